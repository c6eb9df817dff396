"""The simulator as a node: publishes ZED2i-like sensor streams and executes motion commands.

Privileged mode follows /localnav/point_goal (in-place goals turn to their heading) and
/localnav/pose_command LOOK_AROUND by teleporting, one 0.5 m step per frame. Low-level mode walks
the handheld operator to /localnav/pose_command targets, or drives the quadruped with /cmd_vel.
It runs in-process only: the closed-loop runner builds it around a Simulation.
"""

from __future__ import annotations

import math
from typing import Any

from localnav_ros.geometry import yaw_of
from localnav_ros.msgs import msg_type, pose_msg_to_matrix
from localnav_ros.runtime import LATCHED_QOS, Node
from localnav_ros.sim.simulation import Simulation

_COMMAND = msg_type("localnav_msgs/msg/PoseCommand")


class SimulatorNode(Node):
    """Publishes one frame per period and moves the simulated carrier."""

    def __init__(self, runtime: Any, simulation: Simulation, **overrides: Any) -> None:
        super().__init__("simulator", runtime, overrides)
        self.sim = simulation
        period_s = simulation.config.frame_period_s
        self._publishers: dict[str, Any] = {}
        static = simulation.zed.static_messages(self.get_clock().now().nanoseconds)
        for out in static:
            self._publishers[out.topic] = self.create_publisher(out.typename, out.topic, LATCHED_QOS)
            self._publishers[out.topic].publish(out.msg)
        self.create_subscription("geometry_msgs/msg/PoseStamped",
                                 self.declare_parameter("point_goal_topic", "/localnav/point_goal"), self.on_goal, 10)
        self.create_subscription("localnav_msgs/msg/PoseCommand",
                                 self.declare_parameter("pose_command_topic", "/localnav/pose_command"), self.on_command, 10)
        self.create_subscription("geometry_msgs/msg/TwistStamped",
                                 self.declare_parameter("cmd_vel_topic", "/cmd_vel"), self.on_cmd_vel, 10)
        self.create_timer(period_s, self.on_tick)

    def on_goal(self, msg: Any) -> None:
        if self.sim.config.mode != "privileged":
            return
        T = pose_msg_to_matrix(msg.pose)
        (x, y), _ = self.sim.to_map((T[0, 3], T[1, 3]), None)
        if math.hypot(x - self.sim.pose.x_m, y - self.sim.pose.y_m) < 0.3:
            self.sim.turn_to(yaw_of(T[:3, :3]))
        elif not self.sim.go_to((T[0, 3], T[1, 3]), yaw_of(T[:3, :3])):
            self.get_logger().warning(f"point goal ({T[0, 3]:.2f}, {T[1, 3]:.2f}) is unreachable")

    def on_command(self, msg: Any) -> None:
        if msg.command == _COMMAND.LOOK_AROUND:
            self.sim.look_around()
        elif self.sim.config.mode == "lowlevel" and msg.command == _COMMAND.WALK_TO:
            self.sim.go_to((msg.target.position.x, msg.target.position.y), None)
        elif msg.command == _COMMAND.TURN_TO:
            self.sim.turn_to(yaw_of(pose_msg_to_matrix(msg.target)[:3, :3]))

    def on_cmd_vel(self, msg: Any) -> None:
        self.sim.command = (msg.twist.linear.x, msg.twist.linear.y, msg.twist.angular.z)

    def on_tick(self) -> None:
        self.sim.step()
        for out in self.sim.frame(self.get_clock().now().nanoseconds):
            if out.topic not in self._publishers:
                self._publishers[out.topic] = self.create_publisher(out.typename, out.topic, 10)
            self._publishers[out.topic].publish(out.msg)
