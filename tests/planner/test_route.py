"""The route: seen obstacles on a grid, a shortest path around them, a waypoint a lookahead down it."""

import tracemalloc

import numpy as np
import pytest

from localnav_ros.planner.errors import PlannerError
from localnav_ros.planner.route import Route, RouteConfig

S = 1_000_000_000


def _wall(x_m: float, y_from_m: float, y_to_m: float) -> np.ndarray:
    """Points (N, 2) every 5 cm along x = x_m."""
    y = np.arange(y_from_m, y_to_m, 0.05)
    return np.stack([np.full_like(y, x_m), y], axis=1)


def _route(goal_xy: tuple[float, float], points: np.ndarray | None = None) -> Route:
    route = Route(RouteConfig(), inflation_m=0.25)
    route.reset(np.zeros(2), np.array(goal_xy))
    if points is not None:
        route.add(points, np.eye(4))
    return route


def _crosses_wall(a: np.ndarray, b: np.ndarray, x_m: float, y_from_m: float, y_to_m: float) -> bool:
    if (a[0] - x_m) * (b[0] - x_m) > 0.0:
        return False
    y = a[1] + (b[1] - a[1]) * (x_m - a[0]) / (b[0] - a[0])
    return y_from_m <= y <= y_to_m


def test_with_nothing_seen_the_waypoint_lies_a_lookahead_toward_the_goal():
    base = np.array([0.05, 0.05])
    waypoint = _route((6.0, 0.05)).waypoint(base, 0)
    assert np.linalg.norm(waypoint - base) == pytest.approx(1.5, abs=0.15)
    assert waypoint[1] == pytest.approx(0.05, abs=0.1)


def test_a_seen_wall_between_base_and_goal_sends_the_waypoint_around_its_near_end():
    """The wall runs from y = -3 to y = 0.5 at x = 2: the short way round is its upper end."""
    base = np.array([0.05, 0.05])
    waypoint = _route((5.0, 0.05), _wall(2.0, -3.0, 0.5)).waypoint(base, 0)
    assert waypoint[1] > 0.3
    assert not _crosses_wall(base, waypoint, 2.0, -3.3, 0.8)  # in line of sight, inflation included


def test_points_beyond_range_are_not_mapped():
    base = np.array([0.05, 0.05])
    beyond = _route((6.0, 0.05), _wall(4.5, -3.0, 3.0)).waypoint(base, 0)  # farther than range_m 4
    np.testing.assert_allclose(beyond, _route((6.0, 0.05)).waypoint(base, 0))


def test_obstacles_seen_after_a_plan_count_from_the_next_replan():
    base = np.array([0.05, 0.05])
    route = _route((5.0, 0.05))
    straight = route.waypoint(base, 0)
    route.add(_wall(1.0, -3.0, 0.5), np.eye(4))
    np.testing.assert_allclose(route.waypoint(base, S // 2), straight)
    assert route.waypoint(base, S)[1] > 0.3  # replan_s 1 s: now around the wall


def test_with_every_way_closed_the_route_forgets_its_marks():
    """nav2's clear-costmap recovery: a ring of marks around the base (someone walked across
    the door, say) is dropped, and what the camera sees next is mapped again."""
    ring = np.stack([np.cos(a) * np.array([1.0, 0.0]) + np.sin(a) * np.array([0.0, 1.0])
                     for a in np.linspace(0.0, 2.0 * np.pi, 200)])
    route = _route((5.0, 0.05), ring)
    base = np.array([0.05, 0.05])
    waypoint = route.waypoint(base, 0)
    assert np.linalg.norm(waypoint - base) == pytest.approx(1.5, abs=0.15)
    assert waypoint[1] == pytest.approx(0.05, abs=0.1)
    route.add(_wall(2.0, -3.0, 0.5), np.eye(4))
    assert route.waypoint(base, S)[1] > 0.3


def test_off_the_grid_the_route_starts_again_around_the_base():
    """After a jump of the odom frame, say: the old map is forgotten, not read in the wrong place."""
    route = _route((5.0, 0.05), _wall(2.0, -3.0, 3.0))
    base = np.array([30.05, 0.05])
    waypoint = route.waypoint(base, 0)
    assert np.linalg.norm(waypoint - base) == pytest.approx(1.5, abs=0.15)
    assert waypoint[0] < base[0]


def test_a_far_goal_gets_a_bounded_grid_that_rolls_on_with_the_base():
    goal = np.array([1000.0, 1000.0])
    tracemalloc.start()
    route = _route(tuple(goal))
    peak_bytes = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak_bytes < 10e6  # the whole box would be 10^8 cells
    toward = goal / np.linalg.norm(goal)
    for base in (np.array([0.05, 0.05]), toward * 27.5):  # the second 0.7 m from the grid's far corner
        waypoint = route.waypoint(base, 0)
        assert np.linalg.norm(waypoint - base) == pytest.approx(1.5, abs=0.15)
        assert np.dot(waypoint - base, toward) > 1.3


def test_a_grid_side_within_twice_the_margin_is_refused():
    with pytest.raises(PlannerError, match="max_side_m"):
        RouteConfig(margin_m=4.0, max_side_m=8.0)


def test_a_new_goal_forgets_the_map():
    base = np.array([0.05, 0.05])
    route = _route((5.0, 0.05), _wall(2.0, -3.0, 0.5))
    route.reset(np.zeros(2), np.array([5.0, 0.05]))
    assert route.waypoint(base, 0)[1] == pytest.approx(0.05, abs=0.1)
