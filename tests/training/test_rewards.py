"""The E-RLVR reward against worked examples, each term at its boundaries."""

import dataclasses
import math
from pathlib import Path

import pytest

from localnav_ros.training import (
    RewardConfig,
    StepOutcome,
    TrainingError,
    brevity_reward,
    config_from_yaml,
    done_reward,
    exploration_reward,
    group_rewards,
    navigation_reward,
    score_outcome,
    short_success_terms,
)

CONFIG = RewardConfig(target_tokens=32, max_tokens=256, exp_norm_nodes=20, found_bonus=1.0)
REWARD_YAML = Path(__file__).resolve().parents[2] / "config" / "training" / "reward.yaml"


@pytest.mark.parametrize(("state", "expected"), [("success", 1.0), ("failure", -1.0), ("running", 0.0)])
def test_done_term_is_plus_one_minus_one_or_zero(state, expected):
    assert done_reward(state) == expected


@pytest.mark.parametrize(
    ("before_m", "after_m", "expected"),
    [
        (4.0, 2.0, 0.5),     # half-way there
        (4.0, 0.0, 1.0),     # reached the goal
        (4.0, 4.0, 0.0),     # no progress
        (4.0, 6.0, -0.5),    # walked away
        (4.0, 12.0, -1.0),   # clipped at -1
        (0.0, 3.0, 0.0),     # already at the goal: nothing to normalise by
    ],
)
def test_navigation_term_is_clipped_normalised_progress(before_m, after_m, expected):
    assert navigation_reward(True, before_m, after_m) == pytest.approx(expected)


def test_navigation_term_is_zero_while_the_goal_is_unknown():
    assert navigation_reward(False, 4.0, 0.0) == 0.0


@pytest.mark.parametrize(("new_nodes", "expected"), [(0, 0.0), (5, 0.25), (20, 1.0), (60, 1.0)])
def test_exploration_term_normalises_new_nodes_and_saturates(new_nodes, expected):
    assert exploration_reward(False, False, new_nodes, CONFIG) == pytest.approx(expected)


def test_finding_the_goal_pays_the_bonus_whatever_the_node_count():
    assert exploration_reward(False, True, 0, RewardConfig(found_bonus=0.7)) == pytest.approx(0.7)


def test_exploration_term_is_zero_once_the_goal_is_known():
    assert exploration_reward(True, True, 50, CONFIG) == 0.0


@pytest.mark.parametrize(
    ("tokens", "expected"),
    [(0, 1.0), (32, 1.0), (33, 1.0 - 2.0 / 224), (144, 0.0), (255, -1.0 + 2.0 / 224), (256, -1.0), (1000, -1.0)],
)
def test_brevity_term_is_one_to_target_then_linear_to_minus_one_at_max(tokens, expected):
    assert brevity_reward(tokens, CONFIG) == pytest.approx(expected)


@pytest.mark.parametrize("tokens", [0, 16, 32, 144, 256])
def test_an_answer_without_an_allowed_action_earns_the_worst_brevity_whatever_its_length(tokens):
    assert brevity_reward(tokens, CONFIG, valid_answer=False) == -1.0


def test_a_short_broken_answer_scores_below_a_long_valid_one_that_changed_nothing():
    broken = score_outcome(StepOutcome("running", False, False, 5.0, 5.0, 0, 16, valid_answer=False), CONFIG)
    valid = score_outcome(StepOutcome("running", False, False, 5.0, 5.0, 0, 128), CONFIG)
    assert broken.total == pytest.approx(0.25 * -1.0)
    assert broken.total < valid.total


def test_total_weighs_the_terms_two_one_one_quarter():
    success = StepOutcome("success", True, True, 2.0, 0.0, 3, 32)
    components = score_outcome(success, CONFIG)
    assert (components.done, components.nav, components.exp, components.brevity) == (1.0, 1.0, 0.0, 1.0)
    assert components.total == pytest.approx(2.0 * 1 + 1.0 * 1 + 1.0 * 0 + 0.25 * 1)
    wandering = StepOutcome("running", False, False, 5.0, 5.0, 10, 256)
    components = score_outcome(wandering, CONFIG)
    assert components.total == pytest.approx(1.0 * 0.5 + 0.25 * -1.0)
    failed = StepOutcome("failure", True, True, 2.0, 3.0, 0, 144)
    assert score_outcome(failed, CONFIG).total == pytest.approx(2.0 * -1 + 1.0 * -0.5 + 0.25 * 0.0)


def test_shipped_reward_config_holds_the_paper_weights():
    config = config_from_yaml(RewardConfig, REWARD_YAML)
    assert (config.w_done, config.w_nav, config.w_exp, config.w_brevity) == (2.0, 1.0, 1.0, 0.25)


def test_brevity_needs_target_below_max():
    with pytest.raises(TrainingError, match="target_tokens < max_tokens, got 64 and 64"):
        RewardConfig(target_tokens=64, max_tokens=64)


def test_unknown_episode_state_is_rejected():
    with pytest.raises(TrainingError, match="'crashed' not in"):
        StepOutcome("crashed", False, False, 1.0, 1.0, 0, 1)


def test_short_success_pays_only_good_answers_for_being_short():
    terms = short_success_terms([2.0, 2.0, 0.0, -2.0, 0.5], [40, 80, 10, 10, 60], [True, True, True, True, True])
    assert terms[0] > terms[4] > terms[1] > 0.0  # shorter success, higher term
    assert terms[2] == terms[3] == 0.0  # the length of an answer that gained nothing does not count
    assert short_success_terms([1.0], [70], [True]) == [0.5]
    assert short_success_terms([1.0, 1.0], [70, 70], [True, True]) == [0.5, 0.5]


def test_short_success_keeps_a_broken_answer_below_every_valid_one():
    terms = short_success_terms([0.0, 0.0, 1.0], [10, 90, 120], [False, True, True])
    assert terms[0] == -1.0 and terms[1] == 0.0 and terms[2] == 0.5


def test_group_rewards_recompute_the_totals_only_for_short_success():
    config = RewardConfig()
    group = [
        score_outcome(StepOutcome("success", True, True, 1.0, 0.0, 0, 40), config),
        score_outcome(StepOutcome("success", True, True, 1.0, 0.0, 0, 120), config),
        score_outcome(StepOutcome("running", False, False, 0.0, 0.0, 0, 20), config),
    ]
    assert group_rewards(group, config) == group
    shaped = group_rewards(group, dataclasses.replace(config, length_term="short_success"))
    assert [c.brevity for c in shaped] == pytest.approx([1 - 1 / (1 + math.exp(1)), 1 - 1 / (1 + math.exp(-1)), 0.0])
    assert [c.total for c in shaped] == pytest.approx([3.0 + 0.25 * c.brevity for c in shaped[:2]] + [0.0])


def test_unknown_length_term_is_rejected():
    with pytest.raises(TrainingError, match="length_term"):
        RewardConfig(length_term="shorter")
