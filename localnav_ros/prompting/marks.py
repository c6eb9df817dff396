"""Set-of-marks: every visible scene-graph object's id drawn where it appears in an RGB frame.

Frames: T_map_optical maps optical-frame points (z forward, x right, y down, metres) into the map
frame; K is the 3x3 pinhole matrix of the rgb array's own resolution. An object gets a mark when
its centroid lies in front of the camera, inside the frame, and is not hidden: the depth image
at its pixel must not be nearer than the object's own near surface (its box's extent along the
ray) by more than a tolerance, so a chair seen across the room is marked but one behind a wall is
not. Unknown depth (NaN, no depth image) hides nothing.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import cv2
import numpy as np

from localnav_ros.prompting.errors import PromptError
from localnav_ros.scene_graph.types import ObjectNode, SceneGraph

# Distinct colours (RGB) for rooms, cycled by room id; unassigned objects are grey.
ROOM_PALETTE_RGB: tuple[tuple[int, int, int], ...] = (
    (31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
    (140, 86, 75), (227, 119, 194), (188, 189, 34), (23, 190, 207), (255, 215, 0),
)
UNASSIGNED_RGB = (190, 190, 190)


@dataclass(frozen=True)
class CameraFrame:
    """One camera frame with its calibration and pose.

    Attributes:
        rgb: (H, W, 3) uint8, RGB channel order.
        K: 3x3 intrinsics for rgb's resolution, pixels.
        T_map_optical: 4x4 pose of the optical frame in the map frame.
        depth_m: optional (h, w) depth in metres registered to rgb (any resolution; NaN unknown).
        stamp_ns: capture time, nanoseconds.
    """

    rgb: np.ndarray
    K: np.ndarray
    T_map_optical: np.ndarray
    depth_m: np.ndarray | None = None
    stamp_ns: int = 0

    def __post_init__(self) -> None:
        """Check shapes, so a wrong array fails here with its shape, not deep inside OpenCV."""
        if self.rgb.ndim != 3 or self.rgb.shape[2] != 3 or self.rgb.dtype != np.uint8:
            raise PromptError(
                f"rgb must be (H, W, 3) uint8, got {self.rgb.shape} {self.rgb.dtype}; convert bgra8 first"
            )
        if np.shape(self.K) != (3, 3) or np.shape(self.T_map_optical) != (4, 4):
            raise PromptError(
                f"K must be 3x3 and T_map_optical 4x4, got {np.shape(self.K)} and {np.shape(self.T_map_optical)}"
            )
        if self.depth_m is not None and self.depth_m.ndim != 2:
            raise PromptError(f"depth_m must be (h, w) metres, got shape {self.depth_m.shape}")


@dataclass(frozen=True)
class MarksConfig:
    """Visibility and drawing settings.

    Attributes:
        min_depth_m: objects nearer than this along the optical axis (or behind) get no mark.
        occlusion_tolerance_m: slack on top of the object's own extent before depth hides it.
        depth_window_px: half-size of the depth window whose median is compared.
        font_scale: OpenCV font scale of the ids at 360 px image height and below.
    """

    min_depth_m: float = 0.1
    occlusion_tolerance_m: float = 0.3
    depth_window_px: int = 2
    font_scale: float = 0.5


@dataclass(frozen=True)
class Mark:
    """A drawn id: object, its room, pixel (u right, v down) in the marked image, depth in metres."""

    object_id: int
    room_id: int | None
    u_px: float
    v_px: float
    depth_m: float


def room_colour(room_id: int | None) -> tuple[int, int, int]:
    """RGB colour of a room's marks."""
    return UNASSIGNED_RGB if room_id is None else ROOM_PALETTE_RGB[room_id % len(ROOM_PALETTE_RGB)]


