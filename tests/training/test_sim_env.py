"""The closed-loop simulator as the GRPO environment: prompts, independent forks, ground-truth outcomes."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from localnav_ros.decider import DeciderConfig, make_backend
from localnav_ros.training import GrpoConfig, RewardConfig, TrainingError, build_policy, outcome_scorer, run_grpo
from localnav_ros.training.grpo import Completion
from localnav_ros.training.sim_env import SimEpisodeEnv, new_episode, new_late_episode

pytestmark = pytest.mark.slow  # each test runs the whole graph in a simulated home


def teacher_answer(env: SimEpisodeEnv) -> Completion:
    """What the scripted teacher answers the waiting prompt with."""
    answer = make_backend(DeciderConfig(backend="teacher")).decide(env.decision_input()).raw_text
    return Completion(answer, 40)


def test_the_teacher_solves_an_episode_and_each_outcome_is_the_ground_truth():
    env = new_episode(0)
    assert "refrigerator" in env.prompt()
    outcomes = []
    while not env.finished():
        outcomes.append(env.execute(teacher_answer(env)))
    assert [o.episode_state for o in outcomes] == ["running"] * (len(outcomes) - 1) + ["success"]
    assert outcomes[0].new_nodes > 50 and not outcomes[0].goal_in_graph_before  # the first look-around maps a room
    found = next(i for i, o in enumerate(outcomes) if o.goal_in_graph_after)
    assert all(o.goal_in_graph_before for o in outcomes[found + 1:])
    assert outcomes[-1].distance_after_m < 1.0  # done() where the simulator scores success
    assert env.run.results[0].success and env.run.results[0].queries == len(outcomes)
    with pytest.raises(TrainingError, match="has ended"):
        env.prompt()


def test_a_fork_runs_apart_from_its_parent():
    env = new_episode(0)
    prompt = env.prompt()
    branch = env.fork()
    stopped = branch.execute(Completion("<ACTION> done() </ACTION>", 8))
    assert stopped.episode_state == "failure" and branch.finished()  # done() at the start fails
    assert not env.finished() and env.prompt() == prompt and env.run.results == []
    garbled = env.fork().execute(Completion("no action here", 3))
    assert garbled.episode_state == "running" and not garbled.goal_in_graph_after  # an invalid answer is asked again
    assert not garbled.valid_answer and stopped.valid_answer
    explored = env.execute(teacher_answer(env))
    assert explored.episode_state == "running" and explored.new_nodes > 0 and env.prompt() != prompt
    assert explored.valid_answer


def test_a_late_episode_hands_over_where_the_teacher_would_stop():
    env = new_late_episode(0)  # seed 0 draws a prefix of 6 decisions; the teacher's episode is shorter
    assert not env.finished() and env.run.results == []
    assert "done(" in teacher_answer(env).text
    assert env.fork().execute(teacher_answer(env)).episode_state == "success"
    assert env.fork().execute(Completion("<ACTION> find_new_rooms() </ACTION>", 8)).episode_state == "running"


def test_an_episode_with_more_than_one_goal_is_refused():
    from localnav_ros.harness.scenarios import scenario

    home, task = scenario("handheld_four_targets").build(0)
    with pytest.raises(TrainingError, match="4 goals"):
        SimEpisodeEnv(home, task)


def test_one_grpo_step_in_the_simulator(tiny_model, tiny_tokenizer, tmp_path):
    config = GrpoConfig(steps=1, group_size=2, max_new_tokens=8, seed=0)
    policy = build_policy(tiny_model, config)
    result = run_grpo(config, policy, tiny_tokenizer, new_episode, outcome_scorer(RewardConfig()), tmp_path / "rl")
    stat = result.stats[0]
    # a tiny random model never writes an action: every completion is invalid, the episode runs on,
    # and an invalid answer earns the worst brevity term however short it is: 0.25 * -1
    assert stat.mean_reward == pytest.approx(-0.25) and stat.mean_tokens <= 8
    assert (result.adapter_dir / "adapter_config.json").is_file()


def check_branches_in_workers() -> None:
    """Branches scored in two worker processes give the rewards and the forks of branches scored here."""
    from localnav_ros.harness.executors import ProcessExecutor, SerialExecutor
    from localnav_ros.training.grpo import BranchJob, score_branch

    env = new_episode(0)
    score = outcome_scorer(RewardConfig())
    completions = [teacher_answer(env), Completion("<ACTION> done() </ACTION>", 8), Completion("no action here", 3)]
    here = dict(SerialExecutor().map_unordered(score_branch, [BranchJob(score, env.fork(), c) for c in completions]))
    workers = ProcessExecutor(2)
    try:
        there = dict(workers.map_unordered(score_branch, [BranchJob(score, env.fork(), c) for c in completions]))
    finally:
        workers.close()
    assert [there[i][0] for i in range(3)] == [here[i][0] for i in range(3)]
    # The executed fork comes back, so the episode can go on from it.
    assert there[0][1].prompt() == here[0][1].prompt() != env.prompt()
    assert there[1][1].finished() and not env.finished()


def test_branches_scored_in_worker_processes_match_branches_scored_here():
    # In a fresh interpreter, as `train rl --workers` runs: a forked graph holds messages of the
    # typestore's generated classes, and tests that build another typestore rebind those names.
    code = "from tests.training.test_sim_env import check_branches_in_workers; check_branches_in_workers()"
    proc = subprocess.run([sys.executable, "-c", code], cwd=Path(__file__).resolve().parents[2], capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
