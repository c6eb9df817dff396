"""Object instances from the fused voxel map, tracked over updates with stable ids.

An object is a connected set (26-neighbourhood, at voxel resolution) of occupied voxels whose
fused category is an object label, merged with same-label pieces whose boxes overlap or lie within
`object_merge_distance_m`. The default (overlap only) keeps chairs pushed against each other apart;
clustering on 0.1 m cells instead bridged depth holes but merged neighbours, and lost recall
(docs/journal.md). Fewer than `min_object_voxels` voxels make no object: a few mislabelled
edge pixels do not survive the vote and the size test together.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np

from localnav_ros.scene_graph.config import SceneGraphConfig
from localnav_ros.scene_graph.graph import connected_components
from localnav_ros.scene_graph.voxel_map import VoxelMap

_BITS = 21
_OFFSET = 1 << (_BITS - 1)
_NEIGHBOURS = np.array(
    [(dx, dy, dz) for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1) if (dx, dy, dz) > (0, 0, 0)]
)


def pack_keys(ijk: np.ndarray) -> np.ndarray:
    """Global int64 keys of integer voxel coordinates (N, 3), 21 bits per axis."""
    shifted = ijk.astype(np.int64) + _OFFSET
    return (shifted[:, 0] << (2 * _BITS)) | (shifted[:, 1] << _BITS) | shifted[:, 2]


def unpack_keys(keys: np.ndarray) -> np.ndarray:
    """Integer voxel coordinates (N, 3) of keys made by pack_keys."""
    mask = (1 << _BITS) - 1
    return np.stack([(keys >> (2 * _BITS)) & mask, (keys >> _BITS) & mask, keys & mask], axis=1) - _OFFSET


@dataclass(frozen=True)
class ObjectCluster:
    """One extracted instance: its category, voxels (sorted global keys) and geometry in metres.

    centroid_m is the centre of the voxel bounding box, not the voxel mean: the mean leans towards
    the faces the camera saw (a table's top), the box centre much less.
    """

    category_id: int
    voxel_keys: np.ndarray
    centroid_m: tuple[float, float, float]
    bbox_min_m: tuple[float, float, float]
    bbox_max_m: tuple[float, float, float]
    observations: int
    footprint_m: tuple[tuple[float, float], ...] = ()


def extract_objects(
    vmap: VoxelMap, occupied: np.ndarray, labels: np.ndarray, object_labels: frozenset[int], config: SceneGraphConfig
) -> list[ObjectCluster]:
    """Connected same-category clusters of the occupied voxels (flat indices, their fused labels)."""
    flat = occupied
    is_object = np.zeros(256, dtype=bool)
    is_object[[label for label in object_labels if 0 <= label < 255]] = True
    keep = is_object[labels] & (vmap.votes.reshape(-1)[flat] > 0)
    flat, labels = flat[keep], labels[keep].astype(np.int64)
    if len(flat) == 0:
        return []
    ijk = np.stack(np.unravel_index(flat, vmap.shape), axis=1) + vmap.origin
    component = _components(ijk, labels)
    component = _merge_close(component, labels, ijk, config)
    return _clusters(component, labels, ijk, vmap.votes.reshape(-1)[flat], config)


def _components(ijk: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Component of each object voxel (integer coordinates (N, 3)) among same-label 26-neighbours.

    Neighbours are looked up in a dense index volume (one int32 per voxel, for this call only):
    a gather per offset instead of a binary search, which is what keeps 5 cm objects fast. The
    volume spans the object voxels' bounding box plus one voxel on each side, not the whole map:
    an offset then neither leaves the array nor wraps onto a voxel of another row, and filling it
    costs a fraction of the map's size.
    """
    local = ijk - (ijk.min(axis=0) - 1)
    nx, ny, nz = (int(v) for v in local.max(axis=0) + 2)
    flat32 = ((local[:, 0] * ny + local[:, 1]) * nz + local[:, 2]).astype(np.int32)
    index = np.full(nx * ny * nz, -1, dtype=np.int32)
    index[flat32] = np.arange(len(flat32), dtype=np.int32)
    rows, cols = [], []
    for dx, dy, dz in _NEIGHBOURS:
        other = index[flat32 + np.int32(dx * ny * nz + dy * nz + dz)]
        same = np.flatnonzero(other >= 0)
        same = same[labels[other[same]] == labels[same]]
        rows.append(same)
        cols.append(other[same])
    return connected_components(len(flat32), np.concatenate(rows), np.concatenate(cols))


def _merge_close(component: np.ndarray, labels: np.ndarray, ijk: np.ndarray, config: SceneGraphConfig) -> np.ndarray:
    """Relabel components so same-category ones whose boxes lie within the merge distance are one."""
    n = int(component.max()) + 1
    order = np.argsort(component, kind="stable")
    starts = np.flatnonzero(np.r_[True, np.diff(component[order]) != 0])
    low = np.minimum.reduceat(ijk[order], starts, axis=0)
    high = np.maximum.reduceat(ijk[order], starts, axis=0)
    label_of = np.zeros(n, dtype=np.int64)
    label_of[component] = labels
    gap_voxels = config.object_merge_distance_m / config.voxel_size_m
    rows, cols = [], []
    for label in np.unique(label_of):
        members = np.flatnonzero(label_of == label)
        lo, hi = low[members], high[members]
        gaps = np.maximum(lo[:, None, :] - hi[None, :, :], lo[None, :, :] - hi[:, None, :]).max(axis=2)
        a, b = np.nonzero(gaps <= gap_voxels)
        rows.append(members[a])
        cols.append(members[b])
    merged = connected_components(n, np.concatenate(rows), np.concatenate(cols))
    return merged[component]


def _clusters(
    component: np.ndarray, labels: np.ndarray, ijk: np.ndarray, votes: np.ndarray, config: SceneGraphConfig
) -> list[ObjectCluster]:
    order = np.argsort(component, kind="stable")
    component, labels, ijk, votes = component[order], labels[order], ijk[order], votes[order]
    starts = np.flatnonzero(np.r_[True, component[1:] != component[:-1]])
    ends = np.r_[starts[1:], len(component)]
    voxel = config.voxel_size_m
    clusters = []
    for start, end in zip(starts, ends):
        if end - start < config.min_object_voxels:
            continue
        part = ijk[start:end]
        clusters.append(
            ObjectCluster(
                category_id=int(labels[start]),
                voxel_keys=np.sort(pack_keys(part)),
                centroid_m=tuple(float(v) for v in (part.min(axis=0) + part.max(axis=0) + 1) * (voxel / 2)),
                bbox_min_m=tuple(float(v) for v in part.min(axis=0) * voxel),
                bbox_max_m=tuple(float(v) for v in (part.max(axis=0) + 1) * voxel),
                observations=int(votes[start:end].max()),
                footprint_m=footprint(part, voxel),
            )
        )
    clusters.sort(key=lambda c: (c.category_id, c.centroid_m))
    return clusters


def with_current_votes(vmap: VoxelMap, clusters: dict[int, ObjectCluster]) -> dict[int, ObjectCluster]:
    """clusters with `observations` read again from vmap's votes, as extract_objects would give them.

    For a map whose structure_version did not change since the clusters were extracted: then only
    the vote counts can have moved (the voxels, labels and so the clusters are the same).
    """
    if not clusters:
        return {}
    ids = list(clusters)
    keys = [clusters[i].voxel_keys for i in ids]
    flat = np.ravel_multi_index((unpack_keys(np.concatenate(keys)) - vmap.origin).T, vmap.shape)
    starts = np.cumsum([0] + [len(k) for k in keys[:-1]])
    most = np.maximum.reduceat(vmap.votes.reshape(-1)[flat], starts).tolist()
    return {i: replace(clusters[i], observations=int(n)) for i, n in zip(ids, most)}


def footprint(ijk: np.ndarray, voxel_m: float) -> tuple[tuple[float, float], ...]:
    """The smallest-area rectangle around the ground cells of voxels ijk, as four (x, y) corners.

    The navigator measures the success distance against it: the axis-aligned box of an object at
    an angle to the map axes reaches well beyond the object at its corners, and a spot near such a
    corner can lie outside the real success zone.
    """
    cells = ((ijk[:, :2] + 0.5) * voxel_m).astype(np.float32)  # repeats do not change the rectangle
    (cx, cy), (w, h), angle = cv2.minAreaRect(cells)
    corners = cv2.boxPoints(((cx, cy), (w + voxel_m, h + voxel_m), angle))
    return tuple((float(x), float(y)) for x, y in corners)


class ObjectTracker:
    """Gives clusters stable ids: the previous object they overlap most (same category) keeps its id.

    A cluster that swallowed two old objects keeps the id of the one it overlaps most and the other
    id is reported deleted; a split keeps the id on the larger part. Unmatched clusters within
    `reassociate_distance_m` of an unmatched old object of the same category take its id too.
    """

    def __init__(self, reassociate_distance_m: float = 0.3) -> None:
        self.reassociate_distance_m = reassociate_distance_m
        self.objects: dict[int, ObjectCluster] = {}
        self._next_id = 0

    def reset(self) -> list[int]:
        """Forget every object; returns the ids that were dropped."""
        dropped = sorted(self.objects)
        self.objects = {}
        return dropped

    def update(self, clusters: list[ObjectCluster]) -> list[int]:
        """Replace the tracked objects by clusters under stable ids; returns the deleted ids."""
        assignment = self._match_by_overlap(clusters)
        taken = set(assignment.values())
        for index, cluster in enumerate(clusters):
            if index in assignment:
                continue
            best, best_d = None, self.reassociate_distance_m
            for object_id, old in self.objects.items():
                if object_id in taken or old.category_id != cluster.category_id:
                    continue
                d = float(np.linalg.norm(np.subtract(old.centroid_m, cluster.centroid_m)))
                if d <= best_d:
                    best, best_d = object_id, d
            if best is not None:
                assignment[index] = best
                taken.add(best)
        new_objects: dict[int, ObjectCluster] = {}
        for index, cluster in enumerate(clusters):
            if index not in assignment:
                assignment[index] = self._next_id
                self._next_id += 1
            new_objects[assignment[index]] = cluster
        deleted = sorted(set(self.objects) - set(new_objects))
        self.objects = new_objects
        return deleted

    def _match_by_overlap(self, clusters: list[ObjectCluster]) -> dict[int, int]:
        if not self.objects or not clusters:
            return {}
        old_ids = np.array(sorted(self.objects))
        old_keys = np.concatenate([self.objects[i].voxel_keys for i in old_ids])
        old_owner = np.repeat(old_ids, [len(self.objects[i].voxel_keys) for i in old_ids])
        order = np.argsort(old_keys, kind="stable")
        old_keys, old_owner = old_keys[order], old_owner[order]
        pairs: list[tuple[int, int, int]] = []
        for index, cluster in enumerate(clusters):
            where = np.minimum(np.searchsorted(old_keys, cluster.voxel_keys), len(old_keys) - 1)
            owners = old_owner[where[old_keys[where] == cluster.voxel_keys]]
            ids, counts = np.unique(owners, return_counts=True)
            for object_id, count in zip(ids.tolist(), counts.tolist()):
                if self.objects[object_id].category_id == cluster.category_id:
                    pairs.append((-count, object_id, index))
        assignment: dict[int, int] = {}
        used: set[int] = set()
        for _, object_id, index in sorted(pairs):
            if index not in assignment and object_id not in used:
                assignment[index] = object_id
                used.add(object_id)
        return assignment
