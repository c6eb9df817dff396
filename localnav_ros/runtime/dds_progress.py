"""Lock-step replays over DDS: nodes report what they have taken, a player waits for it.

The in-process runtime runs every consequence of a message (builder -> composer -> decider ->
navigator -> planner) at the message's own sim time. Over DDS each hop takes wall time, so a
player that moves /clock on regardless lets a later hop run at a later bag time. With progress
reporting on, each DDS node publishes after every executor step that changed something a
`ProgressReport` (its clock, samples published and taken per topic, the topics it subscribes)
as JSON in a std_msgs/String on PROGRESS_TOPIC; `Barrier.settled` tells the player when every
node has seen the current /clock and taken every sample published so far on each topic it
subscribes, so the next /clock step may go out. This is our own topic, not part of ROS 2: a
live graph (no player) runs without it.
"""

from __future__ import annotations

import json
from collections import Counter
from dataclasses import dataclass, field

PROGRESS_TOPIC = "/localnav/launch/progress"
PROGRESS_TYPE = "std_msgs/msg/String"


@dataclass
class ProgressReport:
    """One node's counts so far."""

    node: str
    clock_ns: int = 0
    published: Counter = field(default_factory=Counter)
    taken: Counter = field(default_factory=Counter)
    subscribed: tuple[str, ...] = ()

    def to_json(self) -> str:
        return json.dumps({"node": self.node, "clock_ns": self.clock_ns, "published": dict(self.published),
                           "taken": dict(self.taken), "subscribed": list(self.subscribed)})

    @staticmethod
    def from_json(text: str) -> ProgressReport:
        data = json.loads(text)
        return ProgressReport(data["node"], int(data["clock_ns"]), Counter(data["published"]), Counter(data["taken"]),
                              tuple(data["subscribed"]))


class Barrier:
    """The latest report of each expected node, and the player's own publication counts."""

    def __init__(self, nodes: tuple[str, ...]) -> None:
        self.nodes = nodes
        self.reports: dict[str, ProgressReport] = {}
        self.published: Counter = Counter()

    def update(self, text: str) -> None:
        report = ProgressReport.from_json(text)
        self.reports[report.node] = report

    def settled(self, clock_ns: int) -> bool:
        """Whether every node has seen clock_ns and taken everything published on its topics."""
        if any(name not in self.reports or self.reports[name].clock_ns < clock_ns for name in self.nodes):
            return False
        total = Counter(self.published)
        for report in self.reports.values():
            total.update(report.published)
        return all(report.taken[topic] >= total[topic] for report in self.reports.values()
                   for topic in report.subscribed)

    def waiting_on(self, clock_ns: int) -> list[str]:
        """The nodes (and topics) that keep the barrier closed, for a log line."""
        total = Counter(self.published)
        for report in self.reports.values():
            total.update(report.published)
        found = [f"{name} (no report)" for name in self.nodes if name not in self.reports]
        for report in self.reports.values():
            if report.clock_ns < clock_ns:
                found.append(f"{report.node} (clock {report.clock_ns})")
            found += [f"{report.node} ({topic}: {report.taken[topic]} of {total[topic]})"
                      for topic in report.subscribed if report.taken[topic] < total[topic]]
        return found
