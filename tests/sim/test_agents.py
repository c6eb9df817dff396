"""Agents: walking and turning commands, velocity limits, collisions, the camera mount, teleporting."""

import math

import numpy as np
import pytest

from localnav_ros.grid import NavGrid
from localnav_ros.sim import SimError
from localnav_ros.sim.agents import (
    BodyPose,
    HandheldAgent,
    QuadrupedAgent,
    QuadrupedConfig,
    camera_pose,
    teleport_poses,
)
from localnav_ros.sim.routes import floor_grids, plan_route, route_length_m


def _open_grid(wall_col: int | None = None) -> NavGrid:
    blocked = np.zeros((60, 60), bool)
    if wall_col is not None:
        blocked[:, wall_col] = True
    return NavGrid.from_masks(np.ones_like(blocked), blocked, (0.0, 0.0), 0.1, robot_radius_m=0.25)


def test_camera_pose_looks_along_the_body_heading_from_its_height():
    T = camera_pose(BodyPose(1.0, 2.0, math.pi / 2), 1.5)
    assert np.allclose(T[:3, 3], (1.0, 2.0, 1.5))
    assert np.allclose(T[:3, 2], (0.0, 1.0, 0.0), atol=1e-12)  # optical z = body heading (+y)
    assert np.allclose(T[:3, 1], (0.0, 0.0, -1.0), atol=1e-12)  # optical y points down


def test_positive_pitch_tilts_the_camera_down():
    T = camera_pose(BodyPose(0.0, 0.0, 0.0), 1.0, pitch_rad=0.2)
    assert T[2, 2] < 0 and T[0, 2] > 0.9


def test_quadruped_accelerates_within_its_limit_and_clips_velocity():
    robot = QuadrupedAgent([_open_grid()], BodyPose(1.0, 3.0, 0.0))
    robot.step((5.0, 0.0, 0.0), 0.1)
    assert robot.velocity[0] == pytest.approx(0.2)
    for _ in range(20):
        robot.step((5.0, 0.0, 0.0), 0.1)
    assert robot.velocity[0] == pytest.approx(QuadrupedConfig().max_velocity[0])
    assert robot.pose.x_m > 3.0 and robot.collisions == 0


def test_quadruped_is_blocked_by_a_wall_and_counts_the_collision():
    robot = QuadrupedAgent([_open_grid(wall_col=30)], BodyPose(2.0, 3.0, 0.0))
    blocked_steps = 0
    for _ in range(60):
        blocked_steps += not robot.step((1.0, 0.0, 0.0), 0.1)
    assert robot.pose.x_m < 3.0 - 0.25 + 0.1  # never closer to the wall than its radius
    assert robot.collisions == blocked_steps > 0
    assert robot.velocity[0] == 0.0


def test_quadruped_turns_in_place_even_against_a_wall():
    robot = QuadrupedAgent([_open_grid(wall_col=30)], BodyPose(2.7, 3.0, 0.0))
    for _ in range(10):
        robot.step((0.0, 0.0, 1.0), 0.1)
    assert robot.pose.yaw_rad > 0.5 and robot.pose.xy == (2.7, 3.0)


def test_quadruped_moves_sideways_in_its_body_frame():
    robot = QuadrupedAgent([_open_grid()], BodyPose(3.0, 3.0, math.pi / 2))
    for _ in range(10):
        robot.step((0.0, 0.5, 0.0), 0.1)
    assert robot.pose.x_m < 2.9 and abs(robot.pose.y_m - 3.0) < 1e-9


def test_a_non_finite_command_is_rejected():
    with pytest.raises(SimError, match="finite"):
        QuadrupedAgent([_open_grid()], BodyPose(1.0, 1.0, 0.0)).step((math.nan, 0.0, 0.0), 0.1)


