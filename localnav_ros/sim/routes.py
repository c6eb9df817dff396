"""Routes through a home across floors: per-floor grid paths joined by stair flights.

A route is a polyline of (x, y, z) points, z being the height of the feet (the floor's height, or
in between on a flight of stairs), so agents can follow one and the privileged mode can teleport
along one without caring whether it changes floor.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from localnav_ros.grid import GridError, NavGrid
from localnav_ros.sim.boxes import occupancy_masks
from localnav_ros.sim.errors import SimError
from localnav_ros.sim.home import Home

XYZ = tuple[float, float, float]


def home_grid(home: Home, resolution_m: float = 0.1, robot_radius_m: float = 0.25, floor: int = 0) -> NavGrid:
    """The grid of one floor of a generated home (rasterised from its boxes)."""
    if not home.boxes:
        raise SimError(f"home {home.seed} has no boxes (a loaded mesh); build its grid with NavGrid.from_masks")
    if not 0 <= floor < home.n_floors:
        raise SimError(f"floor {floor} is not in home {home.seed} with {home.n_floors} floor(s)")
    lo = np.min([r.min_xy_m for r in home.rooms], axis=0) - 0.5
    hi = np.max([r.max_xy_m for r in home.rooms], axis=0) + 0.5
    shape = tuple(int(v) for v in np.ceil((hi - lo) / resolution_m))[::-1]
    floor_cat = int(next(b.category for b in home.boxes if b.instance == 0 and abs(b.max_m[2]) < 1e-6))
    floor_mask, blocked = occupancy_masks(home.boxes, floor * home.floor_height_m, floor_cat, shape, tuple(lo), resolution_m)
    return NavGrid.from_masks(floor_mask, blocked, tuple(lo), resolution_m, robot_radius_m, floor)


def floor_grids(home: Home, resolution_m: float = 0.1, robot_radius_m: float = 0.25) -> list[NavGrid]:
    """One NavGrid per floor of a home, index = floor."""
    return [home_grid(home, resolution_m, robot_radius_m, floor=f) for f in range(home.n_floors)]


def _lift(points: list[tuple[float, float]], z: float) -> list[XYZ]:
    return [(float(x), float(y), z) for x, y in points]


def plan_route(
    home: Home,
    grids: Sequence[NavGrid],
    start_xy_m: tuple[float, float],
    start_floor: int,
    goals_xy_m: Sequence[tuple[float, float]],
    goal_floor: int,
) -> list[XYZ]:
    """Shortest route from start to the nearest goal (all goals on goal_floor), via stairs if needed.

    Raises GridError when no goal on the start floor is reachable, SimError when the floors are not
    joined by stairs or no goal is reachable through them.
    """
    fh = home.floor_height_m
    if start_floor == goal_floor:
        return _lift(grids[start_floor].shortest_path_to_any(start_xy_m, list(goals_xy_m)), start_floor * fh)
    flights = [s for s in home.stairs if {s.floor_from, s.floor_to} == {start_floor, goal_floor}]
    if not flights:
        raise SimError(
            f"no stairs join floor {start_floor} and floor {goal_floor} of home {home.seed}; pick goals on the start floor"
        )
    best: list[XYZ] | None = None
    for s in flights:
        near, far = (s.bottom_xy_m, s.top_xy_m) if s.floor_from == start_floor else (s.top_xy_m, s.bottom_xy_m)
        try:
            a = _lift(grids[start_floor].shortest_path(start_xy_m, near), start_floor * fh)
            b = _lift(grids[goal_floor].shortest_path_to_any(far, list(goals_xy_m)), goal_floor * fh)
        except GridError:
            continue
        route = a + b
        if best is None or route_length_m(route) < route_length_m(best):
            best = route
    if best is None:
        raise SimError(f"no goal on floor {goal_floor} is reachable from {tuple(start_xy_m)} on floor {start_floor}")
    return best


def route_length_m(route: Sequence[XYZ]) -> float:
    """Walking length of a route in metres (3D: a flight counts its slope)."""
    p = np.asarray(route, dtype=float).reshape(-1, 3)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0


def resample(route: Sequence[XYZ], step_m: float) -> list[XYZ]:
    """Points every step_m metres along a route (by 3D length), the last point always included."""
    if step_m <= 0:
        raise SimError(f"step_m={step_m} must be positive")
    p = np.asarray(route, dtype=float).reshape(-1, 3)
    if len(p) < 2:
        return [tuple(map(float, q)) for q in p]
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    stations = np.append(np.arange(0.0, cum[-1], step_m), cum[-1])
    out = np.stack([np.interp(stations, cum, p[:, k]) for k in range(3)], axis=1)
    return [tuple(map(float, q)) for q in out]
