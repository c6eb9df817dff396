"""Sensor messages as the ZED ROS 2 wrapper (v5.1+) publishes them, from a simulated view.

The wrapper's conventions: colour bgra8 on `rgb/color/rect/image`, depth 32FC1 metres on
`depth/depth_registered` (NaN = no stereo match, -inf too close, +inf too far), one CameraInfo
per stream, odometry `odom -> zed_camera_link` on `odom` (also as tf), and the camera extrinsic
`zed_camera_link -> zed_left_camera_frame_optical` on `/tf_static`. The segmenter's output, a mono16
label image in the builder's label space, goes on `/localnav/semantics`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from localnav_ros.geometry import R_BODY_OPTICAL, make_transform, matrix_to_quat
from localnav_ros.msgs import header, make, matrix_to_pose_msg, numpy_to_image
from localnav_ros.sim.camera import CameraIntrinsics


@dataclass(frozen=True)
class ZedTopics:
    """Topic and frame names of the ZED wrapper v5.1+ (the v4.x preset renames images and frames)."""

    rgb: str = "/zed/zed_node/rgb/color/rect/image"
    rgb_info: str = "/zed/zed_node/rgb/color/rect/camera_info"
    depth: str = "/zed/zed_node/depth/depth_registered"
    depth_info: str = "/zed/zed_node/depth/camera_info"
    odom: str = "/zed/zed_node/odom"
    semantics: str = "/localnav/semantics"
    odom_frame: str = "odom"
    camera_frame: str = "zed_camera_link"
    optical_frame: str = "zed_left_camera_frame_optical"


LEFT_CAMERA_OFFSET_M = (0.0, 0.06, 0.0)
"""The left camera of a ZED2i (12 cm baseline) relative to zed_camera_link (x forward, y left)."""

T_LINK_OPTICAL = make_transform(R_BODY_OPTICAL, LEFT_CAMERA_OFFSET_M)
"""zed_camera_link -> zed_left_camera_frame_optical, the extrinsic on /tf_static."""


def camera_info(intrinsics: CameraIntrinsics, stamp_ns: int, frame_id: str) -> Any:
    """A rectified sensor_msgs/CameraInfo (no distortion) for the intrinsics."""
    fx, fy, cx, cy = intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy
    return make(
        "sensor_msgs/msg/CameraInfo",
        header=header(stamp_ns, frame_id), height=intrinsics.height, width=intrinsics.width,
        distortion_model="plumb_bob", d=np.zeros(5),
        k=np.array([fx, 0, cx, 0, fy, cy, 0, 0, 1], float),
        r=np.eye(3).reshape(-1), p=np.array([fx, 0, cx, 0, 0, fy, cy, 0, 0, 0, 1, 0], float),
    )


def transform_stamped(T: np.ndarray, stamp_ns: int, parent: str, child: str) -> Any:
    """A geometry_msgs/TransformStamped of a 4x4 transform T_parent_child."""
    q = matrix_to_quat(T[:3, :3])
    return make(
        "geometry_msgs/msg/TransformStamped",
        header=header(stamp_ns, parent), child_frame_id=child,
        transform=make(
            "geometry_msgs/msg/Transform",
            translation=make("geometry_msgs/msg/Vector3", x=float(T[0, 3]), y=float(T[1, 3]), z=float(T[2, 3])),
            rotation=make("geometry_msgs/msg/Quaternion", x=q[0], y=q[1], z=q[2], w=q[3]),
        ),
    )


def odometry(T_odom_link: np.ndarray, twist_body: np.ndarray, stamp_ns: int, topics: ZedTopics) -> Any:
    """nav_msgs/Odometry odom -> zed_camera_link; twist_body is (vx, vy, vz, wx, wy, wz) in the link frame."""
    return make(
        "nav_msgs/msg/Odometry",
        header=header(stamp_ns, topics.odom_frame), child_frame_id=topics.camera_frame,
        pose=make("geometry_msgs/msg/PoseWithCovariance", pose=matrix_to_pose_msg(T_odom_link), covariance=np.zeros(36)),
        twist=make(
            "geometry_msgs/msg/TwistWithCovariance",
            twist=make(
                "geometry_msgs/msg/Twist",
                linear=make("geometry_msgs/msg/Vector3", x=float(twist_body[0]), y=float(twist_body[1]), z=float(twist_body[2])),
                angular=make("geometry_msgs/msg/Vector3", x=float(twist_body[3]), y=float(twist_body[4]), z=float(twist_body[5])),
            ),
            covariance=np.zeros(36),
        ),
    )


def frame_messages(
    rgb: np.ndarray, depth_m: np.ndarray, category: np.ndarray, intrinsics: CameraIntrinsics,
    T_odom_link: np.ndarray, twist_body: np.ndarray, stamp_ns: int, topics: ZedTopics = ZedTopics(),
) -> list[tuple[str, Any]]:
    """(topic, message) pairs of one camera frame, in the order the wrapper publishes them.

    rgb is (H, W, 3) RGB uint8, depth_m the noisy depth (ZED conventions), category the label image.
    """
    hdr = header(stamp_ns, topics.optical_frame)
    bgra = np.empty(rgb.shape[:2] + (4,), np.uint8)
    bgra[..., :3] = rgb[..., ::-1]
    bgra[..., 3] = 255
    odom = odometry(T_odom_link, twist_body, stamp_ns, topics)
    tf = make("tf2_msgs/msg/TFMessage", transforms=[transform_stamped(T_odom_link, stamp_ns, topics.odom_frame, topics.camera_frame)])
    return [
        (topics.odom, odom),
        ("/tf", tf),
        (topics.rgb_info, camera_info(intrinsics, stamp_ns, topics.optical_frame)),
        (topics.rgb, numpy_to_image(bgra, "bgra8", hdr)),
        (topics.depth_info, camera_info(intrinsics, stamp_ns, topics.optical_frame)),
        (topics.depth, numpy_to_image(depth_m.astype(np.float32), "32FC1", hdr)),
        (topics.semantics, numpy_to_image(category.astype(np.uint16), "mono16", hdr)),
    ]


def static_transforms(stamp_ns: int, topics: ZedTopics = ZedTopics()) -> Any:
    """The /tf_static message: zed_camera_link -> zed_left_camera_frame_optical."""
    return make(
        "tf2_msgs/msg/TFMessage",
        transforms=[transform_stamped(T_LINK_OPTICAL, stamp_ns, topics.camera_frame, topics.optical_frame)],
    )
