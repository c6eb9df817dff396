"""The Node base class our nodes subclass: an rclpy-shaped API over either runtime.

A node is written once against this class. The runtime passed in decides where it runs: the
deterministic in-process executor (tests, simulator, bag replay) or real rclpy on the robot.
Messages are always rosbags dataclasses built with `localnav_ros.msgs.make`.

Every node also gets, from this class and with no code of its own: a /diagnostics report once a
second (see diagnostics.py), and parameters that are read at start-up unless declared with
`on_change`, so `ros2 param set` either takes effect or is refused with the reason.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

from localnav_ros.runtime.api import Logger, Parameter, QoS, Time
from localnav_ros.runtime.diagnostics import (
    DIAGNOSTICS_PERIOD_S,
    DIAGNOSTICS_TOPIC,
    CallbackFigures,
    DiagnosticsReporter,
    diagnostic_array,
)
from localnav_ros.runtime.errors import RuntimeGraphError
from localnav_ros.runtime.parameters import coerce

ParameterHandler = Callable[[dict[str, Any]], str]
"""Requested changes (name -> value) -> "" when applied, else the reason they are refused."""


class Publisher(Protocol):
    def publish(self, msg: Any) -> None: ...
    def get_subscription_count(self) -> int: ...


class Backend(Protocol):
    """What a runtime provides for one node (see InProcessRuntime and RclpyRuntime)."""

    def declare_parameter(self, name: str, default: Any) -> Any: ...
    def create_publisher(self, typename: str, topic: str, qos: QoS) -> Publisher: ...
    def create_subscription(self, typename: str, topic: str, callback: Callable[[Any], None], qos: QoS) -> Any: ...
    def create_timer(self, period_s: float, callback: Callable[[], None]) -> Any: ...
    def now_ns(self) -> int: ...
    def log(self, level: int, message: str) -> None: ...
    def on_set_parameters(self, handler: ParameterHandler) -> None: ...
    def callback_figures(self) -> list[CallbackFigures]: ...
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
        self._on_change: dict[str, Callable[[Any], None]] = {}
        self._logger = Logger(self._backend.log)
        self._clock = Clock(self._backend)
        self._backend.on_set_parameters(self._on_set_parameters)
        self._diagnostics = DiagnosticsReporter(self._backend.now_ns())
        self._diagnostics_pub = self._backend.create_publisher(
            "diagnostic_msgs/msg/DiagnosticArray", DIAGNOSTICS_TOPIC, QoS(depth=10))
        self._backend.create_timer(DIAGNOSTICS_PERIOD_S, self._publish_diagnostics)

    def get_name(self) -> str:
        return self._name

    def declare_parameter(self, name: str, default: Any, *, on_change: Callable[[Any], None] | None = None) -> Any:
        """Declare a parameter and return its value (file or override, else the default).

        Without on_change the value is read once, here: a later `ros2 param set` is refused.
        With it the parameter is dynamic: a set value of the default's type is passed to
        on_change, which applies it (or raises to refuse it, the error becoming the reason).
        """
        value = self._backend.declare_parameter(name, default)
        self._parameters[name] = Parameter(name, value)
        if on_change is not None:
            self._on_change[name] = on_change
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

    def _on_set_parameters(self, changes: dict[str, Any]) -> str:
        """Apply a parameter change request if every name in it is dynamic; else refuse it whole.

        A node that silently kept the value it read at start-up would show the new value in
        `ros2 param get` while acting on the old one, so a change is applied or refused.
        """
        fixed = sorted(set(changes) - set(self._on_change))
        if fixed:
            return (f"{', '.join(fixed)} of node {self._name!r} is read at start-up; restart the node with the "
                    f"new value (--ros-args -p {fixed[0]}:=<value>, or in its parameter file)")
        try:
            values = {name: coerce(name, value, self._parameters[name].value) for name, value in changes.items()}
        except RuntimeGraphError as error:
            return str(error)
        for name, value in values.items():
            try:
                self._on_change[name](value)
            except Exception as error:  # the node's own check refused it: that is the reason to give
                return f"parameter {name!r} of node {self._name!r} refused {value!r}: {error}"
            self._parameters[name] = Parameter(name, value)
        return ""

    def _publish_diagnostics(self) -> None:
        """This node's health over the last period on /diagnostics (see diagnostics.py)."""
        now_ns = self._backend.now_ns()
        health = self._diagnostics.report(self._backend.callback_figures(), now_ns)
        self._diagnostics_pub.publish(diagnostic_array(self._name, health, now_ns))
