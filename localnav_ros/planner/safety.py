"""The safety layer between the planner network and the robot, outside any learned part.

Checks in order, first failure wins: the enable (deadman) input, stale depth, odometry and
goal, then an obstacle closer than the stop distance in the swept corridor of the commanded
motion, in the current depth image or among the remembered points (obstacles that left the
view or were bumped into, see obstacle_memory); what passes is clipped to the platform's
velocity limits and rate-limited by its acceleration limits. Stops are immediate (never
rate-limited): a stale sensor must stop the robot now. An obstacle stops translation only, so
the planner can still turn away, unless a direction a little to the side is clear: then the
translation is turned there (deflected), so the base slides past a corner instead of freezing
in front of it. Time is passed in (nanoseconds on the caller's clock); nothing here reads a
clock. An input stamped after now (the clock stepped back) is stale like an old one: its age is
unknown, so it cannot vouch for the present.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np

from localnav_ros.checks import check_range
from localnav_ros.planner.errors import PlannerError
from localnav_ros.planner.obstacle_memory import CameraMount, MemoryConfig
from localnav_ros.platform.limits import QUADRUPED_LIMITS, PlatformLimits

_in_range = partial(check_range, error=PlannerError)


class SafetyReason(enum.Enum):
    """Why the safety layer let a command through or changed it."""

    OK = "ok"
    DISABLED = "disabled"
    STALE_DEPTH = "stale_depth"
    STALE_ODOM = "stale_odom"
    STALE_GOAL = "stale_goal"
    OBSTACLE = "obstacle"
    DEFLECTED = "deflected"
    UNSEEN_DIRECTION = "unseen_direction"


@dataclass(frozen=True)
class SafetyConfig:
    """Tunables of the safety layer; built from ROS parameters in the node.

    The enable input is a deadman (hold to move): with require_enable, motion stops at the first
    tick after the last enable message is older than enable_timeout_s, so an operator who lets
    go or a link that drops stops the robot. enable_latching makes it a switch instead (the
    last value holds for ever), an explicit opt-in for a bench or a simulator. goal_timeout_s is
    generous because a goal is published once per navigator decision; the navigator re-sends it
    to keep it alive.
    camera_height_m and camera_pitch_down_rad place the camera above the floor, so the obstacle
    memory can tell floor from obstacle; memory.duration_s 0 turns the memory off.
    """

    limits: PlatformLimits = QUADRUPED_LIMITS
    stop_distance_m: float = 0.4
    robot_half_width_m: float = 0.2
    camera_forward_offset_m: float = 0.0
    camera_height_m: float = 0.6
    camera_pitch_down_rad: float = 0.0
    horizontal_fov_rad: float = math.radians(100.0)
    memory: MemoryConfig = field(default_factory=MemoryConfig)
    # A blocked translation is turned by up to this much (in deflection_step_rad steps, toward
    # the side the command turns to first) to the nearest clear direction in view, its speed
    # scaled by the cosine of the turn; 0 stops instead.
    max_deflection_rad: float = math.radians(25.0)
    deflection_step_rad: float = math.radians(5.0)
    # The depth camera's minimum range (the ZED wrapper's depth.min_depth): closer, it reports -inf.
    sensor_min_depth_m: float = 0.3
    depth_timeout_s: float = 0.5
    odom_timeout_s: float = 0.5
    goal_timeout_s: float = 60.0
    require_enable: bool = True
    enable_timeout_s: float = 0.5
    enable_latching: bool = False
    nominal_period_s: float = 0.2
    max_rate_limit_dt_s: float = 0.5

    def __post_init__(self) -> None:
        """Refuse values the layer cannot keep the robot safe with (a negative stop distance, a
        timeout in ms), naming the ROS parameter; angles are checked in the degrees it takes."""
        _in_range("stop_distance_m", self.stop_distance_m, 0.0, 2.0, "m", low_open=True)
        _in_range("robot_half_width_m", self.robot_half_width_m, 0.0, 1.5, "m", low_open=True)
        _in_range("camera_forward_offset_m", self.camera_forward_offset_m, -1.0, 1.0, "m")
        _in_range("camera_height_m", self.camera_height_m, 0.0, 2.0, "m", low_open=True)
        _in_range("camera_pitch_down_deg", math.degrees(self.camera_pitch_down_rad), -90.0, 90.0, "deg")
        _in_range("horizontal_fov_deg", math.degrees(self.horizontal_fov_rad), 0.0, 180.0, "deg",
                  low_open=True, high_open=True)
        _in_range("max_deflection_deg", math.degrees(self.max_deflection_rad), 0.0, 90.0, "deg")
        _in_range("deflection_step_rad", self.deflection_step_rad, 0.0, math.pi / 4, "rad", low_open=True)
        _in_range("sensor_min_depth_m", self.sensor_min_depth_m, 0.0, 5.0, "m")
        _in_range("depth_timeout_s", self.depth_timeout_s, 0.0, 2.0, "s", low_open=True)
        _in_range("odom_timeout_s", self.odom_timeout_s, 0.0, 2.0, "s", low_open=True)
        _in_range("goal_timeout_s", self.goal_timeout_s, 0.0, 3600.0, "s", low_open=True)
        _in_range("enable_timeout_s", self.enable_timeout_s, 0.0, 2.0, "s", low_open=True,
                  hint="for an enable that latches, set enable_latching: true")
        _in_range("nominal_period_s", self.nominal_period_s, 0.0, 1.0, "s", low_open=True)
        _in_range("max_rate_limit_dt_s", self.max_rate_limit_dt_s, 0.0, 60.0, "s", low_open=True)

    @property
    def mount(self) -> CameraMount:
        """The camera's place on the base, for the obstacle memory."""
        return CameraMount(self.camera_forward_offset_m, self.camera_height_m, self.camera_pitch_down_rad,
                           self.horizontal_fov_rad)


