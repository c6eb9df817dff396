"""A route around what the camera has seen since the goal was set, for a policy that sees only
the last frames.

The SRU policy steers toward the goal's bearing. With the goal behind a wall it drives into the
wall, and after a recovery it turns straight back: the policy cannot remember the wall once it
is out of view. Like nav2's rolling costmap and planner under its controller, this keeps every
obstacle point the depth camera saw near the base on a grid in the odom frame, inflated by the
base's radius, and plans a shortest path to the goal on it with unseen cells counted free (an
optimistic planner explores what it has not seen). The policy is given a waypoint a lookahead
down that path, the farthest it can see in a straight free line, instead of the goal itself.
The waypoint keeps its own distance rather than the path's remaining length: the policy,
trained on goals, slows and steers more carefully toward a near one, and in the simulator that
found more goals (docs/journal.md).
The grid covers the start and the goal with a margin and is rebuilt for a new goal; odometry
drifts little over one goal. Its side is bounded (a 1 km goal would need 10^8 cells): a goal
beyond the grid is approached through the grid's free cell nearest it, and the grid is rebuilt
around the base when the base comes within the margin of that cell or leaves the grid (after a
jump of the odom frame, say). Single marks are never cleared; where they close every way from
the base, all are dropped.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import numpy as np
from scipy.sparse.csgraph import dijkstra

from localnav_ros.checks import check_range
from localnav_ros.grid import GridError, NavGrid, pursuit_target, step_graph
from localnav_ros.planner.errors import PlannerError

_in_range = partial(check_range, error=PlannerError)


@dataclass(frozen=True)
class RouteConfig:
    """The route grid and the waypoint; lookahead_m 0 turns the route off (the policy is given
    the goal itself). Points farther than range_m are not mapped, since stereo depth error grows
    with range.
    """

    lookahead_m: float = 1.5
    resolution_m: float = 0.1
    margin_m: float = 4.0
    range_m: float = 4.0
    replan_s: float = 1.0
    max_side_m: float = 24.0  # 240 x 240 cells at most: a replan takes about 21 ms on this CPU

    def __post_init__(self) -> None:
        """Refuse a grid that cannot be built or planned on in time, naming the sru_planner
        parameter (route_*)."""
        _in_range("route_lookahead_m", self.lookahead_m, 0.0, 20.0, "m")
        _in_range("route_resolution_m", self.resolution_m, 0.01, 1.0, "m")
        _in_range("route_margin_m", self.margin_m, 0.0, 50.0, "m", low_open=True)
        _in_range("route_range_m", self.range_m, 0.0, 20.0, "m", low_open=True)
        _in_range("route_replan_s", self.replan_s, 0.0, 60.0, "s", low_open=True)
        _in_range("route_max_side_m", self.max_side_m, 0.0, 200.0, "m", low_open=True)
        if self.max_side_m <= 2.0 * self.margin_m:
            raise PlannerError(f"route max_side_m {self.max_side_m} must exceed twice margin_m {self.margin_m}")


class Route:
    """Obstacles seen on the way to one goal and the shortest path to it through them."""

    def __init__(self, config: RouteConfig, inflation_m: float) -> None:
        """inflation_m: the base's radius, the half width of the corridor the safety layer checks
        (in the simulator a wider inflation closed doors the base fits through)."""
        self.config = config
        self.inflation_m = inflation_m
        self._goal_xy = np.zeros(2)
        self._origin_xy = np.zeros(2)
        self._hits = np.zeros((0, 0), dtype=bool)
        self._plan: tuple[NavGrid, np.ndarray, tuple[float, float]] | None = None
        self._planned_ns: int | None = None

    @property
    def enabled(self) -> bool:
        """Whether the policy is given route waypoints."""
        return self.config.lookahead_m > 0.0

    def reset(self, start_xy_m: np.ndarray, goal_xy_m: np.ndarray) -> None:
        """Forget the map and cover start and goal (odom frame) with a new, empty grid; along an
        axis where that is longer than max_side_m, the grid starts a margin behind the start."""
        config = self.config
        start, goal = np.asarray(start_xy_m, float)[:2], np.asarray(goal_xy_m, float)[:2]
        self._goal_xy = goal.copy()
        low, high = np.minimum(start, goal) - config.margin_m, np.maximum(start, goal) + config.margin_m
        cut = high - low > config.max_side_m
        high = np.where(cut & (goal >= start), low + config.max_side_m, high)
        low = np.where(cut & (goal < start), high - config.max_side_m, low)
        self._origin_xy = low
        shape = np.ceil((high - low) / config.resolution_m)
        self._hits = np.zeros((int(shape[1]), int(shape[0])), dtype=bool)
        self._plan, self._planned_ns = None, None

    def add(self, points_body_m: np.ndarray, T_odom_body: np.ndarray) -> None:
        """Obstacle points (N, 2) (forward, left) seen from the body pose T_odom_body (4x4)."""
        near = points_body_m[np.linalg.norm(points_body_m, axis=1) <= self.config.range_m]
        rows, cols, inside = self._cells(near @ T_odom_body[:2, :2].T + T_odom_body[:2, 3])
        self._hits[rows[inside], cols[inside]] = True

    def waypoint(self, xy_m: np.ndarray, now_ns: int) -> np.ndarray:
        """Where the policy should head from xy_m (odom frame, (2,)): the route's waypoint, or the
        goal itself where even the current view leaves no path."""
        config = self.config
        xy = (float(xy_m[0]), float(xy_m[1]))
        beyond = self._plan is not None and self._plan[2] != tuple(self._goal_xy)
        if not self._covers(xy) or (beyond and np.hypot(*np.subtract(self._plan[2], xy)) < config.margin_m):
            self.reset(np.asarray(xy), self._goal_xy)  # roll the grid on with the base
        if self._planned_ns is None or now_ns - self._planned_ns >= config.replan_s * 1e9:
            self._plan, self._planned_ns = self._replan(), now_ns
            if self._start_cell(xy) is None and self._hits.any():
                # nav2's clear-costmap recovery: the marks closing every way may be gone (a person
                # who walked across, a door since opened); the next frames mark what is still there.
                self._hits[:] = False
                self._plan = self._replan()
        cell = self._start_cell(xy)
        if cell is None:
            return self._goal_xy
        grid, dist, target = self._plan
        return np.asarray(pursuit_target(grid, dist, cell, xy, target, config.lookahead_m))

    def _start_cell(self, xy_m: tuple[float, float]) -> tuple[int, int] | None:
        """The free cell a path from xy_m starts in (on the grid), or None without a path."""
        if self._plan is None:
            return None
        grid, dist, _ = self._plan
        cell = grid.cell(xy_m)
        cell = cell if grid.free[cell] else grid.cell(grid.nearest_free(xy_m))
        return cell if np.isfinite(dist[cell]) else None

    def _cells(self, xy_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Rows, columns and whether they lie on the grid, of points (N, 2) in the odom frame."""
        cols, rows = np.floor((xy_m - self._origin_xy) / self.config.resolution_m).astype(int).T
        return rows, cols, (rows >= 0) & (rows < self._hits.shape[0]) & (cols >= 0) & (cols < self._hits.shape[1])

    def _covers(self, xy_m: tuple[float, float]) -> bool:
        return bool(self._cells(np.array([xy_m]))[2][0])

    def _replan(self) -> tuple[NavGrid, np.ndarray, tuple[float, float]] | None:
        """The inflated grid of the seen obstacles, its distance field (metres, inf where
        unreachable) from the free cell nearest the goal (which may lie inside an object), and the
        point the route leads to: the goal, or that cell for a goal beyond the grid."""
        grid = NavGrid.from_masks(np.ones_like(self._hits), self._hits, tuple(self._origin_xy),
                                  self.config.resolution_m, self.inflation_m)
        goal = (float(self._goal_xy[0]), float(self._goal_xy[1]))
        try:
            nearest = grid.nearest_free(goal)
        except GridError:  # every cell within the base's radius of a seen obstacle
            return None
        r, c = grid.cell(nearest)
        dist = dijkstra(step_graph(grid.free, grid.resolution_m), indices=r * grid.shape[1] + c)
        return grid, dist.reshape(grid.shape), goal if self._covers(goal) else nearest
