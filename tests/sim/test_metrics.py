"""Metric formulas on hand-made episodes: SPL against a worked example, repeats, aggregation."""

import pytest

from localnav_ros.sim import SimError
from localnav_ros.sim.metrics import aggregate, count_repeats, episode_metrics, polyline_length_m, spl, summary


def test_spl_worked_example():
    # Anderson et al. 2018: SPL_i = S_i * l_i / max(p_i, l_i), averaged over episodes.
    episodes = [
        (True, 5.0, 10.0),  # twice the shortest path: 0.5
        (True, 4.0, 4.0),  # optimal: 1.0
        (False, 3.0, 2.0),  # failure: 0.0 however short
        (True, 6.0, 5.0),  # stopped early inside the success radius: capped at 1.0
    ]
    values = [spl(*e) for e in episodes]
    assert values == [0.5, 1.0, 0.0, 1.0]
    results = [episode_metrics(f"e{i}", "sofa", s, l, p) for i, (s, l, p) in enumerate(episodes)]
    agg = aggregate(results)
    assert agg["spl"] == pytest.approx(0.625)
    assert agg["success"] == pytest.approx(0.75)
    assert agg["path_length_m"] == pytest.approx(21.0 / 4)


def test_spl_rejects_negative_or_infinite_lengths():
    with pytest.raises(SimError, match="finite non-negative"):
        spl(True, float("inf"), 3.0)


def test_repeats_count_returns_to_visited_objects():
    assert count_repeats([3, 5, 3, 3, 7, 5]) == 3
    assert count_repeats([]) == 0


def test_queries_tokens_and_latency_are_per_query_means():
    m = episode_metrics(
        "e", "piano", True, 4.0, 8.0, query_prompt_tokens=[90, 250], query_generated_tokens=[10, 50],
        query_prompt_seconds=[0.25, 0.5], query_generation_seconds=[0.75, 1.5], navigated_object_ids=[2, 2],
        collisions=3, runtime_s=9.0,
    )
    assert (m.queries, m.repeats, m.tokens_per_query, m.generated_tokens_per_query) == (2, 1, 200.0, 30.0)
    assert (m.decision_seconds, m.collisions) == (1.5, 3)
    assert (m.prompt_seconds, m.generation_seconds, m.runtime_s) == (0.75, 2.25, 9.0)
    with pytest.raises(SimError, match="one of each per query"):
        episode_metrics("e", "piano", True, 4.0, 8.0, query_generated_tokens=[1], query_prompt_seconds=[1.0])


def test_summary_has_one_entry_per_episode_and_the_means():
    results = [episode_metrics("a", "bed", True, 2.0, 4.0), episode_metrics("b", "bed", False, 2.0, 4.0)]
    s = summary(results)
    assert [e["episode_id"] for e in s["episodes"]] == ["a", "b"]
    assert set(s["episodes"][0]) >= {
        "goal",
        "success",
        "spl",
        "queries",
        "repeats",
        "tokens_per_query",
        "generated_tokens_per_query",
        "decision_seconds",
        "path_length_m",
        "collisions",
        "prompt_seconds",
        "generation_seconds",
        "runtime_s",
    }
    assert s["aggregate"]["spl"] == pytest.approx(0.25) and s["aggregate"]["episodes"] == 2
    with pytest.raises(SimError, match="no episode results"):
        aggregate([])


def test_polyline_length():
    assert polyline_length_m([(0, 0, 0), (0, 3, 4)]) == pytest.approx(5.0)


def test_episodes_that_start_inside_the_success_zone_are_counted_apart():
    at_goal = episode_metrics("a", "bed", True, 0.0, 0.0)
    results = [at_goal, episode_metrics("b", "bed", False, 3.0, 4.0)]
    assert at_goal.started_at_goal and not results[1].started_at_goal
    agg = aggregate(results)
    assert (agg["success"], agg["episodes"], agg["started_at_goal"]) == (0.0, 1.0, 1.0)
    with pytest.raises(SimError, match="nothing to score"):
        aggregate([at_goal])
