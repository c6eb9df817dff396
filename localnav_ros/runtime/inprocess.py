"""A deterministic in-process executor with the node API of rclpy, on a simulated clock.

Everything happens in timestamp order: a message published at time t is delivered at t, after
every event already queued for t (ties break by the order they were queued), and timers fire on
the sim clock. No thread, no wall clock: the same inputs give the same callbacks in the same
order, so a bag replayed twice yields byte-identical outputs. A callback that raises is logged
with its node and counted; the graph goes on. Each node's /diagnostics timer is one more timer
on the same clock: it publishes to no subscriber in the graph, so the other callbacks keep
their order.
"""

from __future__ import annotations

import heapq
import itertools
import logging
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from localnav_ros.runtime.api import QoS
from localnav_ros.runtime.diagnostics import CallbackFigures, CallbackStats, run_counted
from localnav_ros.runtime.errors import RuntimeGraphError
from localnav_ros.runtime.parameters import NodeParameters, load_parameter_file, undeclared_parameters

_log = logging.getLogger(__name__)


def resolve_topic(topic: str, node_name: str = "") -> str:
    """The absolute name of a topic as rclpy resolves it in the root namespace ('~' = node)."""
    if topic.startswith("~"):
        return f"/{node_name}{topic[1:]}"
    return topic if topic.startswith("/") else f"/{topic}"


@dataclass
class RuntimeStats:
    """Per-topic message counts, per-subscription drops and per-callback figures."""

    published: dict[str, int] = field(default_factory=dict)
    dropped: dict[str, int] = field(default_factory=dict)
    callbacks: dict[str, CallbackStats] = field(default_factory=dict)

    @property
    def errors(self) -> int:
        return sum(c.errors for c in self.callbacks.values())


@dataclass(eq=False)
class _Subscription:
    topic: str
    typename: str
    callback: Callable[[Any], None]
    qos: QoS
    key: str
    queue: deque = field(default_factory=deque)
    active: bool = True


@dataclass(eq=False)
class _Timer:
    period_ns: int
    callback: Callable[[], None]
    key: str
    label: str
    active: bool = True

    def cancel(self) -> None:
        self.active = False


class _Publisher:
    def __init__(self, runtime: InProcessRuntime, topic: str, typename: str, qos: QoS) -> None:
        self._runtime, self.topic, self.typename, self.qos = runtime, topic, typename, qos
        self.history: deque = deque(maxlen=qos.depth)

    def publish(self, msg: Any) -> None:
        if getattr(msg, "__msgtype__", self.typename) != self.typename:
            raise RuntimeGraphError(f"{self.topic} carries {self.typename}, got a {msg.__msgtype__}")
        if self.qos.transient_local:
            self.history.append(msg)
        self._runtime._fan_out(self.topic, self.typename, msg, self.qos)

    def get_subscription_count(self) -> int:
        """Subscriptions to this topic, taps (a recorder) included, as rclpy counts matched ones."""
        return sum(sub.active for sub in self._runtime._subscriptions.get(self.topic, []))


