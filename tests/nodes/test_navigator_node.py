"""The navigator node in-process: tasks, graphs, decisions and odometry in; requests, goals, status out."""

import logging
import math

import numpy as np
import pytest

from localnav_ros.geometry import quat_to_matrix, yaw_of, yaw_to_quat
from localnav_ros.msgs import header, make, stamp_to_ns
from localnav_ros.navigator.config import NavigatorConfig
from localnav_ros.runtime import InProcessRuntime
from localnav_ros.runtime.parameters import config_parameters
from localnav_ros.scene_graph.spark_io import to_dsg_bytes
from localnav_ros.scene_graph.types import ObjectNode, PlaceNode, RoomNode, SceneGraph
from nodes.navigator import NavigatorNode

S = 1_000_000_000
TOPICS = ("/localnav/decision_request", "/localnav/point_goal", "/localnav/pose_command", "/localnav/status")


def corridor() -> SceneGraph:
    """One room: five places along x (0..4 m), a mug O(3) on a shelf at the far end."""
    graph = SceneGraph(stamp_ns=1)
    graph.places = {i: PlaceNode(i, (float(i), 0.0, 0.0), room_id=0) for i in range(5)}
    graph.place_edges = [(i, i + 1) for i in range(4)]
    graph.rooms = {0: RoomNode(0, (2.0, 0.0, 0.0), "kitchen", tuple(range(5)))}
    graph.objects = {3: ObjectNode(3, "mug", (4.6, 0.5, 1.0), (4.5, 0.4, 0.9), (4.7, 0.6, 1.1), room_id=0)}
    return graph


def odometry(stamp_ns, x, y, yaw_rad):
    qx, qy, qz, qw = (float(v) for v in yaw_to_quat(yaw_rad))
    pose = make("geometry_msgs/msg/Pose", position=make("geometry_msgs/msg/Point", x=x, y=y, z=0.6),
                orientation=make("geometry_msgs/msg/Quaternion", x=qx, y=qy, z=qz, w=qw))
    return make("nav_msgs/msg/Odometry", header=header(stamp_ns, "odom"), child_frame_id="zed_camera_link",
                pose=make("geometry_msgs/msg/PoseWithCovariance", pose=pose))


def dsg_update(data: bytes, sequence: int, frame: str = "odom"):
    return make("hydra_msgs/msg/DsgUpdate", header=header(0, frame), full_update=True, sequence_number=sequence,
                layer_contents=np.frombuffer(data, dtype=np.uint8))


def map_to_odom(stamp_ns, x, y, yaw_rad):
    """/tf with map -> odom, as a loop-closing estimator publishes it."""
    qx, qy, qz, qw = (float(v) for v in yaw_to_quat(yaw_rad))
    return make("tf2_msgs/msg/TFMessage", transforms=[make(
        "geometry_msgs/msg/TransformStamped", header=header(stamp_ns, "map"), child_frame_id="odom",
        transform=make("geometry_msgs/msg/Transform", translation=make("geometry_msgs/msg/Vector3", x=x, y=y),
                       rotation=make("geometry_msgs/msg/Quaternion", x=qx, y=qy, z=qz, w=qw)))])


def decision(request_id, action, argument=""):
    return make("localnav_msgs/msg/Decision", request_id=request_id, action=action, argument=argument, valid=True)


