"""The closed-loop simulator as the E-RLVR environment: one privileged ObjectNav episode, forkable.

The whole graph runs in-process as in `localnav run` (simulator, scene-graph builder, prompt
composer, navigator), except the VLM decider: this environment plays its part. It spins the
graph until the composer publishes a prompt, hands the prompt to GRPO, and answers it with
the completion it is given, parsed exactly as the decider node parses a model's answer. The
navigator's target check before done() is off here: E-RLVR trains the paper's action decisions,
and done() ends the episode, as the rewards (training.rewards) expect. A
fork is a deep copy of the whole graph (the home and the read-only ray-casters are shared),
so a branch's actions never reach its siblings. What an action did is read from the
simulator's ground truth after the graph has run up to the next prompt:

- episode state: the navigator ended the episode (done(), or the query budget) with success
  or failure, or the time ran out (failure);
- goal in graph: an object of the built graph, put in the map frame, lies within
  MATCH_DISTANCE_M of one of the episode's goal objects and has its category;
- distance: the agent's distance to the nearest goal object (sim.episodes.distance_to_goal_m);
- new nodes: objects, places and rooms the graph gained.

`new_episode` is the factory `localnav train rl --env localnav_ros.training.sim_env:new_episode`
takes: seed -> an episode of the train split. `new_late_episode` lets the scripted teacher play
the first few decisions, so GRPO also sees the states where navigate() and done() decide the
episode, not only its opening, where find_new_rooms() earns a reward almost everywhere.
"""

from __future__ import annotations

import copy
import dataclasses
import random
from typing import Any

import numpy as np

from localnav_ros.adapters.prompt_io import decision_input, decision_message
from localnav_ros.decider import result_from_text, seed_for_request
from localnav_ros.decider.config import TeacherConfig
from localnav_ros.decider.teacher import TeacherBackend
from localnav_ros.decider.types import DecisionInput
from localnav_ros.harness.runner import RunConfig, TaskRun
from localnav_ros.harness.scenarios import episode_tasks
from localnav_ros.scene_graph.spark_io import from_dsg_bytes
from localnav_ros.scene_graph.types import SceneGraph
from localnav_ros.sim.episodes import SequentialTask, distance_to_goal_m
from localnav_ros.sim.graph_scoring import MATCH_DISTANCE_M
from localnav_ros.sim.home import Home
from localnav_ros.training.errors import TrainingError
from localnav_ros.training.grpo import Completion
from localnav_ros.training.rewards import StepOutcome

__all__ = ["BACKEND_NAME", "TEACHER_PREFIX_MAX", "SimEpisodeEnv", "new_episode", "new_late_episode"]

BACKEND_NAME = "grpo"
"""The backend name the environment's decisions carry."""

SPIN_STEP_S = 0.1
"""Sim time the graph runs between checks for a new prompt; the answer comes at most this late."""

TEACHER_PREFIX_MAX = 8
"""new_late_episode: the most decisions the teacher plays first (its episodes take 7.3 on average)."""