@dataclass(frozen=True)
class SafetyInputs:
    """What the layer judges at one tick; stamps in nanoseconds on the caller's clock (None: never)."""

    now_ns: int
    depth_stamp_ns: int | None
    odom_stamp_ns: int | None
    goal_stamp_ns: int | None
    enabled: bool
    enable_stamp_ns: int | None
    depth_m: np.ndarray | None
    remembered_xy_m: np.ndarray | None = None  # (N, 2) body-frame obstacle points no longer in view


@dataclass(frozen=True)
class SafetyState:
    """The last command let through and when, for the acceleration limits."""

    last_command: tuple[float, float, float] = (0.0, 0.0, 0.0)
    last_stamp_ns: int | None = None


@dataclass(frozen=True)
class SafetyResult:
    """A command (vx m/s, vy m/s, wz rad/s) fit to send, why, and the state for the next tick."""

    command: tuple[float, float, float]
    reason: SafetyReason
    state: SafetyState


RAY_TOLERANCE_M = 0.1  # two cells of the obstacle memory's thinning grid


def _stale(now_ns: int, stamp_ns: int | None, timeout_s: float) -> bool:
    """Never received, older than timeout_s, or stamped after now (the clock stepped back)."""
    return stamp_ns is None or not 0 <= now_ns - stamp_ns <= timeout_s * 1e9


def _enabled(config: SafetyConfig, inputs: SafetyInputs) -> bool:
    """Whether the deadman allows motion: not required, or true and held (refreshed within
    enable_timeout_s) unless it latches."""
    if not config.require_enable:
        return True
    return inputs.enabled and (config.enable_latching
                               or not _stale(inputs.now_ns, inputs.enable_stamp_ns, config.enable_timeout_s))


def _nearest_in_corridor(config: SafetyConfig, forward: np.ndarray, left: np.ndarray, direction_rad: float,
                         valid: np.ndarray | bool = True) -> float:
    """Distance along direction_rad to the nearest valid body-frame point (forward, left) in the
    robot-wide corridor ahead, or +inf when none is there."""
    along = forward * math.cos(direction_rad) + left * math.sin(direction_rad)
    across = np.abs(-forward * math.sin(direction_rad) + left * math.cos(direction_rad))
    hit = valid & (along > 0.0) & (across < config.robot_half_width_m)
    return float(along[hit].min()) if hit.any() else math.inf


