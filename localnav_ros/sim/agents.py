"""Agents that carry the camera: a handheld operator and an A2-W-like quadruped.

Both expose the body pose (x, y, yaw on a floor), the camera's T_map_optical for rendering, the
distance travelled and the collision count. Time is passed in (step(dt_s)); the only randomness
(the operator's gait phase and sway amplitudes) is drawn from a seed at construction.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from localnav_ros.geometry import R_BODY_OPTICAL, make_transform, wrap_angle
from localnav_ros.grid import NavGrid
from localnav_ros.sim.errors import SimError
from localnav_ros.sim.home import Home
from localnav_ros.sim.routes import plan_route, resample

XYZ = tuple[float, float, float]


@dataclass(frozen=True)
class BodyPose:
    """Where a body stands: x, y in the map frame (metres), heading yaw (radians, about +z),
    z_m the height of its feet (the floor's height, or between floors on stairs)."""

    x_m: float
    y_m: float
    yaw_rad: float
    z_m: float = 0.0

    @property
    def xy(self) -> tuple[float, float]:
        """(x, y) in metres."""
        return self.x_m, self.y_m

    def floor(self, floor_height_m: float) -> int:
        """Index of the floor the feet are nearest to."""
        return int(round(self.z_m / floor_height_m))

    def matrix(self) -> np.ndarray:
        """T_map_body: x forward, y left, z up, at the feet."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return make_transform(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), (self.x_m, self.y_m, self.z_m))


def camera_pose(
    body: BodyPose,
    height_m: float,
    *,
    forward_m: float = 0.0,
    lateral_m: float = 0.0,
    pitch_rad: float = 0.0,
    roll_rad: float = 0.0,
    yaw_offset_rad: float = 0.0,
) -> np.ndarray:
    """T_map_optical of a camera mounted on a body: offsets in the body frame, pitch positive down."""
    cy, sy = math.cos(yaw_offset_rad), math.sin(yaw_offset_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    R_z = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    R_pitch = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])  # about +y: positive tilts x down
    R_roll = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    T_body_link = make_transform(R_z @ R_pitch @ R_roll, (forward_m, lateral_m, height_m))
    return body.matrix() @ T_body_link @ make_transform(R_BODY_OPTICAL, (0.0, 0.0, 0.0))


def teleport_poses(route: Sequence[XYZ], step_m: float = 0.5, final_yaw_rad: float | None = None) -> list[BodyPose]:
    """The privileged mode's poses: every step_m metres along a route, each facing its next one."""
    pts = resample(route, step_m)
    poses = []
    for i, (x, y, z) in enumerate(pts):
        nx, ny, _ = pts[min(i + 1, len(pts) - 1)]
        if i + 1 < len(pts) and math.hypot(nx - x, ny - y) > 1e-9:
            yaw = math.atan2(ny - y, nx - x)
        else:
            yaw = final_yaw_rad if final_yaw_rad is not None else (poses[-1].yaw_rad if poses else 0.0)
        poses.append(BodyPose(x, y, yaw, z))
    return poses


@dataclass(frozen=True)
class HandheldConfig:
    """The operator: camera height, walking and turning speed, gait sway (metres, radians, Hz)."""

    camera_height_m: float = 1.5
    pitch_rad: float = 0.08
    speed_mps: float = 1.0
    turn_rate_rps: float = 1.2
    step_hz: float = 1.8
    sway_m: float = 0.02
    bob_m: float = 0.015
    yaw_sway_rad: float = 0.02


class HandheldAgent:
    """A person carrying the camera, executing walk-to / turn-to / look-around pose commands.

    walk_to plans the shortest route (across floors via stairs) and follows it at walking speed,
    turning toward the direction of travel; the camera sways and bobs with the gait while walking.
    """

    def __init__(
        self, home: Home, grids: Sequence[NavGrid], pose: BodyPose, config: HandheldConfig = HandheldConfig(), seed: int = 0
    ) -> None:
        self.home, self.grids, self.config = home, list(grids), config
        self.pose = pose
        rng = np.random.default_rng(seed)
        self._phase = float(rng.uniform(0.0, 2.0 * math.pi))
        self._sway_gain = float(rng.uniform(0.8, 1.2))
        self._gait_s = 0.0
        self._route: list[XYZ] = []
        self._target_yaw: float | None = None
        self._turn_left_rad = 0.0
        self.path_length_m = 0.0
        self.collisions = 0

    @property
    def busy(self) -> bool:
        """Whether a command is still being executed."""
        return bool(self._route) or self._target_yaw is not None or self._turn_left_rad > 0.0

    def walk_to(self, xy_m: tuple[float, float], floor: int | None = None) -> None:
        """Start walking to a point (on `floor`, default the current one); raises SimError if unreachable."""
        here = self.pose.floor(self.home.floor_height_m)
        route = plan_route(self.home, self.grids, self.pose.xy, here, [xy_m], here if floor is None else floor)
        self._route = route[1:] if len(route) > 1 else route
        self._target_yaw, self._turn_left_rad = None, 0.0

    def turn_to(self, yaw_rad: float) -> None:
        """Start turning in place to a heading."""
        self._route, self._turn_left_rad = [], 0.0
        self._target_yaw = float(yaw_rad)

    def look_around(self) -> None:
        """Start a full turn in place (counter-clockwise)."""
        self._route, self._target_yaw = [], None
        self._turn_left_rad = 2.0 * math.pi

    def stop(self) -> None:
        """Drop the current command."""
        self._route, self._target_yaw, self._turn_left_rad = [], None, 0.0

    def teleport(self, pose: BodyPose) -> None:
        """Put the operator at a pose (privileged mode), dropping any command."""
        self.stop()
        self.pose = pose

    def step(self, dt_s: float) -> None:
        """Advance the operator by dt_s seconds of the current command."""
        if dt_s < 0:
            raise SimError(f"dt_s={dt_s} is negative; time only moves forward")
        c, p = self.config, self.pose
        max_turn = c.turn_rate_rps * dt_s
        if self._turn_left_rad > 0.0:
            d = min(self._turn_left_rad, max_turn)
            self._turn_left_rad -= d
            self.pose = replace(p, yaw_rad=wrap_angle(p.yaw_rad + d))
            return
        if self._target_yaw is not None:
            err = wrap_angle(self._target_yaw - p.yaw_rad)
            d = float(np.clip(err, -max_turn, max_turn))
            self.pose = replace(p, yaw_rad=wrap_angle(p.yaw_rad + d))
            if abs(err) <= max_turn:
                self._target_yaw = None
            return
        budget = c.speed_mps * dt_s
        x, y, z, yaw = p.x_m, p.y_m, p.z_m, p.yaw_rad
        while self._route and budget > 1e-12:
            tx, ty, tz = self._route[0]
            heading = math.atan2(ty - y, tx - x) if math.hypot(tx - x, ty - y) > 1e-6 else yaw
            err = wrap_angle(heading - yaw)
            yaw = wrap_angle(yaw + float(np.clip(err, -max_turn, max_turn)))
            # Slow down while the body still faces away from the way to go.
            speed_share = max(0.2, math.cos(min(abs(err), math.pi / 2)))
            dist = math.dist((x, y, z), (tx, ty, tz))
            move = min(dist, budget * speed_share)
            if dist > 1e-9:
                f = move / dist
                x, y, z = x + f * (tx - x), y + f * (ty - y), z + f * (tz - z)
            budget -= move / speed_share
            self.path_length_m += move
            self._gait_s += move / c.speed_mps
            if move >= dist - 1e-9:
                self._route.pop(0)
        self.pose = BodyPose(x, y, yaw, z)

    def T_map_optical(self) -> np.ndarray:
        """The camera pose, with the gait's lateral sway, vertical bob and small yaw wobble."""
        c, g = self.config, self._gait_s
        w = 2.0 * math.pi * c.step_hz * g + self._phase
        k = self._sway_gain
        return camera_pose(
            self.pose,
            c.camera_height_m + k * c.bob_m * math.sin(w),
            lateral_m=k * c.sway_m * math.sin(w / 2.0),
            pitch_rad=c.pitch_rad,
            yaw_offset_rad=k * c.yaw_sway_rad * math.sin(w / 2.0 + 0.5),
        )


@dataclass(frozen=True)
class QuadrupedConfig:
    """An A2-W-like base: camera mount, velocity limits (the SRU planner's command scale) and
    acceleration limits for (vx, vy, wz) in m/s, m/s, rad/s (and per second)."""

    camera_height_m: float = 0.6
    camera_forward_m: float = 0.3
    pitch_rad: float = 0.0
    max_velocity: tuple[float, float, float] = (1.5, 1.0, 1.0)
    max_acceleration: tuple[float, float, float] = (2.0, 2.0, 3.0)


class QuadrupedAgent:
    """A holonomic base driven by body-frame velocity commands, blocked by walls and furniture.

    Each step the commanded (vx, vy, wz) is clipped to the velocity limits and approached within
    the acceleration limits; a step whose motion would leave the free cells of the floor's grid
    (obstacles inflated by the robot radius) is blocked: the base stays put, its linear velocity
    drops to zero, and the collision is counted. Turning in place is never blocked.
    """

    def __init__(
        self, grids: Sequence[NavGrid], pose: BodyPose, config: QuadrupedConfig = QuadrupedConfig(), floor_height_m: float = 3.0
    ) -> None:
        self.grids, self.config, self.floor_height_m = list(grids), config, floor_height_m
        self.pose = pose
        self.velocity = (0.0, 0.0, 0.0)
        self.path_length_m = 0.0
        self.collisions = 0

    def teleport(self, pose: BodyPose) -> None:
        """Put the base at a pose at rest (privileged mode)."""
        self.pose, self.velocity = pose, (0.0, 0.0, 0.0)

    def step(self, command: tuple[float, float, float], dt_s: float) -> bool:
        """Apply a (vx, vy, wz) body-frame command for dt_s seconds; False when the step was blocked."""
        if dt_s < 0 or not all(math.isfinite(v) for v in command):
            raise SimError(f"command {command} over dt_s={dt_s} is invalid; pass finite velocities and dt_s >= 0")
        c = self.config
        target = np.clip(np.asarray(command, float), -np.asarray(c.max_velocity), np.asarray(c.max_velocity))
        v = np.asarray(self.velocity, float)
        dv = np.clip(target - v, -np.asarray(c.max_acceleration) * dt_s, np.asarray(c.max_acceleration) * dt_s)
        v = v + dv
        p = self.pose
        yaw_mid = p.yaw_rad + 0.5 * v[2] * dt_s
        dx = (math.cos(yaw_mid) * v[0] - math.sin(yaw_mid) * v[1]) * dt_s
        dy = (math.sin(yaw_mid) * v[0] + math.cos(yaw_mid) * v[1]) * dt_s
        new_xy = (p.x_m + dx, p.y_m + dy)
        grid = self.grids[p.floor(self.floor_height_m)]
        moved = math.hypot(dx, dy) > 0.0
        # A base placed inside an inflated cell may still leave it: then only the target must be free.
        clear = grid.is_free(new_xy) and (not grid.is_free(p.xy) or grid.line_of_sight(p.xy, new_xy))
        if moved and not clear:
            self.collisions += 1
            self.velocity = (0.0, 0.0, float(v[2]))
            self.pose = replace(p, yaw_rad=wrap_angle(p.yaw_rad + v[2] * dt_s))
            return False
        self.velocity = (float(v[0]), float(v[1]), float(v[2]))
        self.path_length_m += math.hypot(dx, dy)
        self.pose = BodyPose(new_xy[0], new_xy[1], wrap_angle(p.yaw_rad + v[2] * dt_s), p.z_m)
        return True

    def T_map_optical(self) -> np.ndarray:
        """The camera pose on the base (no gait sway: the A2-W's body is stabilised)."""
        c = self.config
        return camera_pose(self.pose, c.camera_height_m, forward_m=c.camera_forward_m, pitch_rad=c.pitch_rad)
