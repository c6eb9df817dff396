"""sensor_msgs/CompressedImage in image_transport's formats: jpeg/png colour and compressedDepth.

Recorded bags keep images compressed, as `image_transport` publishes them on `<topic>/compressed`
(jpeg or png) and `<topic>/compressedDepth`. compressedDepth follows
compressed_depth_image_transport: a 12-byte header (int32 format, float32 depthParam[2]) before
the PNG; 32FC1 depth is stored as quantised inverse depth, v = A / z + B with
A = q (q + 1), B = 1 - A / z_max (0 = no depth; saturated at 65535, about 15 cm), and 16UC1
depth as it is.
"""

from __future__ import annotations

import struct
from typing import Any

import cv2
import numpy as np

from localnav_ros.msgs.convert import image_to_numpy, numpy_to_image
from localnav_ros.msgs.errors import MsgError
from localnav_ros.msgs.factory import make

_HEADER = struct.Struct("<iff")
INV_DEPTH = 0
DEPTH_MAX_M = 20.0
DEPTH_QUANTIZATION = 100.0


def compress_colour(image_msg: Any, fmt: str = "jpeg", quality: int = 85) -> Any:
    """A CompressedImage (jpeg or png) of a colour or mono sensor_msgs/Image."""
    pixels = image_to_numpy(image_msg)
    if image_msg.encoding in ("rgb8", "rgba8"):
        pixels = cv2.cvtColor(pixels, cv2.COLOR_RGB2BGR if pixels.shape[2] == 3 else cv2.COLOR_RGBA2BGR)
        encoding = "bgr8"
    elif image_msg.encoding == "bgra8":
        pixels = pixels[..., :3]
        encoding = "bgr8"
    else:
        encoding = image_msg.encoding
    params = [cv2.IMWRITE_JPEG_QUALITY, quality] if fmt == "jpeg" else [cv2.IMWRITE_PNG_COMPRESSION, 3]
    ok, data = cv2.imencode(".jpg" if fmt == "jpeg" else ".png", np.ascontiguousarray(pixels), params)
    if not ok:
        raise MsgError(f"cannot encode a {image_msg.encoding} image as {fmt}")
    return make("sensor_msgs/msg/CompressedImage", header=image_msg.header, format=f"{encoding}; {fmt} compressed bgr8",
                data=data.reshape(-1))


def compress_depth(image_msg: Any) -> Any:
    """A compressedDepth png CompressedImage of a 32FC1 (metres) or 16UC1 (millimetres) image."""
    depth = image_to_numpy(image_msg)
    if image_msg.encoding == "32FC1":
        a = DEPTH_QUANTIZATION * (DEPTH_QUANTIZATION + 1.0)
        b = 1.0 - a / DEPTH_MAX_M
        valid = np.isfinite(depth) & (depth > 0) & (depth < DEPTH_MAX_M)
        coded = np.zeros(depth.shape, np.uint16)
        # Saturate as compressed_depth_image_transport does: nearer than a / (65535 - b) (15 cm)
        # comes back at that distance instead of wrapping around to a far one.
        coded[valid] = np.minimum(a / depth[valid] + b, 65535.0).astype(np.uint16)
        params = (a, b)
    elif image_msg.encoding in ("16UC1", "mono16"):
        coded, params = depth, (0.0, 0.0)
    else:
        raise MsgError(f"compressedDepth takes 32FC1 or 16UC1 images, not {image_msg.encoding!r}")
    ok, data = cv2.imencode(".png", coded, [cv2.IMWRITE_PNG_COMPRESSION, 3])
    if not ok:
        raise MsgError("cannot encode the depth image as png")
    payload = np.frombuffer(_HEADER.pack(INV_DEPTH, *params) + data.tobytes(), np.uint8)
    return make("sensor_msgs/msg/CompressedImage", header=image_msg.header,
                format=f"{image_msg.encoding}; compressedDepth png", data=payload)


def decompress(msg: Any) -> Any:
    """The sensor_msgs/Image of a CompressedImage in any of the formats above."""
    data = np.asarray(msg.data, dtype=np.uint8)
    encoding = msg.format.split(";")[0].strip()
    if "compressedDepth" in msg.format:
        if data.size <= _HEADER.size:
            raise MsgError(f"compressedDepth image of {data.size} bytes has no payload")
        _, a, b = _HEADER.unpack(data[: _HEADER.size].tobytes())
        coded = cv2.imdecode(data[_HEADER.size :], cv2.IMREAD_UNCHANGED)
        if coded is None:
            raise MsgError("compressedDepth payload is not a png image")
        if encoding == "32FC1":
            depth = np.full(coded.shape, np.nan, np.float32)
            nonzero = coded > 0
            depth[nonzero] = a / (coded[nonzero].astype(np.float32) - b)
            return numpy_to_image(depth, "32FC1", msg.header)
        return numpy_to_image(coded, "16UC1", msg.header)
    pixels = cv2.imdecode(data, cv2.IMREAD_UNCHANGED)
    if pixels is None:
        raise MsgError(f"compressed image ({msg.format!r}, {data.size} bytes) does not decode")
    if pixels.ndim == 2:
        return numpy_to_image(pixels, "mono16" if pixels.dtype == np.uint16 else "mono8", msg.header)
    return numpy_to_image(pixels[..., :3], "bgr8", msg.header)
