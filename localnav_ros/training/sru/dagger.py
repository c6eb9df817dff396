"""DAgger's data source: the expert labels every visited state, a mixture of expert and policy acts.

Behaviour cloning alone trains only on the expert's own states, so the policy never learns to
recover from its mistakes; DAgger (Ross et al., 2011) rolls out the current policy (with the
expert acting with probability beta), labels every state it visits with the expert command,
aggregates, and retrains.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from localnav_ros.grid import GridLike
from localnav_ros.planner.depth import preprocess_depth
from localnav_ros.planner.model import SruPlanner
from localnav_ros.planner.state import goal_from_state
from localnav_ros.training.sru.expert import Expert, ExpertConfig, pursuit_command


@dataclass(frozen=True)
class Trajectory:
    """One episode's training rows: depth (T, 40, 64) normalised, states (T, 16), labels (T, 3)."""

    depth: np.ndarray
    states: np.ndarray
    labels: np.ndarray


class ImitationSource:
    """A CommandSource acting as expert (probability beta per step) or policy, recording labels."""

    def __init__(self, expert: ExpertConfig, grids: Sequence[GridLike], goal_xy: tuple[float, float],
                 policy: SruPlanner | None, beta: float, seed: int, toward_waypoint: bool = False) -> None:
        """toward_waypoint: label with a straight drive at the heading the state gives (the route's
        waypoint) where it lies in a free line on the most inflated grid the robot is free on;
        elsewhere (the route runs through something it has not seen) the expert's path to the goal."""
        self.expert = Expert(expert, grids, goal_xy)
        self.toward_waypoint = toward_waypoint
        self.policy = policy
        self.beta = 1.0 if policy is None else beta
        self.rng = np.random.default_rng(seed)
        self._pose: tuple[np.ndarray, float] | None = None
        self._depth: list[np.ndarray] = []
        self._states: list[np.ndarray] = []
        self._labels: list[tuple[float, float, float]] = []

    def observe_pose(self, xy: np.ndarray, yaw_rad: float) -> None:
        """The true pose before this tick (the expert is privileged)."""
        self._pose = (np.asarray(xy, float), float(yaw_rad))

    def step(self, depth_m: np.ndarray, state: np.ndarray) -> np.ndarray:
        """Expert label recorded; the expert's or the policy's command returned."""
        xy, yaw = self._pose
        label = self._label((float(xy[0]), float(xy[1])), yaw, state)
        self._depth.append(preprocess_depth(depth_m))
        self._states.append(np.asarray(state, np.float32))
        self._labels.append(label)
        # The policy steps every tick, even when the expert acts, so its memory follows the episode.
        proposal = self.policy.step(depth_m, state) if self.policy is not None else None
        if proposal is None or self.rng.random() < self.beta:
            return np.asarray(label, np.float32)
        return proposal

    def _label(self, xy: tuple[float, float], yaw: float, state: np.ndarray) -> tuple[float, float, float]:
        """The expert's command; the waypoint is the heading the state holds."""
        if self.toward_waypoint:
            ahead = goal_from_state(state)
            c, s = np.cos(yaw), np.sin(yaw)
            waypoint = (xy[0] + c * ahead[0] - s * ahead[1], xy[1] + s * ahead[0] + c * ahead[1])
            grid = next((g for g, _ in self.expert.fields if g.is_free(xy)), self.expert.fields[-1][0])
            if grid.line_of_sight(xy, waypoint):
                return pursuit_command(self.expert.config, np.asarray(waypoint), np.asarray(xy), yaw)
        return self.expert.command(xy, yaw)

    def reset(self) -> None:
        """New goal: the policy forgets."""
        if self.policy is not None:
            self.policy.reset()

    def trajectory(self) -> Trajectory:
        """Everything recorded so far."""
        n = len(self._states)
        return Trajectory(np.asarray(self._depth, np.float32).reshape(n, 40, 64),
                          np.asarray(self._states, np.float32).reshape(n, 16),
                          np.asarray(self._labels, np.float32).reshape(n, 3))
