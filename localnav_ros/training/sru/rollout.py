"""Closed-loop point-goal episodes in the simulator, shared by training, tests and the benchmark.

One episode: a start pose and a goal 2-10 m of geodesic distance apart in a generated home;
at 5 Hz the depth camera is rendered, the planner controller (the same code the ROS node runs:
preprocessing, state vector, goal check, safety layer) picks a command through a
CommandSource, and the simulator's QuadrupedAgent executes it (acceleration limits; a move into
an obstacle's inflation is blocked and counted as a collision).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from localnav_ros.grid import GridError
from localnav_ros.planner.controller import CommandSource, ControllerConfig, PlannerController
from localnav_ros.planner.errors import PlannerError
from localnav_ros.planner.safety import SafetyConfig
from localnav_ros.sim.agents import BodyPose, QuadrupedAgent, QuadrupedConfig
from localnav_ros.sim.camera import ZED2I_640X360, CameraIntrinsics, ZedDepthModel
from localnav_ros.sim.home import generate_home
from localnav_ros.sim.metrics import spl
from localnav_ros.sim.render import Renderer
from localnav_ros.sim.routes import home_grid
from localnav_ros.vocab import PlannerState

NS = 1_000_000_000
ROBOT_RADIUS_M = 0.25  # the sim base is a disc this wide on the navigation grid that judges collisions


@dataclass(frozen=True)
class PointGoalEpisode:
    """A start pose (x, y m; yaw rad) and a goal (x, y m) in one home, with their geodesic distance."""

    home_seed: int
    start_xy: tuple[float, float]
    start_yaw_rad: float
    goal_xy: tuple[float, float]
    geodesic_m: float


def _sim_controller() -> ControllerConfig:
    """The node's defaults, with the sim camera's mount and a corridor as wide as the sim base
    (the navigation grid's robot radius)."""
    agent = QuadrupedConfig()
    return ControllerConfig(safety=SafetyConfig(camera_forward_offset_m=agent.camera_forward_m,
                                                camera_height_m=agent.camera_height_m,
                                                camera_pitch_down_rad=agent.pitch_rad,
                                                robot_half_width_m=ROBOT_RADIUS_M))


@dataclass(frozen=True)
class RolloutConfig:
    """Episode timing, the quadruped (camera mount, limits) and the controller in the simulator."""

    control_hz: float = 5.0
    max_steps: int = 150
    agent: QuadrupedConfig = field(default_factory=QuadrupedConfig)
    controller: ControllerConfig = field(default_factory=_sim_controller)


@dataclass(frozen=True)
class EpisodeResult:
    """What happened in one episode: success, control steps, steps in collision, path length,
    recoveries the controller started."""

    episode: PointGoalEpisode
    success: bool
    steps: int
    collisions: int
    path_length_m: float
    recoveries: int

    @property
    def spl(self) -> float:
        """Success weighted by (geodesic / max(path length, geodesic))."""
        return spl(self.success, self.episode.geodesic_m, self.path_length_m)


class SimWorld:
    """One generated home with its navigation grid and a depth renderer at render_scale of the ZED.

    navgrid (robot radius ROBOT_RADIUS_M) judges collisions; planning_grids, inflated more, are what
    the expert plans on (the most inflated one that connects start and goal), so its paths keep
    a margin from walls where the home allows instead of grazing them. depth_noise renders what a
    ZED2i publishes instead of clean depth (sim.camera.ZedDepthModel, seeded by the home), to
    measure what sensor errors cost; training and the default benchmark use clean depth.
    """

    def __init__(self, home_seed: int, render_scale: float = 0.2,
                 planning_radii_m: tuple[float, ...] = (0.4, 0.32), depth_noise: bool = False) -> None:
        k = ZED2I_640X360
        self.intrinsics = CameraIntrinsics(round(k.width * render_scale), round(k.height * render_scale),
                                           k.fx * render_scale, k.fy * render_scale,
                                           k.cx * render_scale, k.cy * render_scale)
        self.home = generate_home(home_seed)
        self.navgrid = home_grid(self.home, robot_radius_m=ROBOT_RADIUS_M)
        self.planning_grids = tuple(home_grid(self.home, robot_radius_m=r) for r in planning_radii_m)
        self.renderer = Renderer(self.home, self.intrinsics)
        self.depth_model = ZedDepthModel().scaled(render_scale) if depth_noise else None
        self._rng = np.random.default_rng([home_seed, 2])

    def render_depth(self, T_map_optical: np.ndarray) -> np.ndarray:
        """z-depth (H, W) metres from an optical-frame pose: clean, or with the ZED's errors
        (range-squared noise, NaN holes at edges and the left band, -inf / +inf out of range)."""
        depth_m = self.renderer.render(T_map_optical).depth_m
        return depth_m if self.depth_model is None else self.depth_model.apply(depth_m, self._rng)


def sample_episodes(world: SimWorld, n: int, seed: int, min_geodesic_m: float = 2.0,
                    max_geodesic_m: float = 10.0, max_tries: int = 2000) -> list[PointGoalEpisode]:
    """n episodes in one home with geodesic distance in [min, max], drawn from seed."""
    rng = np.random.default_rng(seed)
    lo = np.min([r.min_xy_m for r in world.home.rooms if r.floor == 0], axis=0)
    hi = np.max([r.max_xy_m for r in world.home.rooms if r.floor == 0], axis=0)
    episodes: list[PointGoalEpisode] = []
    for _ in range(max_tries):
        if len(episodes) == n:
            return episodes
        start, goal = (tuple(float(v) for v in rng.uniform(lo, hi)) for _ in range(2))
        if not (world.navgrid.is_free(start) and world.navgrid.is_free(goal)):
            continue
        try:
            geodesic_m = float(world.navgrid.geodesic_m(start, goal))
        except GridError:  # start and goal in unconnected parts of the floor
            continue
        if min_geodesic_m <= geodesic_m <= max_geodesic_m:
            episodes.append(PointGoalEpisode(world.home.seed, start, float(rng.uniform(-math.pi, math.pi)),
                                             goal, geodesic_m))
    raise PlannerError(f"home {world.home.seed}: only {len(episodes)} of {n} episodes with geodesic "
                          f"{min_geodesic_m}-{max_geodesic_m} m in {max_tries} draws; use another home")


def run_episode(world: SimWorld, episode: PointGoalEpisode, source: CommandSource, config: RolloutConfig,
                pose_listener: Callable[[np.ndarray, float], None] | None = None) -> EpisodeResult:
    """Drive one episode with source picking commands; pose_listener(xy, yaw) hears the true pose
    before every tick (how a privileged expert source sees where the robot is)."""
    controller = PlannerController(config.controller, source)
    agent = QuadrupedAgent([world.navgrid], BodyPose(*episode.start_xy, episode.start_yaw_rad), config.agent)
    dt_ns = int(round(NS / config.control_hz))
    steps, success = 0, False
    for step in range(config.max_steps):
        now_ns = (step + 1) * dt_ns
        vx, vy, wz = agent.velocity
        controller.on_depth(world.render_depth(agent.T_map_optical()), now_ns)
        controller.on_odom(agent.pose.matrix(), np.array([vx, vy, 0.0]), np.array([0.0, 0.0, wz]), now_ns)
        controller.on_enable(True, now_ns)
        if step == 0:
            controller.set_goal(np.array([*episode.goal_xy, 0.0]), "episode", now_ns)
        if pose_listener is not None:
            pose_listener(np.asarray(agent.pose.xy), agent.pose.yaw_rad)
        out = controller.tick(now_ns)
        steps = step + 1
        if out.state is PlannerState.REACHED:
            success = True
            break
        agent.step(out.command, dt_ns / NS)
    return EpisodeResult(episode, success, steps, agent.collisions, agent.path_length_m, controller.recovery.count)
