"""Frontiers: free space at the edge of unknown space, clustered, flagged near doors and stairs.

The test runs on the 2D projection (a free column beside an unknown column), which is immune to the
speckle of unobserved voxels between carving rays, and the cluster size is counted in 3D: the free
voxels in the frontier band (0.1 to 1.5 m above the floor) of the frontier columns, so the paper's
minimum of 45 voxels means what it means in Hydra (a 0.9 m doorway gives several hundred).
Clusters are connected frontier columns split on a `frontier_split_scale_m` grid.

A door opening is a free column whose free run along x or y is door-sized (0.6 to 1.3 m) and
bounded on both ends by occupied columns that are thin across the run (at most 0.3 m: the ends of
a wall, where furniture is deeper). Door and
stairs voxels from the label fusion count as well, for segmenters that label them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import cv2

from localnav_ros.scene_graph.config import SceneGraphConfig
from localnav_ros.scene_graph.places import FreeSpace2D
from localnav_ros.scene_graph.voxel_map import VoxelMap

_DOOR_WIDTH_RANGE_M = (0.6, 1.3)
_MIN_UNKNOWN_AREA_M2 = 0.1
_MAX_WALL_THICKNESS_M = 0.3


@dataclass(frozen=True)
class FrontierCluster:
    """One frontier: stable-ish key (grid bin), centroid in metres, size in voxels, flags."""

    key: int
    position_m: tuple[float, float, float]
    size_voxels: int
    near_door: bool
    near_stairs: bool


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Along axis 1: index of the previous and of the next True cell (-1 / n where none)."""
    n = mask.shape[1]
    idx = np.arange(n)[None, :]
    prev = np.maximum.accumulate(np.where(mask, idx, -1), axis=1)
    nxt = np.flip(np.minimum.accumulate(np.flip(np.where(mask, idx, n), axis=1), axis=1), axis=1)
    return prev, nxt


def door_cells(space: FreeSpace2D) -> np.ndarray:
    """Mask of free columns in a door-sized gap whose two jambs are thin (wall ends, not furniture)."""
    res = space.resolution_m
    low, high = (int(round(w / res)) for w in _DOOR_WIDTH_RANGE_M)
    thin = int(round(_MAX_WALL_THICKNESS_M / res))
    mask = np.zeros_like(space.free)
    for axis in (0, 1):
        occ = np.moveaxis(space.occupied, axis, 1)
        n = occ.shape[1]
        prev, nxt = _runs(occ)
        gap = (prev >= 0) & (nxt < n) & (nxt - prev - 1 >= low) & (nxt - prev - 1 <= high)
        across_prev, across_next = _runs(~occ.T)
        thickness = (across_next - across_prev - 1).T
        jamb_prev = np.take_along_axis(thickness, np.clip(prev, 0, n - 1), axis=1)
        jamb_next = np.take_along_axis(thickness, np.clip(nxt, 0, n - 1), axis=1)
        mask |= np.moveaxis(gap & (jamb_prev <= thin) & (jamb_next <= thin), 1, axis)
    return mask & space.free


def extract_frontiers(
    vmap: VoxelMap,
    space: FreeSpace2D,
    config: SceneGraphConfig,
    door_xy_m: np.ndarray,
    stairs_xy_m: np.ndarray,
) -> list[FrontierCluster]:
    """Frontier clusters of at least `min_frontier_voxels`, flagged by door/stairs points (N, 2)."""
    unknown = ~space.free & ~space.occupied
    n_pieces, pieces = cv2.connectedComponents(unknown.astype(np.uint8), connectivity=4)
    min_cells = _MIN_UNKNOWN_AREA_M2 / space.resolution_m**2
    sizes = np.bincount(pieces.ravel(), minlength=n_pieces)
    big_unknown = ((sizes >= min_cells)[pieces] & unknown).astype(np.uint8)
    cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    frontier = space.free & cv2.dilate(big_unknown, cross, borderValue=0).astype(bool)
    if not frontier.any():
        return []
    low = max(vmap.z_layer(space.floor_z_m + config.frontier_band_m[0]), 0)
    high = min(vmap.z_layer(space.floor_z_m + config.frontier_band_m[1]) + 1, vmap.shape[2])
    band_free = vmap.logodds[:, :, low:high] < 0
    ii, jj = np.nonzero(frontier)
    voxels = band_free[ii, jj].sum(axis=1)
    z_sum = (band_free[ii, jj] * (np.arange(low, high) + vmap.origin[2] + 0.5)).sum(axis=1)
    component = cv2.connectedComponents(frontier.astype(np.uint8), connectivity=8)[1]
    xy = space.cell_centers_m(np.stack([ii, jj], axis=1))
    bins = np.floor(xy / config.frontier_split_scale_m).astype(np.int64) + (1 << 19)
    keys = (component[ii, jj].astype(np.int64) << 40) | (bins[:, 0] << 20) | bins[:, 1]
    unique, inverse = np.unique(keys, return_inverse=True)
    count = np.bincount(inverse, weights=voxels)
    keep = np.flatnonzero(count >= config.min_frontier_voxels)
    weight = np.maximum(count, 1)
    cx = np.bincount(inverse, weights=xy[:, 0] * voxels) / weight
    cy = np.bincount(inverse, weights=xy[:, 1] * voxels) / weight
    cz = np.bincount(inverse, weights=z_sum) / weight * config.voxel_size_m
    centres = np.stack([cx, cy], axis=1)
    doors = np.concatenate([door_xy_m.reshape(-1, 2), space.cell_centers_m(np.argwhere(door_cells(space)))])
    near_door = _near(centres, doors, config.near_door_radius_m)
    near_stairs = _near(centres, stairs_xy_m.reshape(-1, 2), config.near_stairs_radius_m)
    return [
        FrontierCluster(
            key=int(unique[k] & ((1 << 40) - 1)),
            position_m=(float(cx[k]), float(cy[k]), float(cz[k])),
            size_voxels=int(count[k]),
            near_door=bool(near_door[k]),
            near_stairs=bool(near_stairs[k]),
        )
        for k in keep
    ]


def _near(points: np.ndarray, targets: np.ndarray, radius_m: float) -> np.ndarray:
    """Whether each point (N, 2) has a target (M, 2) within radius_m."""
    if len(targets) == 0 or len(points) == 0:
        return np.zeros(len(points), dtype=bool)
    squared = ((points[:, None, :] - targets[None, :, :]) ** 2).sum(axis=2)
    return squared.min(axis=1) <= radius_m**2
