"""Rigid transforms, with the quaternion order fixed in one place.

Quaternions are (x, y, z, w), the ROS message order, everywhere in this project. Transforms are
4x4 homogeneous numpy arrays named T_<to>_<from>: T_map_camera maps camera-frame points into the
map frame. Body frames follow REP 103 (x forward, y left, z up); optical frames follow REP 103's
camera convention (z forward, x right, y down).
"""

from __future__ import annotations

import numpy as np

# Rotation from a camera's body frame (x forward, z up) to its optical frame (z forward, y down).
R_BODY_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def quat_to_matrix(q_xyzw: np.ndarray | tuple[float, float, float, float]) -> np.ndarray:
    """Rotation matrix of a quaternion (x, y, z, w); normalises, rejects a zero quaternion."""
    x, y, z, w = (float(v) for v in q_xyzw)
    n = x * x + y * y + z * z + w * w
    if not np.isfinite(n) or n < 1e-12:
        raise ValueError(f"quaternion {q_xyzw!r} is zero or not finite")
    s = 2.0 / n
    return np.array(
        [
            [1 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w)],
            [s * (x * y + z * w), 1 - s * (x * x + z * z), s * (y * z - x * w)],
            [s * (x * z - y * w), s * (y * z + x * w), 1 - s * (x * x + y * y)],
        ]
    )


def matrix_to_quat(R: np.ndarray) -> np.ndarray:
    """Quaternion (x, y, z, w) with w >= 0 of a rotation matrix."""
    m = np.asarray(R, dtype=float)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = np.sqrt(tr + 1.0) * 2
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2
        q = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2
        q = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
    q = np.array(q)
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q


def make_transform(R: np.ndarray, t: np.ndarray | tuple[float, float, float]) -> np.ndarray:
    """4x4 transform from a rotation matrix and a translation in metres."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def pose_to_matrix(position: tuple[float, float, float], q_xyzw: tuple[float, float, float, float]) -> np.ndarray:
    """4x4 transform of a position (metres) and a quaternion (x, y, z, w)."""
    return make_transform(quat_to_matrix(q_xyzw), position)


def yaw_to_quat(yaw_rad: float) -> np.ndarray:
    """Quaternion (x, y, z, w) of a rotation by yaw_rad about +z."""
    return np.array([0.0, 0.0, np.sin(yaw_rad / 2.0), np.cos(yaw_rad / 2.0)])


def wrap_angle(angle_rad: float) -> float:
    """An angle in radians wrapped to [-pi, pi)."""
    return (angle_rad + np.pi) % (2.0 * np.pi) - np.pi


def yaw_of(R: np.ndarray) -> float:
    """Heading in radians of a rotation's x axis projected on the ground plane."""
    return float(np.arctan2(R[1, 0], R[0, 0]))


def invert(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid 4x4 transform."""
    Ti = np.eye(4)
    Ti[:3, :3] = T[:3, :3].T
    Ti[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return Ti


def transform_points(T: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a 4x4 transform to an (N, 3) array of points."""
    return points @ T[:3, :3].T + T[:3, 3]
