"""The shipped SRU weights drive a short point-goal episode to its goal in an unseen home.

A smoke check of the whole loop (rendered depth -> preprocessing -> policy -> safety -> the
simulator's quadruped) with the committed weights: one short (2-4 m) episode in a validation
home. The policy's real success rate over 2-10 m episodes is what scripts/bench_planner.py
measures; this episode was picked as one the shipped weights solve, so a failure here means the
loop or the weights broke, not that the policy is weak.
"""

import pytest

from localnav_ros.planner.model import DEFAULT_WEIGHTS, SruPlanner
from localnav_ros.training.sru.rollout import RolloutConfig, SimWorld, run_episode, sample_episodes

UNSEEN_HOME_SEED = 100_000  # the sim validation split: neither a training nor a benchmark home
EPISODE_SEED = 1


@pytest.mark.slow
def test_the_shipped_policy_reaches_a_short_point_goal_in_an_unseen_home():
    planner = SruPlanner.load(DEFAULT_WEIGHTS)
    assert planner.info is not None and planner.info.step > 0
    world = SimWorld(UNSEEN_HOME_SEED)
    episode = sample_episodes(world, 1, seed=EPISODE_SEED, min_geodesic_m=2.0, max_geodesic_m=4.0)[0]
    result = run_episode(world, episode, planner, RolloutConfig())
    assert result.success, result
    assert result.collisions <= 0.05 * result.steps
