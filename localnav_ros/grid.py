"""2D navigation grid of one floor: occupancy, robot-radius inflation, geodesic distances, paths.

Shared by the simulator (ground-truth geodesics for SPL), the planner (its route over seen
obstacles) and the planner's training expert, so it imports nothing of theirs.

Geodesics are exact shortest paths on the 8-connected grid (no corner cutting), shortened by
line-of-sight string pulling so that their length approaches the true free-space geodesic that
SPL is defined with (an 8-connected path alone overestimates it by up to 8 %).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import cv2
import numpy as np
from scipy.sparse import coo_matrix, csr_matrix

XY = tuple[float, float]
_SQRT2 = float(np.sqrt(2.0))
_STEPS = (
    (0, 1, 1.0),
    (0, -1, 1.0),
    (1, 0, 1.0),
    (-1, 0, 1.0),
    (1, 1, _SQRT2),
    (1, -1, _SQRT2),
    (-1, 1, _SQRT2),
    (-1, -1, _SQRT2),
)
_CACHE_SIZE = 64


class GridError(Exception):
    """A grid query that has no answer (no free cell, no path) or grids that do not match."""


def distance_px(free: np.ndarray) -> np.ndarray:
    """Euclidean distance (float32, in cells) of every free cell to the nearest cell that is not.

    cv2's exact transform sometimes returns a root one ulp above the correctly rounded one, and
    not the same way from one call to the next on the same input (seen as place clearances that
    differ between two extractions of one map on a loaded machine). The squared distance is a
    whole number of cells, so it is recovered and its root taken again: the same bits every time.
    """
    d = cv2.distanceTransform(free.astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    return np.sqrt(np.rint(np.square(d, dtype=np.float64)).astype(np.float32))


def inflate(blocked: np.ndarray, radius_m: float, resolution_m: float) -> np.ndarray:
    """Cells whose centre lies within radius_m of a blocked cell's centre (blocked cells included).

    A robot's centre must keep its radius from every obstacle: inflating the obstacles by it turns
    the robot into a point for planning.
    """
    if not blocked.any():
        return blocked.copy()
    return distance_px(~blocked) * resolution_m <= radius_m + 1e-6


def _slices(dr: int, dc: int) -> tuple[tuple[slice, slice], tuple[slice, slice]]:
    """(destination, source) slices so that dst[r, c] pairs with src[r - dr, c - dc]."""

    def one(d: int) -> tuple[slice, slice]:
        return (
            (slice(d, None), slice(None, -d))
            if d > 0
            else (slice(None, d), slice(-d, None)) if d < 0 else (slice(None), slice(None))
        )

    (rd, rs), (cd, cs) = one(dr), one(dc)
    return (rd, cd), (rs, cs)


def _move_ok(free: np.ndarray, dr: int, dc: int) -> np.ndarray:
    """Over the destination slice: whether the step from (r - dr, c - dc) to (r, c) is allowed.

    Both cells must be free and, for a diagonal step, both orthogonal neighbours too (no
    squeezing between two obstacles that touch at a corner).
    """
    dst, src = _slices(dr, dc)
    ok = free[dst] & free[src]
    if dr and dc:
        via_row = np.zeros_like(free)
        d, s = _slices(dr, 0)
        via_row[d] = free[s]  # free[r - dr, c]
        via_col = np.zeros_like(free)
        d, s = _slices(0, dc)
        via_col[d] = free[s]  # free[r, c - dc]
        ok &= via_row[dst] & via_col[dst]
    return ok


@dataclass(frozen=True, eq=False)
class NavGrid:
    """Occupancy of one floor; cell (r, c) covers origin + [c, c+1) x [r, r+1) times resolution_m.

    occupied: raw obstacles (and no floor); free: cells a robot centre may occupy (obstacles
    inflated by robot_radius_m).
    """

    origin_xy_m: XY
    resolution_m: float
    robot_radius_m: float
    occupied: np.ndarray
    free: np.ndarray
    floor: int = 0
    _fields: dict = field(default_factory=dict, repr=False)

    @classmethod
    def from_masks(
        cls,
        floor_mask: np.ndarray,
        blocked: np.ndarray,
        origin_xy_m: XY,
        resolution_m: float,
        robot_radius_m: float = 0.25,
        floor: int = 0,
    ) -> "NavGrid":
        """A grid from a walkable-floor mask and an obstacle mask of the same shape."""
        if floor_mask.shape != blocked.shape:
            raise GridError(f"floor mask {floor_mask.shape} and obstacle mask {blocked.shape} differ; rasterise both on one grid")
        occupied = blocked | ~floor_mask
        free = ~inflate(occupied, robot_radius_m, resolution_m)
        return cls(tuple(map(float, origin_xy_m)), float(resolution_m), float(robot_radius_m), occupied, free, floor)

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols) of the grid."""
        return self.free.shape

    def cell(self, xy_m: XY) -> tuple[int, int]:
        """(row, col) of the cell containing a point (may lie outside the grid)."""
        return int(np.floor((xy_m[1] - self.origin_xy_m[1]) / self.resolution_m)), int(
            np.floor((xy_m[0] - self.origin_xy_m[0]) / self.resolution_m)
        )

    def centre(self, cell: tuple[int, int]) -> XY:
        """Map-frame centre of a cell."""
        return (
            self.origin_xy_m[0] + (cell[1] + 0.5) * self.resolution_m,
            self.origin_xy_m[1] + (cell[0] + 0.5) * self.resolution_m,
        )

    def _inside(self, r: int, c: int) -> bool:
        return 0 <= r < self.shape[0] and 0 <= c < self.shape[1]

    def is_free(self, xy_m: XY) -> bool:
        """Whether a robot centred at the point keeps its radius from every obstacle."""
        r, c = self.cell(xy_m)
        return self._inside(r, c) and bool(self.free[r, c])

    def nearest_free(self, xy_m: XY) -> XY:
        """Centre of the free cell nearest to a point (the point's own cell centre if free)."""
        rows, cols = np.nonzero(self.free)
        if rows.size == 0:
            raise GridError(f"floor {self.floor} has no free cell for a robot of radius {self.robot_radius_m} m")
        x = self.origin_xy_m[0] + (cols + 0.5) * self.resolution_m
        y = self.origin_xy_m[1] + (rows + 0.5) * self.resolution_m
        k = int(np.argmin((x - xy_m[0]) ** 2 + (y - xy_m[1]) ** 2))
        return float(x[k]), float(y[k])

    def distance_field(self, goals_xy_m: list[XY]) -> np.ndarray:
        """Grid geodesic (8-connected, metres) from every cell to the nearest goal; inf where unreachable.

        Goals are first moved to their nearest free cell. Cached per goal set.
        """
        cells = tuple(sorted({self.cell(self.nearest_free(g)) for g in goals_xy_m}))
        if not cells:
            raise GridError("distance_field needs at least one goal")
        if cells in self._fields:
            return self._fields[cells]
        dist = np.full(self.shape, np.inf)
        for r, c in cells:
            dist[r, c] = 0.0
        moves = self._moves()
        while True:
            before = dist.copy()
            for dst, src, cost in moves:
                np.minimum(dist[dst], dist[src] + cost, out=dist[dst])
            if np.array_equal(before, dist):
                break
        if len(self._fields) > _CACHE_SIZE:
            self._fields.pop(next(k for k in self._fields if k != "moves"))
        self._fields[cells] = dist
        return dist

    def _moves(self) -> list[tuple[tuple[slice, slice], tuple[slice, slice], np.ndarray]]:
        """Per step direction: destination and source slices and the step cost (inf where not allowed)."""
        if "moves" not in self._fields:
            self._fields["moves"] = [
                (*_slices(dr, dc), np.where(_move_ok(self.free, dr, dc), w * self.resolution_m, np.inf)) for dr, dc, w in _STEPS
            ]
        return self._fields["moves"]

    def _descend(self, dist: np.ndarray, start: tuple[int, int]) -> list[tuple[int, int]]:
        """Cells from start down the distance field to a goal (distance 0)."""
        path = [start]
        r, c = start
        res = self.resolution_m
        while dist[r, c] > 0.0:
            best, best_cell = dist[r, c], None
            for dr, dc, w in _STEPS:
                nr, nc = r + dr, c + dc
                if not self._inside(nr, nc) or not self.free[nr, nc]:
                    continue
                if dr and dc and not (self.free[r + dr, c] and self.free[r, c + dc]):
                    continue
                if dist[nr, nc] + 1e-9 < best and abs(dist[nr, nc] + w * res - dist[r, c]) < 1e-6:
                    best, best_cell = dist[nr, nc], (nr, nc)
            if best_cell is None:
                raise GridError(f"distance field descent stuck at cell {(r, c)}; the field does not match this grid")
            r, c = best_cell
            path.append(best_cell)
        return path

    def line_of_sight(self, a_xy_m: XY, b_xy_m: XY) -> bool:
        """Whether the straight segment a-b stays in free cells (sampled every quarter cell)."""
        a, b = np.asarray(a_xy_m, float), np.asarray(b_xy_m, float)
        n = max(2, int(np.ceil(np.linalg.norm(b - a) / (self.resolution_m / 4))) + 1)
        pts = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
        cols = np.floor((pts[:, 0] - self.origin_xy_m[0]) / self.resolution_m).astype(int)
        rows = np.floor((pts[:, 1] - self.origin_xy_m[1]) / self.resolution_m).astype(int)
        inside = (rows >= 0) & (rows < self.shape[0]) & (cols >= 0) & (cols < self.shape[1])
        return bool(inside.all() and self.free[rows, cols].all())

    def _pull(self, points: list[XY]) -> list[XY]:
        """Drop waypoints that the previous kept one can see past (string pulling)."""
        kept, i = [points[0]], 0
        while i < len(points) - 1:
            j = len(points) - 1
            while j > i + 1 and not self.line_of_sight(points[i], points[j]):
                j -= 1
            kept.append(points[j])
            i = j
        return kept

    def shortest_path_to_any(self, start_xy_m: XY, goals_xy_m: list[XY]) -> list[XY]:
        """Shortest path [(x, y), ...] from start to the nearest of the goals.

        Start and goals are first moved to their nearest free cell (an object's centre lies inside
        an obstacle); the path runs between those cells' centres. Raises GridError when no goal is
        reachable.
        """
        dist = self.distance_field(goals_xy_m)
        start = self.cell(self.nearest_free(start_xy_m))
        if not np.isfinite(dist[start]):
            raise GridError(f"no goal of {list(goals_xy_m)[:4]} is reachable from {tuple(start_xy_m)} on floor {self.floor}")
        return self._pull([self.centre(c) for c in self._descend(dist, start)])

    def shortest_path(self, start_xy_m: XY, goal_xy_m: XY) -> list[XY]:
        """Shortest path [(x, y), ...] from start to goal; raises GridError when unreachable."""
        return self.shortest_path_to_any(start_xy_m, [goal_xy_m])

    def geodesic_to_any_m(self, start_xy_m: XY, goals_xy_m: list[XY]) -> float:
        """Length in metres of the shortest path from start to the nearest goal."""
        return path_length_m(self.shortest_path_to_any(start_xy_m, goals_xy_m))

    def geodesic_m(self, start_xy_m: XY, goal_xy_m: XY) -> float:
        """Length in metres of the shortest path from start to goal; raises GridError when unreachable."""
        return self.geodesic_to_any_m(start_xy_m, [goal_xy_m])


