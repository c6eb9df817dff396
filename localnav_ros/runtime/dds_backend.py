"""The node API on Cyclone DDS without ROS: one node per OS process, topics on ROS 2's wire.

The third runtime beside InProcessRuntime and RclpyRuntime. Each node gets a DDS participant on
one domain; its publishers and subscriptions are raw-CDR writers and readers of `dds_wire`
(topic `rt/<name>`, type `<pkg>::msg::dds_::<Name>_`, payload rosbags' CDR), with the node's QoS
mapped to DDS QoS (keep-last depth, reliable or best effort, volatile or transient local). So a
ROS 2 node on rmw_cyclonedds_cpp in the same domain and network exchanges topic data with it;
docs/DDS.md lists what of ROS 2's graph (discovery info, parameter services) it does not provide.

`spin` is a single-threaded executor, as rclpy's SingleThreadedExecutor: it waits on every
reader and the next timer, runs each callback through `diagnostics.run_counted` (an exception
is logged and counted, the node goes on). The samples taken in one step run in the order they
were written (source timestamp, then subscription order), not subscription by subscription, so
a node sees a bag's odometry, image and depth of one instant in the bag's order, as in-process. With `use_sim_time` (a parameter, as in ROS) the clock
is the latest /clock (rosgraph_msgs/Clock) and timers fire on it: a clock that jumps (the first
/clock, a step of more than CLOCK_JUMP_NS, or a step back) restarts the timers from the new time
without firing the periods in between, as the in-process runtime's `jump_to` does; smaller steps
fire every period they pass, oldest first, before the messages taken after that /clock.

With `report_progress` each node also publishes its progress for a lock-step bag player
(dds_progress.py), and the samples taken in one step run in the order they were written, so
a replay over DDS gives the in-process replay's outputs (docs/DDS.md).

`run_node` handles SIGINT and SIGTERM and runs the node's destroy_node before the participant
goes, waiting for reliable writers' last samples to be acknowledged (the A2-W bridge's
StopMove).
"""

from __future__ import annotations

import itertools
import logging
import time
import traceback
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from localnav_ros.msgs import deserialize, make, serialize, stamp_to_ns
from localnav_ros.runtime.api import QoS
from localnav_ros.runtime.dds_progress import PROGRESS_TOPIC, PROGRESS_TYPE, ProgressReport
from localnav_ros.runtime.dds_wire import RawReader, RawWriter, import_cyclonedds, participant_config
from localnav_ros.runtime.diagnostics import CallbackFigures, CallbackStats, run_counted
from localnav_ros.runtime.errors import RuntimeGraphError
from localnav_ros.runtime.inprocess import resolve_topic
from localnav_ros.runtime.parameters import NodeParameters, load_parameter_file, undeclared_parameters

CLOCK_TOPIC = "/clock"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
CLOCK_QOS = QoS(depth=1, reliable=False)
"""rclcpp's ClockQoS: keep last 1, best effort (a reliable /clock publisher matches it)."""
CLOCK_JUMP_NS = 1_000_000_000
"""A /clock step larger than this (or backwards) restarts the timers instead of firing every period."""
SPIN_PERIOD_S = 0.1
"""Longest wait in one spin step, so a stop request (a signal) is seen within it."""
ACK_WAIT_S = 1.0
"""How long destroy waits for reliable subscribers to acknowledge a node's last samples."""


@dataclass(eq=False)
class _Tracked:
    """A callback's /diagnostics label and counts."""

    label: str
    is_input: bool
    stats: CallbackStats = field(default_factory=CallbackStats)


@dataclass(eq=False)
class _Subscription:
    reader: RawReader
    typename: str
    callback: Callable[[Any], None]
    tracked: _Tracked
    active: bool = True
    lost_reported: int = 0


@dataclass(eq=False)
class _Timer:
    period_ns: int
    callback: Callable[[], None]
    tracked: _Tracked
    next_ns: int
    seq: int
    active: bool = True

    def cancel(self) -> None:
        self.active = False


