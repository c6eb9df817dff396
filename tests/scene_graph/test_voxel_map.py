"""The voxel map: surfaces where the depth says, free space before them, unknown behind, label votes."""

from pathlib import Path

import cv2
import numpy as np
import pytest

from localnav_ros.scene_graph import Frame, PinholeCamera, SceneGraphConfig, SceneGraphError
from localnav_ros.scene_graph.voxel_map import NO_LABEL, VoxelMap
from localnav_ros.sim.graph_scoring import camera_pose

from .conftest import SMALL_CAMERA, wall_frame


def occupied_near(vmap: VoxelMap, xyz_m) -> bool:
    """Whether the voxel holding xyz_m or one of its 26 neighbours is occupied (samples are sparse)."""
    i, j, k = np.floor(np.asarray(xyz_m) / vmap.config.voxel_size_m).astype(int) - vmap.origin
    return bool((vmap.logodds[i - 1 : i + 2, j - 1 : j + 2, k - 1 : k + 2] > 0).any())


def voxel_value(vmap: VoxelMap, array: np.ndarray, xyz_m) -> int:
    ijk = np.floor(np.asarray(xyz_m) / vmap.config.voxel_size_m).astype(int) - vmap.origin
    return int(array[tuple(ijk)])


def test_wall_depth_marks_voxels_at_its_distance():
    vmap = VoxelMap(SceneGraphConfig())
    vmap.integrate(wall_frame(1, 2.0))
    x_occupied = vmap.centers_m(np.flatnonzero(vmap.logodds.reshape(-1) > 0))[:, 0]
    assert len(x_occupied) > 50
    assert x_occupied.min() >= 1.95 and x_occupied.max() <= 2.1
    x_free = vmap.centers_m(np.flatnonzero(vmap.logodds.reshape(-1) < 0))[:, 0]
    assert x_free.min() < 0.5 and 1.8 < x_free.max() < 1.95
    assert voxel_value(vmap, vmap.logodds, (3.0, 0.0, 1.0)) == 0


