"""Free space at floor level: a 2D projection of the voxel map and a graph of places over it.

A column of voxels is free when nothing in the obstacle band (0.1 to 1.2 m above the floor by
default) is occupied and some of it was carved free; it is occupied when any voxel in the band is.
Places are `place_resolution_m` cells of that grid, one per connected piece of free space inside
the cell (so a cell straddling a wall gives one place per side), joined when their free cells
touch. Each place carries its clearance: the largest distance from its free cells to anything not
free, which the room segmentation filters on.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from localnav_ros.grid import distance_px
from localnav_ros.scene_graph.config import SceneGraphConfig
from localnav_ros.scene_graph.voxel_map import VoxelMap

_CELL_BITS = 18
_CELL_OFFSET = 1 << (_CELL_BITS - 1)
_TILT_SAMPLES = 4096


@dataclass(frozen=True)
class FreeSpace2D:
    """Column classification of the voxel map; cell (i, j) covers voxel column origin_xy + (i, j)."""

    origin_xy: np.ndarray
    resolution_m: float
    floor_z_m: float
    free: np.ndarray
    occupied: np.ndarray
    clearance_m: np.ndarray

    def cell_centers_m(self, ij: np.ndarray) -> np.ndarray:
        """Map-frame xy (N, 2) of grid cells (N, 2)."""
        return (ij + self.origin_xy + 0.5) * self.resolution_m

    def cell_of(self, xy_m: np.ndarray) -> np.ndarray:
        """Grid indices (N, 2) of map-frame points (N, 2); may fall outside the grid."""
        return np.floor(np.asarray(xy_m) / self.resolution_m).astype(np.int64) - self.origin_xy


@dataclass(frozen=True)
class PlacesGraph:
    """Places (index p = row) with stable ids, positions, clearance, and edges as index pairs."""

    ids: np.ndarray
    positions_m: np.ndarray
    clearance_m: np.ndarray
    edges: np.ndarray
    place_of_cell: np.ndarray

    def __len__(self) -> int:
        return len(self.ids)

    def nearest(self, xy_m: np.ndarray, max_distance_m: float) -> np.ndarray:
        """Index of the nearest place to each xy (N, 2) within max_distance_m, else -1."""
        points = np.atleast_2d(np.asarray(xy_m, dtype=float))
        if len(self.ids) == 0:
            return np.full(len(points), -1)
        d = np.linalg.norm(points[:, None, :] - self.positions_m[None, :, :2], axis=2)
        best = d.argmin(axis=1)
        return np.where(d[np.arange(len(points)), best] <= max_distance_m, best, -1)


def estimate_floor_z(vmap: VoxelMap, occupied: np.ndarray, labels: np.ndarray, floor_label: int | None) -> float:
    """Height of the floor from the occupied voxels (flat indices, fused labels): the layer with most
    floor-labelled voxels, else the lowest layer holding at least a quarter of the busiest layer's."""
    voxel = vmap.config.voxel_size_m
    if len(occupied) == 0:
        return float(vmap.origin[2]) * voxel
    nz = vmap.shape[2]
    layer = occupied % nz
    if floor_label is not None:
        is_floor = labels == floor_label
        floor_counts = np.bincount(layer[is_floor], minlength=nz)
        if floor_counts.max() >= 50:
            return float(vmap.origin[2] + int(floor_counts.argmax()) + 0.5) * voxel
    counts = np.bincount(layer, minlength=nz)
    lowest_busy = int(np.flatnonzero(counts >= 0.25 * counts.max())[0])
    return float(vmap.origin[2] + lowest_busy + 0.5) * voxel


