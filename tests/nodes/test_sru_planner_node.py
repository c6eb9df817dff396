"""The sru_planner node on the in-process runtime: topics, frames, stops, the deadman, start-up checks
(the a2_bridge node is in test_a2_bridge_node.py)."""

from pathlib import Path

import numpy as np
import pytest
import torch

from localnav_ros.msgs import header, make, matrix_to_pose_msg, numpy_to_image
from localnav_ros.planner.errors import PlannerError
from localnav_ros.planner.model import save_checkpoint
from localnav_ros.planner.policy import SruPolicy, SruPolicyConfig
from localnav_ros.runtime import InProcessRuntime
from nodes.sru_planner import SruPlannerNode

MS = 1_000_000
SMALL = SruPolicyConfig(hidden_size=16, encoder_width=8, attention_dim=16, attention_heads=2,
                        attention_queries=2, actor_hidden=(16,))


@pytest.fixture
def weights(tmp_path) -> Path:
    torch.manual_seed(0)
    path = tmp_path / "policy.pt"
    save_checkpoint(path, SruPolicy(SMALL), seed=0, step=0, source_revision="test", train_config={})
    return path


def _odom(stamp_ns: int, x_m: float):
    pose = matrix_to_pose_msg(np.array([[1, 0, 0, x_m], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], float))
    return make("nav_msgs/msg/Odometry", header=header(stamp_ns, "odom"), child_frame_id="zed_camera_link",
                pose=make("geometry_msgs/msg/PoseWithCovariance", pose=pose))


def _depth(stamp_ns: int, metres: float = 4.0):
    return numpy_to_image(np.full((360, 640), metres, np.float32), "32FC1",
                          header(stamp_ns, "zed_left_camera_frame_optical"))


def _goal(stamp_ns: int, x_m: float, frame: str = "odom"):
    return make("geometry_msgs/msg/PoseStamped", header=header(stamp_ns, frame),
                pose=make("geometry_msgs/msg/Pose", position=make("geometry_msgs/msg/Point", x=x_m),
                          orientation=make("geometry_msgs/msg/Quaternion", w=1.0)))


def _graph(weights: Path, **overrides):
    rt = InProcessRuntime()
    node = SruPlannerNode(rt, weights_path=str(weights), **overrides)
    cmds, statuses = [], []
    rt.subscribe("/cmd_vel", cmds.append)
    rt.subscribe("/localnav/planner_status", statuses.append)
    return rt, node, cmds, statuses


def _feed(rt, t_ns: int, x_m: float = 0.0, depth_m: float = 4.0) -> None:
    rt.publish("/zed/zed_node/depth/depth_registered", _depth(t_ns, depth_m), t_ns)
    rt.publish("/zed/zed_node/odom", _odom(t_ns, x_m), t_ns)
    rt.publish("/localnav/enable", make("std_msgs/msg/Bool", data=True), t_ns)


def test_fresh_inputs_and_a_goal_give_a_base_link_command_and_moving_status(weights):
    rt, node, cmds, statuses = _graph(weights, require_enable=True)
    rt.publish("/localnav/point_goal", _goal(0, 5.0), 0)
    for k in range(1, 11):
        _feed(rt, k * 100 * MS)
        rt.spin_until(k * 100 * MS + 1)
    assert len(cmds) == 5  # 1 s at 5 Hz
    assert cmds[-1].header.frame_id == "base_link"
    assert statuses[-1].state == 1 and statuses[-1].distance_to_goal_m == pytest.approx(5.0)
    assert rt.stats().callbacks and all(s.errors == 0 for s in rt.stats().callbacks.values())


def test_the_route_parameters_reach_the_controller(weights):
    _, on, _, _ = _graph(weights)
    _, off, _, _ = _graph(weights, route_lookahead_m=0.0, route_range_m=3.0)
    assert on.controller.route.enabled and on.controller.route.config.range_m == 4.0
    assert not off.controller.route.enabled and off.controller.route.config.range_m == 3.0


