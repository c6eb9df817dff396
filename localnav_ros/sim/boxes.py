"""Axis-aligned boxes: the building block of procedural homes, as triangles and as grid cells.

Homes are made of boxes so that the mesh stays small (12 triangles a box) for fast ray casting
and so that the navigation grid can rasterise obstacles exactly instead of sampling triangles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Corner order: bit 0 -> x, bit 1 -> y, bit 2 -> z (0 = min, 1 = max).
_CORNER_BITS = np.array([[(i >> 0) & 1, (i >> 1) & 1, (i >> 2) & 1] for i in range(8)], dtype=bool)
# Two triangles per face, wound counter-clockwise seen from outside.
_BOX_TRIANGLES = np.array(
    [
        [0, 2, 3],
        [0, 3, 1],  # z min
        [4, 5, 7],
        [4, 7, 6],  # z max
        [0, 1, 5],
        [0, 5, 4],  # y min
        [2, 6, 7],
        [2, 7, 3],  # y max
        [0, 4, 6],
        [0, 6, 2],  # x min
        [1, 3, 7],
        [1, 7, 5],  # x max
    ],
    dtype=np.int32,
)
TRIANGLES_PER_BOX = len(_BOX_TRIANGLES)


@dataclass(frozen=True)
class Box:
    """A solid axis-aligned box in the map frame (metres) with its labels.

    instance is the SimObject id (0 for structure such as walls and floors); category is the
    label-space index.
    """

    min_m: tuple[float, float, float]
    max_m: tuple[float, float, float]
    instance: int
    category: int


def boxes_to_mesh(boxes: list[Box]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One triangle mesh of many boxes: (vertices (8K,3) float32, triangles (12K,3) int32,
    triangle_instance (12K,) int32, triangle_category (12K,) int32)."""
    if not boxes:
        empty = np.zeros((0,), np.int32)
        return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32), empty, empty.copy()
    lo = np.array([b.min_m for b in boxes], dtype=np.float64)
    hi = np.array([b.max_m for b in boxes], dtype=np.float64)
    vertices = np.where(_CORNER_BITS[None, :, :], hi[:, None, :], lo[:, None, :]).reshape(-1, 3)
    offsets = (np.arange(len(boxes), dtype=np.int32) * 8)[:, None, None]
    triangles = (_BOX_TRIANGLES[None, :, :] + offsets).reshape(-1, 3)
    instance = np.repeat(np.array([b.instance for b in boxes], np.int32), TRIANGLES_PER_BOX)
    category = np.repeat(np.array([b.category for b in boxes], np.int32), TRIANGLES_PER_BOX)
    return vertices.astype(np.float32), triangles.astype(np.int32), instance, category


def rasterize_rects(
    shape: tuple[int, int],
    origin_xy_m: tuple[float, float],
    resolution_m: float,
    rects_min_xy_m: np.ndarray,
    rects_max_xy_m: np.ndarray,
    *,
    touching: bool,
) -> np.ndarray:
    """Boolean (rows=y, cols=x) mask of the cells covered by any of the rectangles.

    Cell (r, c) spans origin + [c, c+1) * res in x and [r, r+1) * res in y. With touching=True a
    cell counts when the rectangle overlaps it at all (obstacles: a 5 cm picture still blocks);
    with touching=False only when its centre lies inside (floor area: no walkable cell sticks out).
    """
    mask = np.zeros(shape, dtype=bool)
    lo = (np.asarray(rects_min_xy_m, dtype=float).reshape(-1, 2) - origin_xy_m) / resolution_m
    hi = (np.asarray(rects_max_xy_m, dtype=float).reshape(-1, 2) - origin_xy_m) / resolution_m
    if touching:
        first = np.floor(lo + 1e-9).astype(int)
        last = np.ceil(hi - 1e-9).astype(int) - 1
    else:
        first = np.ceil(lo - 0.5 - 1e-9).astype(int)
        last = np.floor(hi - 0.5 + 1e-9).astype(int)
    for (c0, r0), (c1, r1) in zip(first, last):
        r0, c0 = max(r0, 0), max(c0, 0)
        r1, c1 = min(r1, shape[0] - 1), min(c1, shape[1] - 1)
        if r0 <= r1 and c0 <= c1:
            mask[r0 : r1 + 1, c0 : c1 + 1] = True
    return mask


def occupancy_masks(
    boxes: list[Box] | tuple[Box, ...],
    floor_z_m: float,
    floor_category: int,
    shape: tuple[int, int],
    origin_xy_m: tuple[float, float],
    resolution_m: float,
    band_m: tuple[float, float] = (0.05, 1.8),
) -> tuple[np.ndarray, np.ndarray]:
    """(walkable floor, blocked) cell masks of one floor at floor_z_m.

    Walkable cells lie on a floor slab whose top is at floor_z_m; blocked cells are touched by a
    box that reaches into the band of heights above the floor where a robot or person would hit it.
    """
    lo = np.array([b.min_m for b in boxes], dtype=float).reshape(-1, 3)
    hi = np.array([b.max_m for b in boxes], dtype=float).reshape(-1, 3)
    cat = np.array([b.category for b in boxes], dtype=int)
    slab = (cat == floor_category) & (np.abs(hi[:, 2] - floor_z_m) < 1e-3)
    solid = (hi[:, 2] > floor_z_m + band_m[0]) & (lo[:, 2] < floor_z_m + band_m[1])
    floor = rasterize_rects(shape, origin_xy_m, resolution_m, lo[slab, :2], hi[slab, :2], touching=False)
    blocked = rasterize_rects(shape, origin_xy_m, resolution_m, lo[solid, :2], hi[solid, :2], touching=True)
    return floor, blocked
