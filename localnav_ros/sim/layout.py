"""Floor plans from a seed: rooms by recursive splitting, doors between adjacent rooms, stairs.

A home's footprint is split recursively (binary space partition) so that rooms tile it without
gaps; walls lie on the split lines and the outline; doors are cut into the walls along a random
spanning tree of the room adjacency graph (plus a few loops), so every room is reachable.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from localnav_ros.sim.errors import SimError

MIN_ROOM_SIDE_M = 2.4
DOOR_WIDTH_M = 0.9
MIN_SHARED_WALL_M = 1.3
GRID_M = 0.1

# Which room types a floor holds: the first ones are always present (largest room first).
GROUND_FLOOR_TYPES = ("living_room", "kitchen", "bathroom", "bedroom")
UPPER_FLOOR_TYPES = ("hallway", "bedroom", "bathroom", "bedroom")
EXTRA_TYPES = ("bedroom", "dining_room", "office", "hallway", "bathroom", "dining_room", "office")


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle in the map plane, metres."""

    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def area(self) -> float:
        """Area in square metres."""
        return (self.x1 - self.x0) * (self.y1 - self.y0)


@dataclass(frozen=True)
class WallLine:
    """A wall's centre line: axis 0 = runs along x at y=coord, axis 1 = runs along y at x=coord."""

    axis: int
    coord: float
    lo: float
    hi: float


@dataclass(frozen=True)
class DoorSpec:
    """A door opening on a wall line between two rooms (indices into the floor's room list)."""

    axis: int
    coord: float
    centre: float
    rooms: tuple[int, int]


@dataclass(frozen=True)
class StairSpec:
    """A straight flight inside one room: footprint, rising direction and its two ends."""

    room: int
    footprint: Rect
    bottom_xy_m: tuple[float, float]
    top_xy_m: tuple[float, float]


def _snap(v: float) -> float:
    return round(v / GRID_M) * GRID_M


def split_rooms(rng: np.random.Generator, n_rooms: int, width_m: float, depth_m: float) -> tuple[list[Rect], list[WallLine]]:
    """Tile a width x depth footprint with n_rooms rectangles; returns the rooms and the split lines."""
    rooms = [Rect(0.0, 0.0, width_m, depth_m)]
    lines: list[WallLine] = []
    while len(rooms) < n_rooms:
        order = sorted(range(len(rooms)), key=lambda i: -rooms[i].area)
        for i in order:
            r = rooms[i]
            along_x = (r.x1 - r.x0) >= (r.y1 - r.y0)
            lo, hi = (r.x0, r.x1) if along_x else (r.y0, r.y1)
            if hi - lo < 2 * MIN_ROOM_SIDE_M:
                continue
            cut_lo, cut_hi = max(lo + MIN_ROOM_SIDE_M, lo + 0.35 * (hi - lo)), min(hi - MIN_ROOM_SIDE_M, lo + 0.65 * (hi - lo))
            cut = _snap(float(rng.uniform(cut_lo, cut_hi)))
            cut = min(max(cut, lo + MIN_ROOM_SIDE_M), hi - MIN_ROOM_SIDE_M)
            if along_x:
                rooms[i : i + 1] = [Rect(r.x0, r.y0, cut, r.y1), Rect(cut, r.y0, r.x1, r.y1)]
                lines.append(WallLine(1, cut, r.y0, r.y1))
            else:
                rooms[i : i + 1] = [Rect(r.x0, r.y0, r.x1, cut), Rect(r.x0, cut, r.x1, r.y1)]
                lines.append(WallLine(0, cut, r.x0, r.x1))
            break
        else:
            raise SimError(f"a {width_m:.1f} x {depth_m:.1f} m footprint cannot hold {n_rooms} rooms; use fewer rooms")
    return rooms, lines


def outline(width_m: float, depth_m: float) -> list[WallLine]:
    """The four exterior wall lines of the footprint."""
    return [
        WallLine(0, 0.0, 0.0, width_m),
        WallLine(0, depth_m, 0.0, width_m),
        WallLine(1, 0.0, 0.0, depth_m),
        WallLine(1, width_m, 0.0, depth_m),
    ]


def adjacency(rooms: list[Rect]) -> list[tuple[int, int, int, float, float, float]]:
    """Pairs of rooms sharing a wall long enough for a door: (i, j, axis, coord, lo, hi)."""
    pairs = []
    for i, a in enumerate(rooms):
        for j in range(i + 1, len(rooms)):
            b = rooms[j]
            for axis, ca, cb, (alo, ahi), (blo, bhi) in (
                (1, a.x1, b.x0, (a.y0, a.y1), (b.y0, b.y1)),
                (1, a.x0, b.x1, (a.y0, a.y1), (b.y0, b.y1)),
                (0, a.y1, b.y0, (a.x0, a.x1), (b.x0, b.x1)),
                (0, a.y0, b.y1, (a.x0, a.x1), (b.x0, b.x1)),
            ):
                lo, hi = max(alo, blo), min(ahi, bhi)
                if abs(ca - cb) < 1e-6 and hi - lo >= MIN_SHARED_WALL_M:
                    pairs.append((i, j, axis, ca, lo, hi))
    return pairs


