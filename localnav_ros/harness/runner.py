"""The closed-loop run: the whole node graph in the simulator, scored with the paper's metrics.

One in-process graph per task (a home and a sequence of goals): simulator, scene-graph builder,
prompt composer, VLM decider, navigator, and in low-level quadruped mode the SRU planner. The
navigator decides when a goal is done; the simulator's ground truth only scores it (within the
success distance of a valid goal object and seeing it). Every topic the graph publishes, except
the raw sensor streams, can be recorded into an output bag.
"""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from localnav_ros.bags import BagWriter, Recorder
from localnav_ros.decider.config import EMBEDDED_ADAPTER, DeciderConfig
from localnav_ros.decider.errors import DeciderError
from localnav_ros.grid import GridError
from localnav_ros.msgs import make
from localnav_ros.navigator.types import is_check_request
from localnav_ros.paths import CONFIG_DIR, staged
from localnav_ros.runtime import InProcessRuntime
from localnav_ros.runtime.parameters import declare_config, load_parameter_file, parameters_for
from localnav_ros.sim.agents import BodyPose
from localnav_ros.sim.episodes import SequentialTask, is_success, shortest_route
from localnav_ros.sim.errors import SimError
from localnav_ros.sim.home import Home
from localnav_ros.sim.metrics import EpisodeMetrics, episode_metrics, summary
from localnav_ros.sim.render import LineOfSight
from localnav_ros.sim.routes import route_length_m
from localnav_ros.sim.simulation import Simulation, SimulationConfig
from localnav_ros.vocab import NavState
from nodes.registry import build_nodes
from nodes.simulator import SimulatorNode

_log = logging.getLogger(__name__)

OUTPUT_TOPICS = (
    "/localnav/task", "/localnav/dsg", "/localnav/scene_graph/markers", "/localnav/decision_request",
    "/localnav/prompt", "/localnav/decision", "/localnav/point_goal", "/localnav/pose_command",
    "/localnav/status", "/localnav/planner_status", "/cmd_vel",
)
"""What the graph publishes; recorded into outputs.mcap (sensor streams are the simulator's)."""


@dataclass(frozen=True)
class RunConfig:
    """A closed-loop run's knobs; decider options go to the vlm_decider node as parameters.

    Attributes:
        platform: handheld or quadruped.
        mode: privileged (teleport, decisions scored apart from locomotion) or lowlevel.
        decider: parameter overrides of the vlm_decider node (backend, llama_cpp.model_path, ...).
        navigator: parameter overrides of the navigator node (max_queries, ...).
        parameter_files: ROS parameter YAML files for every node (config/sim.yaml by default).
        max_leg_s: sim seconds one goal may take before it counts as failed.
        seed: seeds the depth noise, VIO and the decider's sampling.
        external_decider: leave the vlm_decider node out; the caller answers /localnav/prompt
            with /localnav/decision itself (the E-RLVR environment, training.sim_env).
    """

    platform: str = "handheld"
    mode: str = "privileged"
    decider: dict[str, Any] = field(default_factory=lambda: {"backend": "llama_cpp"})
    navigator: dict[str, Any] = field(default_factory=dict)
    parameter_files: tuple[Path, ...] = (CONFIG_DIR / "sim.yaml",)
    max_leg_s: float = 400.0
    seed: int = 0
    external_decider: bool = False


@dataclass
class _Leg:
    episode: Any
    start: BodyPose
    start_path_m: float
    start_collisions: int
    prompt_tokens: list[int] = field(default_factory=list)
    generated_tokens: list[int] = field(default_factory=list)
    prompt_seconds: list[float] = field(default_factory=list)
    generation_seconds: list[float] = field(default_factory=list)
    navigated: list[int] = field(default_factory=list)
    checks: int = 0
    result: EpisodeMetrics | None = None


def build_graph(runtime: InProcessRuntime, sim: Simulation, config: RunConfig) -> dict[str, Any]:
    """The nodes of the closed loop on runtime: the simulator, then the graph a robot runs."""
    deciders = [] if config.external_decider else ["vlm_decider"]
    names = ["scene_graph_builder", "prompt_composer", *deciders, "navigator"]
    if config.mode == "lowlevel" and config.platform == "quadruped":
        names.append("sru_planner")
    overrides = {
        "vlm_decider": {"seed": config.seed, **config.decider},
        "navigator": {"mode": "handheld" if config.platform == "handheld" else "robot", **config.navigator},
        "sru_planner": {"platform": "quadruped", "require_enable": False},
    }
    nodes = {"simulator": SimulatorNode(runtime, sim), **build_nodes(runtime, names, overrides)}
    runtime.check_parameters()
    return nodes


