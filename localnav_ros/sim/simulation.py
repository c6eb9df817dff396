"""One simulated camera carrier in a home: its motion per mode and the ZED messages it produces.

Modes (the paper's): privileged teleports along the shortest route in 0.5 m steps, one step per
camera frame, to score decisions apart from locomotion; low-level moves a handheld operator who
walks to pose commands, or a quadruped base driven by velocity commands (the SRU planner's
/cmd_vel). Rendering, depth noise, VIO odometry and labels come from localnav_ros.sim.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from localnav_ros.geometry import invert, pose_to_matrix, wrap_angle, yaw_of, yaw_to_quat
from localnav_ros.grid import GridError
from localnav_ros.msgs import pose_msg_to_matrix
from localnav_ros.sim.agents import (
    BodyPose,
    HandheldAgent,
    HandheldConfig,
    QuadrupedAgent,
    teleport_poses,
)
from localnav_ros.sim.camera import ZED2I_640X360, CameraIntrinsics
from localnav_ros.sim.errors import SimError
from localnav_ros.sim.home import Home
from localnav_ros.sim.odometry import VioConfig
from localnav_ros.sim.render import Renderer
from localnav_ros.sim.routes import floor_grids, plan_route, route_length_m
from localnav_ros.sim.zed_output import T_LINK_OPTICAL, OutMessage, ZedOutput

MODES = ("privileged", "lowlevel")
PLATFORMS = ("handheld", "quadruped")


@dataclass(frozen=True)
class SimulationConfig:
    """How the carrier moves and what its camera sees.

    Attributes:
        platform: handheld (operator, camera at 1.5 m) or quadruped (A2-W-like, camera at 0.6 m).
        mode: privileged (teleport) or lowlevel (walking operator / velocity-driven base).
        step_m: privileged step along the route (the paper's 0.5 m).
        turn_step_deg: privileged turn per frame during look-arounds and final headings.
        frame_period_s: time between camera frames (the lowlevel agents advance by it).
    """

    platform: str = "handheld"
    mode: str = "privileged"
    intrinsics: CameraIntrinsics = ZED2I_640X360
    seed: int = 0
    step_m: float = 0.5
    turn_step_deg: float = 60.0
    frame_period_s: float = 0.5
    vio: VioConfig = field(default_factory=VioConfig)


class Simulation:
    """A home, a camera carrier in it, and the messages of each frame."""

    def __init__(self, home: Home, start: BodyPose, config: SimulationConfig = SimulationConfig()) -> None:
        if config.platform not in PLATFORMS or config.mode not in MODES:
            raise SimError(f"platform {config.platform!r} / mode {config.mode!r}: use {PLATFORMS} and {MODES}")
        self.home, self.config = home, config
        self.grids = floor_grids(home)
        self.renderer = Renderer(home, config.intrinsics)
        self.zed = ZedOutput(config.intrinsics, seed=config.seed, vio=config.vio)
        if config.platform == "handheld":
            self.agent: HandheldAgent | QuadrupedAgent = HandheldAgent(home, self.grids, start, HandheldConfig(), seed=config.seed)
        else:
            self.agent = QuadrupedAgent(self.grids, start, floor_height_m=home.floor_height_m)
        self._queue: list[BodyPose] = []
        self.T_map_odom = np.eye(4)
        self.path_length_m = 0.0
        self.unreachable_goals = 0
        self.command = (0.0, 0.0, 0.0)

    @property
    def pose(self) -> BodyPose:
        return self.agent.pose

    @property
    def collisions(self) -> int:
        return self.agent.collisions

    @property
    def busy(self) -> bool:
        return bool(self._queue) or (isinstance(self.agent, HandheldAgent) and self.agent.busy)

    def to_map(self, xy_odom_m: tuple[float, float], yaw_odom_rad: float | None) -> tuple[tuple[float, float], float | None]:
        """A goal given in the odometry frame (as the graph and the navigator know it) in the map frame.

        The robot drives until its drifting odometry says it has arrived, so the goal lands where
        the current odometry error puts it: T_map_odom is updated with every frame.
        """
        T = self.T_map_odom @ pose_to_matrix((xy_odom_m[0], xy_odom_m[1], 0.0), tuple(yaw_to_quat(yaw_odom_rad or 0.0)))
        return (float(T[0, 3]), float(T[1, 3])), (yaw_of(T[:3, :3]) if yaw_odom_rad is not None else None)

    def go_to(self, xy_odom_m: tuple[float, float], yaw_odom_rad: float | None) -> bool:
        """Start moving to a point goal in the odometry frame (privileged, or the low-level operator).

        False when the goal is unreachable; the carrier then stays where it is.
        """
        return self.go_to_map(*self.to_map(xy_odom_m, yaw_odom_rad))

    def go_to_map(self, xy_m: tuple[float, float], yaw_rad: float | None) -> bool:
        """go_to for a goal already in the map frame (a script that knows the ground truth)."""
        floor = self.pose.floor(self.home.floor_height_m)
        try:
            if self.config.mode == "privileged":
                route = plan_route(self.home, self.grids, self.pose.xy, floor, [xy_m], floor)
                poses = self._with_turns(teleport_poses(route, self.config.step_m, None)[1:])
                last = poses[-1] if poses else self.pose
                self._queue = poses + self._turn(last, yaw_rad)
            elif isinstance(self.agent, HandheldAgent):
                self.agent.walk_to(xy_m)
        except (SimError, GridError):
            self.unreachable_goals += 1
            return False
        return True

    def turn_to(self, yaw_odom_rad: float) -> None:
        """Turn in place to a heading in the odometry frame."""
        _, yaw_rad = self.to_map((self.pose.x_m, self.pose.y_m), yaw_odom_rad)
        self.turn_to_map(yaw_rad)

    def turn_to_map(self, yaw_rad: float) -> None:
        """turn_to for a heading already in the map frame."""
        if self.config.mode == "privileged":
            self._queue = self._turn(self.pose, yaw_rad)
        elif isinstance(self.agent, HandheldAgent):
            self.agent.turn_to(yaw_rad)

    def look_around(self) -> None:
        """A full turn in place."""
        if self.config.mode == "privileged":
            step = math.radians(self.config.turn_step_deg)
            n = int(round(2.0 * math.pi / step))
            p = self.pose
            self._queue = [BodyPose(p.x_m, p.y_m, wrap_angle(p.yaw_rad + step * (k + 1)), p.z_m) for k in range(n)]
        elif isinstance(self.agent, HandheldAgent):
            self.agent.look_around()

    def _with_turns(self, poses: list[BodyPose]) -> list[BodyPose]:
        """The route's poses with turns on the spot before each heading change beyond one turn step.

        A route can start behind the carrier or double back at a corner; turning there between two
        frames would be a rotation no camera carrier makes (up to 180 degrees in one frame period),
        and the scene-graph builder rightly drops such a frame as an odometry jump.
        """
        out: list[BodyPose] = []
        before = self.pose
        for pose in poses:
            out += self._turn(before, pose.yaw_rad)[:-1]
            out.append(pose)
            before = pose
        return out

    def _turn(self, pose: BodyPose, yaw_rad: float | None) -> list[BodyPose]:
        if yaw_rad is None:
            return []
        step = math.radians(self.config.turn_step_deg)
        error = wrap_angle(yaw_rad - pose.yaw_rad)
        n = max(1, math.ceil(abs(error) / step))
        return [BodyPose(pose.x_m, pose.y_m, wrap_angle(pose.yaw_rad + error * (k + 1) / n), pose.z_m) for k in range(n)]

    def step(self) -> None:
        """Advance the carrier by one frame period."""
        before = self.pose
        if self.config.mode == "privileged":
            if self._queue:
                self.agent.teleport(self._queue.pop(0))
        elif isinstance(self.agent, HandheldAgent):
            self.agent.step(self.config.frame_period_s)
        else:
            self.agent.step(self.command, self.config.frame_period_s)
        self.path_length_m += route_length_m([(before.x_m, before.y_m, before.z_m), (self.pose.x_m, self.pose.y_m, self.pose.z_m)])

    def frame(self, stamp_ns: int) -> list[OutMessage]:
        """The messages of the current view at stamp_ns."""
        T_map_optical = self.agent.T_map_optical()
        messages = self.zed.messages(self.renderer.render(T_map_optical), T_map_optical, stamp_ns)
        odom = next(m.msg for m in messages if m.typename == "nav_msgs/msg/Odometry")
        self.T_map_odom = T_map_optical @ invert(T_LINK_OPTICAL) @ invert(pose_msg_to_matrix(odom.pose.pose))
        return messages
