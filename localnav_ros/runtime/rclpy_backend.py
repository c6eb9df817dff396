"""The node API on real rclpy: the one module of the project that imports rclpy.

Node code only ever sees rosbags message objects. Subscriptions take raw CDR bytes
(`raw=True`) and deserialise them with the project's typestore; publishers serialise with it and
hand rclpy the bytes, which rclpy publishes as they are. The rclpy message classes are imported
only to name the type to the middleware. Parameters are declared on the rclpy node, so
`--ros-args --params-file` and `ros2 param` work as usual.

What this adds to a plain rclpy node, so that a node behaves on the robot as it does in-process:

- every callback runs through `diagnostics.run_counted`: an exception is counted, logged with the
  node, the callback and a traceback, and the node goes on (rclpy's executor would end the
  process), and the counts feed the node's /diagnostics;
- the project's Python logging (`localnav_ros.*`) and each node's Logger write to the node's
  rclpy logger, so to /rosout, at the level `--ros-args --log-level` sets;
- a parameter change (`ros2 param set`) is refused with the reason unless the node declared the
  parameter with `on_change` (Node._on_set_parameters);
- `run_node` handles SIGINT and SIGTERM itself and calls the node's destroy_node() before the
  rclpy context shuts down, so a node's last message (the A2-W bridge's StopMove) still goes
  out. rclpy's own signal handler shuts every context down from its signal thread first, and
  `Context.on_shutdown` callbacks run only after that, too late to publish.
"""

from __future__ import annotations

import importlib
import logging
import signal
import threading
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

from localnav_ros.msgs import deserialize, serialize
from localnav_ros.runtime.api import QoS
from localnav_ros.runtime.diagnostics import CallbackFigures, CallbackStats, run_counted
from localnav_ros.runtime.errors import RuntimeGraphError

SPIN_PERIOD_S = 0.1
"""Longest wait for work in one spin before the loop looks for a stop request (SIGINT, SIGTERM):
Python runs a signal handler only between bytecodes, never inside rcl's wait."""
FORWARDED_LOGGERS = ("localnav_ros",)
"""Python loggers whose records go to the node's rclpy logger."""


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


def log_at(logger: Any, level: int, message: str) -> None:
    """message on an rclpy logger at the severity of a Python logging level.

    One call site per severity: rclpy keys a log call by its file and line and refuses a second
    severity from the same line ("Logger severity cannot be changed between calls").
    """
    if level >= logging.CRITICAL:
        logger.fatal(message)
    elif level >= logging.ERROR:
        logger.error(message)
    elif level >= logging.WARNING:
        logger.warning(message)
    elif level >= logging.INFO:
        logger.info(message)
    else:
        logger.debug(message)


class RclpyLogHandler(logging.Handler):
    """Forwards Python log records to an rclpy logger, prefixed with the record's logger name."""

    def __init__(self, logger: Any) -> None:
        super().__init__()
        self._logger = logger

    def emit(self, record: logging.LogRecord) -> None:
        try:
            log_at(self._logger, record.levelno, f"[{record.name}] {self.format(record)}")
        except Exception:  # a log record must never take the node down
            self.handleError(record)


@dataclass(eq=False)
class _Tracked:
    """A callback's figures: its label in /diagnostics, counts, and messages the middleware lost."""

    label: str
    is_input: bool
    stats: CallbackStats = field(default_factory=CallbackStats)
    dropped: int | None = 0


class _Publisher:
    def __init__(self, publisher: Any, typename: str) -> None:
        self._publisher, self._typename = publisher, typename

    def publish(self, msg: Any) -> None:
        self._publisher.publish(serialize(msg, self._typename))

    def get_subscription_count(self) -> int:
        return self._publisher.get_subscription_count()


