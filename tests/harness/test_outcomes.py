"""Speed-ups change no outcome: val episodes recorded before them end the same way today.

tests/resources/closed_loop_outcomes.json holds success, queries, path length and SPL of teacher
episodes and one embedded-model episode as the code before the speed-ups of issue 40 ran them
(the commit is in the file). Any change to what an episode computes fails here, whichever
optimisation caused it. They were recorded before the target checks existed, so they are off here.
A deliberate change of the teacher's rules re-records its set; the file says when and what changed.
"""

import json
from pathlib import Path

import pytest

from localnav_ros.harness.evaluation import episode_jobs, run_job
from localnav_ros.harness.runner import RunConfig, decider_overrides
from localnav_ros.harness.scenarios import episode_tasks

RECORDED = json.loads((Path(__file__).resolve().parents[1] / "resources" / "closed_loop_outcomes.json").read_text())


@pytest.mark.slow
@pytest.mark.parametrize("recorded", RECORDED["sets"], ids=lambda s: s["decider"])
def test_episodes_end_as_they_did_before_the_speed_ups(recorded):
    navigator = {"max_queries": 25, "check_before_done": False, "check_on_arrival": False}
    config = RunConfig(decider=decider_overrides(recorded["decider"]), navigator=navigator,
                       seed=0)
    tasks = episode_tasks(recorded["split"], recorded["episodes"], recorded["seed"], recorded["episodes_per_home"])
    jobs = episode_jobs(tasks, config)[:len(recorded["outcomes"])]  # a set's first episodes
    for job, expected in zip(jobs, recorded["outcomes"], strict=True):
        (entry,) = run_job(job)
        assert (entry["episode_id"], entry["success"], entry["queries"]) == \
            (expected["episode_id"], expected["success"], expected["queries"])
        assert (entry["path_length_m"], entry["spl"]) == pytest.approx((expected["path_length_m"], expected["spl"]),
                                                                       rel=1e-9), expected["episode_id"]
