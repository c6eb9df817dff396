"""Conversions between messages and numpy: stamps, images, poses.

Images follow sensor_msgs/Image conventions (row-major, `step` bytes per row). Depth arrives as
32FC1 metres (ZED default; NaN occluded, -inf too close, +inf too far) or 16UC1 millimetres
(openni mode); `depth_to_metres` turns both into float32 metres with every invalid pixel NaN.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from localnav_ros.msgs.errors import MsgError
from localnav_ros.msgs.factory import make

_ENCODINGS: dict[str, tuple[type, int]] = {
    "bgra8": (np.uint8, 4), "rgba8": (np.uint8, 4), "bgr8": (np.uint8, 3), "rgb8": (np.uint8, 3),
    "mono8": (np.uint8, 1), "8UC1": (np.uint8, 1), "mono16": (np.uint16, 1), "16UC1": (np.uint16, 1),
    "32FC1": (np.float32, 1),
}


def stamp_to_ns(stamp: Any) -> int:
    """Nanoseconds of a builtin_interfaces/Time."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(ns: int) -> Any:
    """A builtin_interfaces/msg/Time for nanoseconds since the epoch (or sim start)."""
    sec, nanosec = divmod(int(ns), 1_000_000_000)
    return make("builtin_interfaces/msg/Time", sec=sec, nanosec=nanosec)


def header(stamp_ns: int, frame_id: str) -> Any:
    """A std_msgs/msg/Header."""
    return make("std_msgs/msg/Header", stamp=ns_to_stamp(stamp_ns), frame_id=frame_id)


def image_to_numpy(msg: Any) -> np.ndarray:
    """The pixels of a sensor_msgs/Image as (H, W) or (H, W, C), without copying where possible.

    Raises MsgError for an encoding this project does not read or a buffer of the wrong size.
    """
    if msg.encoding not in _ENCODINGS:
        raise MsgError(f"image encoding {msg.encoding!r} is not supported; use one of {sorted(_ENCODINGS)}")
    dtype, channels = _ENCODINGS[msg.encoding]
    itemsize = np.dtype(dtype).itemsize
    row_bytes = int(msg.width) * channels * itemsize
    step = int(msg.step) or row_bytes
    data = np.asarray(msg.data, dtype=np.uint8)
    if step < row_bytes or data.size < step * int(msg.height):
        raise MsgError(
            f"{msg.encoding} image {msg.width}x{msg.height} needs {row_bytes * msg.height} bytes "
            f"(step {step}), got {data.size}"
        )
    rows = data[: step * int(msg.height)].reshape(int(msg.height), step)[:, :row_bytes]
    pixels = np.ascontiguousarray(rows).view(dtype)
    if msg.is_bigendian and itemsize > 1:
        pixels = pixels.byteswap()
    shape = (int(msg.height), int(msg.width)) + ((channels,) if channels > 1 else ())
    return pixels.reshape(shape)


def numpy_to_image(array: np.ndarray, encoding: str, header_msg: Any) -> Any:
    """A sensor_msgs/msg/Image holding array in the given encoding."""
    if encoding not in _ENCODINGS:
        raise MsgError(f"image encoding {encoding!r} is not supported; use one of {sorted(_ENCODINGS)}")
    dtype, channels = _ENCODINGS[encoding]
    arr = np.ascontiguousarray(array, dtype=dtype)
    if arr.ndim != (2 if channels == 1 else 3) or (channels > 1 and arr.shape[2] != channels):
        raise MsgError(f"array of shape {arr.shape} does not fit encoding {encoding} ({channels} channels)")
    height, width = arr.shape[:2]
    return make(
        "sensor_msgs/msg/Image", header=header_msg, height=height, width=width, encoding=encoding,
        is_bigendian=0, step=width * channels * arr.itemsize, data=arr.reshape(-1).view(np.uint8),
    )


def image_to_rgb(msg: Any) -> np.ndarray:
    """A colour sensor_msgs/Image (bgra8, bgr8, rgb8, rgba8) as an (H, W, 3) uint8 RGB array."""
    pixels = image_to_numpy(msg)
    if msg.encoding in ("bgra8", "bgr8"):
        return np.ascontiguousarray(pixels[..., 2::-1])
    if msg.encoding in ("rgb8", "rgba8"):
        return np.ascontiguousarray(pixels[..., :3])
    raise MsgError(f"image encoding {msg.encoding!r} is not a colour encoding")


def depth_to_metres(msg: Any) -> np.ndarray:
    """A depth image (32FC1 metres or 16UC1 millimetres) as float32 metres, invalid pixels NaN."""
    pixels = image_to_numpy(msg)
    if msg.encoding == "32FC1":
        depth = pixels.astype(np.float32, copy=True)
    elif msg.encoding in ("16UC1", "mono16"):
        depth = pixels.astype(np.float32) * 1e-3
        depth[pixels == 0] = np.nan
    else:
        raise MsgError(f"depth encoding {msg.encoding!r} is not 32FC1 or 16UC1")
    depth[~np.isfinite(depth) | (depth <= 0)] = np.nan
    return depth


def pose_msg_to_matrix(pose: Any) -> np.ndarray:
    """4x4 transform of a geometry_msgs/Pose (or Transform: translation/rotation)."""
    from localnav_ros.geometry import pose_to_matrix

    position = getattr(pose, "position", None) or pose.translation
    q = getattr(pose, "orientation", None) or pose.rotation
    return pose_to_matrix((position.x, position.y, position.z), (q.x, q.y, q.z, q.w))


def matrix_to_pose_msg(T: np.ndarray) -> Any:
    """A geometry_msgs/msg/Pose of a 4x4 transform."""
    from localnav_ros.geometry import matrix_to_quat

    q = matrix_to_quat(T[:3, :3])
    return make(
        "geometry_msgs/msg/Pose",
        position=make("geometry_msgs/msg/Point", x=float(T[0, 3]), y=float(T[1, 3]), z=float(T[2, 3])),
        orientation=make("geometry_msgs/msg/Quaternion", x=q[0], y=q[1], z=q[2], w=q[3]),
    )
