"""The home simulator: procedural homes, a ZED2i-like RGB-D + label renderer, agents, episodes.

Everything is seeded and pure: the same seed gives the same home, frames, grid, odometry and
episodes; time is passed in. Map frame z up, metres; optical frames z forward, x right, y down.
open3d is imported only when a Renderer, LineOfSight or mesh loader is used.
"""

from localnav_ros.sim.agents import (
    BodyPose,
    HandheldAgent,
    HandheldConfig,
    QuadrupedAgent,
    QuadrupedConfig,
    camera_pose,
    teleport_poses,
)
from localnav_ros.sim.boxes import Box
from localnav_ros.sim.camera import ZED2I_640X360, ZED2I_VGA, CameraIntrinsics, ZedDepthModel
from localnav_ros.sim.episodes import (
    SPLIT_HOME_SEEDS,
    STRICT_SUCCESS_DISTANCE_M,
    SUCCESS_DISTANCE_M,
    GoalSpec,
    ObjectNavEpisode,
    SequentialTask,
    episode_set,
    episodes_for_home,
    goal_for_text,
    goal_specs,
    is_success,
    make_episode,
    sample_start,
    sequential_task,
    shortest_route,
)
from localnav_ros.sim.errors import SimError
from localnav_ros.sim.home import Door, Home, SimObject, SimRoom, Stairs, generate_home
from localnav_ros.sim.loaders import (
    HabitatEpisode,
    HabitatGoal,
    grid_from_mesh,
    habitat_rotation_to_yaw,
    habitat_to_map,
    load_habitat_episodes,
    load_hm3d_semantic,
    load_mesh_scene,
)
from localnav_ros.sim.metrics import EpisodeMetrics, aggregate, count_repeats, episode_metrics, spl, summary
from localnav_ros.sim.odometry import NO_DRIFT, OdomSample, VioConfig, VioOdometry
from localnav_ros.sim.render import LineOfSight, RenderedFrame, Renderer
from localnav_ros.sim.routes import floor_grids, plan_route, route_length_m

__all__ = [
    "NO_DRIFT",
    "SPLIT_HOME_SEEDS",
    "STRICT_SUCCESS_DISTANCE_M",
    "SUCCESS_DISTANCE_M",
    "ZED2I_640X360",
    "ZED2I_VGA",
    "BodyPose",
    "Box",
    "CameraIntrinsics",
    "Door",
    "EpisodeMetrics",
    "GoalSpec",
    "HabitatEpisode",
    "HabitatGoal",
    "HandheldAgent",
    "HandheldConfig",
    "Home",
    "LineOfSight",
    "ObjectNavEpisode",
    "OdomSample",
    "QuadrupedAgent",
    "QuadrupedConfig",
    "RenderedFrame",
    "Renderer",
    "SequentialTask",
    "SimError",
    "SimObject",
    "SimRoom",
    "Stairs",
    "VioConfig",
    "VioOdometry",
    "ZedDepthModel",
    "aggregate",
    "camera_pose",
    "count_repeats",
    "episode_metrics",
    "episode_set",
    "episodes_for_home",
    "floor_grids",
    "generate_home",
    "goal_for_text",
    "goal_specs",
    "grid_from_mesh",
    "habitat_rotation_to_yaw",
    "habitat_to_map",
    "is_success",
    "load_habitat_episodes",
    "load_hm3d_semantic",
    "load_mesh_scene",
    "make_episode",
    "plan_route",
    "route_length_m",
    "sample_start",
    "sequential_task",
    "shortest_route",
    "spl",
    "summary",
    "teleport_poses",
]