def floor_tilt_rad(vmap: VoxelMap, occupied: np.ndarray, labels: np.ndarray, floor_label: int | None,
                   floor_z_m: float) -> float | None:
    """Tilt of the floor against the map's xy plane: a plane fitted through the floor-labelled voxels
    within half a metre of floor_z_m (another storey stays out), at most _TILT_SAMPLES of them spread
    evenly (it runs with every update). None when fewer than 200 of them, or less than 2 m of floor
    along either axis, make the fit unreliable.

    Everything at floor level assumes a level map frame; a tilt beyond a degree or two means the
    odometry's frame is not levelled by gravity, and the far floor is turning into obstacles.
    """
    if floor_label is None:
        return None
    floor = occupied[labels == floor_label]
    xyz = vmap.centers_m(floor[:: max(len(floor) // _TILT_SAMPLES, 1)])
    xyz = xyz[np.abs(xyz[:, 2] - floor_z_m) <= 0.5]
    if len(xyz) < 200 or np.ptp(xyz[:, :2], axis=0).min() < 2.0:
        return None
    design = np.c_[xyz[:, :2] - xyz[:, :2].mean(axis=0), np.ones(len(xyz))]
    (slope_x, slope_y, _), *_ = np.linalg.lstsq(design, xyz[:, 2], rcond=None)
    return float(np.arctan(np.hypot(slope_x, slope_y)))


def project_free_space(vmap: VoxelMap, floor_z_m: float, config: SceneGraphConfig) -> FreeSpace2D:
    """Classify voxel columns as free or occupied in the obstacle band above floor_z_m."""
    low = max(vmap.z_layer(floor_z_m + config.obstacle_band_m[0]), 0)
    high = min(vmap.z_layer(floor_z_m + config.obstacle_band_m[1]) + 1, vmap.shape[2])
    band = vmap.logodds[:, :, low:high]
    occupied = (band > 0).any(axis=2)
    free = ~occupied & (band < 0).any(axis=2)
    clearance = distance_px(free) * config.voxel_size_m
    return FreeSpace2D(
        origin_xy=vmap.origin[:2].copy(),
        resolution_m=config.voxel_size_m,
        floor_z_m=floor_z_m,
        free=free,
        occupied=occupied,
        clearance_m=clearance,
    )


def build_places(space: FreeSpace2D, config: SceneGraphConfig) -> PlacesGraph:
    """Places over free space: one per connected free piece of each coarse cell, with edges."""
    scale = max(int(round(config.place_resolution_m / space.resolution_m)), 2)
    pieces = cv2.connectedComponents(space.free.astype(np.uint8), connectivity=4)[1]
    ii, jj = np.nonzero(space.free)
    gi, gj = ii + space.origin_xy[0], jj + space.origin_xy[1]
    ci, cj = np.floor_divide(gi, scale), np.floor_divide(gj, scale)
    cell_key = ((ci + _CELL_OFFSET) << _CELL_BITS) | (cj + _CELL_OFFSET)
    place_key = (cell_key << 24) | pieces[ii, jj]
    keys, place_index, counts = np.unique(place_key, return_inverse=True, return_counts=True)
    keep = counts >= config.min_place_free_fraction * scale * scale
    remap = np.where(keep, np.cumsum(keep) - 1, -1)
    place_index = remap[place_index]
    place_of_cell = np.full(space.free.shape, -1, dtype=np.int64)
    place_of_cell[ii, jj] = place_index
    n = int(keep.sum())
    used = place_index >= 0
    weights = np.bincount(place_index[used], minlength=n).astype(float)
    xy = space.cell_centers_m(np.stack([ii[used], jj[used]], axis=1))
    positions = np.zeros((n, 3))
    for axis in (0, 1):
        positions[:, axis] = np.bincount(place_index[used], weights=xy[:, axis], minlength=n) / np.maximum(weights, 1)
    positions[:, 2] = space.floor_z_m
    clearance = np.zeros(n, dtype=np.float32)
    np.maximum.at(clearance, place_index[used], space.clearance_m[ii[used], jj[used]])
    ids = _place_ids(keys[keep])
    return PlacesGraph(ids, positions, clearance, _place_edges(place_of_cell), place_of_cell)


def _place_ids(keys: np.ndarray) -> np.ndarray:
    """Stable ids: the coarse cell, then the rank of the free piece among those in the same cell."""
    cells = keys >> 24
    first = np.r_[True, cells[1:] != cells[:-1]]
    rank = np.arange(len(cells)) - np.maximum.accumulate(np.where(first, np.arange(len(cells)), 0))
    return (cells << 3) | np.minimum(rank, 7)


def _place_edges(place_of_cell: np.ndarray) -> np.ndarray:
    """Index pairs (a < b) of places whose free cells touch (4-neighbourhood)."""
    pairs = []
    for a, b in (
        (place_of_cell[:-1, :], place_of_cell[1:, :]),
        (place_of_cell[:, :-1], place_of_cell[:, 1:]),
    ):
        touch = (a >= 0) & (b >= 0) & (a != b)
        low, high = np.minimum(a[touch], b[touch]), np.maximum(a[touch], b[touch])
        pairs.append(low * (1 << 32) + high)
    keys = np.unique(np.concatenate(pairs))
    return np.stack([keys >> 32, keys & ((1 << 32) - 1)], axis=1)
