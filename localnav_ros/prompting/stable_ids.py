"""Stable VLM-facing ids for rooms and objects across scene-graph updates.

Hydra deletes and recreates every room on each update and merges objects, so its ids churn; a
VLM (and its history lines) must keep seeing the same id for the same room or object. StableIds
matches each update against the previous one: objects by label and distance (or bounding-box
overlap), rooms by shared places (or distance when the graph has no places), greedily from the
best match, deterministically. An object that keeps its source id and label but moved too far
to match (a merge in our builder shifts a centroid) keeps its stable id, and an unmatched node
keeps its source id when that id was never handed out, so a graph whose ids are already stable
(our builder's) passes through unchanged.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, replace
from typing import TypeVar

import numpy as np

from localnav_ros.scene_graph.types import Frontier, ObjectNode, PlaceNode, RoomNode, SceneGraph

logger = logging.getLogger(__name__)

_Node = TypeVar("_Node", ObjectNode, RoomNode, PlaceNode, Frontier)


@dataclass(frozen=True)
class StableIdsConfig:
    """How close a node must stay to keep its id.

    Attributes:
        object_radius_m: an object of the same label whose centroid moved less than this keeps its id.
        object_min_iou: or one whose axis-aligned box overlaps the old one by at least this IoU.
        room_min_place_overlap: a room sharing at least this Jaccard fraction of places keeps its id.
        room_radius_m: without places, a room whose centre moved less than this keeps its id.
    """

    object_radius_m: float = 0.5
    object_min_iou: float = 0.3
    room_min_place_overlap: float = 0.3
    room_radius_m: float = 2.0


@dataclass(frozen=True)
class IdMapping:
    """Source-to-stable id maps of one update."""

    objects: dict[int, int]
    rooms: dict[int, int]


def _box_arrays(objects: list[ObjectNode]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centroids, box minima and box maxima of objects, each (N, 3)."""
    return (
        np.array([o.position_m for o in objects], dtype=float),
        np.array([o.bbox_min_m for o in objects], dtype=float),
        np.array([o.bbox_max_m for o in objects], dtype=float),
    )


def _distances_and_ious(new: list[ObjectNode], old: list[ObjectNode]) -> tuple[np.ndarray, np.ndarray]:
    """(len(new), len(old)) centroid distances in metres and axis-aligned box IoUs."""
    p_new, lo_new, hi_new = _box_arrays(new)
    p_old, lo_old, hi_old = _box_arrays(old)
    dist = np.linalg.norm(p_new[:, None, :] - p_old[None, :, :], axis=2)
    overlap = np.minimum(hi_new[:, None], hi_old[None]) - np.maximum(lo_new[:, None], lo_old[None])
    inter = np.prod(np.clip(overlap, 0.0, None), axis=2)
    vol_new = np.prod(np.clip(hi_new - lo_new, 0.0, None), axis=1)
    vol_old = np.prod(np.clip(hi_old - lo_old, 0.0, None), axis=1)
    union = vol_new[:, None] + vol_old[None, :] - inter
    iou = np.divide(inter, union, out=np.zeros_like(inter), where=union > 0)
    return dist, iou


def _jaccard(a: tuple[int, ...], b: tuple[int, ...]) -> float:
    sa, sb = set(a), set(b)
    union = len(sa | sb)
    return len(sa & sb) / union if union else 0.0


def _greedy(candidates: list[tuple[tuple[float, ...], int, int]]) -> dict[int, int]:
    """One-to-one assignment source -> stable from (sort key, source id, stable id), best first."""
    taken_source: set[int] = set()
    taken_stable: set[int] = set()
    assigned: dict[int, int] = {}
    for _, source, stable in sorted(candidates):
        if source not in taken_source and stable not in taken_stable:
            assigned[source] = stable
            taken_source.add(source)
            taken_stable.add(stable)
    return assigned


def _with(node: _Node, **changes: int | None) -> _Node:
    """node with changes, or node itself where they change nothing.

    The nodes are frozen, so sharing one between graphs is safe; and a graph whose ids are
    already stable (our builder's) would otherwise pay one dataclasses.replace per place.
    """
    for name, value in changes.items():
        old = getattr(node, name)
        if old != value or type(old) is not type(value):
            return replace(node, **changes)
    return node


