"""The value types of the node API shared by both runtimes: QoS, parameters, time, logger.

They mirror the parts of rclpy our nodes use, so node code reads like rclpy code, but they carry
no rclpy types: `Time.to_msg()` gives a rosbags builtin_interfaces/Time, the message form every
node builds with `localnav_ros.msgs.make`.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from localnav_ros.msgs import ns_to_stamp


@dataclass(frozen=True)
class QoS:
    """Quality of service: history depth, reliability and durability (transient local = latched)."""

    depth: int = 10
    reliable: bool = True
    transient_local: bool = False

    @staticmethod
    def of(qos: QoS | int) -> QoS:
        """A QoS from a QoS or a bare history depth (reliable, volatile)."""
        if isinstance(qos, QoS):
            return qos
        if int(qos) < 1:
            raise ValueError(f"QoS depth must be at least 1, got {qos}")
        return QoS(depth=int(qos))


SENSOR_QOS = QoS(depth=5, reliable=False)
"""Best effort, shallow: what sensor drivers often offer."""
LATCHED_QOS = QoS(depth=1, reliable=True, transient_local=True)
"""Late subscribers get the last message (tf_static, maps)."""


@dataclass(frozen=True)
class Parameter:
    """A declared parameter (rclpy's Parameter has .name and .value too)."""

    name: str
    value: Any


@dataclass(frozen=True)
class Time:
    """A point on the node's clock (sim time in-process)."""

    nanoseconds: int

    def to_msg(self) -> Any:
        """This time as a builtin_interfaces/msg/Time."""
        return ns_to_stamp(self.nanoseconds)


class Logger:
    """A node logger with rclpy's method names.

    Messages go to log(level, message), which the node's backend provides: in-process the
    standard logging module (logger `localnav.<node>`), under rclpy the node's rclpy logger, so
    they reach /rosout and obey `--ros-args --log-level`. `once=True` says a message a single
    time per node.
    """

    def __init__(self, log: Callable[[int, str], None]) -> None:
        self._log = log
        self._said: set[str] = set()

    def _emit(self, level: int, message: str, once: bool) -> None:
        if once:
            if message in self._said:
                return
            self._said.add(message)
        self._log(level, message)

    def debug(self, message: str, *, once: bool = False) -> None:
        self._emit(logging.DEBUG, message, once)

    def info(self, message: str, *, once: bool = False) -> None:
        self._emit(logging.INFO, message, once)

    def warning(self, message: str, *, once: bool = False) -> None:
        self._emit(logging.WARNING, message, once)

    warn = warning

    def error(self, message: str, *, once: bool = False) -> None:
        self._emit(logging.ERROR, message, once)
