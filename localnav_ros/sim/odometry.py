"""A visual-inertial odometry model: the ZED's pose estimate with drift, small jumps and jittered stamps.

Drift is modelled the way VIO drifts: each motion increment is measured with an error (translation
noise whose variance grows with the distance moved, a scale error, yaw noise and bias), and the
estimate chains the noisy increments, so a heading error bends all later motion. Now and then the
estimate jumps a little (a loop-closure or relocalisation correction). Seeded, time passed in.

The odom frame is level, as the ZED's is with its IMU fused: it starts at the first pose and its
heading, with z against gravity, so a camera pitched down keeps its pitch in the odometry. (An odom
frame equal to the first pitched pose tilts the whole map: the floor then climbs 8 cm per metre
for the handheld rig's 0.08 rad and turns into obstacles.) Errors are yaw and translation in that
level frame; VIO holds roll and pitch against gravity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from localnav_ros.geometry import invert, make_transform, yaw_of
from localnav_ros.sim.errors import SimError


@dataclass(frozen=True)
class VioConfig:
    """Error magnitudes. Per-metre terms are standard deviations per square-root metre moved."""

    xy_noise_per_sqrt_m: float = 0.01
    z_noise_per_sqrt_m: float = 0.003
    yaw_noise_per_sqrt_m: float = 0.003
    yaw_bias_rad_per_m: float = 0.001
    scale_error: float = 0.005
    jump_rate_hz: float = 0.02
    jump_xy_m: float = 0.05
    jump_yaw_rad: float = 0.01
    stamp_jitter_ns: float = 2e6


NO_DRIFT = VioConfig(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class OdomSample:
    """One odometry output: the stamp the driver would put on it, T_odom_body, body-frame velocities."""

    stamp_ns: int
    T_odom_body: np.ndarray
    linear_velocity_mps: tuple[float, float, float]
    angular_velocity_rps: tuple[float, float, float]
    jumped: bool


def _yaw_matrix(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class VioOdometry:
    """Turns true body poses at true times into drifting odometry; the odom frame is the first pose."""

    def __init__(self, config: VioConfig = VioConfig(), seed: int = 0) -> None:
        self.config = config
        self._rng = np.random.default_rng(seed)
        self._true_prev: np.ndarray | None = None
        self._est: np.ndarray | None = None
        self._stamp_prev_ns: int | None = None
        self._true_stamp_prev_ns: int | None = None
        self.jumps = 0

    def update(self, T_map_body: np.ndarray, true_stamp_ns: int) -> OdomSample:
        """The odometry output for the body at T_map_body at true_stamp_ns (strictly increasing)."""
        if self._true_stamp_prev_ns is not None and true_stamp_ns <= self._true_stamp_prev_ns:
            raise SimError(
                f"stamp {true_stamp_ns} ns is not after the previous {self._true_stamp_prev_ns} ns; feed poses in time order"
            )
        c, rng = self.config, self._rng
        T = np.asarray(T_map_body, dtype=float)
        jumped = False
        if self._true_prev is None:
            est = np.eye(4)
            est[:3, :3] = _yaw_matrix(-yaw_of(T[:3, :3])) @ T[:3, :3]
            dt_s = 0.0
            prev_est = est
        else:
            dt_s = (true_stamp_ns - self._true_stamp_prev_ns) * 1e-9
            delta = invert(self._true_prev) @ T
            dist = float(np.linalg.norm(delta[:3, 3]))
            prev_est = self._est
            heading = _yaw_matrix(yaw_of(prev_est[:3, :3]))
            noise = np.array([*rng.normal(0.0, c.xy_noise_per_sqrt_m * math.sqrt(dist), 2),
                              rng.normal(0.0, c.z_noise_per_sqrt_m * math.sqrt(dist))])
            dyaw = c.yaw_bias_rad_per_m * dist + rng.normal(0.0, c.yaw_noise_per_sqrt_m * math.sqrt(dist))
            est = np.eye(4)
            est[:3, :3] = _yaw_matrix(dyaw) @ prev_est[:3, :3] @ delta[:3, :3]
            est[:3, 3] = prev_est[:3, 3] + prev_est[:3, :3] @ delta[:3, 3] * (1.0 + c.scale_error) + heading @ noise
            if rng.random() < 1.0 - math.exp(-c.jump_rate_hz * dt_s):
                jump = make_transform(_yaw_matrix(rng.normal(0.0, c.jump_yaw_rad)), (*rng.normal(0.0, c.jump_xy_m, 2), 0.0))
                est = jump @ est
                jumped = True
                self.jumps += 1
        stamp = int(true_stamp_ns + round(rng.normal(0.0, c.stamp_jitter_ns))) if c.stamp_jitter_ns > 0 else int(true_stamp_ns)
        if self._stamp_prev_ns is not None:
            stamp = max(stamp, self._stamp_prev_ns + 1)
        if dt_s > 0:
            rel = invert(prev_est) @ est
            lin = tuple(float(v) for v in rel[:3, 3] / dt_s)
            ang = (0.0, 0.0, float(math.atan2(rel[1, 0], rel[0, 0]) / dt_s))
        else:
            lin, ang = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        self._true_prev, self._est = T, est
        self._stamp_prev_ns, self._true_stamp_prev_ns = stamp, true_stamp_ns
        return OdomSample(stamp, est.copy(), lin, ang, jumped)