class _NodeBackend:
    def __init__(self, runtime: InProcessRuntime, name: str, overrides: dict[str, Any]) -> None:
        self._runtime, self._name = runtime, name
        self.parameters = NodeParameters(runtime.parameter_files, name, overrides)
        self._subscriptions: list[_Subscription] = []
        self._timers: list[_Timer] = []

    def declare_parameter(self, name: str, default: Any) -> Any:
        return self.parameters.declare(name, default)

    def create_publisher(self, typename: str, topic: str, qos: QoS) -> _Publisher:
        return self._runtime._add_publisher(self._runtime.remap(resolve_topic(topic, self._name)), typename, qos)

    def create_subscription(self, typename: str, topic: str, callback: Callable[[Any], None], qos: QoS) -> _Subscription:
        resolved = self._runtime.remap(resolve_topic(topic, self._name))
        sub = self._runtime._add_subscription(resolved, typename, callback, qos, f"{self._name}:{resolved}")
        self._subscriptions.append(sub)
        return sub

    def create_timer(self, period_s: float, callback: Callable[[], None]) -> _Timer:
        label = f"timer {callback.__name__}"
        timer = _Timer(int(round(period_s * 1e9)), callback, f"{self._name}:timer:{callback.__name__}", label)
        self._runtime._schedule(self._runtime.now_ns + timer.period_ns, ("timer", timer))
        self._timers.append(timer)
        return timer

    def now_ns(self) -> int:
        return self._runtime.now_ns

    def log(self, level: int, message: str) -> None:
        logging.getLogger(f"localnav.{self._name}").log(level, message)

    def on_set_parameters(self, handler: Callable[[dict[str, Any]], str]) -> None:
        """Nothing sets a parameter while an in-process graph runs: values come from files and
        overrides at construction, so there is no request to hand to handler."""

    def callback_figures(self) -> list[CallbackFigures]:
        """Totals of this node's subscriptions, then timers, in creation order."""
        stats = self._runtime.stats()
        none = CallbackStats()
        return [CallbackFigures.of(sub.topic, True, stats.callbacks.get(sub.key, none), stats.dropped.get(sub.key, 0))
                for sub in self._subscriptions] + [
                CallbackFigures.of(timer.label, False, stats.callbacks.get(timer.key, none), None)
                for timer in self._timers]

    def destroy(self) -> None:
        for sub in self._subscriptions:
            sub.active = False
        for timer in self._timers:
            timer.cancel()


