"""One RGB-D(+labels) frame as the builder takes it, and its pinhole camera.

Depth is float32 z-depth in metres as the ZED wrapper publishes it: NaN = occluded, -inf = too
close, +inf = too far (free space up to the carving range). Labels are a category image of the
same size (uint16, label-space indices) or None. T_map_optical maps optical-frame points (z
forward, x right, y down) into the map frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from localnav_ros.scene_graph.errors import SceneGraphError


@dataclass(frozen=True)
class PinholeCamera:
    """Intrinsics of a rectified pinhole camera, in pixels."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @staticmethod
    def from_matrix(K: np.ndarray, width: int, height: int) -> PinholeCamera:
        """A camera from a 3x3 matrix K (row-major, as in sensor_msgs/CameraInfo.k)."""
        k = np.asarray(K, dtype=float).reshape(3, 3)
        if k[0, 0] <= 0 or k[1, 1] <= 0 or width <= 0 or height <= 0:
            raise SceneGraphError(f"camera K={k.tolist()} {width}x{height} is invalid; is camera_info filled in?")
        return PinholeCamera(int(width), int(height), float(k[0, 0]), float(k[1, 1]), float(k[0, 2]), float(k[1, 2]))


@dataclass(frozen=True)
class Frame:
    """A depth image with its pose, time and optional label image."""

    stamp_ns: int
    depth_m: np.ndarray
    T_map_optical: np.ndarray
    camera: PinholeCamera
    labels: np.ndarray | None = None

    def check(self) -> None:
        """Raise SceneGraphError if shapes or the pose do not fit the camera."""
        shape = (self.camera.height, self.camera.width)
        if self.depth_m.shape != shape:
            raise SceneGraphError(f"depth image {self.depth_m.shape} does not match camera_info {shape}")
        if self.labels is not None and self.labels.shape[:2] != shape:
            raise SceneGraphError(
                f"label image {self.labels.shape} does not match depth {shape}; resize it to the depth image"
            )
        T = np.asarray(self.T_map_optical)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise SceneGraphError(f"T_map_optical must be a finite 4x4 transform, got shape {T.shape}")
        if abs(np.linalg.det(T[:3, :3]) - 1.0) > 1e-3:
            raise SceneGraphError(f"T_map_optical rotation has determinant {np.linalg.det(T[:3, :3]):.4f}, not 1")


@lru_cache(maxsize=16)
def pixel_rays(camera: PinholeCamera, stride: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Rows, columns, optical-frame ray directions (z = 1) and their lengths, every stride-th pixel."""
    rows = np.arange(stride // 2, camera.height, stride)
    cols = np.arange(stride // 2, camera.width, stride)
    vv, uu = np.meshgrid(rows, cols, indexing="ij")
    rays = np.stack(
        [(uu.ravel() - camera.cx) / camera.fx, (vv.ravel() - camera.cy) / camera.fy, np.ones(uu.size)], axis=1
    ).astype(np.float32)
    norms = np.linalg.norm(rays, axis=1)
    rays.setflags(write=False)
    norms.setflags(write=False)
    return rows, cols, rays, norms
