"""The closed-loop run: the whole node graph in the simulator, scored with the paper's metrics.

One in-process graph per task (a home and a sequence of goals): simulator, scene-graph builder,
prompt composer, VLM decider, navigator, and in low-level quadruped mode the SRU planner. The
navigator decides when a goal is done; the simulator's ground truth only scores it (within the
success distance of a valid goal object and seeing it). Every topic the graph publishes, except
the raw sensor streams, can be recorded into an output bag.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from localnav_ros.closedloop.graph import build_nodes
from localnav_ros.closedloop.simulation import Simulation, SimulationConfig
from localnav_ros.msgs import make, msg_type
from localnav_ros.runtime import InProcessRuntime
from localnav_ros.sim.agents import BodyPose
from localnav_ros.sim.episodes import SequentialTask, is_success, shortest_route
from localnav_ros.sim.errors import SimError
from localnav_ros.sim.home import Home
from localnav_ros.sim.metrics import EpisodeMetrics, episode_metrics
from localnav_ros.sim.render import LineOfSight
from localnav_ros.sim.routes import route_length_m

_log = logging.getLogger(__name__)
_NAV_STATUS = msg_type("localnav_msgs/msg/NavStatus")
CONFIG_DIR = Path(__file__).resolve().parents[2] / "config"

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
    result: EpisodeMetrics | None = None


def build_graph(runtime: InProcessRuntime, sim: Simulation, config: RunConfig) -> dict[str, Any]:
    """The nodes of the closed loop on runtime: the simulator, then the graph a robot runs."""
    from nodes.simulator import SimulatorNode

    deciders = [] if config.external_decider else ["vlm_decider"]
    names = ["scene_graph_builder", "prompt_composer", *deciders, "navigator"]
    if config.mode == "lowlevel" and config.platform == "quadruped":
        names.append("sru_planner")
    overrides = {
        "vlm_decider": {"seed": config.seed, **config.decider},
        "navigator": {"mode": "handheld" if config.platform == "handheld" else "robot", **config.navigator},
        "sru_planner": {"platform": "quadruped", "require_enable": False},
    }
    return {"simulator": SimulatorNode(runtime, sim), **build_nodes(runtime, names, overrides)}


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
        leg.prompt_tokens.append(int(msg.prompt_tokens))
        leg.generated_tokens.append(int(msg.generated_tokens))
        leg.prompt_seconds.append(float(msg.prompt_seconds))
        leg.generation_seconds.append(float(msg.generation_seconds))
        if msg.valid and msg.action == "navigate":
            leg.navigated.append(int(msg.argument))

    def _on_status(self, msg: Any) -> None:
        if msg.state not in (_NAV_STATUS.SUCCEEDED, _NAV_STATUS.FAILED):
            return
        leg = self._leg(msg.task_id)
        if leg is not None:
            self._finish(msg.task_id, leg, claimed=msg.state == _NAV_STATUS.SUCCEEDED)

    def _finish(self, task_id: str, leg: _Leg, claimed: bool) -> None:
        success = claimed and is_success(self.home, leg.episode, self.sim.pose, self.los)
        try:
            geodesic = route_length_m(shortest_route(self.home, self.sim.grids, leg.start, leg.episode.view_points_m))
        except SimError:  # no goal view point is reachable from where the leg started: SPL is 0 anyway
            geodesic = float("inf")
        now = time.monotonic()
        leg.result = episode_metrics(
            task_id, leg.episode.goal_text, success, geodesic, self.sim.path_length_m - leg.start_path_m,
            query_prompt_tokens=leg.prompt_tokens, query_generated_tokens=leg.generated_tokens,
            query_prompt_seconds=leg.prompt_seconds,
            query_generation_seconds=leg.generation_seconds, navigated_object_ids=leg.navigated,
            collisions=self.sim.collisions - leg.start_collisions, runtime_s=now - self._wall_mark,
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
        return sorted(self.results, key=lambda r: list(self._episodes).index(r.episode_id))
