"""Velocity commands to Unitree sport-mode requests (the A2-W has no Twist interface).

The robot takes `unitree_api/msg/Request` on `/api/sport/request`: Move (api_id 1008, parameter
JSON {"x": vx, "y": vy, "z": wz}) must be re-sent at a steady rate or the robot coasts on the
last one; StopMove (1003) halts it. Like the community A2 bridges, a command older than 500 ms
is dropped and answered by one StopMove, so a dead planner or a cut link stops the robot.
Receive times (the bridge's own clock) decide age, not header stamps, so clock offsets between
machines cannot keep a stale command alive; a negative age (the clock stepped back) counts as
stale, since the command's real age is then unknown. A command with a NaN or inf is answered by
StopMove too: a planner that produced one is broken, and no value substituted for it is safe.
Shutdown sends exactly one StopMove and nothing after it. No mode sequencing (stand-up) happens
here.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace

import numpy as np

from localnav_ros.checks import check_range
from localnav_ros.platform.errors import PlatformError
from localnav_ros.platform.limits import QUADRUPED_LIMITS, PlatformLimits

MOVE_API_ID = 1008
STOP_MOVE_API_ID = 1003


@dataclass(frozen=True)
class BridgeConfig:
    """Send rate, command timeout and speed clamps of the bridge."""

    rate_hz: float = 20.0
    command_timeout_s: float = 0.5
    limits: PlatformLimits = QUADRUPED_LIMITS

    def __post_init__(self) -> None:
        """Refuse a rate or timeout that would flood the sport service or keep a dead planner's
        last command driving the robot for seconds."""
        check_range("rate_hz", self.rate_hz, 0.0, 100.0, "Hz", low_open=True, error=PlatformError)
        check_range("command_timeout_s", self.command_timeout_s, 0.0, 1.0, "s", low_open=True, error=PlatformError)


@dataclass(frozen=True)
class SportRequest:
    """One sport-mode request: api id, JSON parameter, and its request id."""

    api_id: int
    parameter: str
    request_id: int


@dataclass(frozen=True)
class BridgeState:
    """Latest command (vx, vy, wz), when it arrived (ns), whether the robot was told to stop, and
    whether the bridge has shut down (its final StopMove sent)."""

    command: tuple[float, float, float] = (0.0, 0.0, 0.0)
    received_ns: int | None = None
    stopped: bool = True
    next_request_id: int = 1
    shut_down: bool = False


def clamp_command(limits: PlatformLimits, command: tuple[float, float, float]) -> tuple[float, float, float]:
    """A finite command clipped to the platform's speeds (bridge_tick stops on any other)."""
    vx, vy, wz = command
    return (float(np.clip(vx, -limits.max_backward_mps, limits.max_forward_mps)),
            float(np.clip(vy, -limits.max_lateral_mps, limits.max_lateral_mps)),
            float(np.clip(wz, -limits.max_yaw_rps, limits.max_yaw_rps)))


def on_command(state: BridgeState, command: tuple[float, float, float], now_ns: int) -> BridgeState:
    """State after a /cmd_vel message arrives at now_ns."""
    return replace(state, command=tuple(float(v) for v in command), received_ns=now_ns)


def _request(state: BridgeState, api_id: int, parameter: str) -> tuple[SportRequest, BridgeState]:
    request = SportRequest(api_id, parameter, state.next_request_id)
    return request, replace(state, next_request_id=state.next_request_id + 1,
                            stopped=api_id == STOP_MOVE_API_ID)


def _usable(config: BridgeConfig, state: BridgeState, now_ns: int) -> bool:
    """Whether the latest command may move the robot: it arrived between 0 and command_timeout_s
    ago and is finite. A receive time in the future means the clock stepped back: stale."""
    if state.received_ns is None or not all(math.isfinite(v) for v in state.command):
        return False
    return 0 <= now_ns - state.received_ns <= config.command_timeout_s * 1e9


def bridge_tick(config: BridgeConfig, state: BridgeState, now_ns: int) -> tuple[SportRequest | None, BridgeState]:
    """The request to send at this tick of the fixed-rate timer (None: nothing to send).

    Move while the latest command is fresh and finite; one StopMove when it goes stale or is not
    finite; then silence until a new command arrives. Nothing after shutdown, so the final
    StopMove stays the last request.
    """
    if state.shut_down:
        return None, state
    if _usable(config, state, now_ns):
        vx, vy, wz = clamp_command(config.limits, state.command)
        parameter = json.dumps({"x": round(vx, 4), "y": round(vy, 4), "z": round(wz, 4)})
        return _request(state, MOVE_API_ID, parameter)
    if not state.stopped:
        return _request(state, STOP_MOVE_API_ID, "")
    return None, state


def shutdown_request(state: BridgeState) -> tuple[SportRequest | None, BridgeState]:
    """The StopMove to send when the bridge shuts down, whatever the state; None when it was sent
    already, so a bridge shut down twice (an exception path, then rclpy's shutdown) stops once."""
    if state.shut_down:
        return None, state
    request, state = _request(state, STOP_MOVE_API_ID, "")
    return request, replace(state, shut_down=True)
