"""VIO odometry model: exact without drift, drift growing with distance, jumps, jittered stamps."""

import math

import numpy as np

from localnav_ros.geometry import invert, make_transform
from localnav_ros.sim.agents import BodyPose
from localnav_ros.sim.odometry import NO_DRIFT, VioConfig, VioOdometry


def _walk(n: int, step_m: float = 0.1) -> list[np.ndarray]:
    """A body walking along a gentle arc."""
    return [BodyPose(1.0 + k * step_m, 2.0 + 0.3 * math.sin(k * 0.05), 0.1 + 0.01 * k).matrix() for k in range(n)]


def _stamps(n: int, period_ns: int = 100_000_000) -> list[int]:
    return [1_000_000_000 + k * period_ns for k in range(n)]


def test_without_drift_odometry_is_the_motion_since_the_first_pose():
    poses = _walk(50)
    odo = VioOdometry(NO_DRIFT, seed=0)
    out = [odo.update(T, t) for T, t in zip(poses, _stamps(50))]
    assert np.allclose(out[0].T_odom_body, np.eye(4))
    for T, s in zip(poses, out):
        assert np.allclose(s.T_odom_body, invert(poses[0]) @ T, atol=1e-9)
    assert [s.stamp_ns for s in out] == _stamps(50)
    assert out[10].linear_velocity_mps[0] > 0.9  # about 1 m/s forward


def test_drift_grows_with_the_distance_travelled():
    poses, stamps = _walk(201), _stamps(201)
    errors = {20: [], 200: []}
    for seed in range(12):
        odo = VioOdometry(VioConfig(jump_rate_hz=0.0), seed=seed)
        for k, (T, t) in enumerate(zip(poses, stamps)):
            s = odo.update(T, t)
            if k in errors:
                errors[k].append(np.linalg.norm(s.T_odom_body[:3, 3] - (invert(poses[0]) @ T)[:3, 3]))
    assert np.mean(errors[200]) > 3 * np.mean(errors[20]) > 0


def test_jumps_happen_at_about_their_rate_and_are_flagged():
    odo = VioOdometry(VioConfig(jump_rate_hz=0.5), seed=4)
    samples = [odo.update(T, t) for T, t in zip(_walk(400, 0.01), _stamps(400))]
    n = sum(s.jumped for s in samples)
    assert n == odo.jumps and 8 <= n <= 35  # 0.5 Hz over 40 s: about 20


def test_stamps_are_jittered_but_strictly_increasing():
    odo = VioOdometry(VioConfig(stamp_jitter_ns=5e6), seed=2)
    stamps = _stamps(100, 10_000_000)
    out = [odo.update(T, t).stamp_ns for T, t in zip(_walk(100), stamps)]
    assert all(b > a for a, b in zip(out, out[1:]))
    assert 1e6 < np.std(np.array(out) - np.array(stamps)) < 1e7


def test_same_seed_gives_identical_odometry():
    a = [VioOdometry(seed=9).update(T, t) for T, t in zip(_walk(3), _stamps(3))]
    b = [VioOdometry(seed=9).update(T, t) for T, t in zip(_walk(3), _stamps(3))]
    assert all(np.array_equal(x.T_odom_body, y.T_odom_body) and x.stamp_ns == y.stamp_ns for x, y in zip(a, b))


def test_out_of_order_poses_are_rejected():
    import pytest

    from localnav_ros.sim import SimError

    odo = VioOdometry()
    odo.update(np.eye(4), 10)
    with pytest.raises(SimError, match="not after"):
        odo.update(np.eye(4), 10)


def test_odom_frame_is_level_for_a_pitched_camera():
    """The ZED's odom frame is gravity-aligned: a camera pitched down keeps its pitch in the odometry,
    and a level walk stays at one height (a frame tilted with the camera makes the floor climb)."""
    c, s = math.cos(0.08), math.sin(0.08)
    pitch_down = make_transform(np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]), (0.0, 0.0, 1.5))
    poses = [BodyPose(1.0 + 0.1 * k, 2.0, 0.7).matrix() @ pitch_down for k in range(30)]
    odo = VioOdometry(NO_DRIFT, seed=0)
    out = [odo.update(T, t) for T, t in zip(poses, _stamps(30))]
    assert np.allclose(out[0].T_odom_body[:3, 3], 0.0)
    assert np.allclose(out[0].T_odom_body[:3, :3], pitch_down[:3, :3], atol=1e-9)
    assert abs(out[-1].T_odom_body[2, 3]) < 1e-9
    assert np.isclose(np.hypot(*out[-1].T_odom_body[:2, 3]), 2.9)
