"""The planner's per-tick logic: goal handling, memory resets, the network only on fresh inputs,
the hold-to-move deadman, and configs refused when out of range."""

import numpy as np
import pytest

from localnav_ros.planner.controller import ControllerConfig, PlannerController
from localnav_ros.planner.errors import PlannerError
from localnav_ros.planner.obstacle_memory import MemoryConfig
from localnav_ros.planner.recovery import RecoveryConfig
from localnav_ros.planner.route import RouteConfig
from localnav_ros.planner.safety import SafetyConfig, SafetyReason
from localnav_ros.vocab import PlannerState

MS = 1_000_000


class CountingSource:
    """A command source that drives straight ahead and counts its steps and resets."""

    def __init__(self) -> None:
        self.steps = 0
        self.resets = 0

    def step(self, depth_m: np.ndarray, state: np.ndarray) -> np.ndarray:
        self.steps += 1
        self.last_state = state
        return np.array([0.5, 0.0, 0.0], np.float32)

    def reset(self) -> None:
        self.resets += 1


def _fed(controller: PlannerController, now_ns: int, x_m: float = 0.0, depth_m: float = 5.0) -> None:
    T = np.eye(4)
    T[0, 3] = x_m
    controller.on_depth(np.full((40, 64), depth_m, np.float32), now_ns)
    controller.on_odom(T, np.zeros(3), np.zeros(3), now_ns)
    controller.on_enable(True, now_ns)


def test_the_same_goal_resent_keeps_memory_and_a_new_goal_resets_it():
    source = CountingSource()
    controller = PlannerController(ControllerConfig(), source)
    controller.set_goal(np.array([4.0, 0.0, 0.0]), "a", 0)
    controller.set_goal(np.array([4.0, 0.004, 0.0]), "b", 100 * MS)
    assert source.resets == 1
    controller.set_goal(np.array([4.0, 2.0, 0.0]), "c", 200 * MS)
    assert source.resets == 2


def test_a_tick_steps_the_source_with_the_goal_in_the_state_and_reports_moving():
    source = CountingSource()
    controller = PlannerController(ControllerConfig(route=RouteConfig(lookahead_m=0.0)), source)
    controller.set_goal(np.array([0.0, 3.0, 0.5]), "g", 0)
    _fed(controller, 100 * MS)
    out = controller.tick(100 * MS)
    assert out.state is PlannerState.MOVING and out.reason is SafetyReason.OK and out.goal_id == "g"
    assert out.distance_to_goal_m == pytest.approx(3.0)
    np.testing.assert_allclose(source.last_state[12:16], [0.0, 1.0, 0.0, np.log(4.0)], atol=1e-6)
    assert out.command[0] == pytest.approx(0.4)  # 2 m/s^2 over the nominal 0.2 s period


def test_with_the_route_the_policy_heads_for_its_waypoint_around_a_seen_wall():
    """Open space: a waypoint the lookahead (1.5 m) toward the goal. A wall 2 m ahead across the
    view, the goal 6 m behind it: the waypoint turns to one side of the wall."""
    source = CountingSource()
    controller = PlannerController(ControllerConfig(), source)
    controller.set_goal(np.array([0.0, 3.0, 0.0]), "g", 0)
    _fed(controller, 100 * MS)  # depth 5 m: beyond the route's range
    controller.tick(100 * MS)
    assert source.last_state[13] == pytest.approx(1.0, abs=0.01)
    assert np.exp(source.last_state[15]) - 1.0 == pytest.approx(1.5, abs=0.15)
    walled = PlannerController(ControllerConfig(), source)
    walled.set_goal(np.array([6.0, 0.0, 0.0]), "g", 0)
    _fed(walled, 100 * MS, depth_m=2.0)
    walled.tick(100 * MS)
    assert abs(source.last_state[13]) > 0.5  # goal direction's left component: turned aside


def test_the_route_plans_around_what_is_too_close_for_the_sensor():
    """-inf straight ahead (something within the ZED's 0.3 m): the route marks it at that range
    and its waypoint turns aside, where nothing in the image has a depth to mark."""
    source = CountingSource()
    controller = PlannerController(ControllerConfig(), source)
    controller.set_goal(np.array([6.0, 0.0, 0.0]), "g", 0)
    depth = np.full((40, 64), np.inf, np.float32)
    depth[:, 8:56] = -np.inf
    controller.on_depth(depth, 100 * MS)
    controller.on_odom(np.eye(4), np.zeros(3), np.zeros(3), 100 * MS)
    controller.on_enable(True, 100 * MS)
    controller.tick(100 * MS)
    assert abs(source.last_state[13]) > 0.5  # goal direction's left component: turned aside


def test_stale_inputs_stop_without_running_the_network():
    source = CountingSource()
    controller = PlannerController(ControllerConfig(), source)
    controller.set_goal(np.array([5.0, 0.0, 0.0]), "g", 0)
    _fed(controller, 100 * MS)
    controller.on_enable(True, 900 * MS)  # the operator still holds the deadman
    out = controller.tick(900 * MS)
    assert out.state is PlannerState.STALE and out.reason is SafetyReason.STALE_DEPTH
    assert out.command == (0.0, 0.0, 0.0) and source.steps == 0


def test_within_tolerance_the_goal_is_reached_and_stays_reached():
    source = CountingSource()
    controller = PlannerController(ControllerConfig(goal_tolerance_m=0.75), source)
    controller.set_goal(np.array([1.0, 0.0, 0.0]), "g", 0)
    _fed(controller, 100 * MS, x_m=0.3)
    assert controller.tick(100 * MS).state is PlannerState.REACHED
    _fed(controller, 200 * MS, x_m=-1.0)
    assert controller.tick(200 * MS).state is PlannerState.REACHED and source.steps == 0


