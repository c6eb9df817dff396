"""Plain dataclasses for a 3D scene graph: the contract between builder, composer and navigator.

Every consumer (prompt composer, navigator, teacher, metrics) reads this form, whether the graph
came from our builder or from real Hydra through Spark-DSG. Positions are metres in the map frame
(our builder uses the odometry frame as map). Ids are the source graph's ids; the composer keeps
its own stable ids on top (Hydra renumbers rooms on every update).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class ObjectNode:
    """An object instance (Hydra layer 2, symbol 'O').

    The box is axis-aligned in the graph's frame, which our builder takes from the odometry, so it
    is turned against the walls by the start heading: a sofa 0.9 m x 1.8 m seen at 40 degrees gets a
    1.8 m x 2.0 m box. footprint_m is the tighter ground outline when the source has one (our
    builder: the smallest rectangle around the object's voxels), corners in order; () = the box.
    """

    id: int
    label: str
    position_m: Vec3
    bbox_min_m: Vec3
    bbox_max_m: Vec3
    observations: int = 1
    room_id: int | None = None
    category_id: int = -1
    attributes: tuple[str, ...] = ()
    footprint_m: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True)
class PlaceNode:
    """A free-space place (Hydra layer 3, symbol 'p'); frontiers are separate."""

    id: int
    position_m: Vec3
    room_id: int | None = None
    distance_m: float = 0.0


@dataclass(frozen=True)
class Frontier:
    """A cluster of free voxels that border unknown space (a non-real place, symbol 'f')."""

    id: int
    position_m: Vec3
    size_voxels: int
    near_door: bool = False
    near_stairs: bool = False
    room_id: int | None = None


@dataclass(frozen=True)
class RoomNode:
    """A room (Hydra layer 4, symbol 'R'); position_m is the centre of its free space."""

    id: int
    position_m: Vec3
    label: str = ""
    place_ids: tuple[int, ...] = ()


@dataclass
class SceneGraph:
    """A snapshot of the whole graph at stamp_ns, plus where the agent is."""

    stamp_ns: int = 0
    objects: dict[int, ObjectNode] = field(default_factory=dict)
    places: dict[int, PlaceNode] = field(default_factory=dict)
    place_edges: list[tuple[int, int]] = field(default_factory=list)
    rooms: dict[int, RoomNode] = field(default_factory=dict)
    room_edges: list[tuple[int, int]] = field(default_factory=list)
    frontiers: dict[int, Frontier] = field(default_factory=dict)
    agent_position_m: Vec3 | None = None
    current_room_id: int | None = None

    def objects_in_room(self, room_id: int | None) -> list[ObjectNode]:
        """Objects assigned to room_id (None: the unassigned ones), by id."""
        return sorted((o for o in self.objects.values() if o.room_id == room_id), key=lambda o: o.id)


def ground_distance_m(obj: ObjectNode, point_m: Sequence[float]) -> float:
    """Ground-plane (x, y) distance from point_m to the object's footprint (its bounding box when
    it has none), 0 inside it."""
    if obj.footprint_m:
        outline = np.asarray(obj.footprint_m, dtype=np.float32)
        return max(0.0, -cv2.pointPolygonTest(outline, (float(point_m[0]), float(point_m[1])), True))
    dx = max(obj.bbox_min_m[0] - point_m[0], 0.0, point_m[0] - obj.bbox_max_m[0])
    dy = max(obj.bbox_min_m[1] - point_m[1], 0.0, point_m[1] - obj.bbox_max_m[1])
    return math.hypot(dx, dy)
