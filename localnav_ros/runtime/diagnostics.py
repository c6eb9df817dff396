"""Every node's health on /diagnostics: input rates, drops, callback errors and step latency.

Both runtimes run each callback through `run_counted`, which counts its calls, errors and wall
time and keeps an exception from leaving the callback (the node goes on, the error is counted).
Once a second the Node base class turns the change of those counts since its last report into
one diagnostic_msgs/DiagnosticStatus, so `ros2 topic echo /diagnostics` or rqt_robot_monitor
shows on the robot which input went quiet, which callback raises and how long each step takes,
with no code in the nodes. The figures are wall time and are never recorded: the bag-regression
outputs stay the same with or without them.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from localnav_ros.msgs import header, make

DIAGNOSTICS_TOPIC = "/diagnostics"
DIAGNOSTICS_PERIOD_S = 1.0
"""How often each node reports (ROS convention: about 1 Hz)."""

OK, WARN, ERROR = 0, 1, 2
"""diagnostic_msgs/DiagnosticStatus levels."""


@dataclass
class CallbackStats:
    """How often a callback ran, failed, and how long it took (wall time, for reports only)."""

    calls: int = 0
    errors: int = 0
    seconds: float = 0.0
    last_error: str = ""


def run_counted(stats: CallbackStats, callback: Callable[..., None], *args: Any) -> Exception | None:
    """Run callback(*args), adding the call, its wall time and any exception to stats.

    This is the outermost callback boundary of both runtimes: an exception is counted and returned
    (the caller logs it with its context) instead of raised, so one bad message does not end the
    node. KeyboardInterrupt and SystemExit pass through.
    """
    stats.calls += 1
    start = time.perf_counter()
    try:
        callback(*args)
    except Exception as exc:  # the outermost callback boundary: isolate, count, report
        stats.errors += 1
        stats.last_error = f"{type(exc).__name__}: {exc}"
        return exc
    finally:
        stats.seconds += time.perf_counter() - start
    return None


@dataclass(frozen=True)
class CallbackFigures:
    """One callback's running totals as its runtime counted them.

    Attributes:
        label: the topic of a subscription, "timer <callback name>" for a timer.
        is_input: True for a subscription (it has an input rate and drops).
        calls, errors, seconds, last_error: as in CallbackStats.
        dropped: messages lost before the callback saw them (in-process: queue overflow; rclpy:
            the middleware's message-lost count); None where the middleware does not report it.
    """

    label: str
    is_input: bool
    calls: int
    errors: int
    seconds: float
    dropped: int | None
    last_error: str = ""

    @staticmethod
    def of(label: str, is_input: bool, stats: CallbackStats, dropped: int | None) -> CallbackFigures:
        """A snapshot of stats (which keep counting)."""
        return CallbackFigures(label, is_input, stats.calls, stats.errors, stats.seconds, dropped, stats.last_error)


@dataclass(frozen=True)
class Health:
    """One report: a level (OK / WARN / ERROR), a one-line summary and key-value figures."""

    level: int
    message: str
    values: tuple[tuple[str, str], ...]


class DiagnosticsReporter:
    """Turns successive callback totals into per-period figures (rates and latency of the last period)."""

    def __init__(self, start_ns: int) -> None:
        self._previous: list[CallbackFigures] = []
        self._previous_ns = start_ns

    def report(self, figures: list[CallbackFigures], now_ns: int) -> Health:
        """The health over the period since the last report.

        figures lists a node's callbacks in creation order; a callback created since the last
        report starts from zero.
        """
        period_s = max(now_ns - self._previous_ns, 0) / 1e9
        values: list[tuple[str, str]] = []
        new_errors: list[CallbackFigures] = []
        dropped_on: list[str] = []
        for index, now in enumerate(figures):
            before = self._previous[index] if index < len(self._previous) else CallbackFigures(
                now.label, now.is_input, 0, 0, 0.0, 0 if now.dropped is not None else None)
            calls = now.calls - before.calls
            if now.is_input:
                rate = calls / period_s if period_s > 0 else 0.0
                values.append((f"{now.label}: rate_hz", f"{rate:.2f}"))
                values.append((f"{now.label}: dropped", "n/a" if now.dropped is None else str(now.dropped)))
                if now.dropped is not None and now.dropped > (before.dropped or 0):
                    dropped_on.append(now.label)
            values.append((f"{now.label}: errors", str(now.errors)))
            mean_ms = 1e3 * (now.seconds - before.seconds) / calls if calls else None
            values.append((f"{now.label}: mean_ms", "n/a" if mean_ms is None else f"{mean_ms:.2f}"))
            if now.errors > before.errors:
                new_errors.append(now)
        self._previous, self._previous_ns = list(figures), now_ns
        return Health(*_summary(new_errors, dropped_on, period_s), tuple(values))


def _summary(new_errors: list[CallbackFigures], dropped_on: list[str], period_s: float) -> tuple[int, str]:
    """The level and message of a report: errors first, then drops, else ok."""
    if new_errors:
        worst = new_errors[-1]
        return ERROR, (f"{len(new_errors)} callback(s) raised in the last {period_s:.1f} s; "
                       f"latest on {worst.label}: {worst.last_error} (the log has the traceback)")
    if dropped_on:
        return WARN, f"messages dropped in the last {period_s:.1f} s on {', '.join(dropped_on)}"
    return OK, "ok"


def diagnostic_array(node_name: str, health: Health, now_ns: int) -> Any:
    """health as a diagnostic_msgs/DiagnosticArray with one status named after the node."""
    status = make(
        "diagnostic_msgs/msg/DiagnosticStatus", level=health.level, name=node_name, message=health.message,
        values=[make("diagnostic_msgs/msg/KeyValue", key=k, value=v) for k, v in health.values],
    )
    return make("diagnostic_msgs/msg/DiagnosticArray", header=header(now_ns, ""), status=[status])
