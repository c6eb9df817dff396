"""Episode runs: privileged teleports and low-level steps end in the same metrics."""

import math

import pytest

from localnav_ros.sim import SimError
from localnav_ros.sim.agents import HandheldAgent, QuadrupedAgent
from localnav_ros.sim.episode_run import EpisodeRun
from localnav_ros.sim.episodes import episodes_for_home, shortest_route
from localnav_ros.sim.routes import floor_grids


@pytest.fixture(scope="module")
def setting(homes):
    home = homes[4]
    return home, floor_grids(home), episodes_for_home(home, 2, seed=5)


def test_teleporting_to_the_nearest_view_point_scores_spl_one(setting):
    home, grids, episodes = setting
    ep = episodes[0]
    run = EpisodeRun(home, ep, HandheldAgent(home, grids, ep.start))
    end = shortest_route(home, grids, ep.start, ep.view_points_m)[-1]
    poses = run.teleport_to(end[:2])
    assert all(math.dist(a.xy, b.xy) <= 0.5 + 1e-9 for a, b in zip(poses, poses[1:]))
    m = run.finish(query_prompt_tokens=[100], query_generated_tokens=[20], query_prompt_seconds=[0.3],
                   query_generation_seconds=[0.5], navigated_object_ids=[ep.goal_object_ids[0]])
    assert m.success and m.spl == pytest.approx(1.0, abs=0.02) and m.queries == 1 and m.collisions == 0


def test_a_run_that_stops_at_the_start_fails(setting):
    home, grids, episodes = setting
    run = EpisodeRun(home, episodes[1], HandheldAgent(home, grids, episodes[1].start))
    m = run.finish()
    assert not m.success and m.spl == 0.0 and m.path_length_m == 0.0


def test_low_level_driving_into_a_wall_counts_collisions_and_path(setting):
    home, grids, episodes = setting
    ep = episodes[0]
    run = EpisodeRun(home, ep, QuadrupedAgent(grids, ep.start), eye_height_m=0.6)
    for _ in range(200):
        run.agent.step((1.0, 0.0, 0.0), 0.1)
    m = run.finish()
    assert m.collisions > 0 and m.path_length_m == pytest.approx(run.agent.path_length_m) and m.path_length_m > 0


def test_an_episode_of_another_home_is_rejected(setting, homes):
    home, grids, episodes = setting
    with pytest.raises(SimError, match="belongs to home"):
        EpisodeRun(homes[0], episodes[0], HandheldAgent(homes[0], floor_grids(homes[0]), episodes[0].start))
