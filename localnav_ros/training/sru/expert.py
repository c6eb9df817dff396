"""The privileged expert the policy imitates: grid shortest path + pure pursuit.

It sees the simulator's navigation grid (which the policy never does) and produces the
(vx, vy, wz) command a careful operator would: follow the shortest collision-free path,
steering toward a point a lookahead distance ahead, turning in place when that point is far
off the heading, and slowing in turns. The path is the descent of a distance field from the
goal, so the expert has an answer from every cell, including the states a policy drifted into
(what DAgger needs).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from localnav_ros.grid import GridError, GridLike, pursuit_target
from localnav_ros.planner.errors import PlannerError


@dataclass(frozen=True)
class ExpertConfig:
    """Pure-pursuit gains and speeds (m, m/s, rad/s)."""

    lookahead_m: float = 0.4
    max_forward_mps: float = 1.0
    max_lateral_mps: float = 0.3
    max_yaw_rps: float = 1.0
    yaw_gain: float = 2.0
    lateral_gain: float = 0.5
    turn_in_place_rad: float = math.radians(50.0)
    min_forward_mps: float = 0.3


def pursuit_command(config: ExpertConfig, target_xy: np.ndarray, position_xy: np.ndarray,
                    yaw_rad: float) -> tuple[float, float, float]:
    """Command (vx m/s, vy m/s, wz rad/s) steering toward a target point in the map frame."""
    dx, dy = np.asarray(target_xy, float) - np.asarray(position_xy, float)
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    fwd, left = c * dx + s * dy, -s * dx + c * dy
    alpha = math.atan2(left, fwd)
    wz = float(np.clip(config.yaw_gain * alpha, -config.max_yaw_rps, config.max_yaw_rps))
    if abs(alpha) > config.turn_in_place_rad:
        return 0.0, 0.0, wz
    # Slow down on sharp turns: speed falls with the heading error, never below the minimum.
    heading_factor = math.cos(alpha) ** 2
    vx = config.min_forward_mps + (config.max_forward_mps - config.min_forward_mps) * heading_factor
    vy = float(np.clip(config.lateral_gain * left, -config.max_lateral_mps, config.max_lateral_mps))
    return float(vx), vy, wz


class Expert:
    """Privileged expert for one goal: distance fields from the goal on each grid, computed once.

    Grids go from most to least inflated: the expert follows the first whose field reaches the
    robot's cell, so it keeps a margin from walls where the home allows one and squeezes
    through where it must. A robot inside an obstacle's inflation on every grid is steered from
    the nearest free cell.
    """

    def __init__(self, config: ExpertConfig, grids: Sequence[GridLike], goal_xy: tuple[float, float]) -> None:
        self.config = config
        self.goal_xy = (float(goal_xy[0]), float(goal_xy[1]))
        self.fields = []
        for grid in grids:
            try:
                self.fields.append((grid, grid.distance_field([self.goal_xy])))
            except GridError:
                continue
        if not self.fields:
            raise PlannerError(f"goal {self.goal_xy} has no free cell on any of {len(grids)} grid(s)")

    def command(self, position_xy: tuple[float, float], yaw_rad: float) -> tuple[float, float, float]:
        """Expert (vx, vy, wz) at a pose."""
        xy = (float(position_xy[0]), float(position_xy[1]))
        for grid, dist in self.fields:
            r, c = grid.cell(xy)
            if 0 <= r < dist.shape[0] and 0 <= c < dist.shape[1] and np.isfinite(dist[r, c]) and grid.free[r, c]:
                return self._toward(grid, dist, (r, c), xy, yaw_rad)
        # Off every field: steered from the nearest free cell of the least inflated grid, or where
        # that has no path (a pocket sealed at that inflation, where a rollout once pushed the
        # robot), of the first other grid whose nearest free cell has one.
        for grid, dist in (self.fields[-1], *self.fields[:-1]):
            cell = grid.cell(grid.nearest_free(xy))
            if np.isfinite(dist[cell]):
                return self._toward(grid, dist, cell, xy, yaw_rad)
        raise PlannerError(f"expert found no path from {xy} to {self.goal_xy} on {len(self.fields)} grid(s)")

    def _toward(self, grid: GridLike, dist: np.ndarray, cell: tuple[int, int], xy: tuple[float, float],
                yaw_rad: float) -> tuple[float, float, float]:
        target = pursuit_target(grid, dist, cell, xy, self.goal_xy, self.config.lookahead_m)
        return pursuit_command(self.config, np.asarray(target), np.asarray(xy), yaw_rad)