class StableIds:
    """Keeps room and object ids stable across updates; feed it every graph in order.

    Owns state (the last stable graph and every id handed out); reset() starts over, e.g. for a
    new episode in a new building.
    """

    def __init__(self, config: StableIdsConfig | None = None) -> None:
        """Start with no ids handed out."""
        self.config = config or StableIdsConfig()
        self.reset()

    def reset(self) -> None:
        """Forget every id: the next graph's ids pass through as they are."""
        self._objects: dict[int, ObjectNode] = {}
        self._object_sources: dict[int, int] = {}
        self._rooms: dict[int, RoomNode] = {}
        self._issued_objects: set[int] = set()
        self._issued_rooms: set[int] = set()

    def update(self, graph: SceneGraph) -> tuple[SceneGraph, IdMapping]:
        """The graph with stable room and object ids, and the source-to-stable maps.

        Places, frontiers and their ids pass through; room references (object.room_id,
        frontier.room_id, place.room_id, room_edges, current_room_id) are rewritten.
        """
        rooms = self._match_rooms(graph)
        objects = self._match_objects(graph)

        def room_of(source: int | None) -> int | None:
            return None if source is None else rooms.get(source)

        stable_rooms = {rooms[r.id]: _with(r, id=rooms[r.id]) for r in graph.rooms.values()}
        stable_objects = {
            objects[o.id]: _with(o, id=objects[o.id], room_id=room_of(o.room_id)) for o in graph.objects.values()
        }
        out = replace(
            graph,
            objects=dict(sorted(stable_objects.items())),
            rooms=dict(sorted(stable_rooms.items())),
            places={k: _with(p, room_id=room_of(p.room_id)) for k, p in graph.places.items()},
            frontiers={k: _with(f, room_id=room_of(f.room_id)) for k, f in graph.frontiers.items()},
            room_edges=[(rooms[a], rooms[b]) for a, b in graph.room_edges if a in rooms and b in rooms],
            current_room_id=room_of(graph.current_room_id),
        )
        self._objects = dict(out.objects)
        self._object_sources = {stable: source for source, stable in objects.items()}
        self._rooms = dict(out.rooms)
        return out, IdMapping(objects=objects, rooms=rooms)

    def _match_objects(self, graph: SceneGraph) -> dict[int, int]:
        cfg = self.config
        candidates: list[tuple[tuple[float, ...], int, int]] = []
        old_by_label: dict[str, list[ObjectNode]] = {}
        for old in self._objects.values():
            old_by_label.setdefault(old.label, []).append(old)
        new_by_label: dict[str, list[ObjectNode]] = {}
        for new in graph.objects.values():
            new_by_label.setdefault(new.label, []).append(new)
        for label, news in new_by_label.items():
            olds = old_by_label.get(label)
            if not olds:
                continue
            dist, iou = _distances_and_ious(news, olds)
            same_source = np.array([[n.id == self._object_sources.get(o.id) for o in olds] for n in news])
            close = (dist <= cfg.object_radius_m) | (iou >= cfg.object_min_iou)
            for a, b in zip(*np.nonzero(close | same_source)):
                # Closeness first, so two objects that swap source ids keep their places' ids;
                # an unchanged source id only rescues an object that moved too far to match.
                key = (0.0 if close[a, b] else 1.0, float(dist[a, b]), -float(iou[a, b]))
                candidates.append((key, news[a].id, olds[b].id))
        return self._assign(sorted(graph.objects), _greedy(candidates), self._issued_objects)

    def _match_rooms(self, graph: SceneGraph) -> dict[int, int]:
        cfg = self.config
        candidates: list[tuple[tuple[float, ...], int, int]] = []
        for new in graph.rooms.values():
            for old in self._rooms.values():
                if new.label and old.label and new.label != old.label:
                    continue
                dist = math.dist(new.position_m, old.position_m)
                if new.place_ids and old.place_ids:
                    overlap = _jaccard(new.place_ids, old.place_ids)
                    if overlap >= cfg.room_min_place_overlap:
                        candidates.append(((-overlap, dist), new.id, old.id))
                elif dist <= cfg.room_radius_m:
                    candidates.append(((0.0, dist), new.id, old.id))
        return self._assign(sorted(graph.rooms), _greedy(candidates), self._issued_rooms)

    @staticmethod
    def _assign(source_ids: list[int], matched: dict[int, int], issued: set[int]) -> dict[int, int]:
        """Matched ids kept; the rest take their source id if never issued, else a fresh one."""
        mapping = dict(matched)
        unmatched = [s for s in source_ids if s not in matched]
        for source in unmatched:
            if source not in issued and source not in mapping.values():
                mapping[source] = source
                issued.add(source)
        for source in unmatched:
            if source not in mapping:
                fresh = max(issued | set(mapping.values()), default=-1) + 1
                mapping[source] = fresh
                issued.add(fresh)
        issued.update(mapping.values())
        if unmatched:
            logger.debug("new stable ids %s", {s: mapping[s] for s in unmatched})
        return mapping
