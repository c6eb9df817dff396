"""A rendered frame and its pose as the ZED ROS 2 wrapper (v5.1+) publishes them, plus the label image.

Per camera frame: rgb/color/rect/image (bgra8) and its camera_info, depth/depth_registered
(32FC1 metres with the wrapper's NaN/-inf/+inf) and its camera_info, odom (nav_msgs/Odometry
odom -> zed_camera_link, from the VIO model), /tf (map -> odom identity as with area memory off,
odom -> zed_camera_link) and /localnav/semantics (mono16 category ids, what a segmenter would
publish). Once: /tf_static zed_camera_link -> zed_left_camera_frame_optical. Topic names are the
wrapper's defaults and can be replaced.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from localnav_ros.geometry import R_BODY_OPTICAL, invert, make_transform, matrix_to_quat
from localnav_ros.msgs import header, make, matrix_to_pose_msg, numpy_to_image
from localnav_ros.sim.camera import CameraIntrinsics, ZedDepthModel
from localnav_ros.sim.odometry import VioConfig, VioOdometry
from localnav_ros.sim.render import RenderedFrame

# The left optical frame sits half the ZED2i's 12 cm baseline to the left of zed_camera_link.
T_LINK_OPTICAL = make_transform(R_BODY_OPTICAL, (0.0, 0.06, 0.0))


@dataclass(frozen=True)
class ZedTopics:
    """Topic names (wrapper v5.1+ defaults)."""

    rgb: str = "/zed/zed_node/rgb/color/rect/image"
    rgb_info: str = "/zed/zed_node/rgb/color/rect/camera_info"
    depth: str = "/zed/zed_node/depth/depth_registered"
    depth_info: str = "/zed/zed_node/depth/camera_info"
    odom: str = "/zed/zed_node/odom"
    semantics: str = "/localnav/semantics"
    tf: str = "/tf"
    tf_static: str = "/tf_static"


@dataclass(frozen=True)
class ZedFrames:
    """Frame ids (wrapper v5.1+ defaults)."""

    map: str = "map"
    odom: str = "odom"
    link: str = "zed_camera_link"
    optical: str = "zed_left_camera_frame_optical"


@dataclass(frozen=True)
class OutMessage:
    """One message to publish or record."""

    topic: str
    typename: str
    stamp_ns: int
    msg: object


def camera_info(intrinsics: CameraIntrinsics, stamp_ns: int, frame_id: str):
    """sensor_msgs/CameraInfo of rectified images: plumb_bob with zero distortion, P = [K | 0]."""
    K = intrinsics.matrix
    P = np.hstack([K, np.zeros((3, 1))])
    return make(
        "sensor_msgs/msg/CameraInfo",
        header=header(stamp_ns, frame_id),
        height=intrinsics.height,
        width=intrinsics.width,
        distortion_model="plumb_bob",
        d=np.zeros(5),
        k=K.reshape(-1),
        r=np.eye(3).reshape(-1),
        p=P.reshape(-1),
    )


def transform_stamped(T: np.ndarray, stamp_ns: int, parent: str, child: str):
    """geometry_msgs/TransformStamped of T_parent_child."""
    q = matrix_to_quat(T[:3, :3])
    return make(
        "geometry_msgs/msg/TransformStamped",
        header=header(stamp_ns, parent),
        child_frame_id=child,
        transform=make(
            "geometry_msgs/msg/Transform",
            translation=make("geometry_msgs/msg/Vector3", x=float(T[0, 3]), y=float(T[1, 3]), z=float(T[2, 3])),
            rotation=make("geometry_msgs/msg/Quaternion", x=q[0], y=q[1], z=q[2], w=q[3]),
        ),
    )


class ZedOutput:
    """Turns rendered frames into the wrapper's messages; owns the depth-noise and VIO randomness (seeded)."""

    def __init__(
        self,
        intrinsics: CameraIntrinsics,
        *,
        seed: int = 0,
        depth_model: ZedDepthModel = ZedDepthModel(),
        vio: VioConfig = VioConfig(),
        topics: ZedTopics = ZedTopics(),
        frames: ZedFrames = ZedFrames(),
    ) -> None:
        self.intrinsics, self.depth_model, self.topics, self.frames = intrinsics, depth_model, topics, frames
        self._rng = np.random.default_rng([seed, 1])
        self.odometry = VioOdometry(vio, seed=seed)

    def static_messages(self, stamp_ns: int) -> list[OutMessage]:
        """/tf_static: zed_camera_link -> zed_left_camera_frame_optical (record it once, transient local)."""
        tf = make(
            "tf2_msgs/msg/TFMessage",
            transforms=[transform_stamped(T_LINK_OPTICAL, stamp_ns, self.frames.link, self.frames.optical)],
        )
        return [OutMessage(self.topics.tf_static, "tf2_msgs/msg/TFMessage", stamp_ns, tf)]

    def messages(self, frame: RenderedFrame, T_map_optical: np.ndarray, stamp_ns: int) -> list[OutMessage]:
        """All per-frame messages for a frame rendered at T_map_optical and captured at stamp_ns."""
        t, f, K = self.topics, self.frames, self.intrinsics
        h_optical = header(stamp_ns, f.optical)
        bgra = cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2BGRA)  # alpha 255; fifty times faster than numpy here
        depth = self.depth_model.apply(frame.depth_m, self._rng)
        sample = self.odometry.update(T_map_optical @ invert(T_LINK_OPTICAL), stamp_ns)
        vx, vy, vz = sample.linear_velocity_mps
        wx, wy, wz = sample.angular_velocity_rps
        odom = make(
            "nav_msgs/msg/Odometry",
            header=header(sample.stamp_ns, f.odom),
            child_frame_id=f.link,
            pose=make("geometry_msgs/msg/PoseWithCovariance", pose=matrix_to_pose_msg(sample.T_odom_body)),
            twist=make(
                "geometry_msgs/msg/TwistWithCovariance",
                twist=make(
                    "geometry_msgs/msg/Twist",
                    linear=make("geometry_msgs/msg/Vector3", x=vx, y=vy, z=vz),
                    angular=make("geometry_msgs/msg/Vector3", x=wx, y=wy, z=wz),
                ),
            ),
        )
        tf = make(
            "tf2_msgs/msg/TFMessage",
            transforms=[
                transform_stamped(np.eye(4), sample.stamp_ns, f.map, f.odom),
                transform_stamped(sample.T_odom_body, sample.stamp_ns, f.odom, f.link),
            ],
        )
        return [
            OutMessage(t.rgb, "sensor_msgs/msg/Image", stamp_ns, numpy_to_image(bgra, "bgra8", h_optical)),
            OutMessage(t.rgb_info, "sensor_msgs/msg/CameraInfo", stamp_ns, camera_info(K, stamp_ns, f.optical)),
            OutMessage(t.depth, "sensor_msgs/msg/Image", stamp_ns, numpy_to_image(depth, "32FC1", h_optical)),
            OutMessage(t.depth_info, "sensor_msgs/msg/CameraInfo", stamp_ns, camera_info(K, stamp_ns, f.optical)),
            OutMessage(t.semantics, "sensor_msgs/msg/Image", stamp_ns, numpy_to_image(frame.category, "mono16", h_optical)),
            OutMessage(t.odom, "nav_msgs/msg/Odometry", sample.stamp_ns, odom),
            OutMessage(t.tf, "tf2_msgs/msg/TFMessage", sample.stamp_ns, tf),
        ]
