"""Depth preprocessing and the VAE's shapes."""

import numpy as np
import pytest
import torch

from localnav_ros.planner.depth import preprocess_depth
from localnav_ros.planner.errors import PlannerError
from localnav_ros.planner.policy import DepthVae
from localnav_ros.training.sru.train import vae_loss


def test_depth_is_clipped_resized_and_special_values_mapped():
    depth = np.full((360, 640), 4.0, np.float32)
    depth[:, :320] = 50.0
    depth[:9, 320:] = np.nan  # top rows occluded -> near limit
    out = preprocess_depth(depth)
    assert out.shape == (40, 64) and out.dtype == np.float32
    assert out[20, 0] == pytest.approx(1.0)  # 50 m clipped to 10 m, over 10 m
    assert out[20, 63] == pytest.approx(0.4)
    assert out[0, 63] == pytest.approx(0.025)
    assert preprocess_depth(np.full((40, 64), -np.inf))[0, 0] == pytest.approx(0.025)
    assert preprocess_depth(np.full((40, 64), np.inf))[0, 0] == pytest.approx(1.0)


def test_a_colour_or_tiny_image_is_refused():
    with pytest.raises(PlannerError, match=r"\(360, 640, 3\)"):
        preprocess_depth(np.zeros((360, 640, 3), np.float32))
    with pytest.raises(PlannerError, match=r"\(20, 30\)"):
        preprocess_depth(np.zeros((20, 30), np.float32))


def test_the_vae_latent_is_64_by_5_by_8_and_reconstructs_the_input_shape():
    vae = DepthVae(width=8)
    depth = torch.rand(2, 1, 40, 64)
    recon, mean, log_var = vae(depth, generator=torch.Generator().manual_seed(0))
    assert mean.shape == log_var.shape == (2, 64, 5, 8)
    assert recon.shape == depth.shape
    assert vae_loss(depth, recon, mean, log_var, kl_weight=1e-3).item() > 0.0
