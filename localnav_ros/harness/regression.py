"""Expected outputs of a bag replay: a readable digest of outputs.mcap, stored next to the bag.

A replay's outputs.mcap is megabytes of CDR and changes whenever any float moves, so the
regression suite keeps a digest instead (`bags/<name>/expected/<decider>.json`): scene-graph
summaries at fixed bag times, every prompt text, every decision, the point goals and pose
commands, and /cmd_vel statistics. Texts are stored as lists of lines so a changed prompt reads
as a diff; numbers are rounded so the file stays readable.

`compare` checks a new replay against it within tolerances. Texts (prompts, decisions, operator
instructions) and the sequence of requests must match exactly: a replay is deterministic, so any
change there is a change of behaviour. Counts and positions get tolerances, so a float that moves
on another CPU or library build does not fail the suite while a lost object class, a vanished
room or a goal a metre off does.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypedDict

from localnav_ros.bags import BagMessage, read_bag
from localnav_ros.geometry import quat_to_matrix, yaw_of
from localnav_ros.msgs import msg_type
from localnav_ros.paths import staged
from localnav_ros.scene_graph import from_dsg_bytes
from localnav_ros.vocab import ACTIONS, CHECK_ANSWERS

__all__ = [
    "FORMAT",
    "SCENE_GRAPH_PERIOD_S",
    "CmdVelStats",
    "Decision",
    "ExpectedError",
    "ExpectedFile",
    "Outputs",
    "PoseCommand",
    "PointGoal",
    "Prompt",
    "SceneGraphSample",
    "Setup",
    "Tolerances",
    "compare",
    "portable_differences",
    "expected_dir",
    "extract_outputs",
    "load_expected",
    "write_expected",
]

FORMAT = 1
"""Version of the expected-file layout; a file of another version must be regenerated."""

SCENE_GRAPH_PERIOD_S = 10.0
"""The scene graph is summarised every this many seconds of bag time (and at the end)."""

_COMMAND_NAMES = {value: name for name, value in vars(msg_type("localnav_msgs/msg/PoseCommand")).items()
                  if name.isupper() and isinstance(value, int)}


class ExpectedError(Exception):
    """An expected file that is missing, unreadable or of another layout; the message says how to fix it."""


class SceneGraphSample(TypedDict):
    """The latest /localnav/dsg at bag time t_s, summarised."""

    t_s: float
    objects: dict[str, int]
    rooms: int
    frontiers: int


class Prompt(TypedDict):
    """One /localnav/prompt: its text as lines, the ids it allows, and which images it carries."""

    t_s: float
    request_id: str
    text: list[str]
    valid_object_ids: list[int]
    valid_room_ids: list[int]
    image: bool
    panorama: bool


class Decision(TypedDict):
    """One /localnav/decision without its timings (wall-clock, never reproducible)."""

    t_s: float
    request_id: str
    action: str
    argument: str
    valid: bool
    invalid_reason: str
    raw_text: list[str]
    tokens: list[int]


class PointGoal(TypedDict):
    """One /localnav/point_goal: position in metres and yaw in radians, odometry frame."""

    t_s: float
    x: float
    y: float
    z: float
    yaw: float


class PoseCommand(PointGoal):
    """One /localnav/pose_command: the operator instruction and its target pose."""

    command: str
    text: str


class CmdVelStats(TypedDict):
    """/cmd_vel summed up: |v| is the planar speed sqrt(vx^2 + vy^2), |wz| the yaw rate."""

    count: int
    mean_speed_mps: float
    max_speed_mps: float
    mean_abs_wz_radps: float
    max_abs_wz_radps: float


class Outputs(TypedDict):
    """Everything the regression compares."""

    duration_s: float
    scene_graphs: list[SceneGraphSample]
    prompts: list[Prompt]
    decisions: list[Decision]
    point_goals: list[PointGoal]
    pose_commands: list[PoseCommand]
    cmd_vel: CmdVelStats


class Setup(TypedDict):
    """How the outputs were made: decider backend, nodes, parameter files (project-relative)."""

    decider: str
    nodes: list[str]
    config: list[str]


class ExpectedFile(TypedDict, total=False):
    """The stored file: layout version, setup, outputs, and for a decider whose tokens depend on
    the machine (llama.cpp) the build that made them (absent: none does)."""

    format: int
    setup: Setup
    outputs: Outputs
    build: dict[str, Any]


def expected_dir(bag: Path) -> Path:
    """Where a bag's expected files live: `<bag folder>/expected` (a single-file bag: beside it)."""
    return (bag if bag.is_dir() else bag.parent) / "expected"


