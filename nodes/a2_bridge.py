"""The Unitree A2-W bridge node: /cmd_vel (TwistStamped) -> /api/sport/request (unitree_api/Request).

Thin: parameters, one subscription, a fixed-rate timer calling localnav_ros.navigation.bridge
(Move while commands are fresh, one StopMove when they are older than 500 ms), and a StopMove
on shutdown.
"""

from __future__ import annotations

from localnav_ros.navigation.bridge import BridgeConfig, BridgeState, bridge_tick, on_command, shutdown_request, to_request_msg
from localnav_ros.navigation.safety import PLATFORM_LIMITS
from localnav_ros.runtime import Node, run_node


class A2BridgeNode(Node):
    """Sends a sport-mode request at rate_hz; counts what it sent."""

    def __init__(self, runtime, **parameter_overrides) -> None:  # noqa: ANN001 - a runtime.Runtime
        super().__init__("a2_bridge", runtime, parameter_overrides)
        self.config = BridgeConfig(rate_hz=self.declare_parameter("rate_hz", 20.0),
                                   command_timeout_s=self.declare_parameter("command_timeout_s", 0.5),
                                   limits=PLATFORM_LIMITS["quadruped"])
        self.state = BridgeState()
        self.sent = {"move": 0, "stop_move": 0}
        self.request_pub = self.create_publisher("unitree_api/msg/Request",
                                                 self.declare_parameter("request_topic", "api/sport/request"), 10)
        self.create_subscription("geometry_msgs/msg/TwistStamped", self.declare_parameter("cmd_vel_topic", "cmd_vel"),
                                 self.on_cmd_vel, 10)
        self.create_timer(1.0 / self.config.rate_hz, self.on_tick)

    def on_cmd_vel(self, msg) -> None:  # noqa: ANN001 - geometry_msgs/TwistStamped
        t = msg.twist
        self.state = on_command(self.state, (t.linear.x, t.linear.y, t.angular.z), self.get_clock().now().nanoseconds)

    def on_tick(self) -> None:
        request, self.state = bridge_tick(self.config, self.state, self.get_clock().now().nanoseconds)
        if request is not None:
            self._send(request)

    def _send(self, request) -> None:  # noqa: ANN001 - bridge.SportRequest
        self.sent["stop_move" if request.api_id == 1003 else "move"] += 1
        self.request_pub.publish(to_request_msg(request))

    def destroy_node(self) -> None:
        """Tell the robot to stop before going away."""
        request, self.state = shutdown_request(self.state)
        self._send(request)
        super().destroy_node()


def main(args=None) -> None:  # noqa: ANN001 - ROS argv
    """Run the node on rclpy."""
    run_node(A2BridgeNode, args)


if __name__ == "__main__":
    main()
