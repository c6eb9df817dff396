"""Obstacles the depth camera saw a moment ago, for the safety check once they leave its view.

The ZED sits at the front of the base and sees about 100 degrees ahead: a robot passing a door
has the camera through the opening while the jamb is still beside its shoulder, out of view.
A check on the current image alone then lets the base push into the jamb. This keeps the
obstacle points of the last few seconds in the odom frame (odometry drifts little over that
time) and hands them back in the current body frame, like the observation persistence of a
rolling local costmap. Floor points are left out by height, so the camera pose above the floor
must be configured.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from functools import partial

import numpy as np

from localnav_ros.checks import check_range
from localnav_ros.planner.errors import PlannerError

_in_range = partial(check_range, error=PlannerError)

_MAX_COLUMNS = 64  # pixels sampled per image row (and rows in proportion): plenty for a 0.2 m corridor
_CELL_M = 0.05  # points of one frame are thinned to one per cell of this size


@dataclass(frozen=True)
class CameraMount:
    """Where the depth camera is on the base: ahead of its centre, above the floor, pitched down."""

    forward_m: float
    height_m: float
    pitch_down_rad: float
    horizontal_fov_rad: float


@dataclass(frozen=True)
class MemoryConfig:
    """How long and how far obstacles are kept, and which heights are obstacles (not floor)."""

    duration_s: float = 3.0
    radius_m: float = 1.5
    min_height_m: float = 0.05
    max_height_m: float = 1.0
    # A base that does not move while commanded to has hit something the camera never saw (a
    # door jamb beside the shoulder): after stall_ticks such ticks, an obstacle is remembered
    # just inside the stop distance (0.9 of it) in the direction it was pushing. stall_ticks 0
    # turns this off, for a handheld rig whose operator may ignore the command.
    stall_command_mps: float = 0.2
    stall_speed_mps: float = 0.05
    stall_ticks: int = 2

    def __post_init__(self) -> None:
        """Refuse a memory that cannot tell obstacles from floor or never forgets, naming the
        sru_planner parameter (obstacle_memory_s, stall_ticks, memory.*)."""
        _in_range("obstacle_memory_s", self.duration_s, 0.0, 30.0, "s")
        _in_range("memory.radius_m", self.radius_m, 0.0, 10.0, "m", low_open=True)
        _in_range("memory.min_height_m", self.min_height_m, 0.0, 2.0, "m")
        _in_range("memory.max_height_m", self.max_height_m, self.min_height_m, 3.0, "m", low_open=True,
                  hint="it must exceed memory.min_height_m")
        _in_range("memory.stall_command_mps", self.stall_command_mps, 0.0, 2.0, "m/s", low_open=True)
        _in_range("memory.stall_speed_mps", self.stall_speed_mps, 0.0, self.stall_command_mps, "m/s",
                  high_open=True, hint="it must stay below memory.stall_command_mps")
        _in_range("stall_ticks", self.stall_ticks, 0, 100, "ticks")


def obstacle_points(mount: CameraMount, config: MemoryConfig, depth_m: np.ndarray,
                    too_close_m: float | None = None) -> np.ndarray:
    """Body-frame (forward, left) metres, shape (N, 2), of depth pixels at obstacle height.

    A pinhole with square pixels and a centred principal point, the same camera model as the
    corridor check; pixels without a finite depth (too close, too far, no match) are skipped.
    With too_close_m (the sensor's minimum range), a -inf pixel counts as a point that far along
    its ray instead: something is there, at most that far. That suits a map to plan around, not
    the safety check, which must not take the point for the obstacle's true distance.
    """
    depth = np.asarray(depth_m, dtype=np.float32)
    if depth.ndim != 2:
        raise PlannerError(f"depth for the obstacle memory has shape {depth.shape}; pass (H, W) metres")
    height, width = depth.shape
    stride = max(1, math.ceil(width / _MAX_COLUMNS))
    rows, cols = np.arange(0, height, stride), np.arange(0, width, stride)
    sampled = depth[np.ix_(rows, cols)].astype(np.float64)
    if too_close_m is not None:
        sampled[np.isneginf(sampled)] = too_close_m
    valid = np.isfinite(sampled) & (sampled > 0.0)
    focal_px = (width / 2.0) / math.tan(mount.horizontal_fov_rad / 2.0)
    v, u = np.nonzero(valid)
    z = sampled[valid]
    right = z * (cols[u] - (width - 1) / 2.0) / focal_px
    down = z * (rows[v] - (height - 1) / 2.0) / focal_px
    c, s = math.cos(mount.pitch_down_rad), math.sin(mount.pitch_down_rad)
    forward = mount.forward_m + z * c - down * s
    above_floor = mount.height_m - (down * c + z * s)
    keep = (above_floor > config.min_height_m) & (above_floor < config.max_height_m)
    return np.stack([forward[keep], -right[keep]], axis=1)


class ObstacleMemory:
    """Obstacle points of recent depth frames, kept in the odom frame."""

    def __init__(self, config: MemoryConfig) -> None:
        self.config = config
        self._frames: deque[tuple[int, np.ndarray]] = deque()

    def add(self, points_body: np.ndarray, T_odom_body: np.ndarray, stamp_ns: int) -> None:
        """Points (N, 2) seen from the body pose T_odom_body (4x4) at stamp_ns."""
        near = points_body[np.linalg.norm(points_body, axis=1) <= self.config.radius_m]
        cells = np.unique(np.round(near / _CELL_M), axis=0) * _CELL_M
        xy = cells @ T_odom_body[:2, :2].T + T_odom_body[:2, 3]
        self._frames.append((stamp_ns, xy))

    def points(self, T_odom_body: np.ndarray, now_ns: int) -> np.ndarray:
        """Points (N, 2) younger than duration_s, in the body frame of T_odom_body, within radius_m."""
        while self._frames and now_ns - self._frames[0][0] > self.config.duration_s * 1e9:
            self._frames.popleft()
        if not self._frames:
            return np.zeros((0, 2))
        xy = np.concatenate([f[1] for f in self._frames])
        body = (xy - T_odom_body[:2, 3]) @ T_odom_body[:2, :2]
        return body[np.linalg.norm(body, axis=1) <= self.config.radius_m]
