"""Velocity and acceleration limits of the platforms the graph drives.

The planner clamps its commands to them and the A2-W bridge clamps again before the robot, so
both read the same numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

from localnav_ros.checks import check_range
from localnav_ros.platform.errors import PlatformError


@dataclass(frozen=True)
class PlatformLimits:
    """Velocity (m/s, rad/s) and acceleration (m/s^2, rad/s^2) limits of one platform."""

    max_forward_mps: float
    max_backward_mps: float
    max_lateral_mps: float
    max_yaw_rps: float
    max_linear_accel_mps2: float
    max_yaw_accel_rps2: float

    def __post_init__(self) -> None:
        """Refuse limits no legged or carried platform has: negative, NaN, or a unit slip (deg/s
        for rad/s) that would let the clamps pass anything."""
        check_range("max_forward_mps", self.max_forward_mps, 0.0, 5.0, "m/s", low_open=True, error=PlatformError)
        check_range("max_backward_mps", self.max_backward_mps, 0.0, 5.0, "m/s", error=PlatformError)  # 0: never backwards
        check_range("max_lateral_mps", self.max_lateral_mps, 0.0, 5.0, "m/s", error=PlatformError)
        check_range("max_yaw_rps", self.max_yaw_rps, 0.0, 5.0, "rad/s", low_open=True, error=PlatformError)
        check_range("max_linear_accel_mps2", self.max_linear_accel_mps2, 0.0, 20.0, "m/s^2", low_open=True, error=PlatformError)
        check_range("max_yaw_accel_rps2", self.max_yaw_accel_rps2, 0.0, 30.0, "rad/s^2", low_open=True, error=PlatformError)


# Unitree A2-W in sport mode: the policy's own output range (1.5, 1.0, 1.0), slower backwards
# because the depth camera cannot see behind.
QUADRUPED_LIMITS = PlatformLimits(1.5, 0.3, 1.0, 1.0, 2.0, 3.0)
# A person carrying the sensor follows the command: walking pace, little sidestepping.
HANDHELD_LIMITS = PlatformLimits(1.0, 0.0, 0.3, 0.8, 1.0, 2.0)
PLATFORM_LIMITS = {"quadruped": QUADRUPED_LIMITS, "handheld": HANDHELD_LIMITS}