class _Publisher:
    def __init__(self, writer: RawWriter, topic: str, typename: str, qos: QoS, counts: Counter) -> None:
        self.writer, self.topic, self.typename, self.qos, self._counts = writer, topic, typename, qos, counts

    def publish(self, msg: Any) -> None:
        if getattr(msg, "__msgtype__", self.typename) != self.typename:
            raise RuntimeGraphError(f"{self.topic} carries {self.typename}, got a {msg.__msgtype__}")
        self.writer.write(serialize(msg, self.typename))
        self._counts[self.topic] += 1

    def get_subscription_count(self) -> int:
        return self.writer.subscription_count()


class DdsNodeBackend:
    """One node's publishers, subscriptions, timers, parameters and clock on a DDS participant."""

    def __init__(self, runtime: DdsRuntime, name: str, overrides: dict[str, Any]) -> None:
        self._runtime, self._name = runtime, name
        self.parameters = NodeParameters(runtime.parameter_files, name, overrides)
        self._logger = logging.getLogger(f"localnav.{name}")
        self._publishers: list[_Publisher] = []
        self.subscriptions: list[_Subscription] = []
        self.timers: list[_Timer] = []
        self._destroyed = False
        self.schedule_order = itertools.count()
        """Timers due at one instant run in the order they were scheduled, as in-process."""
        self.progress = ProgressReport(name)
        self.reported_published: Counter = Counter()
        self.use_sim_time = bool(self.parameters.declare("use_sim_time", False))
        self.sim_now_ns: int | None = None
        if self.use_sim_time:
            self.clock_reader = RawReader(runtime.participant, CLOCK_TOPIC, CLOCK_TYPE, CLOCK_QOS)

    def declare_parameter(self, name: str, default: Any) -> Any:
        return self.parameters.declare(name, default)

    def create_publisher(self, typename: str, topic: str, qos: QoS) -> _Publisher:
        resolved = self._runtime.remap(resolve_topic(topic, self._name))
        publisher = _Publisher(RawWriter(self._runtime.participant, resolved, typename, qos), resolved, typename, qos,
                               self.progress.published)
        self._publishers.append(publisher)
        return publisher

    def create_subscription(self, typename: str, topic: str, callback: Callable[[Any], None], qos: QoS) -> _Subscription:
        resolved = self._runtime.remap(resolve_topic(topic, self._name))
        reader = RawReader(self._runtime.participant, resolved, typename, qos)
        subscription = _Subscription(reader, typename, callback, _Tracked(resolved, True))
        self.subscriptions.append(subscription)
        self.progress.subscribed += (resolved,)
        return subscription

    def create_timer(self, period_s: float, callback: Callable[[], None]) -> _Timer:
        period_ns = int(round(period_s * 1e9))
        timer = _Timer(period_ns, callback, _Tracked(f"timer {callback.__name__}", False), self.now_ns() + period_ns,
                       next(self.schedule_order))
        self.timers.append(timer)
        return timer

    def now_ns(self) -> int:
        """/clock's time under use_sim_time (0 until the first /clock, as in ROS), else wall time."""
        if self.use_sim_time:
            return self.sim_now_ns or 0
        return time.time_ns()

    def log(self, level: int, message: str) -> None:
        self._logger.log(level, message)

    def on_set_parameters(self, handler: Callable[[dict[str, Any]], str]) -> None:
        """No parameter service runs on this runtime (docs/DDS.md): values come from files and
        overrides at start-up, so no request ever reaches handler."""

    def callback_figures(self) -> list[CallbackFigures]:
        """Subscriptions then timers, in creation order, with the readers' sample-lost counts."""
        return [CallbackFigures.of(s.tracked.label, True, s.tracked.stats, s.reader.lost()) for s in self.subscriptions] + [
            CallbackFigures.of(t.tracked.label, False, t.tracked.stats, None) for t in self.timers]

    def run(self, tracked: _Tracked, callback: Callable[..., None], *args: Any) -> None:
        """callback counted and isolated: an exception is logged with a traceback, the node goes on."""
        error = run_counted(tracked.stats, callback, *args)
        if error is not None:
            self._logger.error("callback on %s raised (error %d so far); the node goes on:\n%s", tracked.label,
                               tracked.stats.errors, "".join(traceback.format_exception(error)).rstrip())

    def destroy(self) -> None:
        """Stop callbacks and wait (ACK_WAIT_S at most) until reliable subscribers have the last samples."""
        if self._destroyed:
            return
        self._destroyed = True
        for subscription in self.subscriptions:
            subscription.active = False
        for timer in self.timers:
            timer.cancel()
        from cyclonedds.util import duration

        for publisher in self._publishers:
            if publisher.qos.reliable:
                publisher.writer.writer.wait_for_acks(duration(seconds=ACK_WAIT_S))