class GridLike(Protocol):
    """What descend and pursuit_target need of a navigation grid (NavGrid has it)."""

    free: np.ndarray
    resolution_m: float

    def cell(self, xy_m: tuple[float, float]) -> tuple[int, int]: ...

    def centre(self, cell: tuple[int, int]) -> tuple[float, float]: ...

    def is_free(self, xy_m: tuple[float, float]) -> bool: ...

    def nearest_free(self, xy_m: tuple[float, float]) -> tuple[float, float]: ...

    def distance_field(self, goals_xy_m: list[tuple[float, float]]) -> np.ndarray: ...

    def line_of_sight(self, a_xy_m: tuple[float, float], b_xy_m: tuple[float, float]) -> bool: ...


def descend(grid: GridLike, dist_m: np.ndarray, start: tuple[int, int], length_m: float) -> tuple[int, int]:
    """The cell reached by walking length_m down a distance field from start (8-connected, no
    corner cutting), or the goal cell if it comes first."""
    rows, cols = dist_m.shape
    r, c = start
    walked = 0.0
    while walked < length_m and dist_m[r, c] > 0.0:
        best, step = dist_m[r, c], None
        for dr, dc, w in _STEPS:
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


def step_graph(free: np.ndarray, resolution_m: float) -> csr_matrix:
    """The grid's allowed steps (8-connected, no corner cutting, as distance_field takes them) as
    a sparse graph over cells numbered r * cols + c, weighted in metres, for scipy's shortest
    paths: one Dijkstra over it is about 10x faster than distance_field's sweeps on a 60 x 8 m
    grid, which a planner replanning every second needs."""
    index = np.arange(free.size).reshape(free.shape)
    sources, targets, weights = [], [], []
    for dr, dc, w in _STEPS:
        dst, src = _slices(dr, dc)
        ok = _move_ok(free, dr, dc)
        sources.append(index[src][ok])
        targets.append(index[dst][ok])
        weights.append(np.full(int(ok.sum()), w * resolution_m))
    return coo_matrix((np.concatenate(weights), (np.concatenate(sources), np.concatenate(targets))),
                      shape=(free.size, free.size)).tocsr()


def path_length_m(points: list[XY] | np.ndarray) -> float:
    """Summed segment length of a polyline in metres (0 for fewer than two points)."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0