def test_nan_and_too_close_depth_mark_nothing():
    vmap = VoxelMap(SceneGraphConfig(traversed_radius_m=0.0))  # only what the rays say
    frame = wall_frame(1, 2.0)
    frame.depth_m[:, : SMALL_CAMERA.width // 2] = np.nan
    frame.depth_m[:, SMALL_CAMERA.width // 2 :] = -np.inf
    assert vmap.integrate(frame) == 0
    assert np.count_nonzero(vmap.logodds) == 0


def test_too_far_depth_carves_free_space_up_to_the_range_limit():
    vmap = VoxelMap(SceneGraphConfig(max_range_m=4.0))
    vmap.integrate(wall_frame(1, np.inf))
    assert np.count_nonzero(vmap.logodds > 0) == 0
    assert 3.8 < vmap.centers_m(np.flatnonzero(vmap.logodds.reshape(-1) < 0))[:, 0].max() <= 4.0
    no_carving = VoxelMap(SceneGraphConfig(max_range_m=4.0, carve_too_far=False, traversed_radius_m=0.0))
    no_carving.integrate(wall_frame(1, np.inf))
    assert np.count_nonzero(no_carving.logodds) == 0


def test_labels_fuse_to_the_majority_over_frames():
    vmap = VoxelMap(SceneGraphConfig())
    shape = (SMALL_CAMERA.height, SMALL_CAMERA.width)
    for stamp, label in enumerate([3, 5, 3, 5, 3]):
        vmap.integrate(wall_frame(stamp + 1, 2.0, labels=np.full(shape, label, dtype=np.uint16)))
    assert voxel_value(vmap, vmap.label, (2.0, 0.0, 1.0)) == 3


def test_invalid_labels_cast_no_vote():
    vmap = VoxelMap(SceneGraphConfig(), invalid_labels=frozenset({0}))
    shape = (SMALL_CAMERA.height, SMALL_CAMERA.width)
    vmap.integrate(wall_frame(1, 2.0, labels=np.zeros(shape, dtype=np.uint16)))
    assert voxel_value(vmap, vmap.label, (2.0, 0.0, 1.0)) == NO_LABEL


def test_map_grows_and_keeps_what_it_saw():
    vmap = VoxelMap(SceneGraphConfig())
    vmap.integrate(wall_frame(1, 2.0))
    before = np.count_nonzero(vmap.logodds > 0)
    vmap.integrate(wall_frame(2, 2.0, x_m=-20.0))
    assert voxel_value(vmap, vmap.logodds, (2.0, 0.0, 1.0)) > 0
    assert np.count_nonzero(vmap.logodds > 0) == 2 * before


def test_a_surface_in_the_last_layer_of_the_box_grows_it_so_no_voxel_lies_on_a_face():
    # Found in a validation-split trace run: a wall seen in the box's last x layer left it unchanged,
    # and object extraction then looked up a neighbour past the end of the array.
    vmap = VoxelMap(SceneGraphConfig())
    vmap.integrate(wall_frame(1, 2.0))
    last_layer_m = (vmap.origin[0] + vmap.shape[0] - 0.5) * vmap.config.voxel_size_m
    vmap.integrate(wall_frame(2, 2.0, x_m=last_layer_m - 2.0))
    ijk = np.argwhere(vmap.logodds > 0)
    assert voxel_value(vmap, vmap.logodds, (last_layer_m, 0.0, 1.0)) > 0
    assert ijk.min() >= 1 and np.all(ijk.max(axis=0) <= np.array(vmap.shape) - 2)


def test_a_map_past_its_voxel_limit_raises():
    vmap = VoxelMap(SceneGraphConfig(max_map_voxels=1000))
    with pytest.raises(SceneGraphError, match="max_map_voxels"):
        vmap.integrate(wall_frame(1, 2.0))


def read_redwood_poses(path: Path) -> list[np.ndarray]:
    rows = [line.split() for line in path.read_text().splitlines() if line.strip()]
    return [np.array(rows[i + 1 : i + 5], dtype=float) for i in range(0, len(rows), 5)]


def test_open3d_rgbd_frames_reconstruct_surfaces_where_the_depth_says(realdata):
    root = realdata / "open3d_rgbd" / "examples" / "test_data" / "RGBD"
    poses = read_redwood_poses(root / "trajectory.log")
    camera = PinholeCamera(640, 480, 525.0, 525.0, 319.5, 239.5)
    vmap = VoxelMap(SceneGraphConfig())
    depths = []
    for index, T in enumerate(poses):
        raw = cv2.imread(str(root / "depth" / f"{index:05d}.png"), cv2.IMREAD_UNCHANGED)
        depth = raw.astype(np.float32) / 1000.0
        depth[raw == 0] = np.nan
        depths.append(depth)
        vmap.integrate(Frame(index + 1, depth, T, camera))
    v, u = np.mgrid[4:480:8, 4:640:8]
    d = depths[0][v, u]
    ok = np.isfinite(d) & (d > 0.5)
    rays = np.stack([(u[ok] - camera.cx) / camera.fx, (v[ok] - camera.cy) / camera.fy, np.ones(ok.sum())], axis=1)
    R, t = poses[0][:3, :3], poses[0][:3, 3]
    surface = (rays * d[ok, None]) @ R.T + t
    before = (rays * (0.6 * d[ok, None])) @ R.T + t
    occupied = np.mean([voxel_value(vmap, vmap.logodds, p) > 0 for p in surface])
    free = np.mean([voxel_value(vmap, vmap.logodds, p) < 0 for p in before])
    assert occupied > 0.9
    assert free > 0.9


def test_kimera_float_depth_frame_marks_its_near_surfaces_and_ignores_far_ones(realdata):
    folder = realdata / "kimera_vio_rgbd" / "tests" / "data" / "ForRgbd"
    depth = cv2.imread(str(folder / "depth_img_0.tiff"), cv2.IMREAD_UNCHANGED).astype(np.float32)
    camera = PinholeCamera(720, 480, 415.69219381653056, 415.69219381653056, 360.0, 240.0)
    T_body_sensor = np.array([[0, 0, 1, 0], [-1, 0, 0, 0.05], [0, -1, 0, 0], [0, 0, 0, 1]], dtype=float)
    config = SceneGraphConfig()
    vmap = VoxelMap(config)
    vmap.integrate(Frame(1, depth, T_body_sensor, camera))
    centres = vmap.centers_m(np.flatnonzero(vmap.logodds.reshape(-1) > 0))
    assert len(centres) > 1000
    assert np.linalg.norm(centres - T_body_sensor[:3, 3], axis=1).max() <= config.max_range_m + 0.1
    v, u = np.mgrid[4:480:8, 4:720:8]
    d = depth[v, u]
    near = d < 0.8 * config.max_range_m
    rays = np.stack([(u[near] - camera.cx) / camera.fx, (v[near] - camera.cy) / camera.fy, np.ones(near.sum())], axis=1)
    points = (rays * d[near, None]) @ T_body_sensor[:3, :3].T + T_body_sensor[:3, 3]
    assert np.mean([occupied_near(vmap, p) for p in points]) > 0.95


def test_the_cameras_own_path_is_carved_free_below_it_but_not_across_a_jump():
    config = SceneGraphConfig(traversed_radius_m=0.2, traversed_depth_m=0.45)
    vmap = VoxelMap(config)
    blind = np.full((SMALL_CAMERA.height, SMALL_CAMERA.width), np.nan, dtype=np.float32)
    for stamp, x in enumerate((0.0, 0.5, 3.0)):  # 0.5 m is a step, 2.5 m more is a jump
        vmap.integrate(Frame(stamp, blind, camera_pose(x, 0.0, 0.0, 1.0, 0.0), SMALL_CAMERA))

    def free_at(x, y, z):
        ijk = np.floor(np.array([x, y, z]) / config.voxel_size_m).astype(int) - vmap.origin
        return vmap.logodds[tuple(ijk)] < 0

    assert all(free_at(x, 0.0, 0.8) for x in (0.0, 0.25, 0.5, 3.0))   # along the step and at each stop
    assert free_at(0.25, 0.15, 0.6) and not free_at(0.25, 0.3, 0.8)  # within the radius only
    assert not free_at(0.25, 0.0, 0.5)                                # not deeper than traversed_depth_m
    assert not free_at(1.5, 0.0, 0.8)                                 # the jump is not swept


def test_the_structure_version_moves_with_what_the_extractors_see_not_with_log_odds_or_votes():
    vmap = VoxelMap(SceneGraphConfig())
    labels = np.full((SMALL_CAMERA.height, SMALL_CAMERA.width), 7, dtype=np.uint16)
    vmap.integrate(wall_frame(1, 2.0, labels=labels))
    first = vmap.structure_version
    signs, label = np.sign(vmap.logodds), vmap.label.copy()
    for stamp in range(2, 6):  # the same frame again: log-odds and votes grow, signs and labels stay
        vmap.integrate(wall_frame(stamp, 2.0, labels=labels))
    assert vmap.structure_version == first
    assert np.array_equal(np.sign(vmap.logodds), signs) and np.array_equal(vmap.label, label)
    assert voxel_value(vmap, vmap.votes, (2.0, 0.0, 1.0)) > 1
    vmap.integrate(wall_frame(6, 2.0, labels=np.full_like(labels, 9)))  # votes only: 9 takes no voxel yet
    assert vmap.structure_version == first
    vmap.integrate(wall_frame(7, 1.5, labels=labels))  # a nearer wall: new occupied voxels
    assert vmap.structure_version > first