@pytest.fixture
def graph_run():
    def start(**overrides):
        runtime = InProcessRuntime()
        node = NavigatorNode(runtime, **overrides)
        seen = {topic: [] for topic in TOPICS}
        for topic in TOPICS:
            runtime.subscribe(topic, seen[topic].append)
        runtime.publish("/localnav/dsg", dsg_update(to_dsg_bytes(corridor()), 1), 1)
        runtime.publish("/zed/zed_node/odom", odometry(2, 0.0, 0.0, 0.0), 2)
        runtime.publish("/localnav/task", make("localnav_msgs/msg/Task", task_id="t1", goal_text="a mug"), 3)
        runtime.spin_until(S // 2)
        return runtime, node, seen

    return start


def test_a_task_is_asked_for_then_navigate_becomes_a_point_goal_facing_the_object(graph_run):
    runtime, node, seen = graph_run()
    (request,) = seen["/localnav/decision_request"]
    assert (request.request_id, request.task_id, request.goal_text, list(request.history)) == ("t1-1", "t1", "a mug", [])
    runtime.publish("/localnav/decision", decision("t1-1", "navigate", "3"), S)
    runtime.spin_until(2 * S)
    (goal,) = seen["/localnav/point_goal"]
    p = goal.pose.position
    assert goal.header.frame_id == "odom" and (p.x, p.y, p.z) == (4.0, 0.0, 0.6)
    q = goal.pose.orientation
    assert yaw_of(quat_to_matrix((q.x, q.y, q.z, q.w))) == pytest.approx(math.atan2(0.5, 0.6))
    assert seen["/localnav/pose_command"] == []  # robot mode
    runtime.publish("/zed/zed_node/odom", odometry(5 * S // 2, 1.8, 0.0, 0.0), 5 * S // 2)
    runtime.publish("/zed/zed_node/odom", odometry(3 * S, 3.79, 0.1, 0.0), 3 * S)  # within the approach tolerance
    runtime.spin_until(4 * S)
    request = seen["/localnav/decision_request"][-1]  # the target check on arrival (check_on_arrival)
    assert (request.request_id, list(request.history)) == ("t1-check1", ["navigate(O(3)): reached"])
    assert (request.check, request.check_object_id) == (True, 3)
    status = seen["/localnav/status"][-1]
    assert (status.task_id, status.state, status.queries, status.current_action) == ("t1", 1, 1, "")
    assert status.distance_travelled_m == pytest.approx(1.8 + math.hypot(1.99, 0.1))
    assert runtime.stats().errors == 0


def test_status_goes_out_at_one_hertz_and_on_every_change(graph_run):
    runtime, node, seen = graph_run()
    runtime.spin_until(5 * S)
    stamps = [stamp_to_ns(s.header.stamp) for s in seen["/localnav/status"]]
    assert stamps[0] < S  # the change to DECIDING, before the first timer tick
    assert [t for t in stamps if t % S == 0] == [S, 2 * S, 3 * S, 4 * S, 5 * S]


def test_a_blocked_planner_fails_the_goal_and_done_ends_the_task(graph_run):
    runtime, node, seen = graph_run(planner_block_grace_s=0.0, check_before_done=False)
    runtime.publish("/localnav/decision", decision("t1-1", "explore", "0"), S)
    runtime.spin_until(2 * S)
    goal_id = str(stamp_to_ns(seen["/localnav/point_goal"][-1].header.stamp))
    runtime.publish("/localnav/planner_status", make("localnav_msgs/msg/PlannerStatus", goal_id=goal_id, state=3), 2 * S)
    runtime.spin_until(3 * S)
    assert list(seen["/localnav/decision_request"][-1].history) == ["explore(R(0)): failed (blocked)"]
    runtime.publish("/localnav/decision", decision("t1-2", "done"), 3 * S)
    runtime.spin_until(4 * S)
    assert seen["/localnav/status"][-1].state == 4  # SUCCEEDED
    assert node.navigator.results[-1].succeeded


def test_handheld_mode_publishes_operator_commands_beside_the_point_goal(graph_run):
    runtime, node, seen = graph_run(mode="handheld")
    runtime.publish("/localnav/decision", decision("t1-1", "navigate", "3"), S)
    runtime.spin_until(2 * S)
    (command,) = seen["/localnav/pose_command"]
    assert command.command == 1 and "mug O(3)" in command.text  # WALK_TO
    assert command.target.position.x == seen["/localnav/point_goal"][0].pose.position.x


def test_every_config_field_is_a_declared_parameter_and_overrides_reach_the_navigator():
    node = NavigatorNode(InProcessRuntime(), history_length=2, goal_tolerance_m=0.5)
    for parameter in config_parameters(NavigatorConfig):
        node.get_parameter(parameter.name)
    assert (node.navigator.config.history_length, node.navigator.config.goal_tolerance_m) == (2, 0.5)
    assert node.get_parameter("odom_topic").value == "zed/zed_node/odom"


def test_a_corrupt_graph_update_is_dropped_and_counted(graph_run):
    runtime, node, seen = graph_run()
    runtime.publish("/localnav/dsg", dsg_update(b"not a graph", 2), S)
    runtime.spin_until(2 * S)
    assert node.bad_graphs == 1 and runtime.stats().errors == 0
    assert node.navigator.status(2 * S).state == 1  # still deciding on the last good graph


def test_with_a_map_frame_odometry_follows_map_to_odom_and_goals_go_to_the_planner_in_odom(caplog):
    """map -> odom: odom turned 90 degrees and 2 m, 1 m off. The robot, at odom (-1, 2) facing -y, is at
    the map origin facing x; the corridor graph is in map, so navigate(O(3)) picks map (4, 0), which
    is odom (-1, -2). A loop closure moving odom 0.5 m along map x moves the resent goal to (-1, -1.5)."""
    runtime = InProcessRuntime()
    NavigatorNode(runtime, map_frame="map")
    seen = {topic: [] for topic in TOPICS}
    for topic in TOPICS:
        runtime.subscribe(topic, seen[topic].append)
    runtime.publish("/localnav/dsg", dsg_update(to_dsg_bytes(corridor()), 1, "map"), 1)
    runtime.publish("/localnav/task", make("localnav_msgs/msg/Task", task_id="t1", goal_text="a mug"), 2)
    with caplog.at_level(logging.WARNING):
        runtime.publish("/zed/zed_node/odom", odometry(3, -1.0, 2.0, -math.pi / 2), 3)
        runtime.spin_until(S // 4)
    assert seen["/localnav/decision_request"] == []  # no pose in map yet
    assert sum("until map -> odom arrives on /tf" in r.getMessage() for r in caplog.records) == 1
    runtime.publish("/tf", map_to_odom(S // 4, 2.0, 1.0, math.pi / 2), S // 4)
    runtime.publish("/zed/zed_node/odom", odometry(S // 2, -1.0, 2.0, -math.pi / 2), S // 2)
    runtime.spin_until(S)
    (request,) = seen["/localnav/decision_request"]
    runtime.publish("/localnav/decision", decision(request.request_id, "navigate", "3"), S)
    runtime.spin_until(2 * S)
    (goal,) = seen["/localnav/point_goal"]
    q = goal.pose.orientation
    assert goal.header.frame_id == "odom"
    assert (goal.pose.position.x, goal.pose.position.y, goal.pose.position.z) == pytest.approx((-1.0, -2.0, 0.6))
    assert yaw_of(quat_to_matrix((q.x, q.y, q.z, q.w))) == pytest.approx(math.atan2(0.5, 0.6) - math.pi / 2)
    runtime.publish("/tf", map_to_odom(2 * S, 2.5, 1.0, math.pi / 2), 2 * S)
    runtime.spin_until(7 * S)  # past goal_resend_s (5 s)
    resent = seen["/localnav/point_goal"][-1]
    assert (resent.pose.position.x, resent.pose.position.y) == pytest.approx((-1.0, -1.5))
    assert runtime.stats().errors == 0


def test_without_a_map_frame_map_to_odom_is_ignored_and_a_graph_in_another_frame_is_warned_about(graph_run, caplog):
    with caplog.at_level(logging.WARNING):
        runtime, node, seen = graph_run()
        runtime.publish("/tf", map_to_odom(S // 2, 2.0, 1.0, math.pi / 2), S // 2)
        runtime.publish("/localnav/decision", decision("t1-1", "navigate", "3"), S)
        runtime.publish("/localnav/dsg", dsg_update(to_dsg_bytes(corridor()), 2, "map"), S)
        runtime.publish("/localnav/dsg", dsg_update(to_dsg_bytes(corridor()), 3, "map"), S)
        runtime.spin_until(2 * S)
    assert node.map is None
    (goal,) = seen["/localnav/point_goal"]
    assert (goal.pose.position.x, goal.pose.position.y) == (4.0, 0.0)
    warnings = [r.getMessage() for r in caplog.records if "scene graph updates come in frame 'map'" in r.getMessage()]
    assert len(warnings) == 1 and "set the navigator's map_frame" in warnings[0]
