"""Expected outputs of a bag replay: a readable digest of outputs.mcap, stored next to the bag.

A replay's outputs.mcap is megabytes of CDR and changes whenever any float moves, so the
regression suite keeps a digest instead (`bags/<name>/expected/<decider>.json`): scene-graph
summaries at fixed bag times, every prompt text, every decision, the point goals and pose
commands, and /cmd_vel statistics. Texts are stored as lists of lines so a changed prompt reads
as a diff; numbers are rounded so the file stays readable. `expected_compare.compare` checks a
new replay against it within tolerances.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from pathlib import Path
from typing import Any, TypedDict

from localnav_ros.bags import BagMessage, read_bag
from localnav_ros.geometry import quat_to_matrix, yaw_of
from localnav_ros.msgs import msg_type
from localnav_ros.scene_graph import from_dsg_bytes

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


class ExpectedFile(TypedDict):
    """The stored file: layout version, setup, outputs."""

    format: int
    setup: Setup
    outputs: Outputs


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


def write_expected(path: Path, setup: Setup, outputs: Outputs) -> None:
    """Write an expected file (indented JSON, keys in a fixed order, so regenerating gives a clean diff)."""
    data: ExpectedFile = {"format": FORMAT, "setup": setup, "outputs": outputs}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")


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
    missing = [f"setup.{k}" for k in Setup.__annotations__ if k not in data.get("setup", {})]
    missing += [f"outputs.{k}" for k in Outputs.__annotations__ if k not in data.get("outputs", {})]
    if missing:
        raise ExpectedError(f"{path} lacks {', '.join(missing)}; regenerate it with --update-expected")
    return data
