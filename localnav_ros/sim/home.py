"""Procedural multi-room homes from a seed: rooms, doors, stairs, furniture, one labelled mesh.

The home is the simulator's ground truth: the renderer ray-casts its triangle mesh (each triangle
carries an instance id and a label-space category), the navigation grid rasterises its boxes, and
episodes draw goals from its objects. Map frame: z up, the ground floor at z = 0, metres.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from localnav_ros.grid import GridError
from localnav_ros.sim.boxes import Box, boxes_to_mesh, occupancy_masks
from localnav_ros.sim.errors import SimError
from localnav_ros.sim.furnish import FloorPlan, furnish_floor, navigable, seat_person, stand_person, top_up
from localnav_ros.sim.layout import (
    DOOR_WIDTH_M,
    GROUND_FLOOR_TYPES,
    UPPER_FLOOR_TYPES,
    DoorSpec,
    Rect,
    StairSpec,
    WallLine,
    cut_openings,
    outline,
    place_doors,
    place_stairs,
    room_types,
    split_rooms,
)
from localnav_ros.vocab import LabelSpace, load_labelspace

logger = logging.getLogger(__name__)

WALL_HEIGHT_M = 2.6
WALL_THICKNESS_M = 0.1
DOOR_HEIGHT_M = 2.1
FLOOR_HEIGHT_M = 3.0
SLAB_M = 0.05
STAIR_RISE_M, STAIR_RUN_M, STAIR_WIDTH_M, LANDING_M = 0.2, 0.22, 1.0, 0.8
GRID_M = 0.1
MIN_OBJECTS, MAX_OBJECTS = 10, 40
# Goals a home can be asked to contain for sure (labels, plus the one sitting person).
SITTING_PERSON_GOALS = frozenset({"person sitting at a table", "chair with a person sitting on it"})

XY = tuple[float, float]
XYZ = tuple[float, float, float]


@dataclass(frozen=True)
class SimRoom:
    """An axis-aligned room on one floor; ids start at 1 and are unique across floors."""

    id: int
    label: str
    floor: int
    min_xy_m: XY
    max_xy_m: XY


@dataclass(frozen=True)
class Door:
    """A door opening between two rooms; position_m is its centre at floor level."""

    position_m: XYZ
    room_ids: tuple[int, int]
    width_m: float


@dataclass(frozen=True)
class Stairs:
    """A straight flight from floor_from to floor_to; bottom/top_xy_m are free spots at its two ends."""

    floor_from: int
    floor_to: int
    room_ids: tuple[int, int]
    bottom_xy_m: XY
    top_xy_m: XY
    min_xy_m: XY
    max_xy_m: XY

    @property
    def length_m(self) -> float:
        """Walking distance from bottom to top spot along the flight (rise included)."""
        run = float(np.hypot(self.top_xy_m[0] - self.bottom_xy_m[0], self.top_xy_m[1] - self.bottom_xy_m[1]))
        return float(np.hypot(run, FLOOR_HEIGHT_M * (self.floor_to - self.floor_from)))


@dataclass(frozen=True)
class SimObject:
    """An object instance; id >= 1 (0 is structure in label images), category_id from the label space."""

    id: int
    label: str
    category_id: int
    position_m: XYZ
    bbox_min_m: XYZ
    bbox_max_m: XYZ
    room_id: int
    attributes: tuple[str, ...]


@dataclass
class Home:
    """A generated (or loaded) home: semantics plus the labelled triangle mesh and its boxes.

    triangle_instance holds SimObject.id per triangle (0 = structure), triangle_category the
    label-space index. boxes is the solid geometry the mesh was made from (empty for loaded meshes).
    """

    seed: int
    rooms: tuple[SimRoom, ...]
    doors: tuple[Door, ...]
    objects: tuple[SimObject, ...]
    floor_height_m: float
    vertices_m: np.ndarray
    triangles: np.ndarray
    triangle_instance: np.ndarray
    triangle_category: np.ndarray
    boxes: tuple[Box, ...] = ()
    stairs: tuple[Stairs, ...] = ()
    n_floors: int = 1

    def object(self, object_id: int) -> SimObject:
        """The object with this id; raises SimError naming the valid range."""
        for o in self.objects:
            if o.id == object_id:
                return o
        raise SimError(f"home {self.seed} has no object {object_id}; ids are {[o.id for o in self.objects]}")

    def room(self, room_id: int) -> SimRoom:
        """The room with this id; raises SimError listing the ids."""
        for r in self.rooms:
            if r.id == room_id:
                return r
        raise SimError(f"home {self.seed} has no room {room_id}; ids are {[r.id for r in self.rooms]}")

    def room_at(self, xy_m: XY, floor: int = 0) -> SimRoom | None:
        """The room on `floor` containing the point, or None outside every room (e.g. in a wall)."""
        for r in self.rooms:
            if r.floor == floor and r.min_xy_m[0] <= xy_m[0] <= r.max_xy_m[0] and r.min_xy_m[1] <= xy_m[1] <= r.max_xy_m[1]:
                return r
        return None


def _rect_minus(r: Rect, hole: Rect | None) -> list[Rect]:
    """A rectangle with an axis-aligned hole cut out, as up to four rectangles."""
    if hole is None or hole.x1 <= r.x0 or hole.x0 >= r.x1 or hole.y1 <= r.y0 or hole.y0 >= r.y1:
        return [r]
    parts = [
        Rect(r.x0, r.y0, r.x1, hole.y0),
        Rect(r.x0, hole.y1, r.x1, r.y1),
        Rect(r.x0, hole.y0, hole.x0, hole.y1),
        Rect(hole.x1, hole.y0, r.x1, hole.y1),
    ]
    return [p for p in parts if p.x1 - p.x0 > 1e-6 and p.y1 - p.y0 > 1e-6]


def _wall_box(axis: int, coord: float, lo: float, hi: float, z0: float, z1: float, category: int) -> Box:
    t = WALL_THICKNESS_M / 2
    if axis == 0:
        return Box((lo, coord - t, z0), (hi, coord + t, z1), 0, category)
    return Box((coord - t, lo, z0), (coord + t, hi, z1), 0, category)


def _structure(
    rooms: list[Rect], lines: list[WallLine], doors: list[list[DoorSpec]], stair: StairSpec | None, n_floors: int, ls: LabelSpace
) -> list[Box]:
    """Walls with door openings and lintels, floor and ceiling slabs (holed for stairs), stairs, railings."""
    wall, floor, ceiling, stairs_c, railing = (ls.index(n) for n in ("wall", "floor", "ceiling", "stairs", "railing"))
    hole = stair.footprint if stair else None
    boxes: list[Box] = []
    for f in range(n_floors):
        z0 = f * FLOOR_HEIGHT_M
        for line in lines:
            for lo, hi in cut_openings(line, doors[f]):
                boxes.append(_wall_box(line.axis, line.coord, lo, hi, z0, z0 + WALL_HEIGHT_M, wall))
        for d in doors[f]:
            lo, hi = d.centre - DOOR_WIDTH_M / 2, d.centre + DOOR_WIDTH_M / 2
            boxes.append(_wall_box(d.axis, d.coord, lo, hi, z0 + DOOR_HEIGHT_M, z0 + WALL_HEIGHT_M, wall))
        for r in rooms:
            for p in _rect_minus(r, hole if f > 0 else None):
                boxes.append(Box((p.x0, p.y0, z0 - SLAB_M), (p.x1, p.y1, z0), 0, floor))
            for p in _rect_minus(r, hole if f + 1 < n_floors else None):
                boxes.append(Box((p.x0, p.y0, z0 + WALL_HEIGHT_M), (p.x1, p.y1, z0 + WALL_HEIGHT_M + SLAB_M), 0, ceiling))
    if stair is not None:
        fp = stair.footprint
        along_x = fp.x1 - fp.x0 > fp.y1 - fp.y0
        n_steps = int(round(FLOOR_HEIGHT_M / STAIR_RISE_M))
        for k in range(n_steps):
            z1 = (k + 1) * STAIR_RISE_M
            if along_x:
                boxes.append(Box((fp.x0 + k * STAIR_RUN_M, fp.y0, 0.0), (fp.x0 + (k + 1) * STAIR_RUN_M, fp.y1, z1), 0, stairs_c))
            else:
                boxes.append(Box((fp.x0, fp.y0 + k * STAIR_RUN_M, 0.0), (fp.x1, fp.y0 + (k + 1) * STAIR_RUN_M, z1), 0, stairs_c))
        z0, rt = FLOOR_HEIGHT_M, 0.05
        # Railings on the open long side and the bottom end of the stairwell; the top end stays open.
        if along_x:
            boxes += [
                Box((fp.x0, fp.y1, z0), (fp.x1, fp.y1 + rt, z0 + 1.0), 0, railing),
                Box((fp.x0 - rt, fp.y0, z0), (fp.x0, fp.y1 + rt, z0 + 1.0), 0, railing),
            ]
        else:
            boxes += [
                Box((fp.x1, fp.y0, z0), (fp.x1 + rt, fp.y1, z0 + 1.0), 0, railing),
                Box((fp.x0, fp.y0 - rt, z0), (fp.x1 + rt, fp.y0, z0 + 1.0), 0, railing),
            ]
    return boxes


def _door_xy(d: DoorSpec) -> XY:
    return (d.centre, d.coord) if d.axis == 0 else (d.coord, d.centre)


def _grid_frame(width: float, depth: float) -> tuple[tuple[float, float], tuple[int, int]]:
    """Origin and shape of a grid covering the footprint with a 0.5 m margin."""
    return (-0.5, -0.5), (int(round((depth + 1.0) / GRID_M)), int(round((width + 1.0) / GRID_M)))


def _floor_plan(
    rects: list[Rect],
    types: list[str],
    doors: list[DoorSpec],
    stair: StairSpec | None,
    floor: int,
    structure: list[Box],
    width: float,
    depth: float,
    floor_category: int,
) -> FloorPlan:
    origin, shape = _grid_frame(width, depth)
    z0 = floor * FLOOR_HEIGHT_M
    floor_mask, blocked = occupancy_masks(structure, z0, floor_category, shape, origin, GRID_M)
    anchors = [_door_xy(d) for d in doors]
    keepout, mount_keepout = [], []
    for d in doors:
        x, y = _door_xy(d)
        ax, ay = (DOOR_WIDTH_M / 2 + 0.3, 0.9) if d.axis == 0 else (0.9, DOOR_WIDTH_M / 2 + 0.3)
        keepout.append((x - ax, y - ay, x + ax, y + ay))
        mx, my = (DOOR_WIDTH_M / 2 + 0.1, 0.3) if d.axis == 0 else (0.3, DOOR_WIDTH_M / 2 + 0.1)
        mount_keepout.append((x - mx, y - my, x + mx, y + my))
    if stair is not None:
        fp, m = stair.footprint, LANDING_M + 0.2
        keepout.append((fp.x0 - m, fp.y0 - m, fp.x1 + m, fp.y1 + m))
        mount_keepout.append((fp.x0 - 0.3, fp.y0 - 0.3, fp.x1 + 0.3, fp.y1 + 0.3))
        anchors.append(stair.bottom_xy_m if floor == 0 else stair.top_xy_m)
    return FloorPlan(rects, types, z0, origin, GRID_M, floor_mask, blocked, anchors, keepout, mount_keepout)


def _generate(rng: np.random.Generator, seed: int, n: int, two_floors: bool, required: tuple[str, ...], ls: LabelSpace) -> Home:
    area = n * float(rng.uniform(12.0, 17.0))
    aspect = float(rng.uniform(1.0, 1.6))
    width = round(np.sqrt(area * aspect) / GRID_M) * GRID_M
    depth = round(area / width / GRID_M) * GRID_M
    rects, splits = split_rooms(rng, n, width, depth)
    n_floors = 2 if two_floors else 1
    n_steps = int(round(FLOOR_HEIGHT_M / STAIR_RISE_M))
    stair = place_stairs(rng, rects, n_steps * STAIR_RUN_M, STAIR_WIDTH_M, LANDING_M) if two_floors else None
    door_specs = [place_doors(rng, rects) for _ in range(n_floors)]
    types = [room_types(rng, rects, GROUND_FLOOR_TYPES if f == 0 else UPPER_FLOOR_TYPES) for f in range(n_floors)]
    structure = _structure(rects, outline(width, depth) + splits, door_specs, stair, n_floors, ls)
    floor_category = ls.index("floor")
    sitting = any(r in SITTING_PERSON_GOALS for r in required)
    wanted = {r for r in required if r not in SITTING_PERSON_GOALS} | ({"dining"} if sitting else set())
    plans = []
    for f in range(n_floors):
        plan = _floor_plan(rects, types[f], door_specs[f], stair, f, structure, width, depth, floor_category)
        if not navigable(plan):
            raise SimError(f"home seed {seed}: floor {f}'s doors and stairs are not all connected")
        furnish_floor(rng, plan, wanted, (MAX_OBJECTS - 2) // n_floors)
        plans.append(plan)
    if (sitting or rng.random() < 0.7) and not seat_person(rng, plans[0]) and sitting:
        raise SimError(f"home seed {seed}: no free chair at a table to seat the required person")
    if rng.random() < 0.3:
        stand_person(rng, plans[int(rng.integers(n_floors))])
    for plan in plans:
        top_up(rng, plan, len(plan.placed) + max(0, MIN_OBJECTS - sum(len(p.placed) for p in plans)))
    total = sum(len(p.placed) for p in plans)
    if wanted or not MIN_OBJECTS <= total <= MAX_OBJECTS:
        raise SimError(f"home seed {seed}: {total} objects, required {sorted(wanted)} not placed")

    rooms = tuple(
        SimRoom(f * n + i + 1, types[f][i], f, (r.x0, r.y0), (r.x1, r.y1)) for f in range(n_floors) for i, r in enumerate(rects)
    )
    doors = tuple(
        Door((*_door_xy(d), f * FLOOR_HEIGHT_M), (f * n + d.rooms[0] + 1, f * n + d.rooms[1] + 1), DOOR_WIDTH_M)
        for f in range(n_floors)
        for d in door_specs[f]
    )
    stairs = ()
    if stair is not None:
        fp = stair.footprint
        stairs = (
            Stairs(0, 1, (stair.room + 1, n + stair.room + 1), stair.bottom_xy_m, stair.top_xy_m, (fp.x0, fp.y0), (fp.x1, fp.y1)),
        )
    objects, object_boxes = [], []
    for f, plan in enumerate(plans):
        for p in plan.placed:
            oid = len(objects) + 1
            cat = ls.index(p.label)
            lo = np.min([b[0] for b in p.boxes], axis=0)
            hi = np.max([b[1] for b in p.boxes], axis=0)
            objects.append(
                SimObject(
                    oid,
                    p.label,
                    cat,
                    tuple(float(v) for v in (lo + hi) / 2),
                    tuple(float(v) for v in lo),
                    tuple(float(v) for v in hi),
                    f * n + p.room + 1,
                    tuple(p.attributes),
                )
            )
            object_boxes += [Box(tuple(map(float, b[0])), tuple(map(float, b[1])), oid, cat) for b in p.boxes]
    all_boxes = structure + object_boxes
    vertices, triangles, tri_instance, tri_category = boxes_to_mesh(all_boxes)
    logger.debug("home seed %d: %d rooms, %d objects, %d triangles", seed, len(rooms), len(objects), len(triangles))
    return Home(
        seed,
        rooms,
        doors,
        tuple(objects),
        FLOOR_HEIGHT_M,
        vertices,
        triangles,
        tri_instance,
        tri_category,
        tuple(all_boxes),
        stairs,
        n_floors,
    )


def generate_home(seed: int, *, n_rooms: int | None = None, two_floors: bool = False, required: tuple[str, ...] = ()) -> Home:
    """A home from a seed: 4-9 rooms (n_rooms, else drawn), one or two floors, 10-40 objects.

    With two_floors both floors share one room layout (so the stairwell lines up) of
    max(4, ceil(n_rooms / 2)) rooms each, with their own room types and doors.

    required lists labels (e.g. "piano") or the goals in SITTING_PERSON_GOALS that the home must
    contain; layouts are redrawn (from the same seeded stream) until they can. Deterministic: the
    same arguments give an identical home.
    """
    if seed < 0:
        raise SimError(f"home seed {seed} is negative; use a seed >= 0")
    ls = load_labelspace()
    unknown = [r for r in required if r not in SITTING_PERSON_GOALS and r not in ls.names.values()]
    if unknown:
        raise SimError(
            f"required {unknown} are neither labels of {len(ls.names)} label-space names nor {sorted(SITTING_PERSON_GOALS)}"
        )
    rng = np.random.default_rng(seed)
    n = int(rng.integers(4, 10)) if n_rooms is None else n_rooms
    if not 4 <= n <= 9:
        raise SimError(f"n_rooms={n_rooms} is outside 4-9; pass a value in that range or None")
    if two_floors:
        n = max(4, (n + 1) // 2)
    last: SimError | GridError | None = None
    for attempt in range(30):
        try:
            return _generate(rng, seed, n, two_floors, required, ls)
        except (SimError, GridError) as err:
            last = err
            logger.debug("home seed %d attempt %d rejected: %s", seed, attempt, err)
    raise SimError(f"home seed {seed}: no valid home with {n} rooms after 30 layouts (last: {last}); try another seed")
