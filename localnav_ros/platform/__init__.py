"""The platforms the graph drives: their velocity limits and the Unitree A2-W sport-API bridge."""

from localnav_ros.platform.a2w_bridge import (
    BridgeConfig,
    BridgeState,
    SportRequest,
    bridge_tick,
    on_command,
    shutdown_request,
)
from localnav_ros.platform.errors import PlatformError
from localnav_ros.platform.limits import HANDHELD_LIMITS, PLATFORM_LIMITS, QUADRUPED_LIMITS, PlatformLimits

__all__ = [
    "HANDHELD_LIMITS",
    "PLATFORM_LIMITS",
    "QUADRUPED_LIMITS",
    "BridgeConfig",
    "BridgeState",
    "PlatformError",
    "PlatformLimits",
    "SportRequest",
    "bridge_tick",
    "on_command",
    "shutdown_request",
]
