"""The SRU point-goal planner node: depth + odometry + point goal -> /cmd_vel and status.

Thin: declares parameters, converts messages, and calls
localnav_ros.planner.controller.PlannerController at a fixed rate (5 Hz by default).
On the handheld platform the command is the operator's guidance; it is published the same way.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from localnav_ros.checks import check_range
from localnav_ros.msgs import MsgError, depth_to_metres, header, image_to_numpy, make, pose_msg_to_matrix, stamp_to_ns
from localnav_ros.planner.controller import ControllerConfig, PlannerController
from localnav_ros.planner.errors import PlannerError
from localnav_ros.planner.model import DEFAULT_WEIGHTS, SruPlanner
from localnav_ros.platform.limits import PLATFORM_LIMITS
from localnav_ros.runtime import SENSOR_QOS, Node, run_node
from localnav_ros.runtime.parameters import declare_config, degrees

PARAMETER_NAMES = {
    "safety": "",
    "safety.camera_pitch_down_rad": degrees("camera_pitch_down_deg"),
    "safety.horizontal_fov_rad": degrees("horizontal_fov_deg"),
    "safety.max_deflection_rad": degrees("max_deflection_deg"),
    "safety.memory.duration_s": "obstacle_memory_s",
    "safety.memory.stall_ticks": "stall_ticks",
    "recovery": "recovery_",
    "route": "route_",
}
"""The ControllerConfig's parameters as users know them: flat, angles in degrees; the other
obstacle-memory fields as memory.*. Each config checks its ranges when built, so a value out of
range stops the node at start-up with the parameter's name and range."""


class SruPlannerNode(Node):
    """Publishes TwistStamped (frame base_frame) and localnav_msgs/PlannerStatus every tick."""

    def __init__(self, runtime, **parameter_overrides) -> None:  # noqa: ANN001 - a runtime.Runtime
        super().__init__("sru_planner", runtime, parameter_overrides)
        platform = self.declare_parameter("platform", "quadruped")
        if platform not in PLATFORM_LIMITS:
            raise ValueError(f"platform {platform!r} is not one of {sorted(PLATFORM_LIMITS)}")
        rate_hz = self.declare_parameter("rate_hz", 5.0)
        check_range("rate_hz", rate_hz, 1.0, 50.0, "Hz", error=PlannerError)
        weights = self.declare_parameter("weights_path", "")
        config = declare_config(
            self.declare_parameter, ControllerConfig, names=PARAMETER_NAMES,
            given={"safety.limits": PLATFORM_LIMITS[platform], "safety.nominal_period_s": 1.0 / rate_hz})
        self.odom_frame = self.declare_parameter("odom_frame", "odom")
        self.base_frame = self.declare_parameter("base_frame", "base_link")
        self.controller = PlannerController(config, SruPlanner.load(Path(weights) if weights else DEFAULT_WEIGHTS))
        self.dropped_goals = 0
        self.dropped_depth = 0
        self.cmd_pub = self.create_publisher("geometry_msgs/msg/TwistStamped",
                                             self.declare_parameter("cmd_vel_topic", "cmd_vel"), 10)
        self.status_pub = self.create_publisher("localnav_msgs/msg/PlannerStatus",
                                                self.declare_parameter("status_topic", "localnav/planner_status"), 10)
        self.create_subscription("sensor_msgs/msg/Image",
                                 self.declare_parameter("depth_topic", "zed/zed_node/depth/depth_registered"),
                                 self.on_depth, SENSOR_QOS)
        self.create_subscription("nav_msgs/msg/Odometry", self.declare_parameter("odom_topic", "zed/zed_node/odom"),
                                 self.on_odom, 10)
        self.create_subscription("geometry_msgs/msg/PoseStamped",
                                 self.declare_parameter("goal_topic", "localnav/point_goal"), self.on_goal, 10)
        self.create_subscription("std_msgs/msg/Bool", self.declare_parameter("enable_topic", "localnav/enable"),
                                 self.on_enable, 10)
        self.create_timer(1.0 / rate_hz, self.on_tick)

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def on_depth(self, msg) -> None:  # noqa: ANN001 - sensor_msgs/Image
        # 32FC1 keeps the ZED's -inf (too close), which the safety layer treats as an obstacle.
        try:
            depth_m = image_to_numpy(msg).astype(np.float32) if msg.encoding == "32FC1" else depth_to_metres(msg)
        except MsgError as error:  # not depth at all: counted; depth goes stale and the robot stops
            self.dropped_depth += 1
            self.get_logger().warning(f"dropped depth image ({self.dropped_depth} so far): {error}")
            return
        self.controller.on_depth(depth_m, self._now_ns())

    def on_odom(self, msg) -> None:  # noqa: ANN001 - nav_msgs/Odometry (twist in the child frame)
        twist = msg.twist.twist
        self.controller.on_odom(pose_msg_to_matrix(msg.pose.pose),
                                np.array([twist.linear.x, twist.linear.y, twist.linear.z]),
                                np.array([twist.angular.x, twist.angular.y, twist.angular.z]), self._now_ns())

    def on_goal(self, msg) -> None:  # noqa: ANN001 - geometry_msgs/PoseStamped
        if msg.header.frame_id != self.odom_frame:
            self.dropped_goals += 1
            self.get_logger().warning(f"dropped goal in frame {msg.header.frame_id!r}; send it in {self.odom_frame!r}")
            return
        p = msg.pose.position
        self.controller.set_goal(np.array([p.x, p.y, p.z]), str(stamp_to_ns(msg.header.stamp)), self._now_ns())

    def on_enable(self, msg) -> None:  # noqa: ANN001 - std_msgs/Bool
        self.controller.on_enable(bool(msg.data), self._now_ns())

    def on_tick(self) -> None:
        now_ns = self._now_ns()
        recoveries = self.controller.recovery.count
        out = self.controller.tick(now_ns)
        if self.controller.recovery.count > recoveries:
            self.get_logger().info(f"no progress toward goal {out.goal_id}: turning to a clear heading "
                                   f"(recovery {self.controller.recovery.count})")
        vx, vy, wz = out.command
        twist = make("geometry_msgs/msg/Twist",
                     linear=make("geometry_msgs/msg/Vector3", x=vx, y=vy, z=0.0),
                     angular=make("geometry_msgs/msg/Vector3", x=0.0, y=0.0, z=wz))
        self.cmd_pub.publish(make("geometry_msgs/msg/TwistStamped", header=header(now_ns, self.base_frame),
                                  twist=twist))
        self.status_pub.publish(make("localnav_msgs/msg/PlannerStatus", header=header(now_ns, self.odom_frame),
                                     goal_id=out.goal_id, state=int(out.state),
                                     distance_to_goal_m=out.distance_to_goal_m))


def main(args=None) -> None:  # noqa: ANN001 - ROS argv
    """Run the node on rclpy."""
    run_node(SruPlannerNode, args)


if __name__ == "__main__":
    main()
