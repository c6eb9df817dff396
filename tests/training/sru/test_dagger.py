"""DAgger's labels: the expert's path to the goal, or a straight drive at the route's waypoint."""

import numpy as np
import pytest

from localnav_ros.grid import NavGrid
from localnav_ros.planner.state import planner_state
from localnav_ros.training.sru.dagger import ImitationSource
from localnav_ros.training.sru.expert import Expert, ExpertConfig, pursuit_command


def _room(robot_radius_m: float = 0.25) -> NavGrid:
    """A 6 x 4 m room (0.1 m cells) split by a wall at x = 3 m with a gap at y > 2.8 m."""
    floor = np.ones((40, 60), bool)
    blocked = np.zeros((40, 60), bool)
    blocked[:, [0, -1]] = blocked[[0, -1], :] = True
    blocked[:28, 30] = True
    return NavGrid.from_masks(floor, blocked, (0.0, 0.0), 0.1, robot_radius_m=robot_radius_m)


def _label(grids: list[NavGrid], heading_xy: tuple[float, float], toward_waypoint: bool) -> np.ndarray:
    """The label at (1.5, 1.0) facing +x for a goal at (5, 1), with heading_xy in the state."""
    source = ImitationSource(ExpertConfig(), grids, (5.0, 1.0), None, 1.0, seed=0, toward_waypoint=toward_waypoint)
    T = np.eye(4)
    T[:2, 3] = (1.5, 1.0)
    state = planner_state(T, np.zeros(3), np.zeros(3), np.zeros(3), np.array([*heading_xy, 0.0]))
    source.observe_pose(np.array([1.5, 1.0]), 0.0)
    return source.step(np.full((40, 64), 2.0, np.float32), state)


def test_a_waypoint_in_free_line_is_driven_at_straight():
    grid = _room()
    label = _label([grid], (1.5, 2.5), toward_waypoint=True)
    expected = pursuit_command(ExpertConfig(), np.array([1.5, 2.5]), np.array([1.5, 1.0]), 0.0)
    assert label == pytest.approx(expected, abs=1e-5)
    assert label[2] > 0.5  # it turns left toward the waypoint


def test_a_waypoint_behind_a_wall_falls_back_to_the_experts_path_to_the_goal():
    grid = _room()
    expert = Expert(ExpertConfig(), [grid], (5.0, 1.0)).command((1.5, 1.0), 0.0)
    assert _label([grid], (4.0, 1.0), toward_waypoint=True) == pytest.approx(expert, abs=1e-5)


def test_the_free_line_is_judged_on_the_most_inflated_grid_the_robot_is_free_on():
    wide, grid = _room(0.4), _room()
    waypoint = (2.65, 1.0)  # 0.35 m from the wall: in a free line for the robot, not with the wider margin
    straight = pursuit_command(ExpertConfig(), np.array(waypoint), np.array([1.5, 1.0]), 0.0)
    assert _label([grid], waypoint, toward_waypoint=True) == pytest.approx(straight, abs=1e-5)
    expert = Expert(ExpertConfig(), [wide, grid], (5.0, 1.0)).command((1.5, 1.0), 0.0)
    assert _label([wide, grid], waypoint, toward_waypoint=True) == pytest.approx(expert, abs=1e-5)
    assert expert != pytest.approx(straight, abs=1e-3)


def test_without_waypoint_labels_the_heading_in_the_state_is_ignored():
    grid = _room()
    expert = Expert(ExpertConfig(), [grid], (5.0, 1.0)).command((1.5, 1.0), 0.0)
    assert _label([grid], (1.5, 2.5), toward_waypoint=False) == pytest.approx(expert, abs=1e-5)