class DdsRuntime:
    """Builds nodes on one Cyclone DDS participant and spins them.

    Args:
        domain_id: the DDS domain (ROS_DOMAIN_ID); 0 is ROS 2's and Unitree's default.
        interface: the network interface (name such as "lo" or "eth0", or an address); "" lets
            Cyclone choose, or takes CYCLONEDDS_URI from the environment.
        peers: unicast discovery peers (addresses), for networks without multicast.
        max_message_size: the largest RTPS message ("65500B" suits loopback and images); ""
            keeps Cyclone's default (or CYCLONEDDS_URI's).
        parameter_files: ROS 2 parameter YAML files, later ones overriding earlier ones.
        remappings: absolute topic name -> absolute topic name, applied to every node.
        report_progress: publish each node's progress for a lock-step player (dds_progress).
    """

    def __init__(self, domain_id: int = 0, interface: str = "", peers: tuple[str, ...] = (),
                 max_message_size: str = "", parameter_files: list[Path | str] | tuple[Path | str, ...] = (),
                 remappings: dict[str, str] | None = None, report_progress: bool = False) -> None:
        if not 0 <= int(domain_id) <= 232:
            raise RuntimeGraphError(f"DDS domain id must be 0..232 (ROS_DOMAIN_ID), got {domain_id}")
        import_cyclonedds()
        from cyclonedds.domain import Domain, DomainParticipant

        self.parameter_files: dict[str, dict[str, Any]] = {}
        for path in parameter_files:
            for node, values in load_parameter_file(path).items():
                self.parameter_files.setdefault(node, {}).update(values)
        self.remappings = {resolve_topic(k): resolve_topic(v) for k, v in (remappings or {}).items()}
        self.domain_id = int(domain_id)
        # A Domain made with a config keeps that config for every participant of this process.
        config = participant_config(interface, peers, max_message_size)
        self._domain = Domain(self.domain_id, config) if interface or peers or max_message_size else None
        self.participant = DomainParticipant(self.domain_id)
        self._backends: list[DdsNodeBackend] = []
        self._waitset: Any = None
        self._waitset_key: tuple[int, ...] = ()
        self._progress_writer = (RawWriter(self.participant, PROGRESS_TOPIC, PROGRESS_TYPE, QoS(depth=100))
                                 if report_progress else None)

    def create_node(self, name: str, overrides: dict[str, Any]) -> DdsNodeBackend:
        backend = DdsNodeBackend(self, name, overrides)
        self._backends.append(backend)
        return backend

    def check_parameters(self) -> None:
        """Refuse parameters this process's nodes never declared (runtime.parameters.undeclared_parameters).
        Wildcard (/**) ones are not checked: the node that declares one may run in another process."""
        undeclared_parameters({b._name: b.parameters for b in self._backends}, {})

    def remap(self, topic: str) -> str:
        return self.remappings.get(topic, topic)

    def spin_once(self, timeout_s: float = SPIN_PERIOD_S) -> None:
        """Wait up to timeout_s for data or the next wall-clock timer, then run what is due:
        the clock first (sim time), then timers due on it, then the messages taken."""
        from cyclonedds.core import WaitSet
        from cyclonedds.util import duration

        waitset = self._current_waitset(WaitSet)
        waitset.wait(duration(seconds=max(0.0, min(timeout_s, self._wall_wait_s()))))
        for backend in self._backends:
            if backend.use_sim_time:
                self._advance_clock(backend)
            self._fire_timers(backend)
            taken = [(stamp, order, subscription, cdr) for order, subscription in enumerate(backend.subscriptions)
                     if subscription.active for cdr, stamp in subscription.reader.take_stamped()]
            for _, _, subscription, cdr in sorted(taken, key=lambda sample: sample[:2]):
                if subscription.active:
                    backend.run(subscription.tracked, lambda data=cdr, s=subscription: s.callback(
                        deserialize(data, s.typename)))
                backend.progress.taken[subscription.tracked.label] += 1
            if self._progress_writer is not None and (taken or backend.progress.clock_ns != backend.now_ns()
                                                      or backend.progress.published != backend.reported_published):
                self._report(backend)

    def _report(self, backend: DdsNodeBackend) -> None:
        """Publish backend's progress (its clock and counts; lost samples count as taken)."""
        backend.progress.clock_ns = backend.now_ns()
        for subscription in backend.subscriptions:
            lost = subscription.reader.lost()
            backend.progress.taken[subscription.tracked.label] += lost - subscription.lost_reported
            subscription.lost_reported = lost
        backend.reported_published = Counter(backend.progress.published)
        report = make(PROGRESS_TYPE, data=backend.progress.to_json())
        self._progress_writer.write(serialize(report, PROGRESS_TYPE))

    def spin(self, should_stop: Callable[[], bool]) -> None:
        """spin_once until should_stop() is true."""
        while not should_stop():
            self.spin_once()

    def _current_waitset(self, waitset_type: type) -> Any:
        """A waitset on every active reader, rebuilt when the set of readers changed."""
        conditions = [s.reader.condition for b in self._backends for s in b.subscriptions if s.active]
        conditions += [b.clock_reader.condition for b in self._backends if b.use_sim_time]
        key = tuple(id(c) for c in conditions)
        if self._waitset is None or self._waitset_key != key:
            self._waitset = waitset_type(self.participant)
            for condition in conditions:
                self._waitset.attach(condition)
            self._waitset_key = key
        return self._waitset

    def _wall_wait_s(self) -> float:
        """Seconds until the next wall-clock timer is due (SPIN_PERIOD_S when none)."""
        due = [t.next_ns for b in self._backends if not b.use_sim_time for t in b.timers if t.active]
        return (min(due) - time.time_ns()) / 1e9 if due else SPIN_PERIOD_S

    @staticmethod
    def _advance_clock(backend: DdsNodeBackend) -> None:
        """Move backend's sim clock to the latest /clock; a jump restarts its timers from there."""
        stamps = [stamp_to_ns(deserialize(cdr, CLOCK_TYPE).clock) for cdr in backend.clock_reader.take()]
        if not stamps:
            return
        now, before = stamps[-1], backend.sim_now_ns
        backend.sim_now_ns = now
        if before is None or now < before or now - before > CLOCK_JUMP_NS:
            for timer in sorted(backend.timers, key=lambda t: (t.next_ns, t.seq)):
                timer.next_ns, timer.seq = now + timer.period_ns, next(backend.schedule_order)

    @staticmethod
    def _fire_timers(backend: DdsNodeBackend) -> None:
        """Run every timer period due by backend's clock, in deadline order; ties in the order
        they were scheduled (the in-process heap's order: a 1 s timer due with a 0.1 s one goes first)."""
        now = backend.now_ns()
        while True:
            due = [t for t in backend.timers if t.active and t.next_ns <= now]
            if not due:
                return
            timer = min(due, key=lambda t: (t.next_ns, t.seq))
            timer.next_ns = timer.next_ns + timer.period_ns if backend.use_sim_time else max(
                timer.next_ns + timer.period_ns, now)
            timer.seq = next(backend.schedule_order)
            backend.run(timer.tracked, timer.callback)

    def shutdown(self) -> None:
        """Destroy what is left of the nodes (destroy waits for acknowledgements)."""
        for backend in self._backends:
            backend.destroy()


def run_node(node_class: Callable[..., Any], runtime: DdsRuntime, overrides: dict[str, Any] | None = None,
             on_ready: Callable[[Any], None] | None = None) -> None:
    """Build node_class on runtime and spin it until SIGINT or SIGTERM; destroy_node runs once,
    however spinning ends, before the participant goes. The signal handlers are in place before
    the node is built, so a stop that comes while it starts up still ends in destroy_node;
    on_ready(node) runs once it is built (the launcher's readiness line)."""
    from localnav_ros.runtime.rclpy_backend import stop_on_signals  # signal handling only; no rclpy import

    with stop_on_signals() as stop:
        try:
            node = node_class(runtime, **(overrides or {}))
            try:
                runtime.check_parameters()
                if on_ready is not None:
                    on_ready(node)
                runtime.spin(stop.is_set)
            finally:
                node.destroy_node()
        finally:
            runtime.shutdown()
