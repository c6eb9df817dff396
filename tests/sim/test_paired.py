"""Paired comparison of two evaluations: pairing by episode, the interval, McNemar's p."""

import pytest

from localnav_ros.sim.errors import SimError
from localnav_ros.sim.paired import paired_difference


def episodes(successes, queries, ids=None):
    ids = ids or [f"e{i}" for i in range(len(successes))]
    return [{"episode_id": i, "success": s, "queries": q} for i, s, q in zip(ids, successes, queries)]


def test_episodes_pair_by_id_whatever_their_order():
    a = episodes([True, False, False, True], [5, 9, 9, 4])
    b = list(reversed(episodes([True, True, True, True], [5, 6, 7, 4])))
    row = paired_difference(a, b, "success")
    assert (row.episodes, row.mean_a, row.mean_b, row.difference) == (4, 0.5, 1.0, 0.5)
    assert (row.only_a, row.only_b) == (0, 2) and row.mcnemar_p == pytest.approx(0.5)
    assert row.low <= row.difference <= row.high <= 1.0


def test_a_numeric_field_has_an_interval_and_no_discordant_pairs():
    a = episodes([True] * 20, [10] * 20)
    b = episodes([True] * 20, [7] * 10 + [9] * 10)
    row = paired_difference(a, b, "queries")
    assert row.difference == pytest.approx(-2.0) and row.only_a is None and row.mcnemar_p is None
    assert -3.0 <= row.low < -2.0 < row.high <= -1.0
    assert paired_difference(a, b, "queries", seed=3).low == paired_difference(a, b, "queries", seed=3).low


def test_a_clear_difference_on_many_episodes_is_significant():
    a = episodes([False] * 30 + [True] * 10, [1] * 40)
    b = episodes([True] * 40, [1] * 40)
    row = paired_difference(a, b, "success")
    assert row.mcnemar_p < 1e-6 and row.low > 0.5


def test_episodes_started_at_the_goal_and_unshared_ones_are_left_out():
    a = episodes([True, True], [1, 1], ids=["x", "y"]) + [{"episode_id": "z", "success": True, "queries": 1,
                                                            "started_at_goal": True}]
    b = episodes([False, True, False], [1, 1, 1], ids=["x", "z", "w"])
    assert paired_difference(a, b, "success").episodes == 1
    with pytest.raises(SimError, match="share no episode"):
        paired_difference(a, episodes([True], [1], ids=["q"]), "success")
    with pytest.raises(SimError, match="no field"):
        paired_difference(a, b, "spl")
