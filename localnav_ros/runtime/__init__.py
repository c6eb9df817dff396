"""The node runtime: one rclpy-shaped Node API, run in-process or on real rclpy.

`InProcessRuntime` is the deterministic executor on sim time used by tests, the simulator and bag
replay; `RclpyRuntime` (imported lazily, it needs ROS 2) runs the same node classes on a robot.
"""

from localnav_ros.runtime.api import LATCHED_QOS, SENSOR_QOS, Logger, Parameter, QoS, Time
from localnav_ros.runtime.diagnostics import CallbackStats
from localnav_ros.runtime.errors import RuntimeGraphError
from localnav_ros.runtime.inprocess import InProcessRuntime, RuntimeStats, resolve_topic
from localnav_ros.runtime.node import Node
from localnav_ros.runtime.parameters import load_parameter_file

__all__ = [
    "LATCHED_QOS",
    "SENSOR_QOS",
    "CallbackStats",
    "InProcessRuntime",
    "Logger",
    "Node",
    "Parameter",
    "QoS",
    "RuntimeGraphError",
    "RuntimeStats",
    "Time",
    "load_parameter_file",
    "resolve_topic",
    "run_node",
]


def run_node(node_class, args=None):  # noqa: ANN001 - thin lazy wrapper, see rclpy_backend.run_node
    """Build node_class on real rclpy and spin it (imports rclpy only when called)."""
    from localnav_ros.runtime.rclpy_backend import run_node as _run_node

    _run_node(node_class, args)
