"""One simulated camera carrier in a home: its pose, motion and the ZED messages it produces.

Rendering uses the simulator's ray caster; depth gets the ZED2i error model; the label image is
what a segmenter would publish. Motion is the privileged mover (teleport along the shortest path)
in privileged mode; the odometry frame coincides with the map frame (drift-free VIO) unless an
odometry model is added.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from localnav_ros.closedloop.privileged import PrivilegedConfig, PrivilegedMover
from localnav_ros.closedloop.zed import T_LINK_OPTICAL, ZedTopics, frame_messages
from localnav_ros.geometry import make_transform, quat_to_matrix, yaw_to_quat
from localnav_ros.sim.camera import ZED2I_640X360, CameraIntrinsics, ZedDepthModel
from localnav_ros.sim.home import Home
from localnav_ros.sim.navgrid import NavGrid
from localnav_ros.sim.render import Renderer

CAMERA_HEIGHT_M = {"handheld": 1.5, "quadruped": 0.6}
"""Camera height above the floor per platform (a person's chest mount; the A2-W's head)."""


@dataclass(frozen=True)
class SimulationConfig:
    """How the carrier moves and what its camera sees."""

    platform: str = "handheld"
    intrinsics: CameraIntrinsics = ZED2I_640X360
    depth_noise: bool = True
    seed: int = 0
    privileged: PrivilegedConfig = PrivilegedConfig()


class Simulation:
    """A home, a camera carrier in it, and the messages of each frame."""

    def __init__(self, home: Home, start_xy: tuple[float, float], start_yaw: float, config: SimulationConfig) -> None:
        if config.platform not in CAMERA_HEIGHT_M:
            raise ValueError(f"platform {config.platform!r} is unknown; use one of {sorted(CAMERA_HEIGHT_M)}")
        self.home, self.config = home, config
        self.grid = NavGrid.from_home(home)
        self.mover = PrivilegedMover(self.grid, float(start_xy[0]), float(start_xy[1]), float(start_yaw), config.privileged)
        self.renderer = Renderer(home, config.intrinsics)
        self.depth_model = ZedDepthModel()
        self.topics = ZedTopics()
        self._rng = np.random.default_rng(config.seed)
        self.trajectory: list[tuple[float, float]] = [(self.mover.x, self.mover.y)]

    @property
    def position_xy(self) -> tuple[float, float]:
        return self.mover.x, self.mover.y

    def T_map_link(self) -> np.ndarray:
        """The camera body frame (zed_camera_link) in the map frame."""
        R = quat_to_matrix(tuple(yaw_to_quat(self.mover.yaw)))
        return make_transform(R, (self.mover.x, self.mover.y, CAMERA_HEIGHT_M[self.config.platform]))

    def step(self) -> None:
        """Move one step of the current motion and record the trajectory."""
        self.mover.step()
        if self.trajectory[-1] != self.position_xy:
            self.trajectory.append(self.position_xy)

    def frame(self, stamp_ns: int) -> list[tuple[str, Any]]:
        """The (topic, message) pairs of the current view at stamp_ns."""
        T_map_link = self.T_map_link()
        view = self.renderer.render(T_map_link @ T_LINK_OPTICAL)
        depth = self.depth_model.apply(view.depth_m, self._rng) if self.config.depth_noise else view.depth_m
        return frame_messages(view.rgb, depth, view.category, self.config.intrinsics, T_map_link, np.zeros(6), stamp_ns, self.topics)

    def distance_to_object_m(self, object_id: int) -> float:
        """Ground-plane distance from the carrier to the nearest point of an object's box."""
        obj = self.home.object(object_id)
        x, y = self.position_xy
        dx = max(obj.bbox_min_m[0] - x, 0.0, x - obj.bbox_max_m[0])
        dy = max(obj.bbox_min_m[1] - y, 0.0, y - obj.bbox_max_m[1])
        return math.hypot(dx, dy)
