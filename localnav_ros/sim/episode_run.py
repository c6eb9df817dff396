"""One episode in progress, driven either way: privileged teleports or low-level agent steps.

The privileged mode moves the agent along the shortest route in 0.5 m steps (scoring decisions
apart from locomotion); the low-level mode steps the agent with planner velocities or pose
commands. Both accumulate the same path length and collisions and end in the same metrics.
"""

from __future__ import annotations

from collections.abc import Sequence

from localnav_ros.sim.agents import BodyPose, HandheldAgent, QuadrupedAgent, teleport_poses
from localnav_ros.sim.episodes import EYE_HEIGHT_M, ObjectNavEpisode, distance_to_goal_m, is_success
from localnav_ros.sim.errors import SimError
from localnav_ros.sim.home import Home
from localnav_ros.sim.metrics import EpisodeMetrics, episode_metrics
from localnav_ros.sim.render import LineOfSight
from localnav_ros.sim.routes import plan_route, route_length_m

TELEPORT_STEP_M = 0.5


class EpisodeRun:
    """An agent placed at an episode's start, with everything needed to score where it stops.

    eye_height_m is the height the view-point check looks from (the agent's camera height).
    """

    def __init__(
        self,
        home: Home,
        episode: ObjectNavEpisode,
        agent: HandheldAgent | QuadrupedAgent,
        *,
        eye_height_m: float = EYE_HEIGHT_M,
        los: LineOfSight | None = None,
    ) -> None:
        if episode.home_seed != home.seed:
            raise SimError(f"episode {episode.episode_id} belongs to home {episode.home_seed}, not home {home.seed}")
        self.home, self.episode, self.agent = home, episode, agent
        self.eye_height_m = eye_height_m
        self.los = los if los is not None else LineOfSight(home)
        self.teleported_m = 0.0
        agent.teleport(episode.start)

    @property
    def pose(self) -> BodyPose:
        """The agent's body pose."""
        return self.agent.pose

    def teleport_to(self, xy_m: tuple[float, float], floor: int | None = None, step_m: float = TELEPORT_STEP_M) -> list[BodyPose]:
        """Privileged mode: move along the shortest route to a point in step_m steps; returns the poses
        visited (render one frame at each). Raises SimError when the point is unreachable."""
        here = self.pose.floor(self.home.floor_height_m)
        route = plan_route(self.home, self.agent.grids, self.pose.xy, here, [xy_m], here if floor is None else floor)
        poses = teleport_poses([(self.pose.x_m, self.pose.y_m, self.pose.z_m), *route], step_m, self.pose.yaw_rad)
        self.teleported_m += route_length_m([(p.x_m, p.y_m, p.z_m) for p in poses])
        self.agent.teleport(poses[-1])
        return poses

    @property
    def path_length_m(self) -> float:
        """Distance travelled so far, teleports and agent motion together."""
        return self.teleported_m + self.agent.path_length_m

    def distance_to_goal_m(self) -> float:
        """Plan distance from the agent to the nearest valid goal object on its floor."""
        return distance_to_goal_m(self.home, self.episode, self.pose)

    def succeeded(self, strict: bool = False) -> bool:
        """Whether stopping now would be a success (with the view-point check)."""
        return is_success(self.home, self.episode, self.pose, self.los, eye_height_m=self.eye_height_m, strict=strict)

    def finish(
        self,
        *,
        query_prompt_tokens: Sequence[int] = (),
        query_generated_tokens: Sequence[int] = (),
        query_prompt_seconds: Sequence[float] = (),
        query_generation_seconds: Sequence[float] = (),
        navigated_object_ids: Sequence[int] = (),
        strict: bool = False,
    ) -> EpisodeMetrics:
        """The episode's metrics if the agent stops (calls done()) here."""
        return episode_metrics(
            self.episode.episode_id,
            self.episode.goal_text,
            self.succeeded(strict),
            self.episode.geodesic_m,
            self.path_length_m,
            query_prompt_tokens=query_prompt_tokens,
            query_generated_tokens=query_generated_tokens,
            query_prompt_seconds=query_prompt_seconds,
            query_generation_seconds=query_generation_seconds,
            navigated_object_ids=navigated_object_ids,
            collisions=self.agent.collisions,
        )