class TaskRun:
    """Runs one sequential task through the graph and scores each goal as it ends."""

    def __init__(self, home: Home, task: SequentialTask, config: RunConfig,
                 taps: Callable[[InProcessRuntime], None] | None = None, start_ns: int = 0) -> None:
        self.home, self.task, self.config = home, task, config
        self.runtime = InProcessRuntime(parameter_files=list(config.parameter_files), start_ns=start_ns)
        self.sim = Simulation(home, task.start, SimulationConfig(platform=config.platform, mode=config.mode, seed=config.seed))
        self.los = LineOfSight(home)
        if taps is not None:
            taps(self.runtime)
        self.graph = build_graph(self.runtime, self.sim, config)
        self._episodes = {leg.episode_id: leg for leg in task.legs}
        self._open: dict[str, _Leg] = {}
        self.results: list[EpisodeMetrics] = []
        self._wall_mark = time.monotonic()  # a goal's wall-clock runtime runs from the previous goal's end
        self.limit_ns = self.runtime.now_ns + int(config.max_leg_s * 1e9) * len(task.legs)
        self.runtime.subscribe("/localnav/status", self._on_status)
        self.runtime.subscribe("/localnav/decision", self._on_decision)
        task_pub = self.graph["navigator"].create_publisher("localnav_msgs/msg/Task", "/localnav/task", 10)
        for leg in task.legs:
            task_pub.publish(make("localnav_msgs/msg/Task", task_id=leg.episode_id, goal_text=leg.goal_text))

    def _leg(self, task_id: str) -> _Leg | None:
        if task_id not in self._open and task_id in self._episodes and not any(
            r.episode_id == task_id for r in self.results
        ):
            self._open[task_id] = _Leg(self._episodes[task_id], self.sim.pose, self.sim.path_length_m, self.sim.collisions)
        return self._open.get(task_id)

    def _on_decision(self, msg: Any) -> None:
        leg = self._leg(msg.request_id.rsplit("-", 1)[0])
        if leg is None:
            return
        if is_check_request(msg.request_id):  # a target check is not one of the paper's queries
            leg.checks += 1
            return
        leg.prompt_tokens.append(int(msg.prompt_tokens))
        leg.generated_tokens.append(int(msg.generated_tokens))
        leg.prompt_seconds.append(float(msg.prompt_seconds))
        leg.generation_seconds.append(float(msg.generation_seconds))
        if msg.valid and msg.action == "navigate":
            leg.navigated.append(int(msg.argument))

    def _on_status(self, msg: Any) -> None:
        if msg.state not in (NavState.SUCCEEDED, NavState.FAILED):
            return
        leg = self._leg(msg.task_id)
        if leg is not None:
            self._finish(msg.task_id, leg, claimed=msg.state == NavState.SUCCEEDED)

    def _finish(self, task_id: str, leg: _Leg, claimed: bool) -> None:
        success = claimed and is_success(self.home, leg.episode, self.sim.pose, self.los)
        try:
            geodesic = route_length_m(shortest_route(self.home, self.sim.grids, leg.start, leg.episode.view_points_m))
        except (SimError, GridError):  # no goal view point is reachable from where the leg started: SPL is 0 anyway
            geodesic = float("inf")
        now = time.monotonic()
        leg.result = episode_metrics(
            task_id, leg.episode.goal_text, success, geodesic, self.sim.path_length_m - leg.start_path_m,
            query_prompt_tokens=leg.prompt_tokens, query_generated_tokens=leg.generated_tokens,
            query_prompt_seconds=leg.prompt_seconds,
            query_generation_seconds=leg.generation_seconds, navigated_object_ids=leg.navigated,
            collisions=self.sim.collisions - leg.start_collisions, runtime_s=now - self._wall_mark, checks=leg.checks,
            false_stop=claimed and not success,
        )
        self._wall_mark = now
        self.results.append(leg.result)
        del self._open[task_id]
        _log.info("%s %r: %s in %d queries", task_id, leg.episode.goal_text, "success" if success else "failure",
                  len(leg.generated_tokens))

    @property
    def finished(self) -> bool:
        """Every goal has ended (succeeded, failed, or out of time after finish_open_legs)."""
        return len(self.results) == len(self.task.legs)

    def finish_open_legs(self) -> None:
        """Score every goal that has not ended as failed (it ran out of time)."""
        for leg_id in self._episodes:
            if not any(r.episode_id == leg_id for r in self.results):
                leg = self._leg(leg_id)
                if leg is not None:
                    self._finish(leg_id, leg, claimed=False)

    def run(self, on_progress: Callable[[int], None] | None = None) -> list[EpisodeMetrics]:
        """Spin until every goal has ended or run out of time; returns one metrics entry per goal."""
        done = 0
        while not self.finished and self.runtime.now_ns < self.limit_ns:
            self.runtime.spin_for(1.0)
            if on_progress is not None and len(self.results) > done:
                on_progress(len(self.results) - done)
                done = len(self.results)
        self.finish_open_legs()
        if on_progress is not None and len(self.results) > done:
            on_progress(len(self.results) - done)
        return sorted(self.results, key=lambda r: list(self._episodes).index(r.episode_id))


