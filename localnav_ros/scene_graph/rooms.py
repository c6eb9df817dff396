"""Rooms from the places graph: Hydra's clearance filtration, then modularity for the rest.

Doorways are narrow, so keeping only places with clearance above a threshold cuts the graph into
one piece per room. Over a range of thresholds the number of pieces (of at least
`min_room_area_m2`) changes; the pieces at the lowest threshold giving the most pieces are the
room seeds (Hydra's dilation filtration; the most pieces, because a threshold below the door
half-width merges rooms and one above a room's half-width loses it). Places left
out (near walls, in doorways) join the neighbouring room with the best modularity gain
2 * w(n, c) - gamma * deg(c) * deg(n) / m with the paper's gamma 2.0, one ring at a time.
A connected piece of free space with no seed becomes a room of its own when big enough.
"""

from __future__ import annotations

import numpy as np
from localnav_ros.scene_graph.config import SceneGraphConfig
from localnav_ros.scene_graph.graph import connected_components
from localnav_ros.scene_graph.places import PlacesGraph


def segment_rooms(places: PlacesGraph, config: SceneGraphConfig) -> np.ndarray:
    """Room index per place (0..R-1, or -1 for places in no room), deterministic."""
    n = len(places)
    room = np.full(n, -1, dtype=np.int64)
    if n == 0:
        return room
    min_places = max(int(np.ceil(config.min_room_area_m2 / config.place_resolution_m**2)), 1)
    seed_sets = [_pieces(places, places.clearance_m >= t, min_places) for t in config.room_clearance_thresholds_m]
    counts = [int(s.max()) + 1 for s in seed_sets]
    if max(counts) > 0:
        room = seed_sets[counts.index(max(counts))].copy()
    room = _grow(places, room, config.room_modularity_gamma)
    unassigned = _pieces(places, room < 0, min_places)
    room = np.where(unassigned >= 0, unassigned + room.max() + 1, room)
    return _grow(places, room, config.room_modularity_gamma)


def _pieces(places: PlacesGraph, active: np.ndarray, min_places: int) -> np.ndarray:
    """Index of each active place's connected piece (pieces of >= min_places, ordered by first place)."""
    n = len(places)
    e = places.edges
    keep = active[e[:, 0]] & active[e[:, 1]] if len(e) else np.zeros(0, dtype=bool)
    label = connected_components(n, e[keep, 0], e[keep, 1])
    label = np.where(active, label, -1)
    sizes = np.bincount(label[label >= 0], minlength=n)
    big = np.flatnonzero(sizes >= min_places)
    remap = np.full(n + 1, -1, dtype=np.int64)
    remap[big] = np.arange(len(big))
    return remap[label]


def _grow(places: PlacesGraph, room: np.ndarray, gamma: float) -> np.ndarray:
    """Assign unroomed places bordering rooms, ring by ring, to the room of best modularity gain."""
    e = places.edges
    if len(e) == 0 or room.max() < 0:
        return room
    room = room.copy()
    both = np.concatenate([e, e[:, ::-1]])
    degree = np.bincount(both[:, 0], minlength=len(room)).astype(float)
    m = float(len(e))
    while True:
        open_edge = (room[both[:, 0]] < 0) & (room[both[:, 1]] >= 0)
        if not open_edge.any():
            return room
        node, target = both[open_edge, 0], room[both[open_edge, 1]]
        n_rooms = int(room.max()) + 1
        keys, w = np.unique(node * n_rooms + target, return_counts=True)
        pair = np.stack([keys // n_rooms, keys % n_rooms], axis=1)
        room_degree = np.bincount(room[room >= 0], weights=degree[room >= 0], minlength=n_rooms)
        gain = 2.0 * w - gamma * room_degree[pair[:, 1]] * degree[pair[:, 0]] / m
        order = np.lexsort((pair[:, 1], -gain, pair[:, 0]))
        pair = pair[order]
        first = np.r_[True, pair[1:, 0] != pair[:-1, 0]]
        room[pair[first, 0]] = pair[first, 1]


class RoomTracker:
    """Keeps room ids stable: a room takes the id of the previous room sharing most of its places."""

    def __init__(self) -> None:
        self.rooms: dict[int, frozenset[int]] = {}
        self._next_id = 0

    def reset(self) -> list[int]:
        """Forget every room; returns the ids that were dropped."""
        dropped = sorted(self.rooms)
        self.rooms = {}
        return dropped

    def update(self, place_ids: np.ndarray, room_index: np.ndarray) -> tuple[dict[int, int], list[int]]:
        """Map room index -> stable id for this segmentation; returns it and the deleted ids."""
        new_sets = {
            int(r): frozenset(place_ids[room_index == r].tolist()) for r in np.unique(room_index[room_index >= 0])
        }
        pairs = sorted(
            (-len(places & old), old_id, index)
            for index, places in new_sets.items()
            for old_id, old in self.rooms.items()
            if places & old
        )
        ids: dict[int, int] = {}
        used: set[int] = set()
        for _, old_id, index in pairs:
            if index not in ids and old_id not in used:
                ids[index] = old_id
                used.add(old_id)
        for index in sorted(new_sets):
            if index not in ids:
                ids[index] = self._next_id
                self._next_id += 1
        deleted = sorted(set(self.rooms) - set(ids.values()))
        self.rooms = {ids[index]: places for index, places in new_sets.items()}
        return ids, deleted
