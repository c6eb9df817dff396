"""The safety layer: limits, obstacle stop in the direction of motion, stale inputs, the enable input."""

import math

import numpy as np
import pytest

from localnav_ros.planner.errors import PlannerError
from localnav_ros.planner.safety import (
    SafetyConfig,
    SafetyInputs,
    SafetyReason,
    SafetyState,
    apply_safety,
    corridor_clearance_m,
)
from localnav_ros.platform.limits import HANDHELD_LIMITS

MS = 1_000_000
NOW = 10_000 * MS


def _inputs(depth_m=None, **overrides):
    fields = dict(now_ns=NOW, depth_stamp_ns=NOW - 50 * MS, odom_stamp_ns=NOW - 20 * MS,
                  goal_stamp_ns=NOW - 1000 * MS, enabled=True, enable_stamp_ns=NOW - 100 * MS,
                  depth_m=np.full((40, 64), 5.0, np.float32) if depth_m is None else depth_m)
    fields.update(overrides)
    return SafetyInputs(**fields)


def _moving_state():
    return SafetyState((1.0, 0.0, 0.0), NOW - 200 * MS)


def test_a_clear_view_passes_a_command_within_limits():
    result = apply_safety(SafetyConfig(), _inputs(), (1.0, 0.1, 0.2), _moving_state())
    assert result.reason is SafetyReason.OK
    assert result.command == pytest.approx((1.0, 0.1, 0.2))


def test_a_wall_closer_than_the_stop_distance_ahead_stops_translation_but_not_turning():
    wall = np.full((40, 64), 0.3, np.float32)
    result = apply_safety(SafetyConfig(stop_distance_m=0.4), _inputs(wall), (1.0, 0.0, 0.5), _moving_state())
    assert result.reason is SafetyReason.OBSTACLE
    assert result.command[:2] == (0.0, 0.0) and result.command[2] > 0.0


def test_an_obstacle_off_to_the_side_does_not_stop_motion_straight_ahead():
    depth = np.full((40, 64), 5.0, np.float32)
    depth[:, :8] = 0.3  # far left edge of a 100 degree view: about 0.3 m x tan(44 deg) to the left
    config = SafetyConfig(stop_distance_m=0.4, robot_half_width_m=0.2)
    assert apply_safety(config, _inputs(depth), (1.0, 0.0, 0.0), _moving_state()).reason is SafetyReason.OK
    assert corridor_clearance_m(config, depth, math.radians(40.0)) < 0.5


def test_too_close_for_the_sensor_counts_as_an_obstacle():
    depth = np.full((40, 64), 5.0, np.float32)
    depth[18:22, 30:34] = -np.inf
    assert apply_safety(SafetyConfig(), _inputs(depth), (0.5, 0.0, 0.0), _moving_state()).reason is SafetyReason.OBSTACLE


def test_too_close_beside_a_remembered_jamb_does_not_stop_a_move_past_it():
    """A door jamb 0.25 m to the left of the path, 0.25 m ahead of the camera at 45 degrees: too
    close for the sensor, so its pixels at the left of the view are -inf. Alone they stop the base
    (the sensor cannot say how close); with the jamb remembered from farther away, its real place
    (outside the 0.2 m corridor) is checked instead."""
    config = SafetyConfig(camera_forward_offset_m=0.3, robot_half_width_m=0.2)
    depth = np.full((40, 64), 5.0, np.float32)
    depth[:, :9] = -np.inf  # rays 41-50 degrees to the left
    jamb = np.array([[0.55, 0.25], [0.55, 0.3]])
    alone = apply_safety(config, _inputs(depth), (0.5, 0.0, 0.0), _moving_state())
    assert alone.reason is SafetyReason.OBSTACLE
    remembered = apply_safety(config, _inputs(depth, remembered_xy_m=jamb), (0.5, 0.0, 0.0), _moving_state())
    assert remembered.reason is SafetyReason.OK
    assert corridor_clearance_m(config, depth, 0.0, jamb) == pytest.approx(5.3)  # the wall 5 m beyond the camera
    far = np.array([[1.2, 0.9]])  # on those rays, but beyond the sensor's range: explains nothing
    assert corridor_clearance_m(config, depth, 0.0, far) == pytest.approx(0.301)


def test_motion_outside_the_camera_view_is_refused():
    result = apply_safety(SafetyConfig(), _inputs(), (-0.3, 0.0, 0.0), _moving_state())
    assert result.reason is SafetyReason.UNSEEN_DIRECTION
    assert result.command[:2] == (0.0, 0.0)


