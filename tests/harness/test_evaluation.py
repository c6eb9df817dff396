"""Closed-loop evaluation in parallel and resumable: the same episodes give the same outcomes on
one process, on two, after a kill -9 and on Ray."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from localnav_ros.harness.evaluation import EPISODES_FILE, EpisodeLog, episode_jobs, evaluate, outcome, read_episodes
from localnav_ros.harness.executors import ProcessExecutor, SerialExecutor, make_executor
from localnav_ros.harness.runner import RunConfig, decider_overrides
from localnav_ros.harness.scenarios import episode_tasks
from localnav_ros.sim.errors import SimError

TEACHER = RunConfig(decider=decider_overrides("teacher"), navigator={"max_queries": 25}, max_leg_s=30.0)
"""30 sim seconds a goal keeps each episode to a few wall seconds; outcomes stay deterministic."""


@pytest.fixture(scope="module")
def jobs():
    """Three short teacher episodes in three homes of the val split."""
    return episode_jobs(episode_tasks("val", 3, 7, episodes_per_home=1), TEACHER)


def outcomes(content):
    return [outcome(e) for e in content["episodes"]]


def header(ids):
    return {"evaluation": {"configs": [], "episodes": ids}}


def entry(episode_id, success=True):
    return {"episode_id": episode_id, "success": success}


def test_a_torn_last_line_is_dropped_and_the_rest_kept(tmp_path):
    path = tmp_path / EPISODES_FILE
    path.write_text(json.dumps(header(["a", "b"])) + "\n" + json.dumps(entry("a")) + "\n" + '{"episode_id": "b", "succ')
    assert read_episodes(path, header(["a", "b"])) == {"a": entry("a")}
    log = EpisodeLog(path, header(["a", "b"]), resume=True)
    log.append(entry("b", success=False))
    log.close()
    assert read_episodes(path, header(["a", "b"])) == {"a": entry("a"), "b": entry("b", success=False)}


def test_a_resume_into_another_evaluation_is_refused(tmp_path):
    path = tmp_path / EPISODES_FILE
    path.write_text(json.dumps(header(["a"])) + "\n" + json.dumps(entry("a")) + "\n")
    with pytest.raises(SimError, match="another evaluation"):
        read_episodes(path, header(["a", "b"]))


def test_a_broken_line_before_the_last_is_an_error_not_a_silent_loss(tmp_path):
    path = tmp_path / EPISODES_FILE
    path.write_text(json.dumps(header(["a", "b"])) + "\nnot json\n" + json.dumps(entry("b")) + "\n")
    with pytest.raises(SimError, match=":2 is not JSON"):
        read_episodes(path, header(["a", "b"]))


def test_without_resume_an_evaluation_starts_afresh(tmp_path):
    path = tmp_path / EPISODES_FILE
    path.write_text(json.dumps(header(["a"])) + "\n" + json.dumps(entry("a")) + "\n")
    EpisodeLog(path, header(["a", "b"]), resume=False).close()
    assert path.read_text() == json.dumps(header(["a", "b"])) + "\n"


def test_one_worker_runs_here_and_more_spawn_processes():
    assert isinstance(make_executor(1), SerialExecutor)
    assert isinstance(make_executor(2), ProcessExecutor)
    with pytest.raises(SimError, match="at least 1"):
        ProcessExecutor(0)


@pytest.mark.slow
def test_two_workers_give_the_outcomes_of_one_episode_by_episode(jobs, tmp_path):
    serial = evaluate(jobs, tmp_path / "one", SerialExecutor())
    workers = ProcessExecutor(2)
    try:
        parallel = evaluate(jobs, tmp_path / "two", workers)
    finally:
        workers.close()
    assert outcomes(parallel) == outcomes(serial)
    assert [e["episode_id"] for e in serial["episodes"]] == [j.task.legs[0].episode_id for j in jobs]
    assert parallel["aggregate"]["success"] == serial["aggregate"]["success"]
    lines = (tmp_path / "two" / EPISODES_FILE).read_text().splitlines()
    assert len(lines) == 1 + len(jobs)


def children(pid):
    return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]


@pytest.mark.slow
def test_a_killed_evaluation_resumes_to_the_summary_of_an_uninterrupted_one(tmp_path):
    command = [sys.executable, "-m", "localnav_ros.cli", "eval", "objectnav", "--decider", "teacher", "--split", "val",
               "--episodes", "3", "--seed", "7", "--max-leg-s", "30"]
    whole = subprocess.run([*command, "--out", str(tmp_path / "whole"), "--workers", "1"], capture_output=True, text=True)
    assert whole.returncode == 0, whole.stderr
    killed = tmp_path / "killed"
    process = subprocess.Popen([*command, "--out", str(killed), "--workers", "2"], stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
    log = killed / EPISODES_FILE
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and process.poll() is None:
        if log.is_file() and len(log.read_text().splitlines()) >= 2:  # the header and one episode
            break
        time.sleep(0.05)
    workers = children(process.pid)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and any(Path(f"/proc/{w}").exists() for w in workers):
        time.sleep(0.1)
    assert workers and not any(Path(f"/proc/{w}").exists() for w in workers)  # no worker runs on
    assert not (killed / "summary.json").exists()
    done = len(log.read_text().splitlines()) - 1
    assert 1 <= done < 3
    resumed = subprocess.run([*command, "--out", str(killed), "--resume", "--workers", "2"], capture_output=True,
                             text=True)
    assert resumed.returncode == 0, resumed.stderr
    assert f" {done}/3 " in resumed.stderr  # the progress bar starts at the episodes already done
    assert outcomes(json.loads((killed / "summary.json").read_text())) == \
        outcomes(json.loads((tmp_path / "whole" / "summary.json").read_text()))


@pytest.mark.slow
def test_a_local_ray_instance_gives_the_same_outcomes(jobs, tmp_path):
    ray = make_executor(1, "local")  # Ray is the [cluster] extra, which make setup installs
    try:
        on_ray = evaluate(jobs[:2], tmp_path / "ray", ray)
    finally:
        ray.close()
    here = evaluate(jobs[:2], tmp_path / "here", SerialExecutor())
    assert outcomes(on_ray) == outcomes(here)
