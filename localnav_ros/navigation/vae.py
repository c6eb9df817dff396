"""Depth preprocessing and the convolutional VAE whose encoder gives the policy its latent.

The deployed SRU planner sees depth clipped to 0.25-10 m and resized to 40x64, encoded into a
64x5x8 spatial latent by a VAE trained on depth alone. Keeping the latent spatial (rather than
a flat vector) is what lets the attention and the SRU cell reason about where obstacles are.
"""

from __future__ import annotations

import cv2
import numpy as np
import torch
from torch import nn

from localnav_ros.navigation.sru_errors import NavigationError

DEPTH_MIN_M = 0.25
DEPTH_MAX_M = 10.0
DEPTH_SHAPE = (40, 64)
LATENT_SHAPE = (64, 5, 8)


def preprocess_depth(depth_m: np.ndarray) -> np.ndarray:
    """Depth image (H, W) in metres -> (40, 64) float32 in [0, 1] (depth / 10 m after clipping).

    The ZED wrapper's special values are mapped before clipping: -inf (closer than the sensor
    minimum) and NaN (occluded, which in practice means an edge of something near) become the
    near limit, +inf (beyond range) the far limit. Area interpolation averages the pixels a
    coarse cell covers, so thin obstacles fade rather than alias away.
    """
    depth = np.asarray(depth_m, dtype=np.float32)
    if depth.ndim != 2 or depth.shape[0] < DEPTH_SHAPE[0] or depth.shape[1] < DEPTH_SHAPE[1]:
        raise NavigationError(
            f"depth image has shape {depth.shape}; expected (H, W) with H >= {DEPTH_SHAPE[0]} and "
            f"W >= {DEPTH_SHAPE[1]} in metres (pass the 32FC1 image, not a batch or colour image)"
        )
    clean = np.nan_to_num(depth, nan=DEPTH_MIN_M, posinf=DEPTH_MAX_M, neginf=DEPTH_MIN_M)
    clean = np.clip(clean, DEPTH_MIN_M, DEPTH_MAX_M)
    if clean.shape != DEPTH_SHAPE:
        clean = cv2.resize(clean, (DEPTH_SHAPE[1], DEPTH_SHAPE[0]), interpolation=cv2.INTER_AREA)
    return (clean / DEPTH_MAX_M).astype(np.float32)


def build_encoder(width: int) -> nn.Sequential:
    """Encoder (B, 1, 40, 64) -> (B, 128, 5, 8): latent mean and log-variance stacked on channels."""
    return nn.Sequential(
        nn.Conv2d(1, width, 3, stride=2, padding=1), nn.ELU(),  # 20x32
        nn.Conv2d(width, 2 * width, 3, stride=2, padding=1), nn.ELU(),  # 10x16
        nn.Conv2d(2 * width, 2 * width, 3, stride=2, padding=1), nn.ELU(),  # 5x8
        nn.Conv2d(2 * width, 2 * LATENT_SHAPE[0], 1),
    )


class DepthVae(nn.Module):
    """VAE on (B, 1, 40, 64) normalised depth with a (B, 64, 5, 8) latent."""

    def __init__(self, width: int = 32) -> None:
        super().__init__()
        channels = LATENT_SHAPE[0]
        self.encoder = build_encoder(width)
        self.decoder = nn.Sequential(
            nn.Conv2d(channels, 2 * width, 3, padding=1), nn.ELU(),
            nn.ConvTranspose2d(2 * width, 2 * width, 4, stride=2, padding=1), nn.ELU(),  # 10x16
            nn.ConvTranspose2d(2 * width, width, 4, stride=2, padding=1), nn.ELU(),  # 20x32
            nn.ConvTranspose2d(width, 1, 4, stride=2, padding=1),  # 40x64
        )

    def encode(self, depth: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean and log-variance of the latent, each (B, 64, 5, 8)."""
        mean, log_var = self.encoder(depth).chunk(2, dim=1)
        return mean, log_var.clamp(-10.0, 5.0)

    def decode(self, latent: torch.Tensor) -> torch.Tensor:
        """Reconstructed normalised depth (B, 1, 40, 64) from a latent."""
        return torch.sigmoid(self.decoder(latent))

    def forward(self, depth: torch.Tensor, generator: torch.Generator | None = None) -> tuple[torch.Tensor, ...]:
        """Reconstruction, mean and log-variance; the sample uses the given generator (seeded)."""
        mean, log_var = self.encode(depth)
        noise = torch.randn(mean.shape, generator=generator, dtype=mean.dtype)
        recon = self.decode(mean + noise * torch.exp(0.5 * log_var))
        return recon, mean, log_var


def vae_loss(depth: torch.Tensor, recon: torch.Tensor, mean: torch.Tensor, log_var: torch.Tensor,
             kl_weight: float) -> torch.Tensor:
    """Mean squared reconstruction error plus kl_weight times the KL term, per pixel / latent unit."""
    recon_term = torch.mean((recon - depth) ** 2)
    kl_term = -0.5 * torch.mean(1.0 + log_var - mean**2 - torch.exp(log_var))
    return recon_term + kl_weight * kl_term