@pytest.mark.parametrize(
    ("override", "reason"),
    [
        ({"depth_stamp_ns": NOW - 600 * MS}, SafetyReason.STALE_DEPTH),
        ({"odom_stamp_ns": None}, SafetyReason.STALE_ODOM),
        ({"goal_stamp_ns": NOW - 61_000 * MS}, SafetyReason.STALE_GOAL),
        ({"enabled": False}, SafetyReason.DISABLED),
    ],
)
def test_stale_or_disabled_inputs_give_zero_velocity_at_once(override, reason):
    result = apply_safety(SafetyConfig(), _inputs(**override), (1.0, 0.0, 0.5), _moving_state())
    assert result.reason is reason
    assert result.command == (0.0, 0.0, 0.0)


def test_a_deadman_enable_must_be_refreshed():
    config = SafetyConfig(enable_timeout_s=0.3)
    late = _inputs(enable_stamp_ns=NOW - 400 * MS)
    assert apply_safety(config, late, (0.5, 0.0, 0.0), _moving_state()).reason is SafetyReason.DISABLED
    assert apply_safety(config, _inputs(), (0.5, 0.0, 0.0), _moving_state()).reason is SafetyReason.OK


def test_acceleration_is_limited_from_the_last_command():
    config = SafetyConfig()  # quadruped: 2 m/s^2
    result = apply_safety(config, _inputs(), (1.5, 0.0, 0.0), SafetyState((0.0, 0.0, 0.0), NOW - 100 * MS))
    assert result.command[0] == pytest.approx(0.2)
    assert result.state.last_command == result.command and result.state.last_stamp_ns == NOW


def test_the_handheld_platform_caps_speed_and_never_goes_backwards():
    config = SafetyConfig(limits=HANDHELD_LIMITS, max_rate_limit_dt_s=10.0)
    state = SafetyState((0.0, 0.0, 0.0), NOW - 5000 * MS)
    result = apply_safety(config, _inputs(), (1.5, 1.0, 1.0), state)
    assert result.command == pytest.approx((1.0, 0.3, 0.8))


def test_a_non_finite_proposal_is_rejected_with_the_value():
    with pytest.raises(PlannerError, match="nan"):
        apply_safety(SafetyConfig(), _inputs(), (float("nan"), 0.0, 0.0), _moving_state())


def test_the_enable_is_hold_to_move_by_default_with_a_half_second_timeout():
    config = SafetyConfig()
    held = _inputs(enable_stamp_ns=NOW - 500 * MS)
    released = _inputs(enable_stamp_ns=NOW - 501 * MS)
    assert config.require_enable and not config.enable_latching and config.enable_timeout_s == 0.5
    assert apply_safety(config, held, (0.5, 0.0, 0.0), _moving_state()).reason is SafetyReason.OK
    stopped = apply_safety(config, released, (0.5, 0.0, 0.0), _moving_state())
    assert stopped.reason is SafetyReason.DISABLED and stopped.command == (0.0, 0.0, 0.0)


def test_a_latching_enable_is_an_explicit_opt_in_and_false_still_stops():
    config = SafetyConfig(enable_latching=True)
    long_ago = _inputs(enable_stamp_ns=NOW - 3_600_000 * MS)
    assert apply_safety(config, long_ago, (0.5, 0.0, 0.0), _moving_state()).reason is SafetyReason.OK
    released = apply_safety(config, _inputs(enabled=False), (0.5, 0.0, 0.0), _moving_state())
    assert released.reason is SafetyReason.DISABLED


@pytest.mark.parametrize(
    ("stamp", "reason"),
    [
        ("enable_stamp_ns", SafetyReason.DISABLED),
        ("depth_stamp_ns", SafetyReason.STALE_DEPTH),
        ("odom_stamp_ns", SafetyReason.STALE_ODOM),
        ("goal_stamp_ns", SafetyReason.STALE_GOAL),
    ],
)
def test_an_input_stamped_after_now_is_stale_because_the_clock_stepped_back(stamp, reason):
    result = apply_safety(SafetyConfig(), _inputs(**{stamp: NOW + 1 * MS}), (0.5, 0.0, 0.0), _moving_state())
    assert result.reason is reason and result.command == (0.0, 0.0, 0.0)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("stop_distance_m", -0.1, r"^stop_distance_m=-0.1 is out of range: set it within \(0, 2\] m$"),
        ("depth_timeout_s", float("nan"), r"^depth_timeout_s=nan is out of range: set it within \(0, 2\] s$"),
        ("enable_timeout_s", 0.0,
         r"^enable_timeout_s=0 .*\(0, 2\] s; for an enable that latches, set enable_latching: true$"),
        ("camera_pitch_down_rad", math.radians(120.0),
         r"^camera_pitch_down_deg=120 is out of range: set it within \[-90, 90\] deg$"),
        ("horizontal_fov_rad", math.pi, r"^horizontal_fov_deg=180 is out of range: set it within \(0, 180\) deg$"),
    ],
)
def test_a_safety_value_out_of_range_is_refused_in_one_line_naming_the_parameter_and_its_range(field, value, message):
    with pytest.raises(PlannerError, match=message):
        SafetyConfig(**{field: value})