def project(points_map: np.ndarray, K: np.ndarray, T_map_optical: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (N, 2) and optical depths z (N,) of map-frame points (N, 3); pixels are NaN for z <= 0."""
    R, t = T_map_optical[:3, :3], T_map_optical[:3, 3]
    p_optical = (np.asarray(points_map, dtype=float).reshape(-1, 3) - t) @ R
    z = p_optical[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        uvw = p_optical @ np.asarray(K, dtype=float).T
        uv = uvw[:, :2] / uvw[:, 2:3]
    uv[z <= 0] = np.nan
    return uv, z


def resized(frame: CameraFrame, width_px: int, height_px: int) -> CameraFrame:
    """The frame's rgb resized to width_px x height_px with K scaled to match (depth untouched)."""
    h, w = frame.rgb.shape[:2]
    if (w, h) == (width_px, height_px):
        return frame
    sx, sy = width_px / w, height_px / h
    K = np.asarray(frame.K, dtype=float).copy()
    # Pixel centres: u' + 0.5 = sx (u + 0.5).
    K[0, 0], K[0, 1], K[0, 2] = K[0, 0] * sx, K[0, 1] * sx, sx * (K[0, 2] + 0.5) - 0.5
    K[1, 1], K[1, 2] = K[1, 1] * sy, sy * (K[1, 2] + 0.5) - 0.5
    rgb = cv2.resize(frame.rgb, (width_px, height_px), interpolation=cv2.INTER_AREA)
    return CameraFrame(rgb=rgb, K=K, T_map_optical=frame.T_map_optical, depth_m=frame.depth_m, stamp_ns=frame.stamp_ns)


def _depth_at(depth_m: np.ndarray, uv: np.ndarray, image_wh: tuple[int, int], half: int) -> np.ndarray:
    """Median finite depth around each pixel (N, 2) of the rgb image, in the depth image's pixels; NaN if none."""
    hd, wd = depth_m.shape
    ud = np.rint((uv[:, 0] + 0.5) * wd / image_wh[0] - 0.5).astype(int)
    vd = np.rint((uv[:, 1] + 0.5) * hd / image_wh[1] - 0.5).astype(int)
    offsets = np.arange(-half, half + 1)
    cols = np.clip(ud[:, None, None] + offsets[None, None, :], 0, wd - 1)
    rows = np.clip(vd[:, None, None] + offsets[None, :, None], 0, hd - 1)
    window = depth_m[rows, cols].reshape(len(uv), -1).astype(float)
    window[~(np.isfinite(window) & (window > 0))] = np.nan
    # Median of the valid values per row: sorting puts NaN last, so they sit in the first `valid`.
    ordered = np.sort(window, axis=1)
    valid = np.sum(~np.isnan(window), axis=1)
    rows_at = np.arange(len(uv))
    lo, hi = np.maximum(valid - 1, 0) // 2, valid // 2
    median = 0.5 * (ordered[rows_at, lo] + ordered[rows_at, np.minimum(hi, window.shape[1] - 1)])
    return np.where(valid > 0, median, np.nan)


def visible_marks(objects: Iterable[ObjectNode], frame: CameraFrame, config: MarksConfig) -> list[Mark]:
    """Marks of the objects that project into the frame and are not hidden, by object id."""
    objs = sorted(objects, key=lambda o: o.id)
    if not objs:
        return []
    h, w = frame.rgb.shape[:2]
    centres = np.array([o.position_m for o in objs], dtype=float)
    uv, z = project(centres, frame.K, frame.T_map_optical)
    with np.errstate(invalid="ignore"):
        inside = (z > config.min_depth_m) & (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
    index = np.flatnonzero(inside)
    if frame.depth_m is not None and index.size:
        rays = centres[index] - frame.T_map_optical[:3, 3]
        range_m = np.linalg.norm(rays, axis=1)
        half_extent = 0.5 * np.abs(np.array([np.subtract(objs[i].bbox_max_m, objs[i].bbox_min_m) for i in index]))
        # How far each box reaches from its centroid towards the camera, scaled from range to z
        # because the depth image holds z.
        reach_m = np.sum(np.abs(rays / range_m[:, None]) * half_extent, axis=1)
        near_surface_m = z[index] * (1.0 - reach_m / range_m)
        seen_m = _depth_at(frame.depth_m, uv[index], (w, h), config.depth_window_px)
        hidden = np.isfinite(seen_m) & (seen_m < near_surface_m - config.occlusion_tolerance_m)
        index = index[~hidden]
    return [Mark(objs[i].id, objs[i].room_id, float(uv[i, 0]), float(uv[i, 1]), float(z[i])) for i in index]


def draw_marks(rgb: np.ndarray, marks: Iterable[Mark], font_scale: float) -> np.ndarray:
    """A copy of rgb with each mark as a dot in its room colour and its id in a box beside it.

    Far marks are drawn first so near ones stay readable on top.
    """
    out = np.ascontiguousarray(rgb).copy()
    h, w = out.shape[:2]
    # Grow with large images, never shrink below legible: panorama views are only 180 px high.
    growth = max(1.0, h / 360.0)
    scale = font_scale * growth
    thickness = max(1, round(scale * 2))
    radius = round(4 * growth)
    for mark in sorted(marks, key=lambda m: (-m.depth_m, m.object_id)):
        colour = room_colour(mark.room_id)
        centre = (int(round(mark.u_px)), int(round(mark.v_px)))
        label = str(mark.object_id)
        (tw, th), base = cv2.getTextSize(label, cv2.FONT_HERSHEY_SIMPLEX, scale, thickness)
        pad = max(1, thickness)
        x0 = min(max(centre[0] + radius + 1, 0), w - tw - 2 * pad - 1)
        y0 = min(max(centre[1] - radius - th - base - 2 * pad, 0), h - th - base - 2 * pad - 1)
        box = ((x0, y0), (x0 + tw + 2 * pad, y0 + th + base + 2 * pad))
        cv2.rectangle(out, box[0], box[1], colour, cv2.FILLED)
        cv2.rectangle(out, box[0], box[1], (0, 0, 0), 1)
        luminance = 0.299 * colour[0] + 0.587 * colour[1] + 0.114 * colour[2]
        ink = (0, 0, 0) if luminance > 140 else (255, 255, 255)
        cv2.putText(out, label, (x0 + pad, y0 + pad + th), cv2.FONT_HERSHEY_SIMPLEX, scale, ink, thickness, cv2.LINE_AA)
        cv2.circle(out, centre, radius + 1, (0, 0, 0), cv2.FILLED)
        cv2.circle(out, centre, radius, colour, cv2.FILLED)
    return out


def set_of_marks(
    graph: SceneGraph, frame: CameraFrame, width_px: int, height_px: int, config: MarksConfig
) -> tuple[np.ndarray, tuple[Mark, ...]]:
    """The frame at width_px x height_px with every visible object of graph marked, and the marks."""
    if width_px <= 0 or height_px <= 0:
        raise PromptError(f"marked image size {width_px}x{height_px} must be positive")
    small = resized(frame, width_px, height_px)
    marks = visible_marks(graph.objects.values(), small, config)
    return draw_marks(small.rgb, marks, config.font_scale), tuple(marks)
