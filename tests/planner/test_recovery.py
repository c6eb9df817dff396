"""The recovery behaviour: a base without progress spins to a clear heading, drives, hands back
(the controller taking over is in test_controller)."""

import math

import numpy as np

from localnav_ros.planner.recovery import Recovery, RecoveryConfig

MS = 1_000_000
TICK_NS = 200 * MS
GOAL_LEFT = np.array([0.0, 3.0])  # body frame: the goal is to the left


def _watch(recovery: Recovery, ticks: int, step_m: float = 0.0) -> None:
    for k in range(1, ticks + 1):
        recovery.update(np.array([k * step_m, 0.0]), 0.0, GOAL_LEFT, k * TICK_NS)


def test_a_base_that_moves_too_little_over_the_window_starts_a_recovery():
    recovery = Recovery(RecoveryConfig(window_s=4.0, min_progress_m=0.25))
    _watch(recovery, 20)  # 3.8 s: not yet a whole window
    assert not recovery.active
    _watch(recovery, 21)
    assert recovery.active and recovery.count == 1


def test_a_base_that_makes_progress_or_a_disabled_recovery_never_starts_one():
    moving = Recovery(RecoveryConfig(window_s=4.0, min_progress_m=0.25))
    _watch(moving, 100, step_m=0.02)  # 0.1 m/s: 0.4 m a window
    assert not moving.active
    off = Recovery(RecoveryConfig(window_s=0.0))
    _watch(off, 100)
    assert not off.active


def test_the_spin_turns_to_the_goal_side_until_a_clear_heading_then_drives_and_hands_back():
    config = RecoveryConfig(window_s=1.0, spin_rps=0.8, clear_ahead_m=1.0, drive_mps=0.4, drive_s=1.0)
    recovery = Recovery(config)
    _watch(recovery, 6)
    now, yaw = 6 * TICK_NS, 0.0
    commands = []
    for k in range(1, 40):
        now += TICK_NS
        clear_m = 2.0 if yaw >= math.radians(60.0) else 0.5  # a wall ahead, open 60 degrees left
        goal = np.array([3.0 * math.cos(math.pi / 2 - yaw), 3.0 * math.sin(math.pi / 2 - yaw)])
        recovery.update(np.zeros(2), yaw, goal, now)
        command = recovery.command(clear_m, goal, now)
        commands.append(command)
        if command is None:
            break
        yaw += command[2] * 0.2
    spins = [c for c in commands if c is not None and c[0] == 0.0]
    drives = [c for c in commands if c is not None and c[0] > 0.0]
    assert spins and all(c == (0.0, 0.0, 0.8) for c in spins)  # left, the goal's side
    assert math.radians(60.0) <= yaw < math.radians(80.0)
    assert drives == [(0.4, 0.0, 0.0)] * 5  # drive_s at the control rate
    assert commands[-1] is None and not recovery.active


def test_the_spin_skips_a_clear_heading_away_from_the_goal_in_the_first_half_turn():
    recovery = Recovery(RecoveryConfig(window_s=1.0, goal_cone_rad=math.radians(90.0)))
    _watch(recovery, 6)
    behind = np.array([-3.0, 0.0])
    recovery.update(np.zeros(2), 0.1, behind, 7 * TICK_NS)
    assert recovery.command(5.0, behind, 7 * TICK_NS)[0] == 0.0  # clear, but the goal is behind: spin on


def test_a_full_turn_without_a_clear_heading_hands_back_to_the_policy():
    recovery = Recovery(RecoveryConfig(window_s=1.0))
    _watch(recovery, 6)
    now, yaw, command = 6 * TICK_NS, 0.0, (0.0, 0.0, 0.0)
    for _ in range(100):
        now += TICK_NS
        recovery.update(np.zeros(2), math.remainder(yaw, 2 * math.pi), GOAL_LEFT, now)
        command = recovery.command(0.3, GOAL_LEFT, now)
        if command is None:
            break
        yaw += command[2] * 0.2
    assert command is None and not recovery.active
    assert 2 * math.pi <= yaw < 2 * math.pi + 0.2
