"""The simulator as a node: publishes ZED2i-like sensor streams and executes motion commands.

In privileged mode it follows /localnav/point_goal (and /localnav/pose_command LOOK_AROUND) by
teleporting along the shortest path, one 0.5 m step per frame. It only runs in-process: the
closed-loop runner builds it with a Simulation.
"""

from __future__ import annotations

from typing import Any

from localnav_ros.closedloop.simulation import Simulation
from localnav_ros.closedloop.zed import static_transforms
from localnav_ros.geometry import yaw_of
from localnav_ros.msgs import msg_type, pose_msg_to_matrix
from localnav_ros.runtime import LATCHED_QOS, Node

_POSE_COMMAND = msg_type("localnav_msgs/msg/PoseCommand")


class SimulatorNode(Node):
    """Publishes one frame per tick and moves the simulated carrier."""

    def __init__(self, runtime: Any, simulation: Simulation, **overrides: Any) -> None:
        super().__init__("simulator", runtime, overrides)
        self.sim = simulation
        rate_hz = self.declare_parameter("frame_rate_hz", 2.0)
        goal_topic = self.declare_parameter("point_goal_topic", "/localnav/point_goal")
        command_topic = self.declare_parameter("pose_command_topic", "/localnav/pose_command")
        self._publishers: dict[str, Any] = {}
        self._static = self.create_publisher("tf2_msgs/msg/TFMessage", "/tf_static", LATCHED_QOS)
        self._static.publish(static_transforms(self.get_clock().now().nanoseconds, simulation.topics))
        self.create_subscription("geometry_msgs/msg/PoseStamped", goal_topic, self.on_goal, 10)
        self.create_subscription("localnav_msgs/msg/PoseCommand", command_topic, self.on_command, 10)
        self.create_timer(1.0 / rate_hz, self.on_tick)

    def on_goal(self, msg: Any) -> None:
        T = pose_msg_to_matrix(msg.pose)
        if not self.sim.mover.set_goal((T[0, 3], T[1, 3]), yaw_of(T[:3, :3])):
            self.get_logger().warning(f"point goal ({T[0, 3]:.2f}, {T[1, 3]:.2f}) is unreachable")

    def on_command(self, msg: Any) -> None:
        if msg.command == _POSE_COMMAND.LOOK_AROUND:
            self.sim.mover.look_around()

    def on_tick(self) -> None:
        self.sim.step()
        for topic, msg in self.sim.frame(self.get_clock().now().nanoseconds):
            if topic not in self._publishers:
                self._publishers[topic] = self.create_publisher(msg.__msgtype__, topic, 10)
            self._publishers[topic].publish(msg)
