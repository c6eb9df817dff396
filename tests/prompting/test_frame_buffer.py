"""The frame buffer: pairing RGB with pose and depth, thinning, the look-around window."""

from __future__ import annotations

import numpy as np

from localnav_ros.prompting.frame_buffer import FrameBuffer, FrameBufferConfig
from tests.prompting.scenes import K_640, camera_at

MS = 1_000_000


def rgb(value: int = 50) -> np.ndarray:
    return np.full((360, 640, 3), value, dtype=np.uint8)


def test_an_rgb_image_without_a_near_pose_is_dropped_and_counted() -> None:
    buffer = FrameBuffer()
    assert not buffer.add_rgb(100 * MS, rgb(), K_640)
    buffer.add_pose(300 * MS, camera_at((0.0, 0.0, 1.0), 0.0))
    assert not buffer.add_rgb(100 * MS, rgb(), K_640)
    assert buffer.dropped["no_pose"] == 2 and buffer.latest() is None


def test_an_rgb_image_that_arrives_before_its_pose_is_paired_when_the_pose_comes() -> None:
    buffer = FrameBuffer()
    buffer.add_pose(0, camera_at((1.0, 0.0, 1.0), 0.0))
    assert not buffer.add_rgb(500 * MS, rgb(), K_640)  # its pose is still on the way
    buffer.add_pose(502 * MS, camera_at((2.0, 0.0, 1.0), 0.0))
    assert buffer.latest().T_map_optical[0, 3] == 2.0 and buffer.latest().stamp_ns == 500 * MS
    assert buffer.dropped["no_pose"] == 0


def test_rgb_takes_the_nearest_pose_and_depth() -> None:
    buffer = FrameBuffer()
    buffer.add_pose(90 * MS, camera_at((1.0, 0.0, 1.0), 0.0))
    buffer.add_pose(130 * MS, camera_at((2.0, 0.0, 1.0), 0.0))
    buffer.add_pose(110 * MS, camera_at((3.0, 0.0, 1.0), 0.0))  # arrives late
    buffer.add_depth(105 * MS, np.full((360, 640), 2.5, np.float32))
    assert buffer.add_rgb(112 * MS, rgb(), K_640)
    frame = buffer.latest()
    assert frame.T_map_optical[0, 3] == 3.0
    assert frame.depth_m.shape == (180, 320) and float(frame.depth_m[0, 0]) == 2.5


def test_a_large_image_is_stored_at_the_prompt_size_with_its_intrinsics() -> None:
    buffer = FrameBuffer()
    buffer.add_pose(0, camera_at((0.0, 0.0, 1.0), 0.0))
    K = np.array([[640.0, 0.0, 639.5], [0.0, 640.0, 359.5], [0.0, 0.0, 1.0]])
    buffer.add_rgb(0, np.zeros((720, 1280, 3), np.uint8), K)
    frame = buffer.latest()
    assert frame.rgb.shape == (360, 640, 3)
    np.testing.assert_allclose(frame.K, K_640)


def test_history_is_thinned_and_the_window_selects_by_stamp() -> None:
    buffer = FrameBuffer(FrameBufferConfig(keep_rate_hz=2.0, window_s=3.0))
    for i in range(60):  # 15 Hz for 4 s
        stamp = i * 1000 * MS // 15
        buffer.add_pose(stamp, camera_at((0.0, 0.0, 1.0), 0.1 * i))
        buffer.add_rgb(stamp, rgb(), K_640)
    kept = buffer.between(0, 10_000 * MS)
    stamps = [f.stamp_ns for f in kept]
    assert all(b - a >= 500 * MS for a, b in zip(stamps, stamps[1:]))
    assert stamps[0] >= buffer.latest().stamp_ns - 3000 * MS
    assert [f.stamp_ns for f in buffer.between(2000 * MS, 3000 * MS)] == [s for s in stamps if 2000 * MS <= s <= 3000 * MS]
    assert buffer.latest().stamp_ns == 59 * 1000 * MS // 15


def test_depth_that_arrives_after_its_rgb_image_fills_the_paired_frame() -> None:
    buffer = FrameBuffer(FrameBufferConfig(keep_rate_hz=10.0))
    buffer.add_pose(0, camera_at((0.0, 0.0, 1.0), 0.0))
    assert buffer.add_rgb(0, rgb(), K_640) and buffer.latest().depth_m is None
    buffer.add_depth(500 * MS, np.full((360, 640), 2.0, dtype=np.float32))  # another frame's depth
    assert buffer.latest().depth_m is None
    buffer.add_depth(20 * MS, np.full((360, 640), 3.0, dtype=np.float32))
    assert buffer.latest().depth_m.shape == (180, 320) and float(buffer.latest().depth_m[0, 0]) == 3.0
    assert buffer.between(0, 0)[0].depth_m is not None
