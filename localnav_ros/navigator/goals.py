"""Where each action sends the agent: goals over the scene graph's free-space places graph.

Pure geometry on the plain SceneGraph, planar (x, y) throughout, because the planner and the
success check are planar and object centroids, places and the camera sit at different heights.
Reachability and path lengths come from the places graph (Dijkstra over place_edges); a graph
without places (the first seconds of a run) falls back to straight lines, since nothing better
is known. Failures are returned as a GoalRejected with a short reason, which goes into the
decider's history verbatim.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from localnav_ros.navigator.config import NavigatorConfig
from localnav_ros.scene_graph.types import Frontier, SceneGraph, Vec3, ground_distance_m

DEPTH_BAND_M = 0.25
"""Navigate spots whose distances to the object differ less than this count as equally deep."""


@dataclass(frozen=True)
class PoseGoal:
    """A planar goal: position in the odom (= map) frame and the heading to face there."""

    position_m: Vec3
    yaw_rad: float


@dataclass(frozen=True)
class GoalRejected:
    """Why no goal exists for an action (short: it becomes a history line's detail)."""

    reason: str


def planar_distance_m(a: Iterable[float], b: Iterable[float]) -> float:
    """Ground-plane distance between two points (z ignored)."""
    ax, ay, *_ = a
    bx, by, *_ = b
    return math.hypot(ax - bx, ay - by)


def carried_point(point_m: Vec3, before: tuple[Vec3, float], after: tuple[Vec3, float]) -> Vec3:
    """point_m moved with a jump of the odom frame, seen as the robot's pose jumping from `before`
    to `after` (position, yaw): the point keeps its place relative to the robot, which is right
    up to the robot's own motion in the one odometry period the jump spans."""
    (bx, by, bz), byaw = before
    (ax, ay, az), ayaw = after
    turn = ayaw - byaw
    dx, dy = point_m[0] - bx, point_m[1] - by
    c, s = math.cos(turn), math.sin(turn)
    return (ax + c * dx - s * dy, ay + s * dx + c * dy, point_m[2] - bz + az)


def heading_rad(from_m: Iterable[float], to_m: Iterable[float]) -> float:
    """Yaw that faces to_m from from_m (0 for coincident points)."""
    fx, fy, *_ = from_m
    tx, ty, *_ = to_m
    return math.atan2(ty - fy, tx - fx) if (tx, ty) != (fx, fy) else 0.0


class FreeSpace:
    """Path lengths from one start point over a graph's places (Dijkstra, planar edge lengths).

    Built per decision: the agent moves between decisions and the graph changes under it.
    """

    def __init__(self, graph: SceneGraph, start_m: Vec3, link_radius_m: float) -> None:
        """Run Dijkstra from the place nearest start_m (if within link_radius_m): only the nearest,
        since the agent stands in free space and a farther place may lie across a wall."""
        self.graph = graph
        self.start_m = start_m
        self.link_radius_m = link_radius_m
        self.has_places = bool(graph.places)
        self._ids = np.array(sorted(graph.places), dtype=np.int64)
        self._xy = np.array([graph.places[pid].position_m[:2] for pid in self._ids], dtype=float).reshape(-1, 2)
        neighbours: dict[int, list[tuple[int, float]]] = {pid: [] for pid in graph.places}
        for a, b in graph.place_edges:
            if a in graph.places and b in graph.places and a != b:
                length = planar_distance_m(graph.places[a].position_m, graph.places[b].position_m)
                neighbours[a].append((b, length))
                neighbours[b].append((a, length))
        self.path_to_place_m: dict[int, float] = {}
        queue = [(d, pid) for pid, d in self._linked(start_m)]
        queue = sorted(queue)[:1]
        while queue:
            d, pid = heapq.heappop(queue)
            if pid in self.path_to_place_m:
                continue
            self.path_to_place_m[pid] = d
            for other, length in neighbours[pid]:
                if other not in self.path_to_place_m:
                    heapq.heappush(queue, (d + length, other))

    def _linked(self, point_m: Iterable[float]) -> list[tuple[int, float]]:
        """(place id, planar distance) of the places within the link radius of point_m, by id."""
        x, y, *_ = point_m
        distances = np.hypot(self._xy[:, 0] - x, self._xy[:, 1] - y)
        near = np.flatnonzero(distances <= self.link_radius_m)
        return [(int(self._ids[i]), float(distances[i])) for i in near]

    def path_length_m(self, point_m: Iterable[float]) -> float:
        """Path length from the start to point_m through the places graph; inf when unreachable."""
        point = tuple(point_m)
        if not self.has_places:
            return planar_distance_m(self.start_m, point)
        lengths = [self.path_to_place_m[pid] + d for pid, d in self._linked(point) if pid in self.path_to_place_m]
        return min(lengths, default=math.inf)


def object_goal(graph: SceneGraph, object_id: int, free: FreeSpace, config: NavigatorConfig) -> PoseGoal | GoalRejected:
    """navigate(): the free place nearest by path within the success distance of the object, facing it.

    Candidates are places outside the object's footprint (a place under a table is free but
    useless) and at most success_distance_m from it, those in the object's room first (one across
    a wall is as close but cannot see it). Arrival counts anywhere within goal_tolerance_m of the
    spot, so a spot on the rim of the success zone would let the agent stop outside it: spots are
    compared in DEPTH_BAND_M bands of distance beyond success - tolerance, then by path length.
    Without a reachable candidate the goal is a point fallback_standoff_m from the object's centre
    toward the agent, if that point joins the reachable free space.
    """
    obj = graph.objects.get(object_id)
    if obj is None:
        return GoalRejected(f"no object {object_id}")
    candidates = []
    for pid, place in graph.places.items():
        if pid in free.path_to_place_m and 0.0 < ground_distance_m(obj, place.position_m) <= config.success_distance_m:
            # A place in another room is likely behind a wall: no line of sight, so no success.
            other_room = None not in (obj.room_id, place.room_id) and place.room_id != obj.room_id
            beyond_m = ground_distance_m(obj, place.position_m) - (config.success_distance_m - config.goal_tolerance_m)
            band = max(0, math.ceil(beyond_m / DEPTH_BAND_M - 1e-9))
            candidates.append((other_room, band, free.path_to_place_m[pid], pid))
    if candidates:
        *_, pid = min(candidates)
        spot = graph.places[pid].position_m
    else:
        direction = heading_rad(obj.position_m, free.start_m)
        x, y, z = obj.position_m
        spot = (x + config.fallback_standoff_m * math.cos(direction), y + config.fallback_standoff_m * math.sin(direction), z)
        if not math.isfinite(free.path_length_m(spot)):
            return GoalRejected("unreachable")
    return PoseGoal((spot[0], spot[1], free.start_m[2]), heading_rad(spot, obj.position_m))


def room_goal(graph: SceneGraph, room_id: int, free: FreeSpace) -> PoseGoal | GoalRejected:
    """explore(): the room's free-space centre, facing the way the agent travels to it.

    The centre is the room's reachable place nearest RoomNode.position_m (a room's centroid can
    fall inside furniture or outside an L-shaped room); without places, position_m itself.
    """
    room = graph.rooms.get(room_id)
    if room is None:
        return GoalRejected(f"no room {room_id}")
    place_ids = set(room.place_ids) | {pid for pid, p in graph.places.items() if p.room_id == room_id}
    places = [graph.places[pid] for pid in sorted(place_ids) if pid in graph.places]
    if places:
        reachable = [p for p in places if p.id in free.path_to_place_m]
        if not reachable:
            return GoalRejected("unreachable")
        centre = min(reachable, key=lambda p: (planar_distance_m(p.position_m, room.position_m), p.id)).position_m
    else:
        centre = room.position_m
        if not math.isfinite(free.path_length_m(centre)):
            return GoalRejected("unreachable")
    return PoseGoal((centre[0], centre[1], free.start_m[2]), heading_rad(free.start_m, centre))


def ranked_frontiers(graph: SceneGraph, free: FreeSpace, skip_near_m: Iterable[Vec3] = (),
                     skip_radius_m: float = 0.0) -> list[tuple[Frontier, float]]:
    """Reachable frontiers best first, with their path lengths: near doors or stairs, then nearest
    by path, then largest (then lowest id, for determinism). Frontiers within skip_radius_m of a
    point in skip_near_m (ones already driven to) are left out."""
    skip = list(skip_near_m)
    ranked = []
    for frontier in graph.frontiers.values():
        if any(planar_distance_m(frontier.position_m, s) < skip_radius_m for s in skip):
            continue
        length = free.path_length_m(frontier.position_m)
        if math.isfinite(length):
            gateway = frontier.near_door or frontier.near_stairs
            ranked.append(((not gateway, length, -frontier.size_voxels, frontier.id), frontier, length))
    return [(frontier, length) for _, frontier, length in sorted(ranked, key=lambda r: r[0])]


def frontier_goal(frontier: Frontier, free: FreeSpace) -> PoseGoal:
    """find_new_rooms(): the frontier's position, facing into the unknown beyond it."""
    x, y, _ = frontier.position_m
    return PoseGoal((x, y, free.start_m[2]), heading_rad(free.start_m, frontier.position_m))