GAP_NS = 1_000_000_000
"""Sim time between tasks in one output bag, so log times keep increasing."""


def decider_overrides(decider: str, model: str = "", lora: str = EMBEDDED_ADAPTER) -> dict:
    """vlm_decider parameter overrides: the backend, and for llama_cpp a model and adapter GGUF ("" none)."""
    overrides: dict = {"backend": decider, "llama_cpp.lora_path": lora}
    if model:
        overrides["llama_cpp.model_path"] = model
    return overrides


def decider_config(parameter_file: Path, overrides: dict[str, Any]) -> tuple[DeciderConfig, int]:
    """The DeciderConfig the vlm_decider node would build from a parameter file's section and
    overrides, and its run seed: what an offline decider (eval decisions, a benchmark) uses.

    Raises:
        DeciderError: for an override the node does not declare.
        RuntimeGraphError: for an unreadable file or a value of the wrong type.
    """
    values = {**parameters_for(load_parameter_file(parameter_file), "vlm_decider"), **overrides}
    base_seed = int(values.pop("seed", 0))
    declared: set[str] = set()

    def declare(name: str, default: object) -> object:
        declared.add(name)
        return values.get(name, default)  # declare_config checks the type against the default

    config = declare_config(declare, DeciderConfig)
    unknown = sorted(set(overrides) - declared)
    if unknown:
        raise DeciderError(f"no vlm_decider parameters {unknown}")
    return config, base_seed


def run_tasks(tasks: list, config: RunConfig, out: Path, rerun_path: Path | None = None,
              rerun_connect: str | None = None) -> dict:
    """Run every (home, task) pair, recording outputs into out; returns the summary.json content.

    rerun_path and rerun_connect: also write a rerun recording there, stream it to the viewer at
    that address (viz.viewer_url), or both. Each task is a graph of its own with its own clock,
    so the second and later tasks are recorded to rerun_path with "-<task index>" before the suffix.

    outputs.mcap and summary.json replace the previous ones only when every task has run.
    """
    results = []
    start_ns = 0
    total = sum(len(task.legs) for _, task in tasks)
    with staged(out / "summary.json") as summary_path, staged(out / "outputs.mcap") as bag_path:
        with BagWriter(bag_path) as writer, tqdm(total=total, desc="goals", unit="goal") as bar:
            for index, (home, task) in enumerate(tasks):
                recorders = []

                def taps(runtime, index=index, recorders=recorders):
                    Recorder(runtime, writer, OUTPUT_TOPICS)
                    if rerun_path is not None or rerun_connect is not None:
                        from localnav_ros.viz import attach_rerun

                        path = rerun_path if rerun_path is None or index == 0 else \
                            rerun_path.with_name(f"{rerun_path.stem}-{index}{rerun_path.suffix}")
                        recorders.append(attach_rerun(runtime, path, connect=rerun_connect))

                run = TaskRun(home, task, config, taps=taps, start_ns=start_ns)
                try:
                    results += run.run(on_progress=bar.update)
                finally:
                    for recorder in recorders:
                        recorder.close()
                successes = sum(r.success for r in results)
                bar.set_postfix(sr=f"{successes / len(results):.2f}")
                start_ns = run.runtime.now_ns + GAP_NS
        content = summary(results)
        summary_path.write_text(json.dumps(content, indent=2) + "\n")
    return content


def summary_table(content: dict, written: Sequence[Path]) -> str:
    """summary.json content as the per-goal table and the means line that `localnav run` prints,
    naming the files the run wrote."""
    lines = [f"{'episode':<34} {'goal':<34} {'ok':>3} {'spl':>5} {'queries':>7} {'repeats':>7} {'tokens':>7} {'decide_s':>8}"]
    for entry in content["episodes"]:
        lines.append(f"{entry['episode_id']:<34} {entry['goal'][:34]:<34} {'yes' if entry['success'] else 'no':>3} "
                     f"{entry['spl']:5.2f} {entry['queries']:7d} {entry['repeats']:7d} {entry['tokens_per_query']:7.1f} "
                     f"{entry['decision_seconds']:8.2f}")
    agg = content["aggregate"]
    left_out = int(agg.get("started_at_goal", 0))
    at_goal = f" ({left_out} more started inside the success zone, not scored)" if left_out else ""
    lines.append(f"SR {agg['success']:.2f}  SPL {agg['spl']:.2f}  queries {agg['queries']:.1f}  repeats {agg['repeats']:.2f}  "
                 f"tokens/query {agg['tokens_per_query']:.1f} ({agg['generated_tokens_per_query']:.1f} generated)  "
                 f"decision {agg['decision_seconds']:.2f} s  checks {agg.get('checks', 0.0):.1f}  "
                 f"done() away from the goal {agg.get('false_stop', 0.0):.0%}  "
                 f"over {int(agg['episodes'])} goals{at_goal}; wrote {' and '.join(str(p) for p in written)}")
    return "\n".join(lines)
