"""The Node base class our nodes subclass: an rclpy-shaped API over either runtime.

A node is written once against this class. The runtime passed in decides where it runs: the
deterministic in-process executor (tests, simulator, bag replay) or real rclpy on the robot.
Messages are always rosbags dataclasses built with `localnav_ros.msgs.make`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

from localnav_ros.runtime.api import QoS, Logger, Parameter, Time


class Publisher(Protocol):
    def publish(self, msg: Any) -> None: ...


class Backend(Protocol):
    """What a runtime provides for one node (see InProcessRuntime and RclpyRuntime)."""

    def declare_parameter(self, name: str, default: Any) -> Any: ...
    def create_publisher(self, typename: str, topic: str, qos: QoS) -> Publisher: ...
    def create_subscription(self, typename: str, topic: str, callback: Callable[[Any], None], qos: QoS) -> Any: ...
    def create_timer(self, period_s: float, callback: Callable[[], None]) -> Any: ...
    def now_ns(self) -> int: ...
    def destroy(self) -> None: ...


class Runtime(Protocol):
    def create_node(self, name: str, overrides: dict[str, Any]) -> Backend: ...


class Clock:
    """The node's clock; sim time in-process, the ROS clock (use_sim_time aware) under rclpy."""

    def __init__(self, backend: Backend) -> None:
        self._backend = backend

    def now(self) -> Time:
        return Time(self._backend.now_ns())


class Node:
    """Base class of every LocalNav node."""

    def __init__(self, name: str, runtime: Runtime, parameter_overrides: dict[str, Any] | None = None) -> None:
        self._name = name
        self._backend = runtime.create_node(name, dict(parameter_overrides or {}))
        self._parameters: dict[str, Parameter] = {}
        self._logger = Logger(name)
        self._clock = Clock(self._backend)

    def get_name(self) -> str:
        return self._name

    def declare_parameter(self, name: str, default: Any) -> Any:
        """Declare a parameter and return its value (file or override, else the default)."""
        value = self._backend.declare_parameter(name, default)
        self._parameters[name] = Parameter(name, value)
        return value

    def get_parameter(self, name: str) -> Parameter:
        try:
            return self._parameters[name]
        except KeyError:
            raise KeyError(f"parameter {name!r} of node {self._name!r} was never declared") from None

    def create_publisher(self, typename: str, topic: str, qos: QoS | int = 10) -> Publisher:
        return self._backend.create_publisher(typename, topic, QoS.of(qos))

    def create_subscription(
        self, typename: str, topic: str, callback: Callable[[Any], None], qos: QoS | int = 10
    ) -> Any:
        return self._backend.create_subscription(typename, topic, callback, QoS.of(qos))

    def create_timer(self, period_s: float, callback: Callable[[], None]) -> Any:
        if not period_s > 0:
            raise ValueError(f"timer period must be positive, got {period_s} s")
        return self._backend.create_timer(float(period_s), callback)

    def get_logger(self) -> Logger:
        return self._logger

    def get_clock(self) -> Clock:
        return self._clock

    def destroy_node(self) -> None:
        self._backend.destroy()
