"""The A2-W bridge's SportRequest value as a unitree_api/msg/Request message."""

from __future__ import annotations

from typing import Any

from localnav_ros.msgs import make
from localnav_ros.platform.a2w_bridge import SportRequest

__all__ = ["to_request_msg"]


def to_request_msg(request: SportRequest) -> Any:
    """The unitree_api/msg/Request message of a request (lease, policy and binary left default)."""
    identity = make("unitree_api/msg/RequestIdentity", id=request.request_id, api_id=request.api_id)
    header = make("unitree_api/msg/RequestHeader", identity=identity)
    return make("unitree_api/msg/Request", header=header, parameter=request.parameter)
