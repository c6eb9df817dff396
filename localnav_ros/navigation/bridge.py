"""Velocity commands to Unitree sport-mode requests (the A2-W has no Twist interface).

The robot takes `unitree_api/msg/Request` on `/api/sport/request`: Move (api_id 1008, parameter
JSON {"x": vx, "y": vy, "z": wz}) must be re-sent at a steady rate or the robot coasts on the
last one; StopMove (1003) halts it. Like the community A2 bridges, a command older than 500 ms
is dropped and answered by one StopMove, so a dead planner or a cut link stops the robot.
Receive times (the bridge's own clock) decide age, not header stamps, so clock offsets between
machines cannot keep a stale command alive. No mode sequencing (stand-up) happens here.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from localnav_ros.msgs import make
from localnav_ros.navigation.safety import QUADRUPED_LIMITS, PlatformLimits

MOVE_API_ID = 1008
STOP_MOVE_API_ID = 1003


@dataclass(frozen=True)
class BridgeConfig:
    """Send rate, command timeout and speed clamps of the bridge."""

    rate_hz: float = 20.0
    command_timeout_s: float = 0.5
    limits: PlatformLimits = QUADRUPED_LIMITS


@dataclass(frozen=True)
class SportRequest:
    """One sport-mode request: api id, JSON parameter, and its request id."""

    api_id: int
    parameter: str
    request_id: int


@dataclass(frozen=True)
class BridgeState:
    """Latest command (vx, vy, wz), when it arrived (ns), whether the robot was told to stop."""

    command: tuple[float, float, float] = (0.0, 0.0, 0.0)
    received_ns: int | None = None
    stopped: bool = True
    next_request_id: int = 1


def clamp_command(limits: PlatformLimits, command: tuple[float, float, float]) -> tuple[float, float, float]:
    """Command clipped to the platform's speeds; non-finite values become 0."""
    vx, vy, wz = (float(v) if np.isfinite(v) else 0.0 for v in command)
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


def bridge_tick(config: BridgeConfig, state: BridgeState, now_ns: int) -> tuple[SportRequest | None, BridgeState]:
    """The request to send at this tick of the fixed-rate timer (None: nothing to send).

    Move while the latest command is fresh; one StopMove when it goes stale; then silence
    until a new command arrives.
    """
    fresh = state.received_ns is not None and now_ns - state.received_ns <= config.command_timeout_s * 1e9
    if fresh:
        vx, vy, wz = clamp_command(config.limits, state.command)
        parameter = json.dumps({"x": round(vx, 4), "y": round(vy, 4), "z": round(wz, 4)})
        return _request(state, MOVE_API_ID, parameter)
    if not state.stopped:
        return _request(state, STOP_MOVE_API_ID, "")
    return None, state


def shutdown_request(state: BridgeState) -> tuple[SportRequest, BridgeState]:
    """The StopMove to send when the bridge shuts down, whatever the state."""
    return _request(state, STOP_MOVE_API_ID, "")


def to_request_msg(request: SportRequest) -> Any:
    """The unitree_api/msg/Request message of a request (lease, policy and binary left default)."""
    identity = make("unitree_api/msg/RequestIdentity", id=request.request_id, api_id=request.api_id)
    header = make("unitree_api/msg/RequestHeader", identity=identity)
    return make("unitree_api/msg/Request", header=header, parameter=request.parameter)
