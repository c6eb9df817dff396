"""A recovery behaviour outside the network, for a base that has stopped making progress.

The policy sees only the last frames; pinned against an obstacle that stands between it and
the goal, it keeps asking for the blocked direction, the safety layer keeps stopping it, and
nothing changes until the episode ends. Like nav2's progress checker and its spin recovery,
the controller watches how far the base moved over a window; when that is too little it takes
over and turns on the spot until the camera sees a corridor clear well beyond the stop
distance, drives a short way into it, and hands back to the policy with its memory reset. The
spin turns toward the goal's side first, and only a heading within reach of the goal ends it
during the first half turn, so the policy is not handed a view it turns straight away from.
Every command still goes through the safety layer, so the stops and limits hold.
"""

from __future__ import annotations

import enum
import math
from collections import deque
from dataclasses import dataclass
from functools import partial

import numpy as np

from localnav_ros.checks import check_range
from localnav_ros.geometry import wrap_angle
from localnav_ros.planner.errors import PlannerError

_in_range = partial(check_range, error=PlannerError)


@dataclass(frozen=True)
class RecoveryConfig:
    """When the base counts as stuck and how the recovery moves; window_s 0 turns it off.

    The defaults give the policy 4 s to move 0.25 m: a turn toward a goal behind takes about
    3 s at the quadruped's 1 rad/s.
    """

    window_s: float = 4.0
    min_progress_m: float = 0.25
    spin_rps: float = 0.8
    clear_ahead_m: float = 1.0
    goal_cone_rad: float = math.radians(100.0)
    drive_mps: float = 0.4
    drive_s: float = 1.0

    def __post_init__(self) -> None:
        """Refuse a recovery that could not end or would drive blind, naming the sru_planner
        parameter (recovery_*)."""
        _in_range("recovery_window_s", self.window_s, 0.0, 60.0, "s")
        _in_range("recovery_min_progress_m", self.min_progress_m, 0.0, 5.0, "m")
        _in_range("recovery_spin_rps", self.spin_rps, 0.0, 3.0, "rad/s", low_open=True)
        _in_range("recovery_clear_ahead_m", self.clear_ahead_m, 0.0, 10.0, "m", low_open=True)
        _in_range("recovery_goal_cone_rad", self.goal_cone_rad, 0.0, math.pi, "rad", low_open=True)
        _in_range("recovery_drive_mps", self.drive_mps, 0.0, 2.0, "m/s", low_open=True)
        _in_range("recovery_drive_s", self.drive_s, 0.0, 10.0, "s")


class Phase(enum.Enum):
    """What the recovery is doing."""

    WATCHING = "watching"
    SPINNING = "spinning"
    DRIVING = "driving"


class Recovery:
    """Progress watch and the spin-then-drive manoeuvre; the controller feeds it every fresh tick."""

    def __init__(self, config: RecoveryConfig) -> None:
        self.config = config
        self.count = 0
        self._track: deque[tuple[int, np.ndarray]] = deque()
        self._phase = Phase.WATCHING
        self._turned_rad = 0.0
        self._last_yaw = 0.0
        self._direction = 1.0
        self._phase_start_ns = 0

    @property
    def active(self) -> bool:
        """Whether the recovery, not the policy, picks the command now."""
        return self._phase is not Phase.WATCHING

    def reset(self) -> None:
        """Stop any recovery and forget the progress track (a new goal, stale inputs, a recovery's end)."""
        self._track.clear()
        self._phase = Phase.WATCHING

    def update(self, xy_m: np.ndarray, yaw_rad: float, goal_body_xy_m: np.ndarray, now_ns: int) -> None:
        """Record the base pose; start a recovery when it moved too little over the window."""
        config = self.config
        if config.window_s <= 0.0:
            return
        if self._phase is Phase.SPINNING:
            self._turned_rad += abs(wrap_angle(yaw_rad - self._last_yaw))
            self._last_yaw = yaw_rad
            return
        if self._phase is Phase.DRIVING:
            return
        self._track.append((now_ns, np.asarray(xy_m, dtype=float)[:2].copy()))
        if now_ns - self._track[0][0] < config.window_s * 1e9:
            return
        spread_m = max(float(np.linalg.norm(xy - self._track[-1][1])) for _, xy in self._track)
        while now_ns - self._track[0][0] >= config.window_s * 1e9:
            self._track.popleft()
        if spread_m < config.min_progress_m:
            self._start(yaw_rad, goal_body_xy_m, now_ns)

    def command(self, clear_ahead_m: float, goal_body_xy_m: np.ndarray, now_ns: int) -> tuple[float, float, float] | None:
        """The recovery's command at this tick, or None once it has ended (or never started): the
        policy drives again. clear_ahead_m is the free distance straight ahead (depth and memory)."""
        config = self.config
        if self._phase is Phase.SPINNING:
            bearing = abs(math.atan2(goal_body_xy_m[1], goal_body_xy_m[0]))
            towards_goal = bearing <= config.goal_cone_rad or self._turned_rad >= math.pi
            if clear_ahead_m >= config.clear_ahead_m and towards_goal and self._turned_rad > 0.0:
                self._phase, self._phase_start_ns = Phase.DRIVING, now_ns
            elif self._turned_rad >= 2.0 * math.pi:
                self.reset()
                return None
            else:
                return (0.0, 0.0, self._direction * config.spin_rps)
        if self._phase is Phase.DRIVING:
            if now_ns - self._phase_start_ns < config.drive_s * 1e9 and clear_ahead_m >= 0.5 * config.clear_ahead_m:
                return (config.drive_mps, 0.0, 0.0)
            self.reset()
        return None

    def _start(self, yaw_rad: float, goal_body_xy_m: np.ndarray, now_ns: int) -> None:
        self.count += 1
        self._phase, self._phase_start_ns = Phase.SPINNING, now_ns
        self._turned_rad, self._last_yaw = 0.0, yaw_rad
        self._direction = 1.0 if goal_body_xy_m[1] >= 0.0 else -1.0
