"""The navigator node: tasks, decisions, scene graph, odometry, planner status -> requests and goals.

Thin: declares every NavigatorConfig field as a parameter, converts messages at the edge and
calls localnav_ros.navigator.navigator.Navigator, whose outputs it publishes. Scene graphs
(hydra_msgs/DsgUpdate, Spark-DSG binary) are decoded with scene_graph.spark_io.from_dsg_bytes
(or an injected graph_decoder) and pass through prompting.StableIds, so the ids match the ones
the prompt composer shows the decider (both see the same /localnav/dsg stream in order).

The navigator works in odom unless `map_frame` names another frame (`map`): then it follows
map_frame -> odom_frame on /tf, composes odometry with it and sends goals back in odom, the
planner's frame (localnav_ros.navigator.map_frame). The scene graph must then be in map_frame too
(the builder with the same `map_frame`, or Hydra).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

from localnav_ros.geometry import quat_to_matrix, yaw_of, yaw_to_quat
from localnav_ros.msgs import header, make, ns_to_stamp, pose_msg_to_matrix
from localnav_ros.navigator.config import NavigatorConfig
from localnav_ros.navigator.goals import PoseGoal
from localnav_ros.navigator.map_frame import MapFrame
from localnav_ros.navigator.navigator import Navigator
from localnav_ros.navigator.types import (
    DecisionIn,
    DecisionRequestOut,
    NavigatorOutput,
    OperatorCommandOut,
    PointGoalOut,
    StatusOut,
)
from localnav_ros.prompting.stable_ids import StableIds
from localnav_ros.runtime import Node, run_node
from localnav_ros.runtime.parameters import declare_config
from localnav_ros.scene_graph.errors import SceneGraphError
from localnav_ros.scene_graph.spark_io import from_dsg_bytes
from localnav_ros.scene_graph.types import SceneGraph
from localnav_ros.vocab import load_labelspace

GraphDecoder = Callable[[bytes], SceneGraph]


class NavigatorNode(Node):
    """Publishes DecisionRequest, PoseStamped point goals (odom frame), PoseCommand, NavStatus.

    Args:
        runtime: the runtime (in-process or rclpy).
        graph_decoder: DsgUpdate.layer_contents -> SceneGraph; default from_dsg_bytes with the
            label space of the `labelspace_path` parameter (none: labels as the graph names them).
    """

    def __init__(self, runtime, graph_decoder: GraphDecoder | None = None,  # noqa: ANN001 - a runtime.Runtime
                 **parameter_overrides: Any) -> None:
        super().__init__("navigator", runtime, parameter_overrides)
        self.navigator = Navigator(declare_config(self.declare_parameter, NavigatorConfig))
        self.odom_frame = self.declare_parameter("odom_frame", "odom")
        map_frame = self.declare_parameter("map_frame", "odom")
        self.map = MapFrame(map_frame, self.odom_frame) if map_frame != self.odom_frame else None
        labelspace_path = self.declare_parameter("labelspace_path", "")
        labelspace = load_labelspace(labelspace_path) if labelspace_path else None
        self.decode = graph_decoder or functools.partial(from_dsg_bytes, labelspace=labelspace)  # picklable
        self.stable_ids = StableIds() if self.declare_parameter("stable_ids", True) else None
        self.bad_graphs = 0
        self.request_pub = self.create_publisher(
            "localnav_msgs/msg/DecisionRequest",
            self.declare_parameter("decision_request_topic", "localnav/decision_request"), 10)
        self.goal_pub = self.create_publisher(
            "geometry_msgs/msg/PoseStamped", self.declare_parameter("point_goal_topic", "localnav/point_goal"), 10)
        self.command_pub = self.create_publisher(
            "localnav_msgs/msg/PoseCommand", self.declare_parameter("pose_command_topic", "localnav/pose_command"), 10)
        self.status_pub = self.create_publisher(
            "localnav_msgs/msg/NavStatus", self.declare_parameter("status_topic", "localnav/status"), 10)
        self.create_subscription("localnav_msgs/msg/Task", self.declare_parameter("task_topic", "localnav/task"),
                                 self.on_task, 10)
        self.create_subscription("localnav_msgs/msg/Decision",
                                 self.declare_parameter("decision_topic", "localnav/decision"), self.on_decision, 10)
        self.create_subscription("hydra_msgs/msg/DsgUpdate", self.declare_parameter("dsg_topic", "localnav/dsg"),
                                 self.on_dsg, 10)
        self.create_subscription("nav_msgs/msg/Odometry", self.declare_parameter("odom_topic", "zed/zed_node/odom"),
                                 self.on_odom, 10)
        self.create_subscription("localnav_msgs/msg/PlannerStatus",
                                 self.declare_parameter("planner_status_topic", "localnav/planner_status"),
                                 self.on_planner_status, 10)
        tf_topic = self.declare_parameter("tf_topic", "/tf")
        if self.map is not None:
            self.create_subscription("tf2_msgs/msg/TFMessage", tf_topic, self.on_tf, 100)
        self.create_timer(1.0 / self.declare_parameter("tick_rate_hz", 10.0), self.on_tick)
        self.create_timer(1.0 / self.declare_parameter("status_rate_hz", 1.0), self.on_status_timer)

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    # -- inputs ---------------------------------------------------------------------------------
    def on_task(self, msg) -> None:  # noqa: ANN001 - localnav_msgs/Task
        self._publish(self.navigator.add_task(msg.task_id, msg.goal_text, self._now_ns()))

    def on_decision(self, msg) -> None:  # noqa: ANN001 - localnav_msgs/Decision
        decision = DecisionIn(msg.request_id, msg.action, msg.argument, bool(msg.valid), msg.invalid_reason)
        self._publish(self.navigator.on_decision(decision, self._now_ns()))

    def on_dsg(self, msg) -> None:  # noqa: ANN001 - hydra_msgs/DsgUpdate
        frame = self.map.map_frame if self.map is not None else self.odom_frame
        if msg.header.frame_id and msg.header.frame_id != frame:
            self.get_logger().warning(
                f"scene graph updates come in frame {msg.header.frame_id!r}, the navigator works in {frame!r}: "
                f"set the navigator's map_frame (and the builder's) to the graph's frame", once=True)
        try:
            graph = self.decode(bytes(msg.layer_contents))
        except SceneGraphError as error:
            self.bad_graphs += 1
            self.get_logger().error(f"dropped scene graph update {msg.sequence_number} ({self.bad_graphs} so far): {error}")
            return
        if self.stable_ids is not None:
            graph, _ = self.stable_ids.update(graph)
        self._publish(self.navigator.on_graph(graph, self._now_ns()))

    def on_odom(self, msg) -> None:  # noqa: ANN001 - nav_msgs/Odometry
        if self.map is not None:
            pose = self.map.pose_in_map(pose_msg_to_matrix(msg.pose.pose))
            if pose is None:
                self.get_logger().warning(f"odometry is dropped until {self.map.map_frame} -> {self.odom_frame} "
                                          f"arrives on /tf (map_frame is {self.map.map_frame!r})", once=True)
                return
            self._publish(self.navigator.on_odometry(*pose, self._now_ns()))
            return
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        yaw_rad = yaw_of(quat_to_matrix((q.x, q.y, q.z, q.w)))
        self._publish(self.navigator.on_odometry((p.x, p.y, p.z), yaw_rad, self._now_ns()))

    def on_tf(self, msg) -> None:  # noqa: ANN001 - tf2_msgs/TFMessage
        for tf in msg.transforms:
            if tf.header.frame_id == self.map.map_frame and tf.child_frame_id == self.odom_frame:
                self.map.update(pose_msg_to_matrix(tf.transform))

    def on_planner_status(self, msg) -> None:  # noqa: ANN001 - localnav_msgs/PlannerStatus
        self._publish(self.navigator.on_planner_status(msg.goal_id, int(msg.state), self._now_ns()))

    def on_tick(self) -> None:
        self._publish(self.navigator.tick(self._now_ns()))

    def on_status_timer(self) -> None:
        self._publish([self.navigator.status(self._now_ns())])

    # -- outputs --------------------------------------------------------------------------------
    def _pose(self, goal: PoseGoal) -> Any:
        """goal as a geometry_msgs/Pose in odom (from the navigator's map frame, when it has one)."""
        if self.map is not None:
            goal = self.map.goal_in_odom(goal)
        x, y, z = goal.position_m
        qx, qy, qz, qw = (float(v) for v in yaw_to_quat(goal.yaw_rad))
        return make("geometry_msgs/msg/Pose", position=make("geometry_msgs/msg/Point", x=x, y=y, z=z),
                    orientation=make("geometry_msgs/msg/Quaternion", x=qx, y=qy, z=qz, w=qw))

    def _publish(self, outputs: list[NavigatorOutput]) -> None:
        for out in outputs:
            head = header(out.stamp_ns, self.odom_frame)
            if isinstance(out, DecisionRequestOut):
                self.request_pub.publish(make(
                    "localnav_msgs/msg/DecisionRequest", header=head, request_id=out.request_id,
                    task_id=out.task_id, goal_text=out.goal_text, history=list(out.history),
                    lookaround_start=ns_to_stamp(out.lookaround_start_ns),
                    lookaround_end=ns_to_stamp(out.lookaround_end_ns), check=out.check_object_id is not None,
                    check_object_id=out.check_object_id or 0))
            elif isinstance(out, PointGoalOut):
                self.goal_pub.publish(make("geometry_msgs/msg/PoseStamped", header=head, pose=self._pose(out.goal)))
            elif isinstance(out, OperatorCommandOut):
                self.command_pub.publish(make("localnav_msgs/msg/PoseCommand", header=head, command=int(out.command),
                                              target=self._pose(out.goal), text=out.text))
            elif isinstance(out, StatusOut):
                self.status_pub.publish(make(
                    "localnav_msgs/msg/NavStatus", header=head, state=int(out.state), task_id=out.task_id,
                    current_action=out.current_action, queries=out.queries, repeats=out.repeats,
                    distance_travelled_m=out.distance_travelled_m))


def main(args=None) -> None:  # noqa: ANN001 - ROS argv
    """Run the node on rclpy."""
    run_node(NavigatorNode, args)


if __name__ == "__main__":
    main()
