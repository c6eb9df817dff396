"""Pairing depth with labels, poses, camera and extrinsic; dropping what cannot be completed."""

import numpy as np

from localnav_ros.scene_graph import FrameAssembler, chain_static_transforms

from .conftest import SMALL_CAMERA

MS = 1_000_000


def ready_assembler() -> FrameAssembler:
    frames = FrameAssembler(pose_tolerance_ns=20 * MS, label_timeout_ns=300 * MS)
    frames.camera = SMALL_CAMERA
    frames.T_base_optical = np.eye(4)
    return frames


def depth() -> np.ndarray:
    return np.full((SMALL_CAMERA.height, SMALL_CAMERA.width), 2.0, dtype=np.float32)


def test_depth_waits_for_its_labels_and_takes_the_nearest_pose():
    frames = ready_assembler()
    T = np.eye(4)
    T[0, 3] = 1.0
    frames.add_pose(95 * MS, T)
    frames.add_depth(100 * MS, depth())
    assert frames.pop_ready() == []
    frames.add_labels(100 * MS, np.ones((SMALL_CAMERA.height // 2, SMALL_CAMERA.width // 2), dtype=np.uint16))
    (frame,) = frames.pop_ready()
    assert frame.T_map_optical[0, 3] == 1.0 and frame.labels.shape == frame.depth_m.shape


def test_depth_without_labels_is_integrated_bare_after_the_timeout():
    frames = ready_assembler()
    frames.add_pose(100 * MS, np.eye(4))
    frames.add_pose(500 * MS, np.eye(4))
    frames.add_depth(100 * MS, depth())
    frames.add_depth(500 * MS, depth())
    (frame,) = frames.pop_ready()
    assert frame.stamp_ns == 100 * MS and frame.labels is None and frames.drops["no_labels"] == 1


def test_depth_without_camera_info_or_pose_is_dropped_and_counted():
    frames = FrameAssembler()
    frames.add_depth(1, depth())
    assert frames.drops["no_camera_info"] == 1
    frames = ready_assembler()
    frames.add_pose(500 * MS, np.eye(4))
    frames.add_depth(100 * MS, depth())
    frames.add_labels(100 * MS, np.ones(depth().shape, dtype=np.uint16))
    assert frames.pop_ready() == [] and frames.drops["no_pose"] == 1


def test_static_transforms_chain_from_base_to_optical():
    a, b = np.eye(4), np.eye(4)
    a[1, 3], b[2, 3] = 0.06, 0.01
    static = {"left": ("base", a), "optical": ("left", b)}
    assert np.allclose(chain_static_transforms(static, "base", "optical")[:3, 3], (0.0, 0.06, 0.01))
    assert chain_static_transforms(static, "base", "right") is None