def corridor_clearance_m(config: SafetyConfig, depth_m: np.ndarray, direction_rad: float,
                         remembered_xy_m: np.ndarray | None = None) -> float:
    """Distance along direction_rad (body frame, left positive) to the nearest depth point in the
    robot-wide corridor, or +inf when nothing is there.

    -inf depth says only that something is closer than the sensor's minimum range
    (sensor_min_depth_m) along the pixel's ray, so it counts as 1 mm from the camera, unless a
    remembered obstacle point (body frame, N x 2) lies on that column's ray within the range.
    The camera saw that obstacle farther away a moment ago; its remembered place stands in for
    the pixel (points_clearance_m checks it), so a base passing beside a door jamb is not
    stopped by the jamb's -inf pixels at the edge of the view.
    """
    depth = np.asarray(depth_m, dtype=np.float32)
    if depth.ndim != 2:
        raise PlannerError(f"depth for the safety check has shape {depth.shape}; pass (H, W) metres")
    width = depth.shape[1]
    focal_px = (width / 2.0) / math.tan(config.horizontal_fov_rad / 2.0)
    left_per_m = ((width - 1) / 2.0 - np.arange(width)) / focal_px  # y_left / z for each column
    too_close = np.isneginf(depth)
    if too_close.any() and remembered_xy_m is not None and len(remembered_xy_m):
        too_close &= ~_remembered_on_ray(config, np.asarray(remembered_xy_m, float), left_per_m)[None, :]
    z = np.where(too_close, np.float32(1e-3), depth)
    valid = np.isfinite(z)
    z = np.where(valid, z, np.float32(0.0))
    forward = z + config.camera_forward_offset_m
    return _nearest_in_corridor(config, forward, z * left_per_m[None, :], direction_rad, valid)


def _remembered_on_ray(config: SafetyConfig, points_xy_m: np.ndarray, left_per_m: np.ndarray) -> np.ndarray:
    """Per image column: a remembered point lies within RAY_TOLERANCE_M of the column's ray, no
    farther ahead of the camera than the sensor's minimum range (plus the tolerance)."""
    ahead = points_xy_m[:, 0] - config.camera_forward_offset_m
    near = (ahead > 0.0) & (ahead <= config.sensor_min_depth_m + RAY_TOLERANCE_M)
    off_ray = np.abs(points_xy_m[near, 1][None, :] - ahead[near][None, :] * left_per_m[:, None])
    return (off_ray <= RAY_TOLERANCE_M).any(axis=1)


def points_clearance_m(config: SafetyConfig, points_xy_m: np.ndarray, direction_rad: float) -> float:
    """Distance along direction_rad to the nearest body-frame point (N, 2) in the robot-wide
    corridor, or +inf when none is there."""
    return _nearest_in_corridor(config, points_xy_m[:, 0], points_xy_m[:, 1], direction_rad)


def _deflected(config: SafetyConfig, inputs: SafetyInputs, command: np.ndarray) -> np.ndarray | None:
    """The blocked command with its translation turned to the nearest clear direction, or None.

    Candidates are screened on the remembered points (which hold the current frame's
    obstacles) and the first that passes is confirmed by the full check, so a deflection costs
    about one more full check of the depth image.
    """
    speed = math.hypot(command[0], command[1])
    direction = math.atan2(command[1], command[0])
    lim = config.limits
    points = inputs.remembered_xy_m if inputs.remembered_xy_m is not None else np.zeros((0, 2))
    first = 1.0 if command[2] >= 0.0 else -1.0
    for k in range(1, int(config.max_deflection_rad / config.deflection_step_rad + 1e-9) + 1):
        for side in (first, -first):
            turn = side * k * config.deflection_step_rad
            angle = direction + turn
            candidate = np.array([speed * math.cos(turn) * math.cos(angle), speed * math.cos(turn) * math.sin(angle),
                                  command[2]])
            candidate[0] = np.clip(candidate[0], -lim.max_backward_mps, lim.max_forward_mps)
            candidate[1] = np.clip(candidate[1], -lim.max_lateral_mps, lim.max_lateral_mps)
            screened = abs(angle) <= config.horizontal_fov_rad / 2.0 and (
                not len(points) or points_clearance_m(config, points, angle) >= config.stop_distance_m)
            if screened and _obstacle_reason(config, inputs, candidate) is SafetyReason.OK:
                return candidate
    return None


