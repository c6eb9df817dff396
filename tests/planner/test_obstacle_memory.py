"""The obstacle memory: floor against obstacle by height, points kept in the odom frame, expiry,
and the safety check stopping for an obstacle that is no longer in view."""

import math

import numpy as np
import pytest

from localnav_ros.geometry import make_transform
from localnav_ros.planner.obstacle_memory import CameraMount, MemoryConfig, ObstacleMemory, obstacle_points
from localnav_ros.planner.safety import SafetyConfig, SafetyInputs, SafetyReason, SafetyState, apply_safety

MS = 1_000_000
MOUNT = CameraMount(forward_m=0.3, height_m=0.6, pitch_down_rad=0.0, horizontal_fov_rad=math.radians(100.0))


def _floor_depth(mount: CameraMount, shape=(40, 64)) -> np.ndarray:
    """z-depth of a camera seeing nothing but the floor (inf above the horizon)."""
    rows, cols = shape
    focal_px = (cols / 2.0) / math.tan(mount.horizontal_fov_rad / 2.0)
    below = (np.arange(rows) - (rows - 1) / 2.0) / focal_px  # down / z per row
    z = np.where(below > 0, mount.height_m / np.maximum(below, 1e-9), np.inf)
    return np.repeat(z[:, None], cols, axis=1).astype(np.float32)


def test_a_wall_ahead_is_kept_at_its_distance_and_the_floor_is_not():
    wall = obstacle_points(MOUNT, MemoryConfig(), np.full((40, 64), 1.0, np.float32))
    assert len(wall) > 0
    np.testing.assert_allclose(wall[:, 0], 1.3)  # 1 m ahead of a camera 0.3 m ahead of the base centre
    assert wall[:, 1].min() < -0.5 and wall[:, 1].max() > 0.5  # the whole width of the view
    assert len(obstacle_points(MOUNT, MemoryConfig(), _floor_depth(MOUNT))) == 0


def test_too_close_pixels_count_at_the_sensor_range_only_when_asked():
    near = np.full((40, 64), np.inf, np.float32)
    near[:, 28:36] = -np.inf  # something closer than 0.3 m straight ahead
    assert len(obstacle_points(MOUNT, MemoryConfig(), near)) == 0
    marked = obstacle_points(MOUNT, MemoryConfig(), near, too_close_m=0.3)
    assert len(marked) > 0
    np.testing.assert_allclose(marked[:, 0], 0.6)  # 0.3 m beyond a camera 0.3 m ahead of the base centre
    assert np.abs(marked[:, 1]).max() < 0.1


def test_a_camera_pitched_down_still_tells_the_floor_from_a_wall():
    pitched = CameraMount(0.3, 0.6, math.radians(10.0), math.radians(100.0))
    # The floor as the pitched camera sees it: each row's ray tilted 10 degrees further down.
    focal_px = 32 / math.tan(math.radians(50.0))
    tan_below = (np.arange(40) - 19.5) / focal_px
    angle = np.arctan(tan_below) + math.radians(10.0)
    ray_m = np.where(angle > 0, 0.6 / np.sin(np.maximum(angle, 1e-9)), np.inf)
    floor = np.repeat((ray_m * np.cos(np.arctan(tan_below)))[:, None], 64, axis=1).astype(np.float32)
    assert len(obstacle_points(pitched, MemoryConfig(), floor)) == 0
    assert len(obstacle_points(MOUNT, MemoryConfig(), floor)) > 0  # taken for level, it rises off the floor


def test_points_follow_the_base_and_expire():
    memory = ObstacleMemory(MemoryConfig(duration_s=3.0, radius_m=1.5))
    memory.add(np.array([[1.0, 0.0]]), np.eye(4), 0)
    # The base moved 0.5 m forward and turned left 90 degrees: the point is now 0.5 m to its right.
    T = make_transform(np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]), (0.5, 0.0, 0.0))
    np.testing.assert_allclose(memory.points(T, 2900 * MS), [[0.0, -0.5]], atol=1e-9)
    assert len(memory.points(T, 3100 * MS)) == 0


def test_points_beyond_the_radius_are_not_kept():
    memory = ObstacleMemory(MemoryConfig(radius_m=1.5))
    memory.add(np.array([[1.0, 0.0], [2.0, 0.0]]), np.eye(4), 0)
    np.testing.assert_allclose(memory.points(np.eye(4), 0), [[1.0, 0.0]])


@pytest.mark.parametrize("point, reason", [((0.3, 0.1), SafetyReason.OBSTACLE), ((-0.3, 0.0), SafetyReason.OK),
                                           ((0.3, 0.5), SafetyReason.OK)])
def test_a_remembered_point_stops_translation_only_in_the_corridor(point, reason):
    now = 10_000 * MS
    inputs = SafetyInputs(now, now - 50 * MS, now - 20 * MS, now - 1000 * MS, True, now - 100 * MS,
                          np.full((40, 64), 5.0, np.float32), remembered_xy_m=np.array([point]))
    config = SafetyConfig(max_deflection_rad=0.0)
    result = apply_safety(config, inputs, (1.0, 0.0, 0.5), SafetyState((1.0, 0.0, 0.0), now - 200 * MS))
    assert result.reason is reason
    assert (result.command[0] == 0.0) == (reason is SafetyReason.OBSTACLE)


def _blocked_ahead(config: SafetyConfig, command, depth_m=None):
    now = 10_000 * MS
    depth = np.full((40, 64), 5.0, np.float32) if depth_m is None else depth_m
    inputs = SafetyInputs(now, now - 50 * MS, now - 20 * MS, now - 1000 * MS, True, now - 100 * MS, depth,
                          remembered_xy_m=np.array([[0.35, 0.0]]))
    return apply_safety(config, inputs, command, SafetyState((0.5, 0.0, 0.0), now - 200 * MS))


def test_a_blocked_translation_turns_toward_the_side_the_command_turns_to():
    wide = SafetyConfig(max_deflection_rad=math.radians(45.0))
    left = _blocked_ahead(wide, (0.5, 0.0, 0.3))
    assert left.reason is SafetyReason.DEFLECTED
    vx, vy, wz = left.command
    assert vx > 0.0 and vy > 0.0 and wz > 0.0
    turn = math.atan2(vy, vx)
    assert math.radians(35.0) <= turn <= math.radians(45.0)  # the point leaves the 0.2 m corridor past 35
    assert math.hypot(vx, vy) == pytest.approx(0.5 * math.cos(turn), rel=1e-6)  # slower by the cosine of the turn
    right = _blocked_ahead(wide, (0.5, 0.0, -0.3))
    assert right.reason is SafetyReason.DEFLECTED and right.command[1] < 0.0


def test_without_deflection_or_without_a_clear_direction_the_base_stops():
    assert _blocked_ahead(SafetyConfig(max_deflection_rad=0.0), (0.5, 0.0, 0.3)).reason is SafetyReason.OBSTACLE
    assert _blocked_ahead(SafetyConfig(max_deflection_rad=math.radians(25.0)), (0.5, 0.0, 0.3)).reason is SafetyReason.OBSTACLE
    wall = np.full((40, 64), 0.1, np.float32)  # 0.4 m from the base centre across the whole view
    stopped = _blocked_ahead(SafetyConfig(camera_forward_offset_m=0.3), (0.5, 0.0, 0.3), wall)
    assert stopped.reason is SafetyReason.OBSTACLE and stopped.command[:2] == (0.0, 0.0)