class InProcessRuntime:
    """Runs nodes in one process on sim time.

    Args:
        parameter_files: ROS 2 parameter YAML files, later ones overriding earlier ones.
        remappings: absolute topic name -> absolute topic name, applied to every node.
        start_ns: the clock's start, in nanoseconds.
    """

    def __init__(
        self,
        parameter_files: list[Path | str] | tuple[Path | str, ...] = (),
        remappings: dict[str, str] | None = None,
        start_ns: int = 0,
    ) -> None:
        self.parameter_files: dict[str, dict[str, Any]] = {}
        for path in parameter_files:
            for node, values in load_parameter_file(path).items():
                self.parameter_files.setdefault(node, {}).update(values)
        self.remappings = {resolve_topic(k): resolve_topic(v) for k, v in (remappings or {}).items()}
        self.now_ns = int(start_ns)
        self._events: list[tuple[int, int, tuple]] = []
        self._seq = itertools.count()
        self._subscriptions: dict[str, list[_Subscription]] = {}
        self._publishers: dict[str, list[_Publisher]] = {}
        self._stats = RuntimeStats()
        self._nodes: dict[str, _NodeBackend] = {}

    # -- graph construction -------------------------------------------------------------------
    def create_node(self, name: str, overrides: dict[str, Any]) -> _NodeBackend:
        backend = _NodeBackend(self, name, overrides)
        self._nodes[name] = backend
        return backend

    def check_parameters(self) -> None:
        """Refuse parameters the graph's nodes never declared (runtime.parameters.undeclared_parameters):
        a misspelt key in a parameter file, an override or a --decider-param would otherwise be
        ignored without a word. Call it once the graph is built."""
        undeclared_parameters({name: b.parameters for name, b in self._nodes.items()}, self.parameter_files)

    def remap(self, topic: str) -> str:
        return self.remappings.get(topic, topic)

    def _add_publisher(self, topic: str, typename: str, qos: QoS) -> _Publisher:
        self._check_type(topic, typename)
        pub = _Publisher(self, topic, typename, qos)
        self._publishers.setdefault(topic, []).append(pub)
        return pub

    def _add_subscription(
        self, topic: str, typename: str, callback: Callable[[Any], None], qos: QoS, key: str
    ) -> _Subscription:
        self._check_type(topic, typename)
        sub = _Subscription(topic, typename, callback, qos, key, deque())
        self._subscriptions.setdefault(topic, []).append(sub)
        if qos.transient_local:
            for pub in self._publishers.get(topic, []):
                for msg in pub.history:
                    self._enqueue(sub, msg)
        return sub

    def _check_type(self, topic: str, typename: str) -> None:
        known = {p.typename for p in self._publishers.get(topic, [])} | {
            s.typename for s in self._subscriptions.get(topic, []) if s.typename  # taps take any type
        }
        if known and typename not in known:
            raise RuntimeGraphError(f"topic {topic} already carries {sorted(known)}, not {typename}")

    # -- messages and time --------------------------------------------------------------------
    def publish(self, topic: str, msg: Any, stamp_ns: int | None = None) -> None:
        """Inject a message from outside the graph (a bag, the simulator) at stamp_ns (>= now)."""
        when = self.now_ns if stamp_ns is None else max(int(stamp_ns), self.now_ns)
        self._schedule(when, ("inject", resolve_topic(topic), msg))

    def subscribe(self, topic: str, callback: Callable[[Any], None], depth: int = 1_000_000) -> None:
        """Tap a topic from outside the graph (a recorder, a test); sees every message in order."""
        resolved = resolve_topic(topic)
        self._subscriptions.setdefault(resolved, []).append(
            _Subscription(resolved, "", callback, QoS(depth=depth, reliable=False), f"tap:{resolved}", deque())
        )

    def _fan_out(self, topic: str, typename: str, msg: Any, qos: QoS) -> None:
        self._stats.published[topic] = self._stats.published.get(topic, 0) + 1
        for sub in self._subscriptions.get(topic, []):
            if sub.typename and sub.typename != typename:
                raise RuntimeGraphError(f"{topic}: {sub.key} expects {sub.typename}, got {typename}")
            if sub.active and (qos.reliable or not sub.qos.reliable):
                self._enqueue(sub, msg)

    def _enqueue(self, sub: _Subscription, msg: Any) -> None:
        sub.queue.append(msg)
        if len(sub.queue) > sub.qos.depth:
            sub.queue.popleft()
            self._stats.dropped[sub.key] = self._stats.dropped.get(sub.key, 0) + 1
        self._schedule(self.now_ns, ("deliver", sub))

    def _schedule(self, when_ns: int, event: tuple) -> None:
        heapq.heappush(self._events, (when_ns, next(self._seq), event))

    def _run(self, key: str, callback: Callable[..., None], *args: Any) -> None:
        stats = self._stats.callbacks.setdefault(key, CallbackStats())
        error = run_counted(stats, callback, *args)
        if error is not None:
            _log.error("callback %s raised at t=%d ns (error %d)", key, self.now_ns, stats.errors, exc_info=error)

    def spin_until(self, t_ns: int) -> None:
        """Run every delivery and timer due up to and including t_ns, in order; the clock ends at t_ns."""
        while self._events and self._events[0][0] <= t_ns:
            when, _, event = heapq.heappop(self._events)
            self.now_ns = max(self.now_ns, when)
            kind = event[0]
            if kind == "deliver":
                sub = event[1]
                if sub.active and sub.queue:
                    self._run(sub.key, sub.callback, sub.queue.popleft())
            elif kind == "timer":
                timer = event[1]
                if timer.active:
                    self._schedule(self.now_ns + timer.period_ns, ("timer", timer))
                    self._run(timer.key, timer.callback)
            else:
                _, topic, msg = event
                self._fan_out(topic, msg.__msgtype__, msg, QoS(depth=1_000_000))
        self.now_ns = max(self.now_ns, int(t_ns))

    def jump_to(self, t_ns: int) -> None:
        """Move the clock forward to t_ns without firing what lay between, as a sim clock that
        starts (a bag's first /clock) does: pending deliveries run now, timers restart from t_ns."""
        if t_ns < self.now_ns:
            raise RuntimeGraphError(f"the clock runs forward only: now {self.now_ns} ns, asked {t_ns} ns")
        pending = self._events
        self._events = []
        self.now_ns = int(t_ns)
        for _, _, event in sorted(pending, key=lambda e: (e[0], e[1])):
            if event[0] == "timer":
                self._schedule(self.now_ns + event[1].period_ns, event)
            else:
                self._schedule(self.now_ns, event)

    def spin_for(self, duration_s: float) -> None:
        """Run the graph for duration_s of sim time."""
        self.spin_until(self.now_ns + int(round(duration_s * 1e9)))

    def stats(self) -> RuntimeStats:
        """The counts so far (a live object: read it after spinning)."""
        return self._stats
