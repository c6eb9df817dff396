"""Replay a bag into the in-process runtime and record chosen topics into a new bag.

The runtime's clock follows the bag (as `ros2 bag play --clock` drives use_sim_time): each
recorded message is published at its log time after everything due before it has run.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from localnav_ros.bags.errors import BagError
from localnav_ros.bags.reader import BagMessage, read_bag
from localnav_ros.bags.writer import BagWriter
from localnav_ros.msgs import MsgError
from localnav_ros.runtime import InProcessRuntime, resolve_topic

_log = logging.getLogger(__name__)

CLOCK_JUMP_NS = 1_000_000_000
"""A first message further than this ahead of the runtime's clock starts the clock there."""


@dataclass
class ReplayResult:
    """What a replay published, what it could not decode, and where it stopped, if early."""

    published: int = 0
    undecodable: dict[str, int] = field(default_factory=dict)
    start_ns: int = 0
    end_ns: int = 0
    stopped_early: str = ""


def replay(
    messages: Iterable[BagMessage],
    runtime: InProcessRuntime,
    remappings: dict[str, str] | None = None,
    topics: set[str] | None = None,
    tail_s: float = 0.0,
) -> ReplayResult:
    """Publish recorded messages on sim time; the runtime spins up to each message's log time.

    Messages that do not decode are counted per topic and skipped; a bag that ends in damage
    stops the replay where the readable part ends, with the reason in `stopped_early`.
    """
    remap = {resolve_topic(k): resolve_topic(v) for k, v in (remappings or {}).items()}
    result = ReplayResult()
    iterator: Iterator[BagMessage] = iter(messages)
    while True:
        try:
            message = next(iterator)
        except StopIteration:
            break
        except BagError as exc:
            result.stopped_early = str(exc)
            _log.error("replay stopped early: %s", exc)
            break
        if topics is not None and message.topic not in topics:
            continue
        if result.published == 0 and message.log_time_ns > runtime.now_ns + CLOCK_JUMP_NS:
            runtime.jump_to(message.log_time_ns)
            result.start_ns = message.log_time_ns
        try:
            msg = message.decode()
        except (MsgError, BagError):  # an unknown type, or no CDR or no type to decode (reader warned)
            result.undecodable[message.topic] = result.undecodable.get(message.topic, 0) + 1
            continue
        runtime.spin_until(message.log_time_ns - 1)
        runtime.publish(remap.get(message.topic, message.topic), msg, message.log_time_ns)
        result.published += 1
        result.end_ns = message.log_time_ns
    runtime.spin_until(max(runtime.now_ns, result.end_ns) + int(tail_s * 1e9))
    return result


def replay_bag(
    path: Path | str, runtime: InProcessRuntime, remappings: dict[str, str] | None = None,
    topics: set[str] | None = None, tail_s: float = 0.0,
) -> ReplayResult:
    """replay() over a bag on disk."""
    return replay(read_bag(path), runtime, remappings, topics, tail_s)


class Recorder:
    """Records topics of a running in-process graph into a bag, at the sim time of publication."""

    def __init__(self, runtime: InProcessRuntime, writer: BagWriter, topics: Iterable[str]) -> None:
        self._runtime, self._writer = runtime, writer
        for topic in topics:
            resolved = resolve_topic(topic)
            runtime.subscribe(resolved, lambda msg, t=resolved: self._on_message(t, msg))

    def _on_message(self, topic: str, msg: Any) -> None:
        self._writer.write(topic, msg.__msgtype__, self._runtime.now_ns, msg)
