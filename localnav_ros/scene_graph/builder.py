"""The scene-graph builder: frames in, a SceneGraph (rooms, objects, places, frontiers) out.

`integrate` is the per-frame path (voxel map and label fusion, 30+ fps); `update` is the slower
full extraction (objects, places, rooms, frontiers) run at the publishing rate. Neither reads a
clock: stamps come with the frames, and `update` takes an optional timer so a benchmark can split
its time per stage without the logic depending on it.
"""

from __future__ import annotations

import logging
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

import numpy as np

from localnav_ros.scene_graph.config import SceneGraphConfig
from localnav_ros.scene_graph.errors import SceneGraphError
from localnav_ros.scene_graph.frames import Frame
from localnav_ros.scene_graph.frontiers import FrontierCluster, extract_frontiers
from localnav_ros.scene_graph.objects import ObjectTracker, extract_objects, with_current_votes
from localnav_ros.scene_graph.places import (
    PlacesGraph,
    build_places,
    estimate_floor_z,
    floor_tilt_rad,
    project_free_space,
)
from localnav_ros.scene_graph.pose_gate import PoseGate, PoseVerdict
from localnav_ros.scene_graph.rooms import RoomTracker, segment_rooms
from localnav_ros.scene_graph.types import Frontier, ObjectNode, PlaceNode, RoomNode, SceneGraph
from localnav_ros.scene_graph.voxel_map import VoxelMap
from localnav_ros.vocab import LabelSpace

logger = logging.getLogger(__name__)

_ASSIGN_RADIUS_M = 1.0


class FrameStatus(Enum):
    """What `integrate` did with a frame (counted in `SceneGraphBuilder.frame_counts`)."""

    INTEGRATED = "integrated"
    RESET_AFTER_JUMP = "reset_after_jump"
    OUT_OF_ORDER = "out_of_order"
    POSE_JUMP = "pose_jump"
    NO_VALID_DEPTH = "no_valid_depth"
    MAP_LIMIT = "map_limit"


@dataclass(frozen=True)
class _Extraction:
    """What `update` extracted from one structure_version of the map, besides the tracked objects."""

    structure_version: int
    places: PlacesGraph
    room_of_place: np.ndarray
    frontiers: list[FrontierCluster]
    floor_z: float


