"""Furniture and objects placed in rooms by type priors, keeping every door and object reachable.

Each candidate placement is checked against the floor's free space (walls, stairs and objects
inflated by the robot radius): doors and stair ends must stay in one connected region and every
object must keep a free cell within reach, so that every ObjectNav goal drawn later is solvable.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from localnav_ros.grid import inflate
from localnav_ros.sim.boxes import rasterize_rects
from localnav_ros.sim.layout import Rect
from localnav_ros.sim.priors import (
    ATTR_AT_TABLE,
    ATTR_PERSON_ON_CHAIR,
    ATTR_SITTING_ON_CHAIR,
    ATTR_STANDING,
    COLOURED_LABELS,
    COLOURS_RGB,
    ROOM_PRIORS,
    SIZES_M,
    Prior,
)
from localnav_ros.sim.shapes import Bounds, object_boxes

ROBOT_RADIUS_M = 0.25
REACH_M = 0.9  # a free cell this close to an object's footprint makes it reachable (success is 1.0 m)
BAND_M = (0.05, 1.8)  # heights above the floor that block a walking robot or person
WALL_GAP_M = 0.07  # half a wall's thickness plus a small gap
TRIES = 6
FootPrint = tuple[float, float, float, float]


@dataclass
class Placed:
    """An object being placed: footprint (x0, y0, x1, y1), base height, front axis, boxes."""

    label: str
    room: int
    footprint: FootPrint
    z0: float
    height: float
    front: tuple[int, int]
    attributes: list[str]
    boxes: list[Bounds]
    blocking: bool
    partner: int = -1  # index of the object this one may overlap (a chair's table, a person's chair)


@dataclass
class FloorPlan:
    """One floor as the furnisher sees it: rooms, walkable cells, fixed obstacles, what must stay open."""

    rooms: list[Rect]
    types: list[str]
    z0: float
    origin_xy: tuple[float, float]
    resolution_m: float
    floor_mask: np.ndarray
    structure_blocked: np.ndarray
    anchors_xy: list[tuple[float, float]]
    keepout: list[FootPrint]
    mount_keepout: list[FootPrint]
    placed: list[Placed] = field(default_factory=list)


def _overlap(a: FootPrint, b: FootPrint, gap: float = 0.0) -> bool:
    return a[0] < b[2] + gap and b[0] < a[2] + gap and a[1] < b[3] + gap and b[1] < a[3] + gap


def _cell(plan: FloorPlan, xy: tuple[float, float]) -> tuple[int, int]:
    return int((xy[1] - plan.origin_xy[1]) / plan.resolution_m), int((xy[0] - plan.origin_xy[0]) / plan.resolution_m)


def _reachable(plan: FloorPlan, labels: np.ndarray, main: int, fp: FootPrint) -> bool:
    res, (ox, oy) = plan.resolution_m, plan.origin_xy
    c0, c1 = max(int((fp[0] - REACH_M - ox) / res), 0), int((fp[2] + REACH_M - ox) / res) + 1
    r0, r1 = max(int((fp[1] - REACH_M - oy) / res), 0), int((fp[3] + REACH_M - oy) / res) + 1
    window = labels[r0:r1, c0:c1] == main
    if not window.any():
        return False
    rows, cols = np.nonzero(window)
    x = ox + (cols + c0 + 0.5) * res
    y = oy + (rows + r0 + 0.5) * res
    dx = np.maximum(np.maximum(fp[0] - x, x - fp[2]), 0.0)
    dy = np.maximum(np.maximum(fp[1] - y, y - fp[3]), 0.0)
    return bool((np.hypot(dx, dy) <= REACH_M).any())


def navigable(plan: FloorPlan, candidate: Placed | None = None) -> bool:
    """Whether (with candidate added) the anchors are connected and every object is reachable."""
    objects = [*plan.placed, candidate] if candidate is not None else list(plan.placed)
    blocking = [p.footprint for p in objects if p.blocking]
    blocked = plan.structure_blocked.copy()
    if blocking:
        fps = np.array(blocking)
        blocked |= rasterize_rects(blocked.shape, plan.origin_xy, plan.resolution_m, fps[:, :2], fps[:, 2:], touching=True)
    free = plan.floor_mask & ~inflate(blocked | ~plan.floor_mask, ROBOT_RADIUS_M, plan.resolution_m)
    _, labels = cv2.connectedComponents(free.astype(np.uint8), connectivity=8)
    anchor_labels = {int(labels[_cell(plan, a)]) for a in plan.anchors_xy}
    if len(anchor_labels) != 1 or 0 in anchor_labels:
        return False
    main = anchor_labels.pop()
    check = objects if candidate is None or candidate.blocking else [candidate]
    return all(_reachable(plan, labels, main, p.footprint) for p in check)


def _interior(r: Rect) -> FootPrint:
    return r.x0 + WALL_GAP_M, r.y0 + WALL_GAP_M, r.x1 - WALL_GAP_M, r.y1 - WALL_GAP_M


def _size(rng: np.random.Generator, label: str) -> tuple[float, float, float, float]:
    s = SIZES_M[label]
    k = rng.uniform(0.9, 1.1, size=3)
    return round(s[0] * k[0], 2), round(s[1] * k[1], 2), round(s[2] * k[2], 2), (s[3] if len(s) > 3 else 0.0)


def _against_wall(
    rng: np.random.Generator, inner: FootPrint, w: float, d: float, corner: bool
) -> tuple[FootPrint, tuple[int, int]] | None:
    """A footprint with its back to a random wall of the room (at a corner when corner=True)."""
    x0, y0, x1, y1 = inner
    side = int(rng.integers(4))
    front = ((0, 1), (0, -1), (1, 0), (-1, 0))[side]
    along_lo, along_hi = (x0, x1) if side < 2 else (y0, y1)
    if along_hi - along_lo < w or (y1 - y0 if side < 2 else x1 - x0) < d:
        return None
    if corner:
        a = along_lo if rng.random() < 0.5 else along_hi - w
    else:
        a = float(rng.uniform(along_lo, along_hi - w))
    if side == 0:
        return (a, y0, a + w, y0 + d), front
    if side == 1:
        return (a, y1 - d, a + w, y1), front
    if side == 2:
        return (x0, a, x0 + d, a + w), front
    return (x1 - d, a, x1, a + w), front


def _candidate(rng: np.random.Generator, plan: FloorPlan, room: int, prior: Prior) -> Placed | None:
    inner = _interior(plan.rooms[room])
    w, d, h, mount_z = _size(rng, prior.label)
    z0, support = plan.z0, -1
    if prior.placement in ("wall", "corner", "mount"):
        got = _against_wall(rng, inner, w, d, prior.placement == "corner")
        if got is None:
            return None
        fp, front = got
        z0 += mount_z
    elif prior.placement in ("center", "dining"):
        cx = (inner[0] + inner[2]) / 2 + float(rng.uniform(-0.3, 0.3))
        cy = (inner[1] + inner[3]) / 2 + float(rng.uniform(-0.3, 0.3))
        if rng.random() < 0.5:
            w, d = d, w
        fp = (cx - w / 2, cy - d / 2, cx + w / 2, cy + d / 2)
        front = ((0, 1), (0, -1), (1, 0), (-1, 0))[int(rng.integers(4))]
    else:  # 'on' a supporting object in the same room
        hosts = [i for i, p in enumerate(plan.placed) if p.room == room and p.label == prior.support]
        if not hosts:
            return None
        support = hosts[int(rng.integers(len(hosts)))]
        s = plan.placed[support]
        sx0, sy0, sx1, sy1 = s.footprint
        if sx1 - sx0 < w or sy1 - sy0 < d:
            return None
        x, y = float(rng.uniform(sx0, sx1 - w)), float(rng.uniform(sy0, sy1 - d))
        fp, front, z0 = (x, y, x + w, y + d), s.front, s.z0 + s.height
    if not (inner[0] - 1e-6 <= fp[0] and fp[2] <= inner[2] + 1e-6 and inner[1] - 1e-6 <= fp[1] and fp[3] <= inner[3] + 1e-6):
        return None
    blocking = prior.placement != "on" and z0 - plan.z0 < BAND_M[1]
    attributes = [str(rng.choice(sorted(COLOURS_RGB)))] if prior.label in COLOURED_LABELS else []
    return Placed(prior.label, room, fp, z0, h, front, attributes, object_boxes(prior.label, fp, z0, h, front), blocking, support)


def _top(p: Placed) -> float:
    return p.z0 + p.height


def _fits(plan: FloorPlan, cand: Placed) -> bool:
    """No keep-out or 3D overlap (partners excepted), and the floor stays navigable."""
    mounted = cand.partner < 0 and cand.z0 > plan.z0 + 1e-6
    keepout = plan.mount_keepout if mounted else plan.keepout
    if (cand.partner < 0 or cand.blocking) and any(_overlap(cand.footprint, k) for k in keepout):
        return False
    allowed = {cand.partner, plan.placed[cand.partner].partner} if cand.partner >= 0 else set()
    for i, p in enumerate(plan.placed):
        if i in allowed:
            continue
        if _overlap(cand.footprint, p.footprint, 0.05) and cand.z0 < _top(p) and p.z0 < _top(cand):
            return False
    return navigable(plan, cand)


def _dining_chairs(rng: np.random.Generator, plan: FloorPlan, table: int) -> list[Placed]:
    """Chair candidates around a table, seats tucked 0.1 m under its edge, facing it."""
    x0, y0, x1, y1 = plan.placed[table].footprint
    room = plan.placed[table].room
    s, tuck = 0.46, 0.1
    spots: list[tuple[FootPrint, tuple[int, int]]] = []
    for lo, hi, along_x in ((x0, x1, True), (y0, y1, False)):
        n = 2 if hi - lo >= 1.2 else 1
        for k in range(n):
            c = lo + (k + 0.5) * (hi - lo) / n
            if along_x:
                spots += [
                    ((c - s / 2, y0 - s + tuck, c + s / 2, y0 + tuck), (0, 1)),
                    ((c - s / 2, y1 - tuck, c + s / 2, y1 - tuck + s), (0, -1)),
                ]
            else:
                spots += [
                    ((x0 - s + tuck, c - s / 2, x0 + tuck, c + s / 2), (1, 0)),
                    ((x1 - tuck, c - s / 2, x1 - tuck + s, c + s / 2), (-1, 0)),
                ]
    order = rng.permutation(len(spots))
    h = round(SIZES_M["chair"][2] * float(rng.uniform(0.95, 1.05)), 2)
    colour = str(rng.choice(sorted(COLOURS_RGB)))
    return [
        Placed(
            "chair",
            room,
            spots[k][0],
            plan.z0,
            h,
            spots[k][1],
            [colour],
            object_boxes("chair", spots[k][0], plan.z0, h, spots[k][1]),
            True,
            table,
        )
        for k in order
    ]


def _try_place(rng: np.random.Generator, plan: FloorPlan, room: int, prior: Prior) -> bool:
    for _ in range(TRIES):
        cand = _candidate(rng, plan, room, prior)
        if cand is not None and _fits(plan, cand):
            plan.placed.append(cand)
            if prior.placement == "dining":
                table, wanted = len(plan.placed) - 1, int(rng.integers(2, 7))
                for chair in _dining_chairs(rng, plan, table):
                    if wanted and _fits(plan, chair):
                        plan.placed.append(chair)
                        wanted -= 1
            return True
    return False


def furnish_floor(rng: np.random.Generator, plan: FloorPlan, required: set[str], max_objects: int) -> None:
    """Place objects from the priors: first what every room of its type has (probability 1, and the
    required labels, each in the first room whose type can hold it), then the optional rest.

    Placed required labels are removed from `required`; "dining" stands for a table with chairs.
    """
    for essential in (True, False):
        for room, room_type in enumerate(plan.types):
            for prior in ROOM_PRIORS[room_type]:
                forced = prior.label in required or (prior.placement == "dining" and "dining" in required)
                if (forced or prior.probability >= 1.0) != essential:
                    continue
                if not essential and rng.random() >= prior.probability:
                    continue
                for _ in range(int(rng.integers(prior.min_count, prior.max_count + 1))):
                    if len(plan.placed) >= max_objects:
                        return
                    if _try_place(rng, plan, room, prior):
                        required.discard(prior.label)
                        if prior.placement == "dining":
                            required.discard("dining")


def top_up(rng: np.random.Generator, plan: FloorPlan, target: int, attempts: int = 30) -> None:
    """Add objects from random rooms' priors until the floor holds target objects or attempts run out."""
    for _ in range(attempts):
        if len(plan.placed) >= target:
            return
        room = int(rng.integers(len(plan.rooms)))
        priors = [p for p in ROOM_PRIORS[plan.types[room]] if p.placement not in ("on", "dining")]
        _try_place(rng, plan, room, priors[int(rng.integers(len(priors)))])


