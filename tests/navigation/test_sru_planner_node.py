"""The sru_planner and a2_bridge nodes on the in-process runtime: topics, frames, stops."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from localnav_ros.msgs import header, make, matrix_to_pose_msg, numpy_to_image
from localnav_ros.navigation.sru_model import save_checkpoint
from localnav_ros.navigation.sru_policy import SruPolicy, SruPolicyConfig
from localnav_ros.runtime import InProcessRuntime
from nodes.a2_bridge import A2BridgeNode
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


def test_the_bridge_turns_cmd_vel_into_moves_then_one_stop_move_and_stops_on_shutdown():
    rt = InProcessRuntime()
    node = A2BridgeNode(rt)
    requests = []
    rt.subscribe("/api/sport/request", requests.append)
    twist = make("geometry_msgs/msg/Twist", linear=make("geometry_msgs/msg/Vector3", x=2.0),
                 angular=make("geometry_msgs/msg/Vector3", z=0.3))
    rt.publish("/cmd_vel", make("geometry_msgs/msg/TwistStamped", header=header(0, "base_link"), twist=twist), 0)
    rt.spin_until(1000 * MS)
    api = [r.header.identity.api_id for r in requests]
    assert api.count(1008) == 10 and api[-1] == 1003 and api.count(1003) == 1  # 20 Hz for 500 ms
    assert json.loads(requests[0].parameter) == {"x": 1.5, "y": 0.0, "z": 0.3}
    node.destroy_node()
    rt.spin_until(1100 * MS)
    assert requests[-1].header.identity.api_id == 1003 and len(requests) == 12
