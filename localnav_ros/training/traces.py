"""Teacher traces: privileged closed-loop episodes recorded as SFT records (dataset's format).

A tap on the runtime pairs every /localnav/prompt with the /localnav/decision that answers it
(same request id), so each record holds exactly the Prompt message the decider received: its
text is the whole user turn a backend sends (decider.chat.build_messages), its set-of-marks
frame and look-around panorama the images a vision backend attaches. Episodes come from the
same selection `localnav eval objectnav` uses (harness.scenarios.episode_tasks); only the
decisions of successful episodes are kept, since SFT should imitate what worked, and the
manifest counts what was left out (failed episodes, invalid answers, unanswered prompts).
Records are written episode by episode, so a run that dies late keeps what it finished.

With a teacher to relabel (DAgger, training.dagger), the decider that drives is the student, and
every prompt it got is kept, failed episodes included, answered by the scripted teacher: those
are the states the student's own mistakes lead to, which teacher traces never reach.

manifest.json (TraceManifest): backend, decider_parameters, split, seed (episode selection and
run seed), episodes_per_home, home_seeds, episodes_requested, episodes_run,
successful_episodes, failed_episodes, success_rate, decisions_kept, dropped (reason -> count),
episodes (per episode: episode_id, home_id, goal, success, decisions, counterfactual_checks,
kept), relabelled (answers are the teacher's), check_negatives (counterfactual checks asked at
each target check, outcome "counterfactual"; training.check_negatives), revision, wall_seconds.
"""

from __future__ import annotations

import json
import logging
import time
from collections import Counter
from collections.abc import Iterator, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from localnav_ros.paths import git_revision
from localnav_ros.training.check_negatives import CheckNegatives
from localnav_ros.training.dataset import IMAGES_DIR, TRACES_FILE, TraceRecord, write_traces
from localnav_ros.training.errors import TrainingError

__all__ = ["MANIFEST_FILE", "Exchange", "TaskTraces", "TraceJob", "TraceManifest", "TraceTap", "collect_traces",
           "episode_records", "in_order", "relabelling_teacher", "run_trace_job"]

logger = logging.getLogger(__name__)

MANIFEST_FILE = "manifest.json"
PROMPT_TOPIC = "/localnav/prompt"
DECISION_TOPIC = "/localnav/decision"


@dataclass(frozen=True)
class Exchange:
    """One answered prompt: the localnav_msgs/Prompt the decider received and its Decision, or a
    counterfactual target check the teacher answered beside the run (training.check_negatives)."""

    prompt: Any
    decision: Any
    counterfactual: bool = False

    @property
    def episode_id(self) -> str:
        """The task the request belongs to (request ids are "<task_id>-<n>", as the runner reads them)."""
        return str(self.decision.request_id).rsplit("-", 1)[0]


class TraceTap:
    """Pairs prompts with the decisions answering them, by request id, for one TaskRun.

    Attached through TaskRun's `taps`, i.e. before the decider subscribes, so it sees every
    prompt the decider sees and in the same order. A decision without a prompt, or a prompt
    seen twice, is counted in `dropped`; prompts never answered stay in `unanswered`.
    """

    def __init__(self) -> None:
        self.exchanges: list[Exchange] = []
        self.dropped: Counter[str] = Counter()
        self._pending: dict[str, Any] = {}

    def attach(self, runtime: Any) -> None:
        """Subscribe to the prompt and decision topics of an InProcessRuntime."""
        runtime.subscribe(PROMPT_TOPIC, self._on_prompt)
        runtime.subscribe(DECISION_TOPIC, self._on_decision)

    @property
    def unanswered(self) -> int:
        """Prompts that got no decision (the decider's queue dropped them, or its callback failed)."""
        return len(self._pending)

    def _on_prompt(self, msg: Any) -> None:
        if msg.request_id in self._pending:
            self.dropped["duplicate_prompt"] += 1
        self._pending[msg.request_id] = msg

    def _on_decision(self, msg: Any) -> None:
        prompt = self._pending.pop(msg.request_id, None)
        if prompt is None:
            self.dropped["decision_without_prompt"] += 1
            return
        self.exchanges.append(Exchange(prompt, msg))


def _write_png(folder: Path, relative: str, image_msg: Any) -> str:
    """Write a sensor_msgs/Image as folder/relative (PNG, lossless so the drawn ids stay legible);
    "" for the empty image a prompt carries when it has none.

    Raises:
        MsgError: for an image that is not a colour image.
        TrainingError: when the PNG cannot be written.
    """
    import cv2  # lazy: only trace writing needs it

    from localnav_ros.msgs import image_to_rgb

    if not int(image_msg.width) or not int(image_msg.height):
        return ""
    rgb = image_to_rgb(image_msg)
    if not cv2.imwrite(str(folder / relative), np.ascontiguousarray(rgb[:, :, ::-1])):
        raise TrainingError(f"could not write {folder / relative}; check the folder is writable")
    return relative