class SceneGraphBuilder:
    """Owns the voxel map and the id trackers; one per camera stream."""

    def __init__(self, config: SceneGraphConfig, labelspace: LabelSpace) -> None:
        self.config = config
        self.labelspace = labelspace
        self.map = VoxelMap(config, invalid_labels=labelspace.invalid_labels)
        self.objects = ObjectTracker()
        self.rooms = RoomTracker()
        self.gate = PoseGate(config)
        self.frame_counts: Counter[str] = Counter()
        self.deleted_object_ids: list[int] = []
        self.deleted_room_ids: list[int] = []
        self.stage_ms: dict[str, float] = {}
        self.floor_tilt_rad: float | None = None
        self._last_stamp_ns: int | None = None
        self._agent_position_m: np.ndarray | None = None
        self._extraction: _Extraction | None = None
        self._floor_label = self._label_or_none("floor")
        self._door_labels = [self._label_or_none(n) for n in config.door_label_names]
        self._stairs_labels = [self._label_or_none(n) for n in config.stairs_label_names]

    def _label_or_none(self, name: str) -> int | None:
        try:
            return self.labelspace.index(name)
        except KeyError:
            return None

    def integrate(self, frame: Frame) -> FrameStatus:
        """Fuse one frame into the map unless it is stale or its pose jumped (dropped and counted).

        Raises SceneGraphError only for a malformed frame (image sizes, a pose that is no rigid
        transform): a caller bug, not bad sensor data.
        """
        if self._last_stamp_ns is not None and frame.stamp_ns <= self._last_stamp_ns:
            return self._count(FrameStatus.OUT_OF_ORDER)
        frame.check()
        verdict = self.gate.check(frame.stamp_ns, frame.T_map_optical)
        if verdict is PoseVerdict.JUMP:
            logger.warning("odometry jump at %d ns: frame dropped", frame.stamp_ns)
            return self._count(FrameStatus.POSE_JUMP)
        status = FrameStatus.INTEGRATED
        if verdict is PoseVerdict.RESET:
            logger.warning("odometry re-anchored at %d ns: map reset", frame.stamp_ns)
            self.reset()
            status = FrameStatus.RESET_AFTER_JUMP
        self._last_stamp_ns = frame.stamp_ns
        self._agent_position_m = np.asarray(frame.T_map_optical[:3, 3], dtype=float)
        try:
            hits = self.map.integrate(frame)
        except SceneGraphError as error:
            logger.warning("frame at %d ns not integrated: %s", frame.stamp_ns, error)
            return self._count(FrameStatus.MAP_LIMIT)
        if hits == 0 and not np.isposinf(frame.depth_m).any():
            return self._count(FrameStatus.NO_VALID_DEPTH)
        return self._count(status)

    def reset(self) -> None:
        """Empty map and graph; the dropped ids are reported as deleted by the next update."""
        self.map.reset()
        self.deleted_object_ids += self.objects.reset()
        self.deleted_room_ids += self.rooms.reset()

    def _count(self, status: FrameStatus) -> FrameStatus:
        self.frame_counts[status.value] += 1
        return status

    def update(self, stamp_ns: int, timer: Callable[[], float] | None = None, reuse: bool = True) -> SceneGraph:
        """Extract the whole graph from the map; ids stay stable where the map did not change.

        While the map's structure_version stays (the camera stood still: the same frame again), the
        last extraction is reused and only the vote counts and the agent are read again; the graph
        is the one a full extraction gives. reuse=False extracts again anyway (a benchmark timing it).
        """
        clock = timer or (lambda: 0.0)
        marks = [clock()]
        graph = SceneGraph(stamp_ns=stamp_ns)
        if self.map.logodds.size == 0:
            return graph
        last = self._extraction
        if reuse and last is not None and last.structure_version == self.map.structure_version:
            self.objects.objects = with_current_votes(self.map, self.objects.objects)
            stages = ("reused", "assemble")
        else:
            last = self._extraction = self._extract(clock, marks)
            stages = ("objects", "places", "rooms", "frontiers", "assemble")
        marks.append(clock())
        self._fill(graph, last.places, last.room_of_place, last.frontiers, last.floor_z)
        marks.append(clock())
        self.stage_ms = {name: (b - a) * 1e3 for name, a, b in zip(stages, marks, marks[1:])}
        return graph

    def _extract(self, clock: Callable[[], float], marks: list[float]) -> _Extraction:
        """Objects (into the tracker), places, rooms and frontiers of the map as it is; a mark per stage."""
        cfg = self.config
        occupied = np.flatnonzero(self.map.logodds.reshape(-1) > 0)
        labels = self.map.label.reshape(-1)[occupied]
        clusters = extract_objects(self.map, occupied, labels, self.labelspace.object_labels, cfg)
        self.deleted_object_ids += self.objects.update(clusters)
        marks.append(clock())
        floor_z = cfg.floor_z_m
        if floor_z is None:
            floor_z = estimate_floor_z(self.map, occupied, labels, self._floor_label)
        self.floor_tilt_rad = floor_tilt_rad(self.map, occupied, labels, self._floor_label, floor_z)
        space = project_free_space(self.map, floor_z, cfg)
        places = build_places(space, cfg)
        marks.append(clock())
        room_index = segment_rooms(places, cfg)
        room_ids, deleted_rooms = self.rooms.update(places.ids, room_index)
        self.deleted_room_ids += deleted_rooms
        room_of_place = np.array([room_ids.get(int(r), -1) if r >= 0 else -1 for r in room_index], dtype=np.int64)
        marks.append(clock())
        frontiers = extract_frontiers(
            self.map, space, cfg, self._label_points(occupied, labels, self._door_labels),
            self._label_points(occupied, labels, self._stairs_labels),
        )
        return _Extraction(self.map.structure_version, places, room_of_place, frontiers, floor_z)

    def take_deleted(self) -> tuple[list[int], list[int]]:
        """Object and room ids deleted since the last call (for DsgUpdate.deleted_nodes)."""
        deleted = (sorted(set(self.deleted_object_ids)), sorted(set(self.deleted_room_ids)))
        self.deleted_object_ids, self.deleted_room_ids = [], []
        return deleted

    def _label_points(self, occupied: np.ndarray, labels: np.ndarray, wanted: list[int | None]) -> np.ndarray:
        """Map-frame xy of the occupied voxels (flat indices, fused labels) with a wanted label."""
        wanted_ids = [label for label in wanted if label is not None and 0 <= label < 255]
        if not wanted_ids:
            return np.zeros((0, 2))
        table = np.zeros(256, dtype=bool)
        table[wanted_ids] = True
        flat = occupied[table[labels]]
        return self.map.centers_m(flat)[:, :2]

    def _fill(
        self, graph: SceneGraph, places: PlacesGraph, room_of_place: np.ndarray, frontiers: list[FrontierCluster],
        floor_z: float,
    ) -> None:
        """Turn the extracted pieces into the plain dataclasses, objects and frontiers assigned to rooms."""
        # Whole arrays to Python lists at once: tolist() converts exactly as float() and int() per
        # element would, without a numpy scalar per value (hundreds of places per update).
        ids, rooms = places.ids.tolist(), room_of_place.tolist()
        for place_id, position, room, clearance in zip(
            ids, places.positions_m.tolist(), rooms, places.clearance_m.tolist()
        ):
            graph.places[place_id] = PlaceNode(
                id=place_id, position_m=tuple(position), room_id=room if room >= 0 else None, distance_m=clearance
            )
        edges = places.edges.tolist()
        graph.place_edges = [(ids[a], ids[b]) for a, b in edges]
        room_edges = set()
        for a, b in edges:
            ra, rb = rooms[a], rooms[b]
            if ra >= 0 and rb >= 0 and ra != rb:
                room_edges.add((min(ra, rb), max(ra, rb)))
        graph.room_edges = sorted(room_edges)
        for room_id in sorted(set(room_of_place.tolist()) - {-1}):
            members = np.flatnonzero(room_of_place == room_id)
            centre = places.positions_m[members].mean(axis=0)
            graph.rooms[room_id] = RoomNode(
                id=room_id,
                position_m=(float(centre[0]), float(centre[1]), floor_z),
                place_ids=tuple(sorted(ids[i] for i in members)),
            )

        def room_at(xy: tuple[float, float]) -> int | None:
            nearest = int(places.nearest(np.array([xy]), _ASSIGN_RADIUS_M)[0])
            room = int(room_of_place[nearest]) if nearest >= 0 else -1
            return room if room >= 0 else None

        for object_id, cluster in sorted(self.objects.objects.items()):
            graph.objects[object_id] = ObjectNode(
                id=object_id,
                label=self.labelspace.name(cluster.category_id),
                position_m=cluster.centroid_m,
                bbox_min_m=cluster.bbox_min_m,
                bbox_max_m=cluster.bbox_max_m,
                observations=cluster.observations,
                room_id=room_at(cluster.centroid_m[:2]),
                category_id=cluster.category_id,
                footprint_m=cluster.footprint_m,
            )
        frontier_by_id: dict[int, FrontierCluster] = {}
        for cluster in frontiers:
            frontier_id = cluster.key
            while frontier_id in frontier_by_id:
                frontier_id += 1 << 40
            frontier_by_id[frontier_id] = cluster
        # In id order, as a decoded graph holds them (Spark-DSG keeps a layer's nodes sorted).
        for frontier_id, cluster in sorted(frontier_by_id.items()):
            graph.frontiers[frontier_id] = Frontier(
                id=frontier_id,
                position_m=cluster.position_m,
                size_voxels=cluster.size_voxels,
                near_door=cluster.near_door,
                near_stairs=cluster.near_stairs,
                room_id=room_at(cluster.position_m[:2]),
            )
        if self._agent_position_m is not None:
            graph.agent_position_m = tuple(float(v) for v in self._agent_position_m)
            graph.current_room_id = room_at(tuple(self._agent_position_m[:2]))
