"""The planner's per-tick logic, ROS-free: latest inputs in, a safe command and a status out.

The sru_planner node feeds it messages converted to numpy; the simulator's closed-loop runs
feed it rendered depth and the agent's pose. Both therefore run the same preprocessing, route,
state vector, policy, goal check, recovery and safety layer. The policy is stepped only when every
input is fresh, so its recurrent memory never integrates a stale view; its state is reset on a
new goal and after a recovery.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np

from localnav_ros.checks import check_range
from localnav_ros.geometry import yaw_of
from localnav_ros.planner.errors import PlannerError
from localnav_ros.planner.obstacle_memory import ObstacleMemory, obstacle_points
from localnav_ros.planner.recovery import Recovery, RecoveryConfig
from localnav_ros.planner.route import Route, RouteConfig
from localnav_ros.planner.safety import (
    SafetyConfig,
    SafetyInputs,
    SafetyReason,
    SafetyState,
    apply_safety,
    corridor_clearance_m,
    input_reason,
    points_clearance_m,
)
from localnav_ros.planner.state import goal_in_body, planner_state
from localnav_ros.vocab import PlannerState

_STATE_OF_REASON = {
    SafetyReason.OK: PlannerState.MOVING,
    SafetyReason.DEFLECTED: PlannerState.MOVING,
    SafetyReason.DISABLED: PlannerState.BLOCKED,
    SafetyReason.OBSTACLE: PlannerState.BLOCKED,
    SafetyReason.UNSEEN_DIRECTION: PlannerState.BLOCKED,
    SafetyReason.STALE_DEPTH: PlannerState.STALE,
    SafetyReason.STALE_ODOM: PlannerState.STALE,
    SafetyReason.STALE_GOAL: PlannerState.STALE,
}


class CommandSource(Protocol):
    """Anything that maps (depth_m, state) to a command and can forget its memory (SruPlanner)."""

    def step(self, depth_m: np.ndarray, state: np.ndarray) -> np.ndarray: ...

    def reset(self) -> None: ...


@dataclass(frozen=True)
class ControllerConfig:
    """Goal tolerance (published 0.75 m, planar), the safety layer's, the recovery's and the
    route's configuration."""

    goal_tolerance_m: float = 0.75
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    recovery: RecoveryConfig = field(default_factory=RecoveryConfig)
    route: RouteConfig = field(default_factory=RouteConfig)

    def __post_init__(self) -> None:
        """Refuse a tolerance that reaches every goal at once or none ever (the nested configs
        check themselves)."""
        check_range("goal_tolerance_m", self.goal_tolerance_m, 0.0, 5.0, "m", low_open=True, error=PlannerError)


@dataclass(frozen=True)
class PlannerOutput:
    """One tick's result: command (vx m/s, vy m/s, wz rad/s), status, distance, safety verdict."""

    command: tuple[float, float, float]
    state: PlannerState
    distance_to_goal_m: float
    reason: SafetyReason
    goal_id: str


