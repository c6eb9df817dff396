"""The node API on real rclpy: the one module of the project that imports rclpy.

Node code only ever sees rosbags message objects. Subscriptions take raw CDR bytes
(`raw=True`) and deserialise them with the project's typestore; publishers serialise with it and
hand rclpy the bytes, which rclpy publishes as they are. The rclpy message classes are imported
only to name the type to the middleware. Parameters are declared on the rclpy node, so
`--ros-args --params-file` and `ros2 param` work as usual.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from localnav_ros.msgs import deserialize, serialize
from localnav_ros.runtime.api import QoS
from localnav_ros.runtime.errors import RuntimeGraphError


def _import_rclpy() -> Any:
    try:
        import rclpy
    except ImportError as exc:
        raise ImportError(
            "rclpy is not importable: source /opt/ros/jazzy/setup.bash (and the workspace with "
            "localnav_msgs, hydra_msgs, unitree_api), or run the graph in-process with `localnav run`"
        ) from exc
    return rclpy


def rclpy_class(typename: str) -> type:
    """The generated rclpy class of 'pkg/msg/Name'."""
    package, kind, name = typename.split("/")
    try:
        return getattr(importlib.import_module(f"{package}.{kind}"), name)
    except (ImportError, AttributeError) as exc:
        raise RuntimeGraphError(f"message package for {typename} is not built in this ROS workspace") from exc


def rclpy_qos(qos: QoS) -> Any:
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=qos.depth,
        reliability=ReliabilityPolicy.RELIABLE if qos.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if qos.transient_local else DurabilityPolicy.VOLATILE,
    )


class _Publisher:
    def __init__(self, publisher: Any, typename: str) -> None:
        self._publisher, self._typename = publisher, typename

    def publish(self, msg: Any) -> None:
        self._publisher.publish(serialize(msg, self._typename))


class _NodeBackend:
    def __init__(self, rclpy_node: Any) -> None:
        self._node = rclpy_node

    def declare_parameter(self, name: str, default: Any) -> Any:
        return self._node.declare_parameter(name, default).value

    def create_publisher(self, typename: str, topic: str, qos: QoS) -> _Publisher:
        return _Publisher(self._node.create_publisher(rclpy_class(typename), topic, rclpy_qos(qos)), typename)

    def create_subscription(self, typename: str, topic: str, callback: Callable[[Any], None], qos: QoS) -> Any:
        def on_bytes(data: bytes) -> None:
            callback(deserialize(data, typename))

        return self._node.create_subscription(rclpy_class(typename), topic, on_bytes, rclpy_qos(qos), raw=True)

    def create_timer(self, period_s: float, callback: Callable[[], None]) -> Any:
        return self._node.create_timer(period_s, callback)

    def now_ns(self) -> int:
        return int(self._node.get_clock().now().nanoseconds)

    def destroy(self) -> None:
        self._node.destroy_node()


class RclpyRuntime:
    """Creates real rclpy nodes for our Node classes and spins them."""

    def __init__(self, args: list[str] | None = None) -> None:
        self._rclpy = _import_rclpy()
        if not self._rclpy.ok():
            self._rclpy.init(args=args)
        self._nodes: list[Any] = []

    def create_node(self, name: str, overrides: dict[str, Any]) -> _NodeBackend:
        from rclpy.parameter import Parameter

        node = self._rclpy.create_node(
            name, parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()]
        )
        self._nodes.append(node)
        return _NodeBackend(node)

    def spin(self) -> None:
        """Spin every node until shutdown (Ctrl-C)."""
        from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

        executor = SingleThreadedExecutor()
        for node in self._nodes:
            executor.add_node(node)
        try:
            executor.spin()
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        finally:
            executor.shutdown()
            for node in self._nodes:
                node.destroy_node()
            if self._rclpy.ok():
                self._rclpy.shutdown()


def run_node(node_class: Callable[..., Any], args: list[str] | None = None) -> None:
    """Entry point of a node executable: build node_class on rclpy and spin it."""
    runtime = RclpyRuntime(args)
    node_class(runtime)
    runtime.spin()
