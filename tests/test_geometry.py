import numpy as np
import pytest

from localnav_ros.geometry import (
    R_BODY_OPTICAL, invert, make_transform, matrix_to_quat, quat_to_matrix, transform_points, yaw_of, yaw_to_quat,
)


def test_quaternion_order_is_xyzw():
    # 90 degrees about z maps x to y.
    R = quat_to_matrix((0.0, 0.0, np.sqrt(0.5), np.sqrt(0.5)))
    np.testing.assert_allclose(R @ [1, 0, 0], [0, 1, 0], atol=1e-12)


def test_matrix_to_quat_inverts_quat_to_matrix_with_positive_w():
    rng = np.random.default_rng(1)
    for _ in range(50):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        back = matrix_to_quat(quat_to_matrix(q))
        np.testing.assert_allclose(back, q if q[3] >= 0 else -q, atol=1e-9)


def test_negative_w_quaternions_as_in_real_tf_static_are_the_same_rotation():
    q = (0.5, -0.5, 0.5, -0.5)  # nav2_turtlebot.mcap's optical frame rotation
    np.testing.assert_allclose(quat_to_matrix(q), quat_to_matrix(tuple(-v for v in q)), atol=1e-12)


def test_zero_quaternion_is_rejected():
    with pytest.raises(ValueError, match="zero or not finite"):
        quat_to_matrix((0, 0, 0, 0))


def test_optical_frame_looks_along_body_x():
    np.testing.assert_allclose(R_BODY_OPTICAL @ [0, 0, 1], [1, 0, 0])  # optical z = body forward
    np.testing.assert_allclose(R_BODY_OPTICAL @ [1, 0, 0], [0, -1, 0])  # optical x = body right


def test_invert_and_yaw():
    T = make_transform(quat_to_matrix(yaw_to_quat(1.2)), (3.0, -1.0, 0.2))
    np.testing.assert_allclose(invert(T) @ T, np.eye(4), atol=1e-12)
    assert yaw_of(T[:3, :3]) == pytest.approx(1.2)
    np.testing.assert_allclose(transform_points(invert(T), transform_points(T, np.ones((2, 3)))), np.ones((2, 3)))


def test_wrap_angle_maps_into_minus_pi_to_pi():
    from localnav_ros.geometry import wrap_angle

    assert wrap_angle(3 * np.pi / 2) == pytest.approx(-np.pi / 2)
    assert wrap_angle(-np.pi) == pytest.approx(-np.pi)
    assert wrap_angle(0.25) == pytest.approx(0.25)