def seat_person(rng: np.random.Generator, plan: FloorPlan) -> bool:
    """Seat one person on a chair at a table; marks the chair and the person with their attributes."""
    chairs = [
        i for i, p in enumerate(plan.placed) if p.label == "chair" and p.partner >= 0 and plan.placed[p.partner].label == "table"
    ]
    for k in rng.permutation(len(chairs)):
        chair = plan.placed[chairs[int(k)]]
        x0, y0, x1, y1 = chair.footprint
        fx, fy = chair.front
        fp = (x0 + min(fx, 0) * 0.25, y0 + min(fy, 0) * 0.25, x1 + max(fx, 0) * 0.25, y1 + max(fy, 0) * 0.25)
        person = Placed(
            "person",
            chair.room,
            fp,
            plan.z0,
            1.3,
            chair.front,
            [ATTR_SITTING_ON_CHAIR, ATTR_AT_TABLE],
            object_boxes("person", fp, plan.z0, 1.3, chair.front, sitting=True),
            True,
            chairs[int(k)],
        )
        if _fits(plan, person):
            plan.placed.append(person)
            chair.attributes.append(ATTR_PERSON_ON_CHAIR)
            return True
    return False


def stand_person(rng: np.random.Generator, plan: FloorPlan) -> bool:
    """Place one standing person in a random room."""
    for room in rng.permutation(len(plan.rooms)):
        placed = _try_place(rng, plan, int(room), Prior("person", 1.0, 1, 1, "center"))
        if placed:
            plan.placed[-1].attributes.append(ATTR_STANDING)
            return True
    return False
