"""The ZED2i camera model: intrinsics and the wrapper's depth conventions (NaN, -inf, +inf)."""

import numpy as np
import pytest

from localnav_ros.sim import ZED2I_640X360, ZED2I_VGA, SimError, ZedDepthModel


def test_intrinsics_have_the_wrapper_resolutions_and_a_centred_principal_point():
    assert (ZED2I_640X360.width, ZED2I_640X360.height) == (640, 360)
    assert (ZED2I_VGA.width, ZED2I_VGA.height) == (672, 376)
    K = ZED2I_640X360.matrix
    assert K.shape == (3, 3) and K[0, 0] == ZED2I_640X360.fx and K[1, 2] == ZED2I_640X360.cy


def test_project_puts_the_optical_axis_on_the_principal_point():
    uv = ZED2I_640X360.project(np.array([[0.0, 0.0, 2.0], [1.0, 0.5, 2.0]]))
    assert np.allclose(uv[0], (320.0, 180.0))
    assert np.allclose(uv[1], (320.0 + 262.0 * 0.5, 180.0 + 262.0 * 0.25))
    with pytest.raises(SimError, match="behind the camera"):
        ZED2I_640X360.project(np.array([[0.0, 0.0, -1.0]]))


def test_too_close_is_minus_inf_and_too_far_or_no_hit_is_plus_inf():
    depth = np.full((20, 40), 2.0, np.float32)
    depth[:, 10:15] = 0.1
    depth[:, 20:25] = 30.0
    depth[:, 30:35] = np.inf
    out = ZedDepthModel(dropout_p=0.0, left_band_px=0, edge_px=0).apply(depth, np.random.default_rng(0))
    assert np.isneginf(out[:, 11:14]).all()
    assert np.isposinf(out[:, 21:24]).all() and np.isposinf(out[:, 31:34]).all()
    assert np.isfinite(out[:, :9]).all()


def test_occlusion_edges_and_the_left_border_are_nan():
    depth = np.full((30, 60), 1.0, np.float32)
    depth[:, 30:] = 5.0
    out = ZedDepthModel(dropout_p=0.0).apply(depth, np.random.default_rng(1))
    assert np.isnan(out[:, :8]).all()
    assert np.isnan(out[:, 29:31]).all()
    assert np.isfinite(out[:, 10:28]).all() and np.isfinite(out[:, 32:]).all()


def test_noise_grows_with_the_square_of_range():
    model = ZedDepthModel(dropout_p=0.0, left_band_px=0)
    rng = np.random.default_rng(2)
    near = model.apply(np.full((200, 200), 2.0, np.float32), rng)
    far = model.apply(np.full((200, 200), 8.0, np.float32), rng)
    ratio = np.std(far) / np.std(near)
    assert 14.0 < ratio < 18.0  # (8 / 2) ** 2 = 16
    assert abs(np.std(near) - 0.0025 * 4.0) < 0.001


def test_same_seed_gives_the_same_noise():
    depth = np.full((10, 10), 3.0, np.float32)
    a = ZedDepthModel().apply(depth, np.random.default_rng(5))
    b = ZedDepthModel().apply(depth, np.random.default_rng(5))
    assert np.array_equal(a, b, equal_nan=True)


def test_a_non_image_is_rejected():
    with pytest.raises(SimError, match="one \\(H, W\\) image"):
        ZedDepthModel().apply(np.zeros((2, 3, 4)), np.random.default_rng(0))


def test_a_scaled_model_keeps_the_errors_angular_size():
    small = ZedDepthModel().scaled(0.2)  # the planner rollouts' 128 x 72 render
    assert (small.noise_cell_px, small.left_band_px, small.edge_px) == (2, 2, 1)
    assert small.sigma_per_m2 == ZedDepthModel().sigma_per_m2 and small.dropout_p == ZedDepthModel().dropout_p
    out = small.apply(np.full((72, 128), 3.0, np.float32), np.random.default_rng(3))
    assert np.isnan(out[:, :2]).all() and np.isfinite(out[:, 2:]).mean() > 0.99
