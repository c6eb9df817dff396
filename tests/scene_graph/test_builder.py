"""The builder on bad input: stale and jumping frames are dropped and counted, never smeared."""

import numpy as np
import pytest

from localnav_ros.scene_graph import Frame, FrameStatus, SceneGraphBuilder, SceneGraphConfig, SceneGraphError
from localnav_ros.vocab import load_labelspace

from .conftest import SMALL_CAMERA, S, wall_frame


@pytest.fixture
def builder() -> SceneGraphBuilder:
    return SceneGraphBuilder(SceneGraphConfig(), load_labelspace())


def occupied_x_m(builder: SceneGraphBuilder) -> np.ndarray:
    return builder.map.centers_m(np.flatnonzero(builder.map.logodds.reshape(-1) > 0))[:, 0]


def test_frames_older_than_the_last_integrated_are_dropped_and_counted(builder):
    assert builder.integrate(wall_frame(2 * S, 2.0)) is FrameStatus.INTEGRATED
    assert builder.integrate(wall_frame(1 * S, 3.0)) is FrameStatus.OUT_OF_ORDER
    assert builder.integrate(wall_frame(2 * S, 3.0)) is FrameStatus.OUT_OF_ORDER
    assert builder.frame_counts["out_of_order"] == 2
    assert occupied_x_m(builder).max() < 2.1


def test_a_single_odometry_jump_is_dropped_without_smearing_the_map(builder):
    builder.integrate(wall_frame(S // 10, 2.0))
    assert builder.integrate(wall_frame(2 * S // 10, 2.0, x_m=10.0)) is FrameStatus.POSE_JUMP
    assert builder.integrate(wall_frame(3 * S // 10, 2.0)) is FrameStatus.INTEGRATED
    assert builder.frame_counts["pose_jump"] == 1
    assert occupied_x_m(builder).max() < 2.1


def test_odometry_re_anchored_for_several_frames_resets_the_map(builder):
    builder.integrate(wall_frame(S // 10, 2.0))
    statuses = [builder.integrate(wall_frame((k + 2) * S // 10, 2.0, x_m=10.0)) for k in range(3)]
    assert statuses == [FrameStatus.POSE_JUMP, FrameStatus.POSE_JUMP, FrameStatus.RESET_AFTER_JUMP]
    assert occupied_x_m(builder).min() > 11.9


def test_slow_motion_over_a_long_gap_is_not_a_jump(builder):
    builder.integrate(wall_frame(S, 2.0))
    assert builder.integrate(wall_frame(11 * S, 2.0, x_m=10.0)) is FrameStatus.INTEGRATED


def test_depth_without_any_valid_pixel_is_counted(builder):
    assert builder.integrate(wall_frame(S, np.nan)) is FrameStatus.NO_VALID_DEPTH
    assert builder.frame_counts["no_valid_depth"] == 1


def test_a_depth_image_of_the_wrong_size_raises(builder):
    frame = Frame(S, np.ones((10, 10), dtype=np.float32), np.eye(4), SMALL_CAMERA)
    with pytest.raises(SceneGraphError, match="does not match camera_info"):
        builder.integrate(frame)


def test_a_label_image_of_the_wrong_size_raises(builder):
    with pytest.raises(SceneGraphError, match="label image"):
        builder.integrate(wall_frame(S, 2.0, labels=np.zeros((5, 5), dtype=np.uint16)))


def test_a_pose_that_is_not_a_rotation_raises(builder):
    frame = wall_frame(S, 2.0)
    bad = Frame(S, frame.depth_m, frame.T_map_optical * 2.0, SMALL_CAMERA)
    with pytest.raises(SceneGraphError, match="T_map_optical"):
        builder.integrate(bad)


def test_an_empty_map_gives_an_empty_graph(builder):
    graph = builder.update(5)
    assert graph.stamp_ns == 5 and not graph.objects and not graph.rooms and not graph.frontiers


def test_config_rejects_unknown_parameters_naming_the_known_ones():
    with pytest.raises(SceneGraphError, match="unknown scene-graph parameters \\['voxel_size'\\]"):
        SceneGraphConfig.from_dict({"voxel_size": 0.05})


def test_config_defaults_are_the_papers():
    config = SceneGraphConfig.from_dict({"room_clearance_thresholds_m": [0.4, 0.5]})
    assert (config.voxel_size_m, config.frontier_split_scale_m, config.min_frontier_voxels) == (0.05, 0.5, 45)
    assert config.room_modularity_gamma == 2.0
    assert config.room_clearance_thresholds_m == (0.4, 0.5)
