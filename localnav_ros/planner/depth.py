"""The planner's depth input: the ZED image in metres -> the (40, 64) array the policy encodes.

Torch-free, so the onnxruntime planner on the robot and the torch policy in training share it.
"""

from __future__ import annotations

import cv2
import numpy as np

from localnav_ros.planner.errors import PlannerError

DEPTH_MIN_M = 0.25
DEPTH_MAX_M = 10.0
DEPTH_SHAPE = (40, 64)


def preprocess_depth(depth_m: np.ndarray) -> np.ndarray:
    """Depth image (H, W) in metres -> (40, 64) float32 in [0, 1] (depth / 10 m after clipping).

    The ZED wrapper's special values are mapped before clipping: -inf (closer than the sensor
    minimum) and NaN (occluded, which in practice means an edge of something near) become the
    near limit, +inf (beyond range) the far limit. Area interpolation averages the pixels a
    coarse cell covers, so thin obstacles fade rather than alias away.
    """
    depth = np.asarray(depth_m, dtype=np.float32)
    if depth.ndim != 2 or depth.shape[0] < DEPTH_SHAPE[0] or depth.shape[1] < DEPTH_SHAPE[1]:
        raise PlannerError(
            f"depth image has shape {depth.shape}; expected (H, W) with H >= {DEPTH_SHAPE[0]} and "
            f"W >= {DEPTH_SHAPE[1]} in metres (pass the 32FC1 image, not a batch or colour image)"
        )
    clean = np.nan_to_num(depth, nan=DEPTH_MIN_M, posinf=DEPTH_MAX_M, neginf=DEPTH_MIN_M)
    clean = np.clip(clean, DEPTH_MIN_M, DEPTH_MAX_M)
    if clean.shape != DEPTH_SHAPE:
        clean = cv2.resize(clean, (DEPTH_SHAPE[1], DEPTH_SHAPE[0]), interpolation=cv2.INTER_AREA)
    return (clean / DEPTH_MAX_M).astype(np.float32)
