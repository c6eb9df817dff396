"""The privileged expert: pure pursuit toward a target and descent around a wall on a real NavGrid."""

import numpy as np
import pytest

from localnav_ros.grid import NavGrid, descend
from localnav_ros.planner.errors import PlannerError
from localnav_ros.training.sru.expert import Expert, ExpertConfig, pursuit_command


def _room(gap: bool) -> NavGrid:
    """A 6 x 4 m room (0.1 m cells) split by a wall at x = 3 m, with a gap at y > 3 m if gap."""
    floor = np.ones((40, 60), bool)
    blocked = np.zeros((40, 60), bool)
    blocked[:, [0, -1]] = blocked[[0, -1], :] = True
    blocked[: 28 if gap else 40, 30] = True
    return NavGrid.from_masks(floor, blocked, (0.0, 0.0), 0.1, robot_radius_m=0.25)


def test_a_target_straight_ahead_gives_full_forward_speed_and_no_turn():
    config = ExpertConfig()
    vx, vy, wz = pursuit_command(config, np.array([2.0, 0.0]), np.array([0.0, 0.0]), 0.0)
    assert vx == pytest.approx(config.max_forward_mps) and vy == pytest.approx(0.0) and wz == pytest.approx(0.0)


def test_a_target_behind_the_robot_makes_it_turn_in_place_toward_it():
    vx, vy, wz = pursuit_command(ExpertConfig(), np.array([-5.0, 0.5]), np.array([0.0, 0.0]), 0.0)
    assert (vx, vy) == (0.0, 0.0) and wz > 0.0


def test_descent_walks_the_lookahead_length_toward_the_goal():
    grid = _room(gap=True)
    dist = grid.distance_field([(1.0, 1.0)])
    start = grid.cell((2.0, 1.0))
    end = descend(grid, dist, start, 0.6)
    assert dist[end] == pytest.approx(dist[start] - 0.6, abs=0.05)
    assert descend(grid, dist, start, 50.0) == grid.cell(grid.nearest_free((1.0, 1.0)))


def test_the_expert_heads_for_the_gap_rather_than_straight_at_the_goal_behind_the_wall():
    grid = _room(gap=True)
    # Robot facing the goal (+x) at y = 1 m; the wall's gap is at y > 3 m, so the expert turns left.
    vx, vy, wz = Expert(ExpertConfig(), [grid], (4.5, 1.0)).command((1.5, 1.0), 0.0)
    assert wz > 0.5


def test_an_unreachable_goal_raises_with_both_points():
    expert = Expert(ExpertConfig(), [_room(gap=False)], (4.5, 1.0))
    with pytest.raises(PlannerError, match=r"\(1.5, 1.0\).*\(4.5, 1.0\)"):
        expert.command((1.5, 1.0), 0.0)


def test_in_a_pocket_sealed_on_the_least_inflated_grid_the_expert_steers_out_on_another():
    """A 2.1 m block with a 0.9 m hole: the hole is free but sealed at 0.25 m inflation and
    filled at 0.5 m. A DAgger rollout once pushed the robot beside such a pocket, and the expert
    raised there; now it steers from the 0.5 m grid's nearest free cell, behind the robot."""
    floor = np.ones((60, 60), bool)
    blocked = np.zeros((60, 60), bool)
    blocked[:, [0, -1]] = blocked[[0, -1], :] = True
    blocked[20:41, 20:41] = True
    blocked[26:35, 26:35] = False
    grids = [NavGrid.from_masks(floor, blocked, (0.0, 0.0), 0.1, robot_radius_m=r) for r in (0.5, 0.25)]
    xy = (2.75, 3.05)
    assert np.isinf(grids[1].distance_field([(5.0, 5.0)])[grids[1].cell(grids[1].nearest_free(xy))])
    vx, vy, wz = Expert(ExpertConfig(), grids, (5.0, 5.0)).command(xy, 0.0)
    assert (vx, vy) == (0.0, 0.0) and wz > 0.5
