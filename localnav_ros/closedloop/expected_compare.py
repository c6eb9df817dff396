"""A replay's outputs against its expected file: a readable list of differences, within tolerances.

Texts (prompts, decisions, operator instructions) and the sequence of requests must match exactly:
a replay is deterministic, so any change there is a change of behaviour. Counts and positions get
tolerances, so a float that moves on another CPU or library build does not fail the suite while a
lost object class, a vanished room or a goal a metre off does.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from localnav_ros.closedloop.expected import Outputs, SceneGraphSample

__all__ = ["Tolerances", "compare"]


@dataclass(frozen=True)
class Tolerances:
    """How far a replay may drift from its expected file before it counts as a difference.

    Attributes:
        objects_per_label: absolute difference in one label's object count.
        rooms: absolute difference in the room count.
        frontiers_abs: absolute difference in the frontier count always allowed.
        frontiers_rel: larger differences allowed as a fraction of the expected frontier count.
        time_s: difference of a message's bag time, in seconds.
        position_m: difference of a goal coordinate, in metres.
        yaw_rad: difference of a goal heading, in radians.
        velocity: difference of a /cmd_vel mean or maximum, in m/s or rad/s.
    """

    objects_per_label: int = 1
    rooms: int = 1
    frontiers_abs: int = 2
    frontiers_rel: float = 0.25
    time_s: float = 0.5
    position_m: float = 0.1
    yaw_rad: float = 0.1
    velocity: float = 0.05


def _first_line_difference(expected: list[str], actual: list[str]) -> str:
    for number, (want, got) in enumerate(zip(expected, actual), start=1):
        if want != got:
            return f"line {number}: expected {want!r}, got {got!r}"
    return f"{len(expected)} lines expected, got {len(actual)}"


def _scene_graph(where: str, want: SceneGraphSample, got: SceneGraphSample, tol: Tolerances) -> list[str]:
    out = []
    if abs(want["t_s"] - got["t_s"]) > tol.time_s:
        out.append(f"{where}: sampled at {got['t_s']} s, expected {want['t_s']} s")
    for label in sorted(set(want["objects"]) | set(got["objects"])):
        n_want, n_got = want["objects"].get(label, 0), got["objects"].get(label, 0)
        if abs(n_want - n_got) > tol.objects_per_label:
            out.append(f"{where}: {n_got} {label} objects, expected {n_want} +-{tol.objects_per_label}")
    if abs(want["rooms"] - got["rooms"]) > tol.rooms:
        out.append(f"{where}: {got['rooms']} rooms, expected {want['rooms']} +-{tol.rooms}")
    allowed = max(tol.frontiers_abs, tol.frontiers_rel * want["frontiers"])
    if abs(want["frontiers"] - got["frontiers"]) > allowed:
        out.append(f"{where}: {got['frontiers']} frontiers, expected {want['frontiers']} +-{allowed:g}")
    return out


def _record(where: str, want: dict[str, Any], got: dict[str, Any], tol: Tolerances) -> list[str]:
    """Field by field: lists of lines and other values exactly, times and poses within tolerance."""
    limits = {"t_s": tol.time_s, "x": tol.position_m, "y": tol.position_m, "z": tol.position_m, "yaw": tol.yaw_rad}
    out = []
    for key, value in want.items():
        other = got.get(key)
        if key in limits:
            if other is None or abs(value - other) > limits[key]:
                out.append(f"{where}: {key} {other}, expected {value} +-{limits[key]:g}")
        elif isinstance(value, list) and value and isinstance(value[0], str):
            if other != value:
                out.append(f"{where}: {key} differs at {_first_line_difference(value, other or [])}")
        elif other != value:
            out.append(f"{where}: {key} {other!r}, expected {value!r}")
    return out


def _sequence(name: str, want: list[Any], got: list[Any], tol: Tolerances, key: str | None) -> list[str]:
    out = []
    if len(want) != len(got):
        out.append(f"{name}: {len(got)} recorded, expected {len(want)}")
    for index, (w, g) in enumerate(zip(want, got)):
        where = f"{name}[{index}]" + (f" ({w[key]})" if key else f" (t={w['t_s']} s)")
        out += _scene_graph(where, w, g, tol) if name == "scene_graphs" else _record(where, w, g, tol)
    return out


def compare(expected: Outputs, actual: Outputs, tolerances: Tolerances | None = None) -> list[str]:
    """Every difference between two digests that exceeds its tolerance, as one readable line each."""
    tol = tolerances or Tolerances()
    out = _sequence("scene_graphs", expected["scene_graphs"], actual["scene_graphs"], tol, None)
    out += _sequence("prompts", expected["prompts"], actual["prompts"], tol, "request_id")
    out += _sequence("decisions", expected["decisions"], actual["decisions"], tol, "request_id")
    out += _sequence("point_goals", expected["point_goals"], actual["point_goals"], tol, None)
    out += _sequence("pose_commands", expected["pose_commands"], actual["pose_commands"], tol, None)
    want, got = expected["cmd_vel"], actual["cmd_vel"]
    if want["count"] != got["count"]:
        out.append(f"cmd_vel: {got['count']} commands, expected {want['count']}")
    for key in ("mean_speed_mps", "max_speed_mps", "mean_abs_wz_radps", "max_abs_wz_radps"):
        if abs(want[key] - got[key]) > tol.velocity:
            out.append(f"cmd_vel: {key} {got[key]}, expected {want[key]} +-{tol.velocity:g}")
    if abs(expected["duration_s"] - actual["duration_s"]) > tol.time_s:
        out.append(f"duration_s: {actual['duration_s']}, expected {expected['duration_s']}")
    return out
