import math

import numpy as np
import pytest

from localnav_ros.closedloop.privileged import PrivilegedConfig, PrivilegedMover, wrap_angle
from localnav_ros.sim.navgrid import NavGrid


def open_grid(width_m=6.0, depth_m=4.0, wall=None):
    res = 0.1
    floor = np.ones((int(depth_m / res), int(width_m / res)), bool)
    blocked = np.zeros_like(floor)
    if wall is not None:
        blocked[:, wall[0]:wall[1]] = True
        blocked[:5, wall[0]:wall[1]] = False  # a gap at the bottom
    return NavGrid.from_masks(floor, blocked, (0.0, 0.0), res, 0.2)


def test_steps_are_half_a_metre_and_end_on_the_goal_facing_its_heading():
    mover = PrivilegedMover(open_grid(), 0.55, 2.05, 0.0)
    assert mover.set_goal((4.55, 2.05), math.pi / 2)
    positions = []
    while mover.busy:
        mover.step()
        positions.append((mover.x, mover.y))
    steps = [math.dist(a, b) for a, b in zip([(0.55, 2.05)] + positions, positions)]
    assert max(steps) <= 0.5 + 1e-9
    assert math.dist(positions[-1], (4.55, 2.05)) < 0.11
    assert mover.yaw == pytest.approx(math.pi / 2)
    assert mover.travelled_m == pytest.approx(4.0, abs=0.15)


def test_paths_go_around_walls_and_unreachable_goals_are_refused():
    mover = PrivilegedMover(open_grid(wall=(28, 32)), 1.0, 3.5, 0.0)
    assert mover.set_goal((5.0, 3.5), None)
    while mover.busy:
        mover.step()
    assert mover.travelled_m > 4.0 + 1.0  # the detour through the gap
    walled = PrivilegedMover(NavGrid.from_masks(np.ones((40, 60), bool), _column(40, 60, 30), (0.0, 0.0), 0.1, 0.2), 1.0, 2.0, 0.0)
    assert not walled.set_goal((5.0, 2.0), None)
    assert walled.failed_goals == 1 and not walled.busy


def _column(rows, cols, at):
    mask = np.zeros((rows, cols), bool)
    mask[:, at - 2:at + 2] = True
    return mask


def test_a_look_around_turns_a_full_circle_in_equal_steps():
    mover = PrivilegedMover(open_grid(), 1.0, 1.0, 0.3, PrivilegedConfig(turn_step_rad=math.radians(60)))
    mover.look_around()
    yaws = []
    while mover.busy:
        mover.step()
        yaws.append(mover.yaw)
    assert len(yaws) == 6
    assert wrap_angle(yaws[-1] - 0.3) == pytest.approx(0.0, abs=1e-9)