def _t(log_time_ns: int, start_ns: int) -> float:
    return round((log_time_ns - start_ns) / 1e9, 3)


def _pose(t_s: float, pose: Any) -> PointGoal:
    p, q = pose.position, pose.orientation
    yaw = yaw_of(quat_to_matrix((q.x, q.y, q.z, q.w)))
    return {"t_s": t_s, "x": round(p.x, 3), "y": round(p.y, 3), "z": round(p.z, 3), "yaw": round(yaw, 3)}


def _summarise_graph(t_s: float, message: BagMessage) -> SceneGraphSample:
    graph = from_dsg_bytes(bytes(message.decode().layer_contents))
    labels = Counter(o.label for o in graph.objects.values())
    return {"t_s": t_s, "objects": dict(sorted(labels.items())), "rooms": len(graph.rooms),
            "frontiers": len(graph.frontiers)}


def _scene_graphs(messages: list[BagMessage], start_ns: int, period_s: float) -> list[SceneGraphSample]:
    """The latest graph at every period_s of bag time, and the last graph at its own time."""
    samples: list[SceneGraphSample] = []
    period_ns = int(period_s * 1e9)
    latest: BagMessage | None = None
    due_ns = start_ns + period_ns
    for message in messages:
        while message.log_time_ns > due_ns:
            if latest is not None:
                samples.append(_summarise_graph(_t(due_ns, start_ns), latest))
            due_ns += period_ns
        latest = message
    if latest is not None:
        samples.append(_summarise_graph(_t(latest.log_time_ns, start_ns), latest))
    return samples


def _cmd_vel(messages: list[BagMessage]) -> CmdVelStats:
    speeds, yaw_rates = [], []
    for message in messages:
        twist = message.decode().twist
        speeds.append(math.hypot(twist.linear.x, twist.linear.y))
        yaw_rates.append(abs(twist.angular.z))

    def mean(values: list[float]) -> float:
        return round(math.fsum(values) / len(values), 4) if values else 0.0

    return {"count": len(speeds), "mean_speed_mps": mean(speeds), "max_speed_mps": round(max(speeds, default=0.0), 4),
            "mean_abs_wz_radps": mean(yaw_rates), "max_abs_wz_radps": round(max(yaw_rates, default=0.0), 4)}


