"""ObjectNav episodes: reachable goals, valid goal sets, view points, success, splits, sequences."""

import math

import numpy as np
import pytest

from localnav_ros.sim import SimError
from localnav_ros.sim.agents import BodyPose, teleport_poses
from localnav_ros.sim.episodes import (
    PERSON_ON_CHAIR_GOAL,
    SPLIT_HOME_SEEDS,
    episode_set,
    episodes_for_home,
    goal_for_text,
    is_success,
    make_episode,
    sample_start,
    sequential_task,
    shortest_route,
)
from localnav_ros.sim.home import generate_home
from localnav_ros.sim.metrics import spl
from localnav_ros.sim.render import LineOfSight
from localnav_ros.sim.routes import floor_grids, route_length_m


@pytest.fixture(scope="module")
def val_episodes():
    return episode_set("val", 6, seed=3, episodes_per_home=3)


def test_episode_sets_are_deterministic_and_drawn_from_the_split(val_episodes):
    again = episode_set("val", 6, seed=3, episodes_per_home=3)
    assert again == val_episodes
    assert all(e.home_seed in SPLIT_HOME_SEEDS["val"] and e.split == "val" for e in val_episodes)
    assert not set(SPLIT_HOME_SEEDS["train"]) & set(SPLIT_HOME_SEEDS["val"])
    assert not set(SPLIT_HOME_SEEDS["val"]) & set(SPLIT_HOME_SEEDS["test"])


def test_valid_goal_set_is_every_matching_object(val_episodes):
    for e in val_episodes:
        home = generate_home(e.home_seed)
        assert set(e.goal_object_ids) == {o.id for o in home.objects if e.goal.matches(o)}


def test_following_the_shortest_route_succeeds_with_spl_one(val_episodes):
    for e in val_episodes:
        home = generate_home(e.home_seed)
        grids, los = floor_grids(home), LineOfSight(home)
        assert e.geodesic_m >= 2.0 and math.isfinite(e.geodesic_m) and e.view_points_m
        route = shortest_route(home, grids, e.start, e.view_points_m)
        end = teleport_poses(route, 0.5)[-1]
        assert is_success(home, e, end, los)
        assert not is_success(home, e, e.start, los)
        assert spl(True, e.geodesic_m, route_length_m(route)) == pytest.approx(1.0)


def test_strict_success_needs_a_quarter_metre():
    home = generate_home(7, required=("chair with a person sitting on it",))
    grids, los = floor_grids(home), LineOfSight(home)
    ep = make_episode(home, grids, los, PERSON_ON_CHAIR_GOAL, sample_start(np.random.default_rng(0), home, grids), "e")
    assert len(ep.goal_object_ids) == 1
    chair = home.object(ep.goal_object_ids[0])

    def gap(p):
        dx = max(chair.bbox_min_m[0] - p[0], p[0] - chair.bbox_max_m[0], 0.0)
        dy = max(chair.bbox_min_m[1] - p[1], p[1] - chair.bbox_max_m[1], 0.0)
        return math.hypot(dx, dy)

    assert ep.view_points_m and all(gap(p) <= 1.0 for p in ep.view_points_m)
    for p in ep.view_points_m:
        pose = BodyPose(p[0], p[1], 0.0)
        assert is_success(home, ep, pose) and is_success(home, ep, pose, strict=True) == (gap(p) <= 0.25)
    assert not is_success(home, ep, BodyPose(chair.bbox_max_m[0] + 0.6, chair.position_m[1], 0.0), strict=True)


def test_a_goal_the_home_lacks_raises():
    home = generate_home(1)
    grids, los = floor_grids(home), LineOfSight(home)
    with pytest.raises(SimError, match="no object in home"):
        make_episode(home, grids, los, goal_for_text("grand harp"), BodyPose(1.0, 1.0, 0.0), "x")


def test_goal_texts_map_to_labels_and_attributes():
    assert goal_for_text("tv monitor").label == "tv_monitor"
    red = goal_for_text("red sofa")
    assert (red.label, red.attributes) == ("sofa", ("red",))
    assert goal_for_text("chair with a person sitting on it") == PERSON_ON_CHAIR_GOAL


def test_sequential_task_legs_start_where_the_previous_ended():
    home = generate_home(7, required=("sofa", "bathtub", "person sitting at a table"))
    grids = floor_grids(home)
    start = sample_start(np.random.default_rng(1), home, grids, room_label="bathroom")
    assert home.room_at(start.xy).label == "bathroom"
    task = sequential_task(home, ["sofa", "bathtub", "person sitting at a table"], start, "t")
    assert [leg.goal_text for leg in task.legs] == ["sofa", "bathtub", "person sitting at a table"]
    for prev, leg in zip(task.legs, task.legs[1:]):
        assert leg.start.xy in {(p[0], p[1]) for p in prev.view_points_m}


def test_two_floor_homes_give_reachable_episodes():
    home = generate_home(11, two_floors=True)
    eps = episodes_for_home(home, 4, seed=0, two_floors=True)
    assert all(math.isfinite(e.geodesic_m) for e in eps)


def test_unknown_split_is_rejected():
    with pytest.raises(SimError, match="split 'dev'"):
        episode_set("dev", 1, seed=0)