def test_no_goal_is_idle_and_a_bad_goal_is_refused():
    controller = PlannerController(ControllerConfig(), CountingSource())
    assert controller.tick(0).state is PlannerState.IDLE
    with pytest.raises(PlannerError, match="nan"):
        controller.set_goal(np.array([np.nan, 0.0, 0.0]), "g", 0)


def test_a_base_that_stalls_while_pushing_stops_pushing_that_way():
    """Commanded forward, measured still (an obstacle the camera never saw): after the stall
    ticks the direction is remembered as blocked, with a clear view."""
    controller = PlannerController(ControllerConfig(), CountingSource())
    controller.set_goal(np.array([5.0, 0.0, 0.0]), "g", 0)
    reasons = []
    for k in range(1, 6):
        _fed(controller, k * 200 * MS)  # zero measured velocity every tick
        reasons.append(controller.tick(k * 200 * MS).reason)
    assert reasons[:2] == [SafetyReason.OK, SafetyReason.OK]
    assert SafetyReason.OBSTACLE in reasons
    moving = PlannerController(ControllerConfig(), CountingSource())
    moving.set_goal(np.array([5.0, 0.0, 0.0]), "g", 0)
    for k in range(1, 6):
        moving.on_depth(np.full((40, 64), 5.0, np.float32), k * 200 * MS)
        moving.on_odom(np.eye(4), np.array([0.4, 0.0, 0.0]), np.zeros(3), k * 200 * MS)
        moving.on_enable(True, k * 200 * MS)
        assert moving.tick(k * 200 * MS).reason is SafetyReason.OK


def test_a_policy_pinned_against_a_wall_is_taken_over_by_the_recovery_and_reset_after():
    """A wall 0.3 m ahead: the safety layer stops the policy's push, so the base stays put; after
    the window the controller spins without asking the policy, through the safety layer."""
    source = CountingSource()
    controller = PlannerController(ControllerConfig(), source)
    controller.set_goal(np.array([5.0, 0.0, 0.0]), "g", 0)
    outputs, steps_before = [], None
    for k in range(1, 60):
        now = k * 200 * MS
        _fed(controller, now, depth_m=0.3)
        outputs.append(controller.tick(now))
        if controller.recovery.active and steps_before is None:
            steps_before = source.steps
    assert controller.recovery.count == 1
    assert all(o.command[:2] == (0.0, 0.0) for o in outputs)  # the wall never clears: no translation
    spinning = [o for o in outputs[25:] if o.command[2] != 0.0]
    assert spinning and all(0.0 < o.command[2] <= 0.8 for o in spinning)  # rate-limited up to spin_rps
    assert source.steps == steps_before  # the policy is not asked while the recovery runs
    resets = source.resets
    controller.set_goal(np.array([0.0, 5.0, 0.0]), "h", 60 * 200 * MS)
    assert not controller.recovery.active and source.resets == resets + 1


def test_motion_stops_at_the_first_tick_after_the_last_enable_is_older_than_the_timeout():
    """At 5 Hz with the default 0.5 s deadman: the operator lets go after the enable at 1.0 s."""
    controller = PlannerController(ControllerConfig(route=RouteConfig(lookahead_m=0.0)), CountingSource())
    controller.set_goal(np.array([5.0, 0.0, 0.0]), "g", 0)
    reasons = {}
    for k in range(1, 10):
        now = k * 200 * MS
        controller.on_depth(np.full((40, 64), 5.0, np.float32), now)
        controller.on_odom(np.eye(4), np.array([0.4, 0.0, 0.0]), np.zeros(3), now)  # moving: no stall
        if now <= 1000 * MS:
            controller.on_enable(True, now)
        reasons[now // MS] = controller.tick(now)
    assert reasons[1400].reason is SafetyReason.OK and reasons[1400].command[0] > 0.0
    assert reasons[1600].reason is SafetyReason.DISABLED and reasons[1600].command == (0.0, 0.0, 0.0)
    assert reasons[1600].state is PlannerState.BLOCKED


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: ControllerConfig(goal_tolerance_m=-0.75),
         r"^goal_tolerance_m=-0.75 is out of range: set it within \(0, 5\] m$"),
        (lambda: ControllerConfig(safety=SafetyConfig(stop_distance_m=-0.4)), r"^stop_distance_m=-0.4 .*\(0, 2\] m$"),
        (lambda: MemoryConfig(duration_s=-3.0), r"^obstacle_memory_s=-3 is out of range: set it within \[0, 30\] s$"),
        (lambda: MemoryConfig(stall_ticks=-1), r"^stall_ticks=-1 is out of range: set it within \[0, 100\] ticks$"),
        (lambda: RecoveryConfig(spin_rps=0.0), r"^recovery_spin_rps=0 is out of range: set it within \(0, 3\] rad/s$"),
        (lambda: RouteConfig(range_m=-4.0), r"^route_range_m=-4 is out of range: set it within \(0, 20\] m$"),
    ],
)
def test_a_planner_value_out_of_range_is_refused_wherever_its_config_is_nested(build, message):
    with pytest.raises(PlannerError, match=message):
        build()


def test_the_off_values_stay_allowed():
    config = ControllerConfig(safety=SafetyConfig(memory=MemoryConfig(duration_s=0.0, stall_ticks=0),
                                                  max_deflection_rad=0.0),
                              recovery=RecoveryConfig(window_s=0.0), route=RouteConfig(lookahead_m=0.0))
    assert not PlannerController(config, CountingSource()).route.enabled