def episode_records(
    exchanges: list[Exchange], success: bool, folder: Path, home_id: str, split: str, goal: str,
    dropped: Counter[str], teacher: Any | None = None,
) -> list[TraceRecord]:
    """One episode's exchanges as records, images written under folder/images; none if it failed.

    A failed episode's decisions, invalid answers and prompts whose image cannot be converted
    are left out and counted in dropped; step is the decision's index within the episode
    (gaps mark what was left out), and a counterfactual check's the step of the check it came
    with (its images are named by its request id's suffix). With a teacher (a backend with
    decide()), every prompt is kept, whatever the episode's result and the decider's answer,
    with the teacher's answer as the response and "relabelled" as the outcome; a teacher answer
    that is not valid is dropped. Counterfactual checks keep the teacher's answer they came with.
    """
    from localnav_ros.adapters.prompt_io import decision_input
    from localnav_ros.msgs import MsgError

    if not success and teacher is None:
        dropped["failed_episode_decision"] += len(exchanges)
        return []
    records = []
    decisions = 0
    for exchange in exchanges:
        prompt, decision = exchange.prompt, exchange.decision
        step, suffix = decisions, ""
        if exchange.counterfactual:
            suffix = "x" + str(decision.request_id).rsplit("x", 1)[1]  # it comes just before its check
        else:
            decisions += 1
        response, outcome = decision.raw_text, "counterfactual" if exchange.counterfactual else "success"
        if teacher is not None and not exchange.counterfactual:
            # The teacher draws its wording from its own seed and the request id, not from the input's seed.
            label = teacher.decide(decision_input(prompt, seed=0))
            if not label.valid:
                dropped["invalid_teacher_label"] += 1
                continue
            response, outcome = label.raw_text, "relabelled"
        elif not decision.valid:
            dropped["invalid_decision"] += 1
            continue
        stem = f"{IMAGES_DIR}/{exchange.episode_id}_{step:03d}{suffix}"
        try:
            image = _write_png(folder, f"{stem}.png", prompt.image)
            panorama = _write_png(folder, f"{stem}_panorama.png", prompt.panorama)
        except MsgError as error:
            dropped["bad_image"] += 1
            logger.warning("request %s: image left out (%s)", decision.request_id, error)
            continue
        records.append(TraceRecord(
            episode_id=exchange.episode_id, home_id=home_id, split=split, step=step, goal=goal,
            prompt_text=prompt.text, response_text=response, image_path=image,
            valid_object_ids=[int(i) for i in prompt.valid_object_ids],
            valid_room_ids=[int(i) for i in prompt.valid_room_ids],
            outcome=outcome, panorama_path=panorama, check=bool(prompt.check), request_id=str(decision.request_id),
        ))
    return records


@dataclass
class TraceManifest:
    """How a trace folder was made (manifest.json; the module docstring lists the fields)."""

    backend: str
    decider_parameters: dict[str, Any]
    split: str
    seed: int
    episodes_per_home: int
    episodes_requested: int
    home_seeds: list[int] = field(default_factory=list)
    episodes_run: int = 0
    successful_episodes: int = 0
    failed_episodes: int = 0
    success_rate: float = 0.0
    decisions_kept: int = 0
    dropped: dict[str, int] = field(default_factory=dict)
    episodes: list[dict[str, Any]] = field(default_factory=list)
    relabelled: bool = False
    check_negatives: int = 0
    revision: str = ""
    wall_seconds: float = 0.0


@dataclass(frozen=True)
class TraceJob:
    """One task's episodes to run and turn into records (picklable, for an executor's workers)."""

    home: Any
    task: Any
    config: Any
    folder: Path
    split: str
    relabel: bool
    check_negatives: int = 0


@dataclass
class TaskTraces:
    """What one TraceJob gave: its records (images already written), per-episode entries, drops."""

    records: list[TraceRecord]
    episodes: list[dict[str, Any]]
    dropped: Counter[str]
    home_seed: int


def relabelling_teacher() -> Any:
    """The teacher as the graph's vlm_decider runs it (config/sim.yaml's teacher section)."""
    from localnav_ros.decider.teacher import TeacherBackend
    from localnav_ros.harness.runner import decider_config, decider_overrides
    from localnav_ros.paths import CONFIG_DIR

    return TeacherBackend(decider_config(CONFIG_DIR / "sim.yaml", decider_overrides("teacher"))[0].teacher)


def run_trace_job(job: TraceJob) -> TaskTraces:
    """Run one task through a fresh graph and keep its episodes' records (in a worker process too)."""
    from localnav_ros.decider.llama_cpp_backend import models_kept_loaded
    from localnav_ros.harness.runner import TaskRun

    teacher = relabelling_teacher() if job.relabel else None
    tap = TraceTap()
    negatives = CheckNegatives(job.check_negatives, relabelling_teacher() if job.check_negatives else None,
                               lambda prompt, decision: tap.exchanges.append(Exchange(prompt, decision, True)))

    def attach(runtime: Any) -> None:
        tap.attach(runtime)
        if job.check_negatives:
            negatives.attach(runtime)

    with models_kept_loaded():
        run = TaskRun(job.home, job.task, job.config, taps=attach)
        negatives.node = run.graph["prompt_composer"]
        results = run.run()
    dropped: Counter[str] = Counter(tap.dropped)
    dropped["unanswered_prompt"] += tap.unanswered
    home_id = f"{job.split}-{job.task.home_seed}" + ("-2f" if job.task.two_floors else "")
    out = TaskTraces([], [], dropped, job.task.home_seed)
    for leg, result in zip(job.task.legs, results):
        exchanges = [e for e in tap.exchanges if e.episode_id == leg.episode_id]
        kept = episode_records(exchanges, result.success, job.folder, home_id, job.split, leg.goal_text, dropped,
                               teacher)
        counterfactual = sum(e.counterfactual for e in exchanges)
        out.episodes.append({"episode_id": leg.episode_id, "home_id": home_id, "goal": leg.goal_text,
                             "success": bool(result.success), "decisions": len(exchanges) - counterfactual,
                             "counterfactual_checks": counterfactual, "kept": len(kept)})
        out.records += kept
    return out