def extract_outputs(outputs_bag: Path, start_ns: int, period_s: float = SCENE_GRAPH_PERIOD_S) -> Outputs:
    """The digest of a replay's outputs bag; times are seconds since start_ns (the input bag's start)."""
    by_topic: dict[str, list[BagMessage]] = {}
    for message in read_bag(outputs_bag):
        by_topic.setdefault(message.topic, []).append(message)
    prompts: list[Prompt] = []
    for m in by_topic.get("/localnav/prompt", []):
        msg = m.decode()
        prompts.append({"t_s": _t(m.log_time_ns, start_ns), "request_id": msg.request_id,
                        "text": msg.text.split("\n"), "valid_object_ids": [int(i) for i in msg.valid_object_ids],
                        "valid_room_ids": [int(i) for i in msg.valid_room_ids],
                        "image": bool(msg.image.width), "panorama": bool(msg.panorama.width)})
    decisions: list[Decision] = []
    for m in by_topic.get("/localnav/decision", []):
        msg = m.decode()
        decisions.append({"t_s": _t(m.log_time_ns, start_ns), "request_id": msg.request_id, "action": msg.action,
                          "argument": msg.argument, "valid": bool(msg.valid), "invalid_reason": msg.invalid_reason,
                          "raw_text": msg.raw_text.split("\n"),
                          "tokens": [int(msg.prompt_tokens), int(msg.generated_tokens)]})
    commands: list[PoseCommand] = []
    for m in by_topic.get("/localnav/pose_command", []):
        msg = m.decode()
        pose = _pose(_t(m.log_time_ns, start_ns), msg.target)
        commands.append({**pose, "command": _COMMAND_NAMES.get(int(msg.command), str(msg.command)), "text": msg.text})
    all_times = [m.log_time_ns for ms in by_topic.values() for m in ms]
    return {
        "duration_s": _t(max(all_times, default=start_ns), start_ns),
        "scene_graphs": _scene_graphs(by_topic.get("/localnav/dsg", []), start_ns, period_s),
        "prompts": prompts,
        "decisions": decisions,
        "point_goals": [_pose(_t(m.log_time_ns, start_ns), m.decode().pose)
                        for m in by_topic.get("/localnav/point_goal", [])],
        "pose_commands": commands,
        "cmd_vel": _cmd_vel(by_topic.get("/cmd_vel", [])),
    }


def write_expected(path: Path, setup: Setup, outputs: Outputs, build: dict[str, Any] | None = None) -> None:
    """Write an expected file (indented JSON, keys in a fixed order, so regenerating gives a clean diff)."""
    data: ExpectedFile = {"format": FORMAT, "setup": setup, "outputs": outputs}
    if build:
        data["build"] = build
    with staged(path) as partial:
        partial.write_text(json.dumps(data, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")


def load_expected(path: Path) -> ExpectedFile:
    """Read and check an expected file.

    Raises:
        ExpectedError: for a missing file, bad JSON, another layout version or missing sections.
    """
    if not path.is_file():
        raise ExpectedError(f"no expected file {path}; create it with `localnav replay BAG --decider ... --update-expected`")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as error:
        raise ExpectedError(f"{path} is not JSON ({error}); regenerate it with --update-expected") from error
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        found = data.get("format") if isinstance(data, dict) else type(data).__name__
        raise ExpectedError(f"{path} has layout {found!r}, this code reads {FORMAT}; regenerate it with --update-expected")
    missing = [k for k in ("setup", "outputs") if not isinstance(data.get(k), dict)]
    missing += [f"setup.{k}" for k in Setup.__annotations__ if k not in data.get("setup", {})]
    missing += [f"outputs.{k}" for k in Outputs.__annotations__ if k not in data.get("outputs", {})]
    if missing:
        raise ExpectedError(f"{path} lacks {', '.join(missing)}; regenerate it with --update-expected")
    return data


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


def portable_differences(expected: Outputs, actual: Outputs) -> list[str]:
    """What must hold on any machine, whatever tokens its llama.cpp build samples: every decision
    parses to an allowed action, and the prompts up to the first decision (made before the model
    said anything) are identical."""
    differences = [f"decision {d['request_id']} at {d['t_s']} s is not an allowed action: "
                   f"{d['invalid_reason'] or repr(d['action'])}"
                   for d in actual["decisions"] if not d["valid"] or d["action"] not in ACTIONS + CHECK_ANSWERS]
    if not actual["decisions"]:
        differences.append("the graph made no decision")
    first_s = min((d["t_s"] for d in expected["decisions"]), default=math.inf)
    want = [p["text"] for p in expected["prompts"] if p["t_s"] <= first_s]
    got = [p["text"] for p in actual["prompts"][: len(want)]]
    if got != want:
        where = next((i for i, (w, g) in enumerate(zip(want, got)) if w != g), len(got))
        detail = _first_line_difference(want[where], got[where]) if where < len(got) else "missing"
        differences.append(f"prompt {where} (before the first decision) differs: {detail}")
    return differences