class _NodeBackend:
    def __init__(self, rclpy_node: Any) -> None:
        self.node = rclpy_node
        self._logger = rclpy_node.get_logger()
        self._tracked: list[_Tracked] = []
        self._destroyed = False

    def declare_parameter(self, name: str, default: Any) -> Any:
        return self.node.declare_parameter(name, default).value

    def create_publisher(self, typename: str, topic: str, qos: QoS) -> _Publisher:
        return _Publisher(self.node.create_publisher(rclpy_class(typename), topic, rclpy_qos(qos)), typename)

    def create_subscription(self, typename: str, topic: str, callback: Callable[[Any], None], qos: QoS) -> Any:
        from rclpy.event_handler import SubscriptionEventCallbacks, UnsupportedEventTypeError

        tracked = _Tracked(topic, True)

        def on_bytes(data: bytes) -> None:
            callback(deserialize(data, typename))

        def on_lost(info: Any) -> None:
            tracked.dropped = (tracked.dropped or 0) + int(info.total_count_change)

        arguments = (rclpy_class(typename), topic, self._guarded(tracked, on_bytes), rclpy_qos(qos))
        try:
            subscription = self.node.create_subscription(
                *arguments, raw=True, event_callbacks=SubscriptionEventCallbacks(message_lost=on_lost))
        except UnsupportedEventTypeError:  # this middleware does not report lost messages
            subscription = self.node.create_subscription(*arguments, raw=True)
            tracked.dropped = None
        tracked.label = subscription.topic_name
        self._tracked.append(tracked)
        return subscription

    def create_timer(self, period_s: float, callback: Callable[[], None]) -> Any:
        tracked = _Tracked(f"timer {callback.__name__}", False, dropped=None)
        self._tracked.append(tracked)
        return self.node.create_timer(period_s, self._guarded(tracked, callback))

    def _guarded(self, tracked: _Tracked, callback: Callable[..., None]) -> Callable[..., None]:
        """callback counted and isolated: an exception is logged with its context, not raised into rclpy."""

        def run(*args: Any) -> None:
            error = run_counted(tracked.stats, callback, *args)
            if error is not None:
                self._logger.error(f"callback on {tracked.label} raised (error {tracked.stats.errors} so far); "
                                   f"the node goes on:\n{''.join(traceback.format_exception(error)).rstrip()}")

        return run

    def now_ns(self) -> int:
        return int(self.node.get_clock().now().nanoseconds)

    def log(self, level: int, message: str) -> None:
        log_at(self._logger, level, message)

    def on_set_parameters(self, handler: Callable[[dict[str, Any]], str]) -> None:
        """Answer every parameter set request with handler's verdict.

        rclpy also calls this while a parameter is being declared (it is not on the node yet):
        that is no change to judge.
        """
        from rcl_interfaces.msg import SetParametersResult

        def on_set(parameters: list[Any]) -> Any:
            changes = {p.name: p.value for p in parameters if self.node.has_parameter(p.name)}
            reason = handler(changes) if changes else ""
            return SetParametersResult(successful=not reason, reason=reason)

        self.node.add_on_set_parameters_callback(on_set)

    def callback_figures(self) -> list[CallbackFigures]:
        return [CallbackFigures.of(t.label, t.is_input, t.stats, t.dropped) for t in self._tracked]

    def destroy(self) -> None:
        """Destroy the rclpy node once (a node's destroy_node and the runtime's shutdown both ask)."""
        if not self._destroyed:
            self._destroyed = True
            self.node.destroy_node()


class RclpyRuntime:
    """Creates real rclpy nodes for our Node classes, spins them, and shuts down in order."""

    def __init__(self, args: list[str] | None = None) -> None:
        self._rclpy = _import_rclpy()
        if not self._rclpy.ok():
            from rclpy.signals import SignalHandlerOptions

            # No rclpy signal handler: it would shut the context down before destroy_node ran.
            self._rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        self._backends: list[_NodeBackend] = []
        self._log_handler: RclpyLogHandler | None = None
        self._log_levels: dict[str, int] = {}

    def create_node(self, name: str, overrides: dict[str, Any]) -> _NodeBackend:
        from rclpy.parameter import Parameter

        node = self._rclpy.create_node(
            name, parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()]
        )
        backend = _NodeBackend(node)
        self._backends.append(backend)
        if self._log_handler is None:
            self._forward_python_logging(node.get_logger())
        return backend

    def _forward_python_logging(self, rclpy_logger: Any) -> None:
        """Send the project's Python log records to rclpy_logger, at its level.

        rcutils and Python number the severities alike (DEBUG 10 ... FATAL/CRITICAL 50), so the
        rclpy logger's effective level (`--ros-args --log-level`) is the Python level too.
        """
        self._log_handler = RclpyLogHandler(rclpy_logger)
        for name in FORWARDED_LOGGERS:
            python_logger = logging.getLogger(name)
            self._log_levels[name] = python_logger.level
            python_logger.addHandler(self._log_handler)
            python_logger.setLevel(int(rclpy_logger.get_effective_level()))

    def spin(self, stop: threading.Event) -> None:
        """Spin every node until stop is set (SIGINT, SIGTERM), the context shuts down or a
        KeyboardInterrupt comes from elsewhere (a SIGINT handler other than ours): each is a stop."""
        from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

        executor = SingleThreadedExecutor()
        for backend in self._backends:
            executor.add_node(backend.node)
        try:
            while not stop.is_set() and self._rclpy.ok():
                executor.spin_once(timeout_sec=SPIN_PERIOD_S)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        finally:
            executor.shutdown()

    def shutdown(self) -> None:
        """Destroy what is left of the rclpy nodes, stop forwarding logs, shut the context down."""
        for backend in self._backends:
            backend.destroy()
        if self._log_handler is not None:
            for name, level in self._log_levels.items():
                logging.getLogger(name).removeHandler(self._log_handler)
                logging.getLogger(name).setLevel(level)
            self._log_handler = None
        self._rclpy.try_shutdown()


@contextmanager
def stop_on_signals() -> Iterator[threading.Event]:
    """An event that SIGINT and SIGTERM set (instead of raising or killing) while the block runs.

    Setting a flag, not raising KeyboardInterrupt, keeps a signal from cutting a callback or
    destroy_node off halfway; the previous handlers are back afterwards.
    """
    stop = threading.Event()
    previous = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield stop
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def run_node(node_class: Callable[..., Any], args: list[str] | None = None) -> None:
    """Entry point of a node executable: build node_class on rclpy, spin it until SIGINT or SIGTERM.

    However spinning ends (a signal, an exception, the context shut down elsewhere), the node's
    destroy_node() runs exactly once, before rclpy shuts down, then the exception (if any) goes on.
    """
    runtime = RclpyRuntime(args)
    try:
        node = node_class(runtime)
        with stop_on_signals() as stop:
            try:
                runtime.spin(stop)
            finally:
                node.destroy_node()
    finally:
        runtime.shutdown()