def test_handheld_walks_around_a_wall_at_walking_speed():
    grid = _open_grid()
    blocked = np.zeros((60, 60), bool)
    blocked[:45, 30] = True
    grid = NavGrid.from_masks(np.ones_like(blocked), blocked, (0.0, 0.0), 0.1)
    from localnav_ros.sim.home import Home

    home = Home(
        0, (), (), (), 3.0, np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32), np.zeros(0, np.int32), np.zeros(0, np.int32)
    )
    agent = HandheldAgent(home, [grid], BodyPose(1.0, 1.0, 0.0), seed=3)
    agent.walk_to((5.0, 1.0))
    t = 0.0
    while agent.busy and t < 60:
        agent.step(0.1)
        t += 0.1
        assert grid.is_free(agent.pose.xy)
    assert math.dist(agent.pose.xy, (5.0, 1.0)) < 0.1
    assert agent.path_length_m > 8.0  # around the wall, not through it
    assert t >= agent.path_length_m / agent.config.speed_mps - 0.1


def test_handheld_turns_and_looks_around_at_its_turn_rate(homes):
    h = homes[0]
    grids = floor_grids(h)
    start = grids[0].nearest_free(h.doors[0].position_m[:2])
    agent = HandheldAgent(h, grids, BodyPose(*start, 0.0))
    agent.turn_to(math.pi / 2)
    steps = 0
    while agent.busy:
        agent.step(0.1)
        steps += 1
    assert agent.pose.yaw_rad == pytest.approx(math.pi / 2) and steps == math.ceil((math.pi / 2) / (1.2 * 0.1))
    agent.look_around()
    for _ in range(100):
        agent.step(0.1)
    assert not agent.busy and agent.pose.yaw_rad == pytest.approx(math.pi / 2)


def test_handheld_camera_sways_while_walking_but_not_when_standing(homes):
    h = homes[0]
    grids = floor_grids(h)
    a, b = h.doors[0].position_m[:2], h.doors[-1].position_m[:2]
    agent = HandheldAgent(h, grids, BodyPose(*grids[0].nearest_free(a), 0.0), seed=1)
    still = [agent.T_map_optical()[2, 3] for _ in range(3)]
    agent.walk_to(b)
    heights = []
    for _ in range(20):
        agent.step(0.05)
        heights.append(agent.T_map_optical()[2, 3])
    assert np.ptp(still) == 0.0 and 0.005 < np.ptp(heights) < 0.05


def test_teleport_poses_step_half_a_metre_along_the_route(homes):
    h = homes[2]
    grids = floor_grids(h)
    start = grids[0].nearest_free(h.doors[0].position_m[:2])
    goal = grids[0].nearest_free(h.objects[-1].position_m[:2])
    route = plan_route(h, grids, start, 0, [goal], 0)
    poses = teleport_poses(route, 0.5)
    steps = [math.dist(p.xy, q.xy) for p, q in zip(poses, poses[1:])]
    assert all(s <= 0.5 + 1e-9 for s in steps) and all(s > 0.3 for s in steps[:-1])  # chords at corners
    assert sum(steps) == pytest.approx(route_length_m(route), rel=0.05)
    assert all(grids[0].is_free(p.xy) for p in poses)


def test_route_across_floors_climbs_the_stairs(two_floor_home):
    h = two_floor_home
    grids = floor_grids(h)
    s = h.stairs[0]
    start = grids[0].nearest_free(h.doors[0].position_m[:2])
    goal = next(o for o in h.objects if h.room(o.room_id).floor == 1)
    route = plan_route(h, grids, start, 0, [grids[1].nearest_free(goal.position_m[:2])], 1)
    zs = [p[2] for p in route]
    assert zs[0] == 0.0 and zs[-1] == h.floor_height_m
    poses = teleport_poses(route, 0.5)
    mid = [p for p in poses if 0.0 < p.z_m < h.floor_height_m]
    assert mid and all(
        s.min_xy_m[0] - 0.5 <= p.x_m <= s.max_xy_m[0] + 0.5 and s.min_xy_m[1] - 0.5 <= p.y_m <= s.max_xy_m[1] + 0.5 for p in mid
    )