class SimEpisodeEnv:
    """One single-goal episode of the closed loop, paused at each decision (training.grpo.BranchingEnv)."""

    def __init__(self, home: Home, task: SequentialTask, config: RunConfig = RunConfig()) -> None:
        if len(task.legs) != 1:
            raise TrainingError(f"task {task.task_id} has {len(task.legs)} goals; the environment runs one")
        self.home, self.episode = home, task.legs[0]
        navigator = {"check_before_done": False, "check_on_arrival": False, **config.navigator}
        self.run = TaskRun(home, task, dataclasses.replace(config, external_decider=True, navigator=navigator))
        self.seed = config.seed
        self._prompt: Any = None
        self._dsg: Any = None
        self.run.runtime.subscribe("/localnav/prompt", self._on_prompt)
        self.run.runtime.subscribe("/localnav/dsg", self._on_dsg)
        self._advance()

    def _on_prompt(self, msg: Any) -> None:
        self._prompt = msg

    def _on_dsg(self, msg: Any) -> None:
        self._dsg = msg

    def _advance(self) -> None:
        """Run the graph until a prompt waits for an answer or the episode has ended."""
        runtime = self.run.runtime
        while self._prompt is None and not self.run.finished:
            if runtime.now_ns >= self.run.limit_ns:
                self.run.finish_open_legs()
                break
            runtime.spin_for(SPIN_STEP_S)

    def _waiting(self) -> Any:
        """The Prompt message the episode waits on.

        Raises:
            TrainingError: when the episode has ended.
        """
        if self._prompt is None:
            raise TrainingError("the episode has ended; there is no prompt to answer")
        return self._prompt

    def prompt(self) -> str:
        """The composer's prompt text the episode waits on (TrainingError once it has ended)."""
        return str(self._waiting().text)

    def decision_input(self) -> DecisionInput:
        """The waiting prompt as a decider backend receives it (TrainingError once it has ended)."""
        msg = self._waiting()
        return decision_input(msg, seed_for_request(self.seed, msg.request_id))

    def fork(self) -> SimEpisodeEnv:
        """An independent copy of the whole graph at this decision; the home is shared (read-only)."""
        return copy.deepcopy(self, {id(self.home): self.home})

    def finished(self) -> bool:
        return self._prompt is None

    def execute(self, completion: Completion) -> StepOutcome:
        """Answer the waiting prompt with the completion, run the graph to the next prompt, and say what changed."""
        msg, inp = self._waiting(), self.decision_input()
        before = self._graph()
        distance_before = distance_to_goal_m(self.home, self.episode, self.run.sim.pose)
        self._prompt = None
        result = result_from_text(completion.text, inp, BACKEND_NAME, generated_tokens=completion.n_tokens)
        self.run.runtime.publish("/localnav/decision", decision_message(result, msg, self.run.runtime.now_ns))
        self._advance()
        after = self._graph()
        return StepOutcome(
            episode_state=self.state(),
            goal_in_graph_before=self._goal_in(before),
            goal_in_graph_after=self._goal_in(after),
            distance_before_m=distance_before,
            distance_after_m=distance_to_goal_m(self.home, self.episode, self.run.sim.pose),
            new_nodes=max(0, _node_count(after) - _node_count(before)),
            response_tokens=completion.n_tokens,
            valid_answer=result.valid,
        )

    def state(self) -> str:
        """running, success or failure (the simulator's scoring of where the navigator stopped)."""
        if not self.run.results:
            return "running"
        return "success" if self.run.results[0].success else "failure"

    def _graph(self) -> SceneGraph:
        if self._dsg is None:
            return SceneGraph()
        return from_dsg_bytes(bytes(np.asarray(self._dsg.layer_contents, dtype=np.uint8)))

    def _goal_in(self, graph: SceneGraph) -> bool:
        """A built object, in the map frame, matches one of the episode's goal objects."""
        T = self.run.sim.T_map_odom
        for obj in graph.objects.values():
            xyz = T[:3, :3] @ np.asarray(obj.position_m, float) + T[:3, 3]
            for oid in self.episode.goal_object_ids:
                truth = self.home.object(oid)
                close = np.linalg.norm(xyz - np.asarray(truth.position_m, float)) <= MATCH_DISTANCE_M
                if truth.category_id == obj.category_id and close:
                    return True
        return False


def _node_count(graph: SceneGraph) -> int:
    return len(graph.objects) + len(graph.places) + len(graph.rooms)


def new_episode(seed: int) -> SimEpisodeEnv:
    """An episode of the train split drawn by seed (one home and goal per seed), privileged mode."""
    home, task = episode_tasks("train", 1, seed)[0]
    return SimEpisodeEnv(home, task, RunConfig(seed=seed))


def new_late_episode(seed: int) -> SimEpisodeEnv:
    """new_episode(seed) after the teacher has played its first k decisions, k uniform in 0..TEACHER_PREFIX_MAX.

    The teacher (fixed wording, as in the SFT traces) stops short of done(): where it would
    end the episode, the state is handed over, so the policy decides whether to stop.
    """
    env = new_episode(seed)
    teacher = TeacherBackend(TeacherConfig(varied_wording=False, list_goal_objects=True))
    for _ in range(random.Random(seed).randint(0, TEACHER_PREFIX_MAX)):
        if env.finished():
            break
        answer = teacher.decide(env.decision_input())
        if answer.action == "done":
            break
        env.execute(Completion(answer.raw_text, answer.generated_tokens))
    return env
