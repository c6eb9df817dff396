"""The ZED2i camera model: pinhole intrinsics of the wrapper's resolutions and its depth errors.

Depth as the ZED ROS 2 wrapper publishes it (32FC1, metres): stereo noise whose standard
deviation grows with the square of range (disparity error is constant in pixels), NaN where the
stereo match fails (occlusion edges, the left image border the right camera cannot see, speckle),
-inf closer than the minimum range and +inf beyond the maximum range or where nothing is hit.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from localnav_ros.sim.errors import SimError


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics in pixels; the ray of pixel (u, v) is ((u - cx) / fx, (v - cy) / fy, 1)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @property
    def matrix(self) -> np.ndarray:
        """The 3x3 camera matrix K."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def project(self, points_optical_m: np.ndarray) -> np.ndarray:
        """Pixel coordinates (N, 2) of optical-frame points (N, 3) with z > 0."""
        p = np.asarray(points_optical_m, dtype=float).reshape(-1, 3)
        if (p[:, 2] <= 0).any():
            raise SimError(f"{int((p[:, 2] <= 0).sum())} points lie behind the camera (z <= 0); project only points in front")
        return np.stack([self.fx * p[:, 0] / p[:, 2] + self.cx, self.fy * p[:, 1] / p[:, 2] + self.cy], axis=1)


# Nominal rectified left-camera intrinsics (factory calibration differs per unit by a few pixels):
# HD720 (fx about 524) published with pub_downscale_factor 2, and VGA.
ZED2I_640X360 = CameraIntrinsics(640, 360, 262.0, 262.0, 320.0, 180.0)
ZED2I_VGA = CameraIntrinsics(672, 376, 265.0, 265.0, 336.0, 188.0)


@dataclass(frozen=True)
class ZedDepthModel:
    """Depth errors of a ZED2i in NEURAL-like mode.

    sigma_per_m2: noise std in metres is sigma_per_m2 * z^2 (0.0025: 2 cm at 3 m, 0.56 m at 15 m,
    within the 1 % / 5 % accuracy ZED2i quotes at those ranges). edge_jump: relative depth jump
    between neighbours that marks an occlusion edge; edge_px: its half width. left_band_px: the
    left border without stereo match. dropout_p: isolated failed matches per pixel.
    noise_cell_px: the noise is drawn on a grid of this pitch and interpolated, because stereo
    matching windows (and the ZED's NEURAL depth filtering) make neighbouring errors correlated;
    1 gives independent per-pixel noise.
    """

    min_depth_m: float = 0.3
    max_depth_m: float = 20.0
    sigma_per_m2: float = 0.0025
    edge_jump: float = 0.1
    edge_px: int = 1
    left_band_px: int = 8
    dropout_p: float = 0.002
    noise_cell_px: int = 8

    def scaled(self, scale: float) -> ZedDepthModel:
        """The model for images rendered at scale times the 640-pixel width: its pixel pitches
        (noise cell, left band, edge half width) shrink with the image, so errors keep their
        angular size; per-pixel dropout and the metric terms stay."""
        return replace(self, edge_px=max(1, round(self.edge_px * scale)),
                       left_band_px=max(1, round(self.left_band_px * scale)),
                       noise_cell_px=max(1, round(self.noise_cell_px * scale)))

    def apply(self, depth_m: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Noisy float32 depth from a clean z-depth image (inf where nothing is hit)."""
        z = np.asarray(depth_m, dtype=np.float32)
        if z.ndim != 2:
            raise SimError(f"depth image has shape {z.shape}; pass one (H, W) image")
        finite = np.isfinite(z)
        noise = self._noise(z.shape, rng)
        with np.errstate(invalid="ignore"):
            out = np.where(finite, z + np.float32(self.sigma_per_m2) * z * z * noise, np.float32(np.inf))
        out[out < self.min_depth_m] = -np.inf
        out[out > self.max_depth_m] = np.inf
        holes = self._edges(z, finite)
        holes[:, : self.left_band_px] = True
        holes |= rng.random(z.shape, dtype=np.float32) < self.dropout_p
        np.putmask(out, holes, np.float32(np.nan))
        return out

    def _noise(self, shape: tuple[int, ...], rng: np.random.Generator) -> np.ndarray:
        """Unit-variance noise, correlated over noise_cell_px (bilinear over a coarse grid)."""
        cell = max(1, int(self.noise_cell_px))
        if cell == 1:
            return rng.standard_normal(shape, dtype=np.float32)
        coarse = rng.standard_normal((shape[0] // cell + 2, shape[1] // cell + 2), dtype=np.float32)
        rows = np.arange(shape[0], dtype=np.float32) / cell
        cols = np.arange(shape[1], dtype=np.float32) / cell
        r0, c0 = rows.astype(int), cols.astype(int)
        fr, fc = (rows - r0)[:, None], (cols - c0)[None, :]
        # Blend along columns on the coarse rows first, then pick rows: the same float32 operations
        # per pixel as blending after picking, on a coarse-height array instead of two full ones.
        across = coarse[:, c0] * (1 - fc) + coarse[:, c0 + 1] * fc
        smooth = across[r0] * (1 - fr) + across[r0 + 1] * fr
        # Bilinear blending shrinks the variance; rescale to unit standard deviation per pixel.
        weight = np.sqrt(((1 - fr) ** 2 + fr**2) * ((1 - fc) ** 2 + fc**2))
        return (smooth / weight).astype(np.float32)

    def _edges(self, z: np.ndarray, finite: np.ndarray) -> np.ndarray:
        """Pixels within edge_px of a depth discontinuity between two finite neighbours."""
        zf = np.where(finite, z, 0.0)
        edge = np.zeros(z.shape, dtype=bool)
        for a, b, fa, fb, ea, eb in (
            (zf[:-1], zf[1:], finite[:-1], finite[1:], edge[:-1], edge[1:]),
            (zf[:, :-1], zf[:, 1:], finite[:, :-1], finite[:, 1:], edge[:, :-1], edge[:, 1:]),
        ):
            jump = fa & fb & (np.abs(a - b) > self.edge_jump * np.minimum(a, b))
            ea |= jump
            eb |= jump
        for _ in range(self.edge_px - 1):
            grown = edge.copy()
            grown[1:] |= edge[:-1]
            grown[:-1] |= edge[1:]
            grown[:, 1:] |= edge[:, :-1]
            grown[:, :-1] |= edge[:, 1:]
            edge = grown
        return edge
