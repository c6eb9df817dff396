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
from typing import Protocol

import numpy as np

from localnav_ros.navigation.sru_errors import NavigationError
from localnav_ros.sim.errors import SimError


class GridLike(Protocol):
    """What the expert needs of a navigation grid (localnav_ros.sim.navgrid.NavGrid has it)."""

    free: np.ndarray
    resolution_m: float

    def cell(self, xy_m: tuple[float, float]) -> tuple[int, int]: ...

    def centre(self, cell: tuple[int, int]) -> tuple[float, float]: ...

    def is_free(self, xy_m: tuple[float, float]) -> bool: ...

    def nearest_free(self, xy_m: tuple[float, float]) -> tuple[float, float]: ...

    def distance_field(self, goals_xy_m: list[tuple[float, float]]) -> np.ndarray: ...

    def line_of_sight(self, a_xy_m: tuple[float, float], b_xy_m: tuple[float, float]) -> bool: ...


_NEIGHBOURS = ((0, 1, 1.0), (0, -1, 1.0), (1, 0, 1.0), (-1, 0, 1.0),
               (1, 1, math.sqrt(2)), (1, -1, math.sqrt(2)), (-1, 1, math.sqrt(2)), (-1, -1, math.sqrt(2)))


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


def descend(grid: GridLike, dist_m: np.ndarray, start: tuple[int, int], length_m: float) -> tuple[int, int]:
    """The cell reached by walking length_m down a distance field from start (8-connected, no
    corner cutting), or the goal cell if it comes first."""
    rows, cols = dist_m.shape
    r, c = start
    walked = 0.0
    while walked < length_m and dist_m[r, c] > 0.0:
        best, step = dist_m[r, c], None
        for dr, dc, w in _NEIGHBOURS:
            nr, nc = r + dr, c + dc
            if not (0 <= nr < rows and 0 <= nc < cols) or dist_m[nr, nc] >= best:
                continue
            if dr and dc and not (grid.free[r + dr, c] and grid.free[r, c + dc]):
                continue
            best, step = dist_m[nr, nc], (nr, nc, w)
        if step is None:
            break
        r, c = step[0], step[1]
        walked += step[2] * grid.resolution_m
    return r, c


def pursuit_target(grid: GridLike, dist_m: np.ndarray, cell: tuple[int, int], xy_m: tuple[float, float],
                   goal_xy_m: tuple[float, float], lookahead_m: float) -> tuple[float, float]:
    """The point to steer at from xy_m in cell: the farthest of lookahead, half of it and one cell
    down the field that xy_m sees in a straight free line (the goal itself where the walk reaches
    it); else the cell's own centre (always in line), so a robot off the cell centres never
    drives into an inflated corner."""
    for length_m in (lookahead_m, lookahead_m / 2.0, grid.resolution_m):
        end = descend(grid, dist_m, cell, length_m)
        candidate = goal_xy_m if dist_m[end] == 0.0 else grid.centre(end)
        if grid.line_of_sight(xy_m, candidate):
            return candidate
    return grid.centre(cell)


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
            except SimError:
                continue
        if not self.fields:
            raise NavigationError(f"goal {self.goal_xy} has no free cell on any of {len(grids)} grid(s)")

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
        raise NavigationError(f"expert found no path from {xy} to {self.goal_xy} on {len(self.fields)} grid(s)")

    def _toward(self, grid: GridLike, dist: np.ndarray, cell: tuple[int, int], xy: tuple[float, float],
                yaw_rad: float) -> tuple[float, float, float]:
        target = pursuit_target(grid, dist, cell, xy, self.goal_xy, self.config.lookahead_m)
        return pursuit_command(self.config, np.asarray(target), np.asarray(xy), yaw_rad)
