"""The Unitree A2-W bridge node: /cmd_vel (TwistStamped) -> /api/sport/request (unitree_api/Request).

Thin: parameters, one subscription, a fixed-rate timer calling localnav_ros.platform.a2w_bridge
(Move while commands are fresh and finite, one StopMove when they are older than 500 ms or hold a
NaN or inf), and exactly one StopMove from destroy_node, which the runtime calls on every way the
node ends (SIGINT, SIGTERM, an exception, the graph being torn down).

`a2_bridge --dds --interface eth0` runs it without ROS on the DDS runtime: the request topic
/api/sport/request is then the DDS topic rt/api/sport/request that Unitree's SDK2 writes.
"""

from __future__ import annotations

import argparse
import logging
import sys

from localnav_ros.adapters.sport_request import to_request_msg
from localnav_ros.platform.a2w_bridge import (
    STOP_MOVE_API_ID,
    BridgeConfig,
    BridgeState,
    bridge_tick,
    on_command,
    shutdown_request,
)
from localnav_ros.platform.limits import PLATFORM_LIMITS
from localnav_ros.runtime import Node, run_node
from localnav_ros.runtime.parameters import declare_config


class A2BridgeNode(Node):
    """Sends a sport-mode request at rate_hz; counts what it sent."""

    def __init__(self, runtime, **parameter_overrides) -> None:  # noqa: ANN001 - a runtime.Runtime
        super().__init__("a2_bridge", runtime, parameter_overrides)
        self.config = declare_config(self.declare_parameter, BridgeConfig,
                                     given={"limits": PLATFORM_LIMITS["quadruped"]})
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
        self.sent["stop_move" if request.api_id == STOP_MOVE_API_ID else "move"] += 1
        self.request_pub.publish(to_request_msg(request))

    def destroy_node(self) -> None:
        """Tell the robot to stop before going away, whatever state a raised callback or a timer
        that never ran left; a second call does nothing, so the robot gets one StopMove."""
        request, self.state = shutdown_request(self.state)
        if request is None:
            return
        try:
            self._send(request)
        finally:
            super().destroy_node()


def main(args=None) -> None:  # noqa: ANN001 - ROS argv
    """Run the node on rclpy, or with a first argument --dds straight on Cyclone DDS (main_dds)."""
    argv = sys.argv[1:] if args is None else list(args)
    if argv[:1] == ["--dds"]:
        main_dds(argv[1:])
        return
    run_node(A2BridgeNode, args)


def main_dds(argv: list[str]) -> None:
    """Run the bridge without ROS, as Unitree's SDK2 talks to the robot: Request samples on the
    DDS topic rt/api/sport/request (unitree_api::msg::dds_::Request_) of --domain on --interface
    (the robot's 192.168.123.x network), parameters from --params-file (docs/DDS.md)."""
    from localnav_ros.runtime.dds_backend import DdsRuntime
    from localnav_ros.runtime.dds_backend import run_node as run_dds_node

    parser = argparse.ArgumentParser(prog="a2_bridge --dds", description=main_dds.__doc__)
    parser.add_argument("--domain", type=int, default=0, help="DDS domain id (Unitree's SDK uses 0)")
    parser.add_argument("--interface", default="", help="network interface name or address, e.g. eth0")
    parser.add_argument("--params-file", action="append", default=[], help="ROS 2 parameter YAML (repeatable)")
    options = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    run_dds_node(A2BridgeNode, DdsRuntime(options.domain, options.interface,
                                          parameter_files=options.params_file))


if __name__ == "__main__":
    main()
