"""Scoring a built graph against a simulated home's ground truth, and the scripted tours that feed it.

The issue's accuracy targets, measured the same way by the tests and scripts/bench_scene_graph.py:
object recall over ground-truth objects seen from within 3 m, precision over every predicted
object, median centroid error of matches; rooms counted and checked by the share of places lying
in the right room; every doorway from explored into unexplored space needing a frontier within
1 m. It lives in the simulator, not beside the builder, because only the simulator has ground truth.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from localnav_ros.geometry import R_BODY_OPTICAL, make_transform
from localnav_ros.scene_graph.frames import Frame, PinholeCamera
from localnav_ros.scene_graph.types import SceneGraph
from localnav_ros.sim.camera import CameraIntrinsics, ZedDepthModel
from localnav_ros.sim.render import Renderer
from localnav_ros.sim.routes import home_grid

SEEN_RANGE_M = 3.0
MATCH_DISTANCE_M = 0.75
FRONTIER_DOOR_DISTANCE_M = 1.0
EXPLORED_FRACTION = 0.3


def camera_pose(x_m: float, y_m: float, yaw_rad: float, height_m: float, pitch_down_rad: float) -> np.ndarray:
    """T_map_optical of a camera at (x, y, height) looking along yaw, tilted down by pitch."""
    cy, sy, cp, sp = np.cos(yaw_rad), np.sin(yaw_rad), np.cos(pitch_down_rad), np.sin(pitch_down_rad)
    R_map_body = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]]) @ np.array(
        [[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]]
    )
    return make_transform(R_map_body @ R_BODY_OPTICAL, (x_m, y_m, height_m))


def tour_poses(
    home: Any, room_ids: list[int], *, step_m: float = 0.5, spin_views: int = 8, height_m: float = 0.9,
    pitch_down_rad: float = 0.2,
) -> list[np.ndarray]:
    """Poses visiting rooms in order (paths through doors, then a look-around at each centre)."""
    grid = home_grid(home)
    centres = []
    for room_id in room_ids:
        room = home.room(room_id)
        centres.append(grid.nearest_free(((room.min_xy_m[0] + room.max_xy_m[0]) / 2, (room.min_xy_m[1] + room.max_xy_m[1]) / 2)))
    poses: list[np.ndarray] = []
    yaw = 0.0
    for index, centre in enumerate(centres):
        if index:
            path = np.asarray(grid.shortest_path(centres[index - 1], centre))
            for a, b in zip(path[:-1], path[1:]):
                yaw = float(np.arctan2(b[1] - a[1], b[0] - a[0]))
                for s in np.arange(0.0, np.linalg.norm(b - a), step_m):
                    p = a + (b - a) * s / np.linalg.norm(b - a)
                    poses.append(camera_pose(p[0], p[1], yaw, height_m, pitch_down_rad))
        for k in range(spin_views):
            poses.append(camera_pose(centre[0], centre[1], yaw + 2 * np.pi * k / spin_views, height_m, pitch_down_rad))
    return poses


@dataclass
class TourRecord:
    """What the tour showed: ids of objects seen within SEEN_RANGE_M (by enough pixels)."""

    seen_object_ids: set[int]


def render_tour(
    home: Any, poses: list[np.ndarray], camera: PinholeCamera, *, seed: int, period_ns: int = 500_000_000,
    min_pixels: int = 40, record: TourRecord | None = None,
) -> Iterator[Frame]:
    """Frames of the home along poses: ZED-noised depth, ground-truth category labels.

    period_ns spaces the frames: 0.5 s makes the tour's steps walking speed and its turns (a path
    corner, a look-around step) ones a real camera makes, so the pose gate accepts them."""
    intrinsics = CameraIntrinsics(camera.width, camera.height, camera.fx, camera.fy, camera.cx, camera.cy)
    renderer = Renderer(home, intrinsics)
    noise, rng = ZedDepthModel(), np.random.default_rng(seed)
    scale = camera.width * camera.height / (640 * 360)
    for index, T in enumerate(poses):
        view = renderer.render(T)
        if record is not None:
            near = view.instance[(view.depth_m <= SEEN_RANGE_M) & (view.instance > 0)]
            ids, counts = np.unique(near, return_counts=True)
            record.seen_object_ids.update(int(i) for i in ids[counts >= min_pixels * scale])
        yield Frame(
            stamp_ns=(index + 1) * period_ns, depth_m=noise.apply(view.depth_m, rng), T_map_optical=T,
            camera=camera, labels=view.category,
        )


@dataclass(frozen=True)
class Accuracy:
    """Scores of one graph against ground truth (see the module docstring)."""

    object_recall: float
    object_precision: float
    median_centroid_error_m: float
    rooms_predicted: int
    rooms_true: int
    place_room_accuracy: float
    doors_to_unexplored: int
    doors_with_frontier: int


def score(graph: SceneGraph, home: Any, seen_object_ids: set[int]) -> Accuracy:
    """Accuracy of graph against home (objects, rooms, frontiers)."""
    matches, errors = _match_objects(graph, home)
    truth_seen = [o for o in home.objects if o.id in seen_object_ids]
    recall = sum(o.id in matches.values() for o in truth_seen) / max(len(truth_seen), 1)
    precision = len(matches) / max(len(graph.objects), 1)
    place_room = {pid: home.room_at(p.position_m[:2]) for pid, p in graph.places.items()}
    votes: dict[int, Counter[int]] = {}
    for pid, place in graph.places.items():
        if place.room_id is not None and place_room[pid] is not None:
            votes.setdefault(place.room_id, Counter())[place_room[pid].id] += 1
    mapping = {room: counter.most_common(1)[0][0] for room, counter in votes.items()}
    judged = [pid for pid in graph.places if place_room[pid] is not None]
    right = sum(mapping.get(graph.places[pid].room_id) == place_room[pid].id for pid in judged)
    area = Counter(place_room[pid].id for pid in judged)
    explored = set()
    for room in home.rooms:
        full = (room.max_xy_m[0] - room.min_xy_m[0]) * (room.max_xy_m[1] - room.min_xy_m[1])
        if area[room.id] * _place_area(graph) >= EXPLORED_FRACTION * full:
            explored.add(room.id)
    frontier_xy = np.array([f.position_m[:2] for f in graph.frontiers.values()]).reshape(-1, 2)
    doors = [d for d in home.doors if (d.room_ids[0] in explored) != (d.room_ids[1] in explored)]
    covered = sum(
        len(frontier_xy) > 0
        and float(np.min(np.linalg.norm(frontier_xy - np.asarray(d.position_m[:2]), axis=1))) <= FRONTIER_DOOR_DISTANCE_M
        for d in doors
    )
    return Accuracy(
        object_recall=recall,
        object_precision=precision,
        median_centroid_error_m=float(np.median(errors)) if errors else float("nan"),
        rooms_predicted=len(graph.rooms),
        rooms_true=len(explored),
        place_room_accuracy=right / max(len(judged), 1),
        doors_to_unexplored=len(doors),
        doors_with_frontier=int(covered),
    )


def _place_area(graph: SceneGraph) -> float:
    """Floor area one place stands for, from the spacing of neighbouring places."""
    if not graph.place_edges:
        return 0.09
    a, b = graph.place_edges[0]
    step = np.linalg.norm(np.subtract(graph.places[a].position_m[:2], graph.places[b].position_m[:2]))
    return float(max(min(step, 0.6), 0.1)) ** 2


def _match_objects(graph: SceneGraph, home: Any) -> tuple[dict[int, int], list[float]]:
    """Greedy same-category matching by centroid distance; predicted id -> true id, and the errors."""
    pairs = []
    for obj in graph.objects.values():
        for truth in home.objects:
            if truth.category_id == obj.category_id:
                d = float(np.linalg.norm(np.subtract(obj.position_m, truth.position_m)))
                if d <= MATCH_DISTANCE_M:
                    pairs.append((d, obj.id, truth.id))
    matches: dict[int, int] = {}
    errors = []
    for d, pred, truth in sorted(pairs):
        if pred not in matches and truth not in matches.values():
            matches[pred] = truth
            errors.append(d)
    return matches, errors
