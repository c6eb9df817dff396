"""A stand-in for the parts of rclpy the adapter uses (rclpy cannot be installed here).

It keeps rclpy's call shapes and the behaviours the adapter depends on, taken from rclpy
(Jazzy) itself:
- declaring a parameter runs the on-set-parameters callbacks before the parameter exists on the
  node (`has_parameter` is False then), and a refusal there raises, as rclpy's
  InvalidParameterValueException does; `set_parameters` (what `ros2 param set` calls) returns
  the callbacks' SetParametersResult;
- a logger refuses a second severity from the same call site (rclpy keys a call by file and
  line: "Logger severity cannot be changed between calls");
- publishing on a shut-down context raises, as rclpy's publish does;
- a subscription's topic_name is the resolved name; a middleware without message-lost events
  refuses `event_callbacks` with UnsupportedEventTypeError.
The executor does no work of its own: a test gives `on_spin`, called by each spin_once.
"""

from __future__ import annotations

import sys
import types
from dataclasses import dataclass, field

import pytest

SEVERITIES = {"debug": 10, "info": 20, "warning": 30, "warn": 30, "error": 40, "fatal": 50}


class ContextShutDown(RuntimeError):
    """What rclpy raises for a publish on a shut-down context (RCLError: context is invalid)."""


class FakeLogger:
    def __init__(self, name: str, level: int = 20) -> None:
        self.name, self.level = name, level
        self.records: list[tuple[int, str]] = []
        self._call_sites: dict[tuple[str, int], int] = {}

    def get_effective_level(self) -> int:
        return self.level

    def _log(self, severity: int, message: str) -> bool:
        caller = sys._getframe(2)  # the frame that called debug(), info(), ...
        site = (caller.f_code.co_filename, caller.f_lineno)
        if self._call_sites.setdefault(site, severity) != severity:
            raise ValueError("Logger severity cannot be changed between calls.")
        if severity < self.level:
            return False
        self.records.append((severity, message))
        return True

    def __getattr__(self, name: str):
        if name not in SEVERITIES:
            raise AttributeError(name)
        return lambda message: self._log(SEVERITIES[name], message)


@dataclass
class FakeParameter:
    name: str
    value: object


@dataclass
class SetParametersResult:
    successful: bool = False
    reason: str = ""


class InvalidParameterValueException(Exception):
    pass


class UnsupportedEventTypeError(Exception):
    pass


@dataclass
class SubscriptionEventCallbacks:
    message_lost: object = None


@dataclass
class FakeSubscription:
    msg_class: type
    topic_name: str
    callback: object
    qos: dict
    raw: bool
    event_callbacks: SubscriptionEventCallbacks | None


class FakeContext:
    def __init__(self) -> None:
        self.initialised = False
        self.init_args: dict = {}

    def ok(self) -> bool:
        return self.initialised


class FakeRclpyNode:
    def __init__(self, rclpy: FakeRclpy, name: str, parameter_overrides: list) -> None:
        self.rclpy, self.name = rclpy, name
        self.overrides = {p.name: p.value for p in parameter_overrides}
        self.parameters: dict[str, object] = {}
        self.on_set_callbacks: list = []
        self.published: list[tuple[str, bytes]] = []
        self.subscriptions: list[FakeSubscription] = []
        self.timers: list[tuple[float, object]] = []
        self.logger = FakeLogger(name, rclpy.log_level)
        self.destroyed_while_ok: list[bool] = []

    def declare_parameter(self, name, default):
        value = self.overrides.get(name, default)
        for callback in self.on_set_callbacks:
            result = callback([FakeParameter(name, value)])
            if not result.successful:
                raise InvalidParameterValueException(f"{name}: {result.reason}")
        self.parameters[name] = value
        return types.SimpleNamespace(value=value)

    def has_parameter(self, name):
        return name in self.parameters

    def add_on_set_parameters_callback(self, callback):
        self.on_set_callbacks.append(callback)

    def set_parameters(self, parameters):
        """What the parameter service does for `ros2 param set`: callbacks first, then store."""
        for callback in self.on_set_callbacks:
            result = callback(parameters)
            if not result.successful:
                return [result]
        self.parameters.update({p.name: p.value for p in parameters})
        return [SetParametersResult(successful=True)]

    def create_publisher(self, msg_class, topic, qos):
        def publish(data):
            if not self.rclpy.context.ok():
                raise ContextShutDown(f"failed to publish on {topic}: the context is invalid")
            self.published.append((topic, data))

        def get_subscription_count():
            return sum(s.topic.lstrip("/") == topic.lstrip("/") for s in self.subscriptions)

        return types.SimpleNamespace(publish=publish, get_subscription_count=get_subscription_count)

    def create_subscription(self, msg_class, topic, callback, qos, raw=False, event_callbacks=None):
        if event_callbacks is not None and event_callbacks.message_lost and not self.rclpy.reports_lost_messages:
            raise UnsupportedEventTypeError("message lost events are not supported by this middleware")
        subscription = FakeSubscription(msg_class, topic if topic.startswith("/") else f"/{topic}", callback, qos,
                                        raw, event_callbacks)
        self.subscriptions.append(subscription)
        return subscription

    def create_timer(self, period, callback):
        self.timers.append((period, callback))
        return (period, callback)

    def timer(self, period):
        """The callback the adapter gave rclpy for the one timer of this period."""
        (callback,) = [cb for p, cb in self.timers if p == period]
        return callback

    def get_clock(self):
        return types.SimpleNamespace(now=lambda: types.SimpleNamespace(nanoseconds=self.rclpy.now_ns))

    def get_logger(self):
        return self.logger

    def destroy_node(self):
        self.destroyed_while_ok.append(self.rclpy.context.ok())


