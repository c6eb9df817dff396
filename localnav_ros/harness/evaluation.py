"""Closed-loop evaluation on every core or on a Ray cluster, resumable episode by episode.

An evaluation is a list of jobs, one per task (a home and its goals, pickled whole to whichever
process runs it). Every job runs in a graph of its own from sim time 0, so its result does not
depend on the process that runs it or on what ran there before: N workers give the results of
one, episode by episode (the wall-clock timings aside).

Every finished episode is appended to `episodes.jsonl` as one line and flushed to disk, after a
first line that names the evaluation (its run configuration and episode ids). A run stopped at
any point, kill -9 included, goes on with `resume=True`: the episodes already in the file are not
run again, a torn last line is dropped, and the summary.json written at the end is the one an
uninterrupted run writes (entries in job order).
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from localnav_ros.bags import BagWriter, Recorder
from localnav_ros.decider.llama_cpp_backend import models_kept_loaded
from localnav_ros.harness.executors import Executor
from localnav_ros.harness.runner import OUTPUT_TOPICS, RunConfig, TaskRun
from localnav_ros.paths import staged
from localnav_ros.sim.episodes import SequentialTask
from localnav_ros.sim.errors import SimError
from localnav_ros.sim.home import Home
from localnav_ros.sim.metrics import EpisodeMetrics, summary

EPISODES_FILE = "episodes.jsonl"
TIMING_FIELDS = ("decision_seconds", "prompt_seconds", "generation_seconds", "runtime_s")
"""Wall-clock fields of an episode entry: they differ between runs; every other field does not."""


@dataclass(frozen=True)
class Job:
    """One task of an evaluation, self-contained so any process can run it.

    Attributes:
        home: the home (plain data; the ray-casters are rebuilt where the job runs).
        task: its goals, in order.
        config: the closed-loop run's knobs.
        record: also record the graph's outputs into this bag (None: record nothing).
    """

    home: Home
    task: SequentialTask
    config: RunConfig
    record: Path | None = None

    @property
    def episode_ids(self) -> list[str]:
        return [leg.episode_id for leg in self.task.legs]


def run_job(job: Job) -> list[dict]:
    """Run one job's task through a fresh graph; one episode entry (EpisodeMetrics.to_dict) per goal.

    The graph is fresh, the decider's model is not: a worker loads it at its first job and keeps it.
    """
    with models_kept_loaded():
        if job.record is None:
            return [r.to_dict() for r in TaskRun(job.home, job.task, job.config).run()]
        job.record.parent.mkdir(parents=True, exist_ok=True)
        with BagWriter(job.record) as writer:
            run = TaskRun(job.home, job.task, job.config, taps=lambda runtime: Recorder(runtime, writer, OUTPUT_TOPICS))
            return [r.to_dict() for r in run.run()]


def _header(jobs: Sequence[Job]) -> dict:
    """The first line of episodes.jsonl: what was evaluated (configurations and episode ids, in order)."""
    configs = {json.dumps(_jsonable(dataclasses.asdict(job.config)), sort_keys=True) for job in jobs}
    return {"evaluation": {"configs": sorted(configs), "episodes": [e for job in jobs for e in job.episode_ids]}}


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    return value if isinstance(value, (str, int, float, bool, type(None))) else str(value)


def read_episodes(path: Path, header: dict) -> dict[str, dict]:
    """The episode entries of an episodes.jsonl that header describes, by episode id.

    A torn last line (the process was killed while writing it) is dropped.

    Raises:
        SimError: when the file belongs to another evaluation, or a line other than the last is broken.
    """
    lines = path.read_text().splitlines()
    entries: dict[str, dict] = {}
    for number, line in enumerate(lines):
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            if number == len(lines) - 1:
                break
            raise SimError(f"{path}:{number + 1} is not JSON; the file is damaged, evaluate into another --out") from None
        if number == 0:
            if record != header:
                raise SimError(f"{path} holds another evaluation (other episodes or run configuration); "
                               f"evaluate into another --out, or run without --resume to start it again")
            continue
        entries[record["episode_id"]] = record
    return entries


class EpisodeLog:
    """episodes.jsonl, appended one flushed line per finished episode."""

    def __init__(self, path: Path, header: dict, resume: bool) -> None:
        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)
        self.entries = read_episodes(path, header) if resume and path.is_file() and path.stat().st_size else {}
        # Written anew without a torn last line, so appends start on a line of their own; replaced
        # in one rename, so a stop while writing it loses nothing.
        with staged(path) as fresh:
            fresh.write_text("".join(json.dumps(r) + "\n" for r in [header, *self.entries.values()]))
        self._file = path.open("a")

    def append(self, entry: dict) -> None:
        self._file.write(json.dumps(entry) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())
        self.entries[entry["episode_id"]] = entry

    def close(self) -> None:
        self._file.close()


def evaluate(jobs: Sequence[Job], out: Path, executor: Executor, resume: bool = False) -> dict:
    """Run every job not already in out/episodes.jsonl on executor; returns the summary.json content.

    Entries are appended as jobs finish; summary.json (every episode, in job order) is written
    when all are in. A progress bar shows the episodes done, the success rate so far and the time left.

    Raises:
        SimError: for a resume into another evaluation's file, or two jobs with one episode id.
    """
    ids = [e for job in jobs for e in job.episode_ids]
    if len(set(ids)) != len(ids):
        raise SimError("two jobs share an episode id; episodes.jsonl needs one id per episode")
    log = EpisodeLog(out / EPISODES_FILE, _header(jobs), resume)
    try:
        todo = [job for job in jobs if not all(e in log.entries for e in job.episode_ids)]
        with tqdm(total=len(ids), initial=len(ids) - sum(len(job.episode_ids) for job in todo), desc="episodes",
                  unit="ep") as bar:
            for _, entries in executor.map_unordered(run_job, todo):
                for entry in entries:
                    log.append(entry)
                bar.update(len(entries))
                successes = sum(bool(e["success"]) for e in log.entries.values())
                bar.set_postfix(sr=f"{successes / len(log.entries):.2f}")
        content = summary([EpisodeMetrics(**log.entries[e]) for e in ids])
    finally:
        log.close()
    with staged(out / "summary.json") as path:
        path.write_text(json.dumps(content, indent=2) + "\n")
    return content


def outcome(entry: dict) -> dict:
    """An episode entry without its wall-clock timings: what must not change between runs of one episode."""
    return {k: v for k, v in entry.items() if k not in TIMING_FIELDS}


def episode_jobs(tasks: Sequence[tuple[Home, SequentialTask]], config: RunConfig, record_dir: Path | None = None) -> list[Job]:
    """One job per (home, task); with record_dir each records its outputs into record_dir/<task id>.mcap."""
    return [Job(home, task, config, None if record_dir is None else record_dir / f"{task.task_id}.mcap")
            for home, task in tasks]