class PlannerController:
    """Holds the latest depth, odometry, goal and enable input with their stamps (ns)."""

    def __init__(self, config: ControllerConfig, source: CommandSource) -> None:
        self.config = config
        self.source = source
        self._depth: tuple[np.ndarray, int] | None = None
        self._odom: tuple[np.ndarray, np.ndarray, np.ndarray, int] | None = None
        self._goal: tuple[np.ndarray, str, int] | None = None
        self._enable: tuple[bool, int] | None = None
        self._safety = SafetyState()
        self._reached = False
        self._memory = ObstacleMemory(config.safety.memory)
        self._remembered_stamp_ns: int | None = None
        self._stalled_ticks = 0
        self.recovery = Recovery(config.recovery)
        self.route = Route(config.route, config.safety.robot_half_width_m)
        self._route_started = False

    def set_goal(self, goal_odom_m: np.ndarray, goal_id: str, stamp_ns: int) -> None:
        """A goal in the odom frame: a new position resets the policy memory; the same position
        (within 1 cm, whatever its id) only refreshes the goal's stamp, so a navigator can re-send
        its goal to keep it alive."""
        goal = np.asarray(goal_odom_m, dtype=float)[:3]
        if goal.shape != (3,) or not np.all(np.isfinite(goal)):
            raise PlannerError(f"goal {goal_odom_m!r} must be 3 finite coordinates in the odom frame")
        same = self._goal is not None and bool(np.allclose(self._goal[0], goal, atol=0.01))
        if not same:
            self.source.reset()
            self.recovery.reset()
            self._route_started = False
            self._reached = False
        self._goal = (goal, goal_id, stamp_ns)

    def on_depth(self, depth_m: np.ndarray, stamp_ns: int) -> None:
        """Latest depth image (H, W) in metres."""
        self._depth = (np.asarray(depth_m, dtype=np.float32), stamp_ns)

    def on_odom(self, T_odom_body: np.ndarray, lin_vel_body_mps: np.ndarray, ang_vel_body_rps: np.ndarray,
                stamp_ns: int) -> None:
        """Latest body pose in the odom frame and body-frame twist."""
        self._odom = (np.asarray(T_odom_body, float), np.asarray(lin_vel_body_mps, float),
                      np.asarray(ang_vel_body_rps, float), stamp_ns)

    def on_enable(self, enabled: bool, stamp_ns: int) -> None:
        """Latest enable / deadman input."""
        self._enable = (bool(enabled), stamp_ns)

    def distance_to_goal_m(self) -> float:
        """Planar distance from the latest odometry to the goal, or NaN without both."""
        if self._goal is None or self._odom is None:
            return float("nan")
        return float(np.linalg.norm(goal_in_body(self._odom[0], self._goal[0])))

    def tick(self, now_ns: int) -> PlannerOutput:
        """Decide the command at now_ns."""
        goal_id = self._goal[1] if self._goal is not None else ""
        distance_m = self.distance_to_goal_m()
        if self._goal is None:
            return self._stop(now_ns, PlannerState.IDLE, distance_m, SafetyReason.OK, goal_id)
        if self._reached or distance_m <= self.config.goal_tolerance_m:
            self._reached = True
            return self._stop(now_ns, PlannerState.REACHED, distance_m, SafetyReason.OK, goal_id)
        inputs = SafetyInputs(
            now_ns=now_ns,
            depth_stamp_ns=self._depth[1] if self._depth else None,
            odom_stamp_ns=self._odom[3] if self._odom else None,
            goal_stamp_ns=self._goal[2],
            enabled=self._enable[0] if self._enable else False,
            enable_stamp_ns=self._enable[1] if self._enable else None,
            depth_m=self._depth[0] if self._depth else None,
        )
        # Judge the inputs first, so the network only ever runs (and remembers) fresh inputs.
        gate = input_reason(self.config.safety, inputs)
        if gate is not SafetyReason.OK:
            self.recovery.reset()
            return self._stop(now_ns, _STATE_OF_REASON[gate], distance_m, gate, goal_id)
        T_odom_body, lin_vel, ang_vel, _ = self._odom
        if self.route.enabled and not self._route_started:
            self.route.reset(T_odom_body[:2, 3], self._goal[0][:2])
            self._route_started = True
        self._map_new_frame(T_odom_body)
        inputs = replace(inputs, remembered_xy_m=self._remembered_obstacles(T_odom_body, lin_vel, now_ns))
        heading_odom = self._heading(T_odom_body, now_ns)
        proposal = self._recovery_command(inputs, T_odom_body, heading_odom, now_ns)
        if proposal is None:
            state = planner_state(T_odom_body, lin_vel, ang_vel, np.asarray(self._safety.last_command), heading_odom)
            proposal = self.source.step(self._depth[0], state)
        result = apply_safety(self.config.safety, inputs, proposal, self._safety)
        self._safety = result.state
        return PlannerOutput(result.command, _STATE_OF_REASON[result.reason], distance_m, result.reason, goal_id)

    def _heading(self, T_odom_body: np.ndarray, now_ns: int) -> np.ndarray:
        """Where the policy heads (odom frame): the route's waypoint, or the goal without a route."""
        goal = self._goal[0]
        if not self.route.enabled:
            return goal
        return np.array([*self.route.waypoint(T_odom_body[:2, 3], now_ns), goal[2]])

    def _recovery_command(self, inputs: SafetyInputs, T_odom_body: np.ndarray, heading_odom: np.ndarray,
                          now_ns: int) -> tuple[float, float, float] | None:
        """The recovery's command while it runs, else None; the policy's memory is reset when a
        recovery ends, so it does not carry the stuck view into the new one. The spin turns
        toward the policy's heading."""
        goal_body = goal_in_body(T_odom_body, heading_odom)[:2]
        self.recovery.update(T_odom_body[:2, 3], yaw_of(T_odom_body[:3, :3]), goal_body, now_ns)
        if not self.recovery.active:
            return None
        clear_m = min(corridor_clearance_m(self.config.safety, inputs.depth_m, 0.0, inputs.remembered_xy_m),
                      points_clearance_m(self.config.safety, inputs.remembered_xy_m, 0.0))
        command = self.recovery.command(clear_m, goal_body, now_ns)
        if command is None:
            self.source.reset()
        return command

    def _map_new_frame(self, T_odom_body: np.ndarray) -> None:
        """Obstacle points of a depth frame not mapped before into the memory and the route."""
        safety = self.config.safety
        depth_m, stamp_ns = self._depth
        if stamp_ns == self._remembered_stamp_ns or (safety.memory.duration_s <= 0.0 and not self.route.enabled):
            return
        if safety.memory.duration_s > 0.0:
            self._memory.add(obstacle_points(safety.mount, safety.memory, depth_m), T_odom_body, stamp_ns)
        if self.route.enabled:
            self.route.add(obstacle_points(safety.mount, safety.memory, depth_m, safety.sensor_min_depth_m),
                           T_odom_body)
        self._remembered_stamp_ns = stamp_ns

    def _remembered_obstacles(self, T_odom_body: np.ndarray, lin_vel_body_mps: np.ndarray,
                              now_ns: int) -> np.ndarray:
        """Obstacle points of recent depth frames and of stalls, in the current body frame; a stall
        goes on the route's map too."""
        safety = self.config.safety
        memory = safety.memory
        if memory.duration_s <= 0.0:
            return np.zeros((0, 2))
        pushed = np.asarray(self._safety.last_command[:2])
        pushing = np.linalg.norm(pushed) >= memory.stall_command_mps
        stalled = pushing and np.linalg.norm(lin_vel_body_mps[:2]) < memory.stall_speed_mps
        self._stalled_ticks = self._stalled_ticks + 1 if stalled else 0
        if 0 < memory.stall_ticks <= self._stalled_ticks:
            bump = pushed / np.linalg.norm(pushed) * 0.9 * safety.stop_distance_m
            self._memory.add(bump[None, :], T_odom_body, now_ns)
            if self.route.enabled:
                self.route.add(bump[None, :], T_odom_body)
        return self._memory.points(T_odom_body, now_ns)

    def _stop(self, now_ns: int, state: PlannerState, distance_m: float, reason: SafetyReason,
              goal_id: str) -> PlannerOutput:
        self._safety = SafetyState((0.0, 0.0, 0.0), now_ns)
        return PlannerOutput((0.0, 0.0, 0.0), state, distance_m, reason, goal_id)