def _obstacle_reason(config: SafetyConfig, inputs: SafetyInputs, command: np.ndarray) -> SafetyReason:
    speed = math.hypot(command[0], command[1])
    if speed < 1e-3:
        return SafetyReason.OK
    direction = math.atan2(command[1], command[0])
    if abs(direction) > config.horizontal_fov_rad / 2.0:
        return SafetyReason.UNSEEN_DIRECTION
    clearance_m = math.inf
    if inputs.depth_m is not None:
        clearance_m = corridor_clearance_m(config, inputs.depth_m, direction, inputs.remembered_xy_m)
    if inputs.remembered_xy_m is not None and len(inputs.remembered_xy_m):
        clearance_m = min(clearance_m, points_clearance_m(config, inputs.remembered_xy_m, direction))
    return SafetyReason.OBSTACLE if clearance_m < config.stop_distance_m else SafetyReason.OK


def input_reason(config: SafetyConfig, inputs: SafetyInputs) -> SafetyReason:
    """Whether the inputs allow motion at all: the enable input first, then staleness."""
    now = inputs.now_ns
    for reason, bad in (
        (SafetyReason.DISABLED, not _enabled(config, inputs)),
        (SafetyReason.STALE_DEPTH, _stale(now, inputs.depth_stamp_ns, config.depth_timeout_s)),
        (SafetyReason.STALE_ODOM, _stale(now, inputs.odom_stamp_ns, config.odom_timeout_s)),
        (SafetyReason.STALE_GOAL, _stale(now, inputs.goal_stamp_ns, config.goal_timeout_s)),
    ):
        if bad:
            return reason
    return SafetyReason.OK


def apply_safety(config: SafetyConfig, inputs: SafetyInputs, command: np.ndarray | tuple[float, float, float],
                 state: SafetyState) -> SafetyResult:
    """Command fit to send for a proposed (vx, vy, wz); pure, deterministic."""
    proposed = np.asarray(command, dtype=float)
    if proposed.shape != (3,) or not np.all(np.isfinite(proposed)):
        raise PlannerError(f"proposed command {proposed!r} must be 3 finite values (vx, vy, wz)")
    now = inputs.now_ns
    reason = input_reason(config, inputs)
    if reason is not SafetyReason.OK:
        return SafetyResult((0.0, 0.0, 0.0), reason, SafetyState((0.0, 0.0, 0.0), now))
    lim = config.limits
    target = np.array([np.clip(proposed[0], -lim.max_backward_mps, lim.max_forward_mps),
                       np.clip(proposed[1], -lim.max_lateral_mps, lim.max_lateral_mps),
                       np.clip(proposed[2], -lim.max_yaw_rps, lim.max_yaw_rps)])
    reason = _obstacle_reason(config, inputs, target)
    if reason is SafetyReason.OBSTACLE and config.max_deflection_rad > 0.0:
        deflected = _deflected(config, inputs, target)
        if deflected is not None:
            target, reason = deflected, SafetyReason.DEFLECTED
    if reason not in (SafetyReason.OK, SafetyReason.DEFLECTED):
        target[:2] = 0.0
    previous = np.asarray(state.last_command, dtype=float)
    if state.last_stamp_ns is None:
        dt_s = config.nominal_period_s
    else:
        dt_s = min(max(now - state.last_stamp_ns, 0) / 1e9, config.max_rate_limit_dt_s)
    step = np.array([lim.max_linear_accel_mps2, lim.max_linear_accel_mps2, lim.max_yaw_accel_rps2]) * dt_s
    out = previous + np.clip(target - previous, -step, step)
    if reason not in (SafetyReason.OK, SafetyReason.DEFLECTED):
        out[:2] = 0.0
    result = (float(out[0]), float(out[1]), float(out[2]))
    return SafetyResult(result, reason, replace(state, last_command=result, last_stamp_ns=now))
