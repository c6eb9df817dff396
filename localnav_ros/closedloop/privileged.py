"""The simulator's privileged mover: teleport along the shortest path in 0.5 m steps.

It scores decisions apart from locomotion (the paper's privileged mode): a point goal is reached
by jumping along the navigation grid's shortest path, one step per camera frame, then turning to
the goal's heading; a look-around turns in place in equal steps. Body pose is (x, y, yaw) on the
ground plane of the map frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from localnav_ros.sim.errors import SimError
from localnav_ros.sim.navgrid import NavGrid

XY = tuple[float, float]


@dataclass(frozen=True)
class PrivilegedConfig:
    """Step sizes of the teleporting agent (the paper's 0.5 m steps)."""

    step_m: float = 0.5
    turn_step_rad: float = math.radians(60.0)


def wrap_angle(angle_rad: float) -> float:
    """An angle in [-pi, pi)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


@dataclass
class PrivilegedMover:
    """Moves a body pose toward the current goal, one step per call to `step`."""

    grid: NavGrid
    x: float
    y: float
    yaw: float
    config: PrivilegedConfig = PrivilegedConfig()
    _path: list[XY] = field(default_factory=list, init=False)
    _goal_yaw: float | None = field(default=None, init=False)
    _turns_left: int = field(default=0, init=False)
    travelled_m: float = field(default=0.0, init=False)
    failed_goals: int = field(default=0, init=False)

    def set_goal(self, goal_xy: XY, goal_yaw: float | None) -> bool:
        """Plan to a goal; False (and no motion) when it is unreachable from here."""
        self._turns_left = 0
        try:
            path = self.grid.shortest_path((self.x, self.y), goal_xy)
        except SimError:
            self._path, self._goal_yaw = [], None
            self.failed_goals += 1
            return False
        self._path = _resample(path[1:], self.config.step_m, (self.x, self.y))
        self._goal_yaw = goal_yaw
        return True

    def look_around(self) -> None:
        """Turn a full circle in place, one turn step per call to `step`."""
        self._path, self._goal_yaw = [], None
        self._turns_left = int(round(2.0 * math.pi / self.config.turn_step_rad))

    @property
    def busy(self) -> bool:
        return bool(self._path) or self._goal_yaw is not None or self._turns_left > 0

    def step(self) -> None:
        """Advance one step: along the path, else toward the goal heading, else around the circle."""
        if self._path:
            nx, ny = self._path.pop(0)
            if math.hypot(nx - self.x, ny - self.y) > 1e-6:
                self.yaw = math.atan2(ny - self.y, nx - self.x)
            self.travelled_m += math.hypot(nx - self.x, ny - self.y)
            self.x, self.y = nx, ny
        elif self._goal_yaw is not None:
            error = wrap_angle(self._goal_yaw - self.yaw)
            turn = float(np.clip(error, -self.config.turn_step_rad, self.config.turn_step_rad))
            self.yaw = wrap_angle(self.yaw + turn)
            if abs(error) <= self.config.turn_step_rad:
                self._goal_yaw = None
        elif self._turns_left > 0:
            self.yaw = wrap_angle(self.yaw + self.config.turn_step_rad)
            self._turns_left -= 1


def _resample(path: list[XY], step_m: float, start: XY) -> list[XY]:
    """Points every step_m along the polyline start -> path, ending exactly at its last point."""
    points = [start] + list(path)
    out: list[XY] = []
    carry = 0.0
    for (ax, ay), (bx, by) in zip(points, points[1:]):
        length = math.hypot(bx - ax, by - ay)
        s = step_m - carry
        while s < length:
            out.append((ax + (bx - ax) * s / length, ay + (by - ay) * s / length))
            s += step_m
        carry = (carry + length) % step_m
    if points[-1] != start and (not out or out[-1] != points[-1]):
        out.append(points[-1])
    return out