@dataclass
class FakeRclpy:
    """The stand-in's state: nodes created, the context, the clock, what spin_once does."""

    nodes: list[FakeRclpyNode] = field(default_factory=list)
    context: FakeContext = field(default_factory=FakeContext)
    now_ns: int = 42
    log_level: int = 20
    reports_lost_messages: bool = True
    on_spin: object = None
    spins: int = 0


def _module(name: str, **members) -> types.ModuleType:
    module = types.ModuleType(name)
    module.__dict__.update(members)
    return module


def _message_module(name: str, *classes: str) -> types.ModuleType:
    return _module(name, **{c: type(c, (), {}) for c in classes})


@pytest.fixture
def fake_rclpy(monkeypatch) -> FakeRclpy:
    """rclpy, rcl_interfaces and the message modules the tests use, replaced for one test."""
    fake = FakeRclpy()

    def init(*, args=None, signal_handler_options=None):
        fake.context.initialised = True
        fake.context.init_args = {"args": args, "signal_handler_options": signal_handler_options}

    def try_shutdown():
        fake.context.initialised = False

    def create_node(name, parameter_overrides):
        fake.nodes.append(FakeRclpyNode(fake, name, parameter_overrides))
        return fake.nodes[-1]

    class ExternalShutdownException(Exception):
        pass

    class SingleThreadedExecutor:
        def __init__(self):
            self.nodes, self.shut_down = [], False

        def add_node(self, node):
            self.nodes.append(node)

        def spin_once(self, timeout_sec=None):
            fake.spins += 1
            if not fake.context.ok():
                raise ExternalShutdownException()
            if fake.on_spin is not None:
                fake.on_spin()

        def shutdown(self, timeout_sec=None):
            self.shut_down = True

    modules = {
        "rclpy": _module("rclpy", ok=fake.context.ok, init=init, try_shutdown=try_shutdown, create_node=create_node),
        "rclpy.parameter": _module("rclpy.parameter", Parameter=lambda name, value: FakeParameter(name, value)),
        "rclpy.qos": _module(
            "rclpy.qos", QoSProfile=lambda **kw: kw, HistoryPolicy=types.SimpleNamespace(KEEP_LAST="keep_last"),
            ReliabilityPolicy=types.SimpleNamespace(RELIABLE="reliable", BEST_EFFORT="best_effort"),
            DurabilityPolicy=types.SimpleNamespace(TRANSIENT_LOCAL="transient_local", VOLATILE="volatile")),
        "rclpy.signals": _module("rclpy.signals", SignalHandlerOptions=types.SimpleNamespace(NO="no", ALL="all")),
        "rclpy.executors": _module("rclpy.executors", SingleThreadedExecutor=SingleThreadedExecutor,
                                   ExternalShutdownException=ExternalShutdownException),
        "rclpy.event_handler": _module("rclpy.event_handler", SubscriptionEventCallbacks=SubscriptionEventCallbacks,
                                       UnsupportedEventTypeError=UnsupportedEventTypeError),
        "rcl_interfaces": _module("rcl_interfaces"),
        "rcl_interfaces.msg": _module("rcl_interfaces.msg", SetParametersResult=SetParametersResult),
        "std_msgs": _module("std_msgs"),
        "std_msgs.msg": _message_module("std_msgs.msg", "String"),
        "diagnostic_msgs": _module("diagnostic_msgs"),
        "diagnostic_msgs.msg": _message_module("diagnostic_msgs.msg", "DiagnosticArray"),
    }
    for name, module in modules.items():
        monkeypatch.setitem(sys.modules, name, module)
    return fake


@pytest.fixture
def rclpy_runtime(fake_rclpy):
    """An RclpyRuntime on the stand-in, shut down after the test (it forwards Python logging meanwhile)."""
    from localnav_ros.runtime.rclpy_backend import RclpyRuntime

    runtime = RclpyRuntime()
    yield runtime
    runtime.shutdown()