def place_doors(rng: np.random.Generator, rooms: list[Rect], extra_door_p: float = 0.25) -> list[DoorSpec]:
    """Doors along a random spanning tree of the adjacency graph, plus extra loops with extra_door_p."""
    pairs = adjacency(rooms)
    parent = list(range(len(rooms)))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    doors = []
    for k in rng.permutation(len(pairs)):
        i, j, axis, coord, lo, hi = pairs[int(k)]
        joins = find(i) != find(j)
        if joins or rng.random() < extra_door_p:
            parent[find(i)] = find(j)
            margin = DOOR_WIDTH_M / 2 + 0.2
            centre = _snap(float(rng.uniform(lo + margin, hi - margin))) if hi - lo > 2 * margin else (lo + hi) / 2
            doors.append(DoorSpec(axis, coord, centre, (i, j)))
    if len({find(i) for i in range(len(rooms))}) != 1:
        raise SimError(f"rooms {rooms} are not all connected by shared walls of >= {MIN_SHARED_WALL_M} m")
    return doors


def cut_openings(line: WallLine, doors: list[DoorSpec], width_m: float = DOOR_WIDTH_M) -> list[tuple[float, float]]:
    """The solid pieces (lo, hi) of a wall line once its doors' openings are removed."""
    cuts = sorted(
        d.centre for d in doors if d.axis == line.axis and abs(d.coord - line.coord) < 1e-6 and line.lo < d.centre < line.hi
    )
    pieces, start = [], line.lo
    for c in cuts:
        if c - width_m / 2 > start:
            pieces.append((start, c - width_m / 2))
        start = c + width_m / 2
    if line.hi > start:
        pieces.append((start, line.hi))
    return pieces


def place_stairs(rng: np.random.Generator, rooms: list[Rect], length_m: float, width_m: float, landing_m: float) -> StairSpec:
    """A straight flight along one wall of a room long enough for it plus a landing at each end."""
    need = length_m + 2 * landing_m + 0.2
    candidates = []
    for i, r in enumerate(rooms):
        if r.x1 - r.x0 >= need and r.y1 - r.y0 >= width_m + 1.4:
            candidates.append((i, 0))
        if r.y1 - r.y0 >= need and r.x1 - r.x0 >= width_m + 1.4:
            candidates.append((i, 1))
    if not candidates:
        raise SimError(f"no room has a side of {need:.1f} m for the stairs; try another seed or more room space")
    i, axis = candidates[int(rng.integers(len(candidates)))]
    r = rooms[i]
    inset = 0.05
    if axis == 0:  # rises along +x against the room's y0 wall
        x0 = _snap((r.x0 + r.x1) / 2 - length_m / 2)
        foot = Rect(x0, r.y0 + inset, x0 + length_m, r.y0 + inset + width_m)
        ym = (foot.y0 + foot.y1) / 2
        return StairSpec(i, foot, (x0 - landing_m / 2, ym), (x0 + length_m + landing_m / 2, ym))
    y0 = _snap((r.y0 + r.y1) / 2 - length_m / 2)
    foot = Rect(r.x0 + inset, y0, r.x0 + inset + width_m, y0 + length_m)
    xm = (foot.x0 + foot.x1) / 2
    return StairSpec(i, foot, (xm, y0 - landing_m / 2), (xm, y0 + length_m + landing_m / 2))


def room_types(rng: np.random.Generator, rooms: list[Rect], base: tuple[str, ...]) -> list[str]:
    """Room type per room: the base types to the largest rooms (bathroom to a small one), extras after."""
    n = len(rooms)
    extras = [EXTRA_TYPES[int(k)] for k in rng.permutation(len(EXTRA_TYPES))]
    wanted = list(base[:n]) + (extras * n)[: max(0, n - len(base))]
    by_area = sorted(range(n), key=lambda i: -rooms[i].area)
    labels = [""] * n
    # Bathrooms go to the smallest rooms, everything else largest first.
    small_first = [t for t in wanted if t == "bathroom"]
    large_first = [t for t in wanted if t != "bathroom"]
    for idx, t in zip(by_area, large_first + small_first):
        labels[idx] = t
    return labels