def test_stale_odometry_stops_the_robot_and_reports_stale(weights):
    rt, node, cmds, statuses = _graph(weights)
    rt.publish("/localnav/point_goal", _goal(0, 5.0), 0)
    _feed(rt, 100 * MS)
    for k in range(2, 20):  # the operator holds the deadman throughout
        rt.publish("/localnav/enable", make("std_msgs/msg/Bool", data=True), k * 100 * MS)
    rt.spin_until(2000 * MS)
    assert statuses[-1].state == 4
    twist = cmds[-1].twist
    assert (twist.linear.x, twist.linear.y, twist.angular.z) == (0.0, 0.0, 0.0)


def test_a_goal_within_tolerance_is_reached_and_a_goal_in_another_frame_is_dropped(weights):
    rt, node, cmds, statuses = _graph(weights)
    rt.publish("/localnav/point_goal", _goal(0, 0.5, frame="map"), 0)
    _feed(rt, 100 * MS, x_m=0.0)
    rt.spin_until(250 * MS)
    assert statuses[-1].state == 0 and node.dropped_goals == 1
    rt.publish("/localnav/point_goal", _goal(300 * MS, 0.5), 300 * MS)
    _feed(rt, 300 * MS, x_m=0.0)
    rt.spin_until(450 * MS)
    assert statuses[-1].state == 2


def test_without_the_enable_input_the_planner_is_blocked(weights):
    rt, node, cmds, statuses = _graph(weights)
    rt.publish("/localnav/point_goal", _goal(0, 5.0), 0)
    rt.publish("/zed/zed_node/depth/depth_registered", _depth(100 * MS), 100 * MS)
    rt.publish("/zed/zed_node/odom", _odom(100 * MS, 0.0), 100 * MS)
    rt.spin_until(250 * MS)
    assert statuses[-1].state == 3 and cmds[-1].twist.linear.x == 0.0


def _hold_then_release(rt, release_ns: int, end_ns: int) -> None:
    """Depth and odometry every 100 ms until end_ns; the enable only until release_ns."""
    for t in range(100 * MS, end_ns, 100 * MS):
        rt.publish("/zed/zed_node/depth/depth_registered", _depth(t), t)
        rt.publish("/zed/zed_node/odom", _odom(t, 0.0), t)
        if t <= release_ns:
            rt.publish("/localnav/enable", make("std_msgs/msg/Bool", data=True), t)


def test_the_deadman_is_hold_to_move_by_default_and_latching_is_an_opt_in(weights):
    held, _, _, statuses = _graph(weights, stall_ticks=0)
    latched, _, _, latched_statuses = _graph(weights, stall_ticks=0, enable_latching=True)
    for rt in (held, latched):
        rt.publish("/localnav/point_goal", _goal(0, 5.0), 0)
        _hold_then_release(rt, release_ns=1000 * MS, end_ns=2500 * MS)
        rt.spin_until(2500 * MS)
    by_time = {s.header.stamp.sec * 1000 + s.header.stamp.nanosec // MS: s.state for s in statuses}
    assert by_time[1400] == 1 and by_time[1600] == 3  # moving; blocked at the first tick past 0.5 s
    assert latched_statuses[-1].state == 1


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ({"stop_distance_m": -0.1}, r"^stop_distance_m=-0.1 is out of range: set it within \(0, 2\] m$"),
        ({"enable_timeout_s": 0.0}, r"^enable_timeout_s=0 .*set enable_latching: true$"),
        ({"camera_pitch_down_deg": 100.0}, r"^camera_pitch_down_deg=100 .*\[-90, 90\] deg$"),
        ({"recovery_window_s": -4.0}, r"^recovery_window_s=-4 .*\[0, 60\] s$"),
        ({"rate_hz": 0.0}, r"^rate_hz=0 is out of range: set it within \[1, 50\] Hz$"),
    ],
)
def test_a_parameter_out_of_range_stops_the_planner_at_start_up_naming_it_and_its_range(weights, override, message):
    with pytest.raises(PlannerError, match=message):
        SruPlannerNode(InProcessRuntime(), weights_path=str(weights), **override)