def in_order(results: Iterator[tuple[int, Any]]) -> Iterator[Any]:
    """An executor's (index, result) pairs, whatever order they finish in, yielded by index."""
    waiting: dict[int, Any] = {}
    following = 0
    for index, result in results:
        waiting[index] = result
        while following in waiting:
            yield waiting.pop(following)
            following += 1


def collect_traces(
    split: str,
    episodes: int,
    seed: int,
    decider: str,
    out: str | Path,
    *,
    episodes_per_home: int = 10,
    decider_parameters: Mapping[str, Any] | None = None,
    max_leg_s: float = 400.0,
    relabel: bool = False,
    check_negatives: int = 0,
    executor: Any | None = None,
) -> TraceManifest:
    """Run `episodes` episodes of a split in privileged mode and write the successful ones' decisions.

    Args:
        split: train, val or test (traces for SFT come from train).
        episodes: How many episodes; homes and starts are drawn from seed as in `localnav eval`.
        seed: Seeds the episode selection and the run (depth noise, VIO, sampling).
        decider: The vlm_decider backend (teacher, openai, llama_cpp, replay).
        out: The trace folder (traces.jsonl, images/, manifest.json); must not hold traces yet.
        episodes_per_home: Episodes drawn per home (fewer gives more homes for the same count).
        decider_parameters: Further vlm_decider parameters, e.g. {"openai.base_url": ...}.
        max_leg_s: Sim seconds an episode may take before it counts as failed.
        relabel: Keep every prompt the decider got, answered by the scripted teacher (DAgger).
        check_negatives: At each target check, this many counterfactual checks of other objects,
            answered by the teacher (training.check_negatives; 0: none).
        executor: Where the tasks run (harness.executors; default this process). Records are
            written in task order whatever order the tasks finish in, so the folder is the same
            for any executor.

    Raises:
        TrainingError: for episodes < 1, or a folder that already holds traces.
    """
    from localnav_ros.harness.executors import SerialExecutor
    from localnav_ros.harness.runner import RunConfig
    from localnav_ros.harness.scenarios import episode_tasks

    if episodes < 1:
        raise TrainingError(f"episodes={episodes}: ask for at least one episode")
    folder = Path(out)
    if (folder / TRACES_FILE).exists():
        raise TrainingError(f"{folder / TRACES_FILE} exists; choose a new --out folder or delete that one")
    (folder / IMAGES_DIR).mkdir(parents=True, exist_ok=True)
    parameters = dict(decider_parameters or {})
    config = RunConfig(platform="handheld", mode="privileged", decider={"backend": decider, **parameters},
                       max_leg_s=max_leg_s, seed=seed)
    manifest = TraceManifest(decider, parameters, split, seed, episodes_per_home, episodes, relabelled=relabel,
                             check_negatives=check_negatives, revision=git_revision())
    jobs = [TraceJob(home, task, config, folder, split, relabel, check_negatives)
            for home, task in episode_tasks(split, episodes, seed, episodes_per_home)]
    dropped: Counter[str] = Counter()
    started = time.perf_counter()

    def run_episodes() -> Iterator[TraceRecord]:
        # A generator written as it runs: records of finished episodes are on disk if a later one crashes.
        for part in in_order((executor or SerialExecutor()).map_unordered(run_trace_job, jobs)):
            dropped.update(part.dropped)
            manifest.episodes += part.episodes
            manifest.decisions_kept += len(part.records)
            if part.home_seed not in manifest.home_seeds:
                manifest.home_seeds.append(part.home_seed)
            logger.info("%d/%d episodes, %d decisions kept", len(manifest.episodes), episodes, manifest.decisions_kept)
            yield from part.records

    write_traces(run_episodes(), folder)
    manifest.episodes_run = len(manifest.episodes)
    manifest.successful_episodes = sum(e["success"] for e in manifest.episodes)
    manifest.failed_episodes = manifest.episodes_run - manifest.successful_episodes
    manifest.success_rate = manifest.successful_episodes / manifest.episodes_run
    manifest.dropped = {reason: count for reason, count in sorted(dropped.items()) if count}
    manifest.wall_seconds = time.perf_counter() - started
    (folder / MANIFEST_FILE).write_text(json.dumps(asdict(manifest), indent=2) + "\n")
    return manifest
