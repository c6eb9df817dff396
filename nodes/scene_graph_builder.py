"""The scene-graph builder node: depth + labels + odometry -> /localnav/dsg and RViz markers.

Thin: declares parameters (every SceneGraphConfig field, topic and frame names with ZED wrapper
v5.1 defaults), decodes messages, feeds localnav_ros.scene_graph.FrameAssembler and
SceneGraphBuilder, and publishes hydra_msgs/DsgUpdate (Spark-DSG binary, as Hydra does) plus a
visualization_msgs/MarkerArray at rate_hz. The colour image is not needed: labels come from the
segmenter on /localnav/semantics. An image that does not convert (a wrong encoding, a short
buffer) is logged and counted in `rejected`, never raised.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import fields

import numpy as np

from localnav_ros.msgs import MsgError, depth_to_metres, header, image_to_numpy, make, pose_msg_to_matrix, stamp_to_ns
from localnav_ros.runtime import LATCHED_QOS, SENSOR_QOS, Node, run_node
from localnav_ros.scene_graph import (
    FrameAssembler,
    PinholeCamera,
    SceneGraphBuilder,
    SceneGraphConfig,
    SceneGraphError,
    chain_static_transforms,
    load_labelspace,
    node_symbol_values,
    to_dsg_bytes,
    to_marker_array,
)
from localnav_ros.scene_graph.labelspace import DEFAULT_LABELSPACE

LABEL_ENCODINGS = ("mono16", "16UC1", "mono8", "8UC1")
"""Category images are one integer label per pixel; anything else is rejected at the edge."""


class SceneGraphBuilderNode(Node):
    """Integrates every complete frame on arrival; extracts and publishes the graph on a timer."""

    def __init__(self, runtime, **parameter_overrides) -> None:  # noqa: ANN001 - a runtime.Runtime
        super().__init__("scene_graph_builder", runtime, parameter_overrides)
        values = {}
        for f in fields(SceneGraphConfig):
            default = getattr(SceneGraphConfig, f.name)
            # ROS parameters have no None: floor_z_m NaN means "estimate the floor from the map".
            default = float("nan") if default is None else list(default) if isinstance(default, tuple) else default
            value = self.declare_parameter(f.name, default)
            values[f.name] = None if isinstance(value, float) and math.isnan(value) else value
        self.config = SceneGraphConfig.from_dict(values)
        labelspace = load_labelspace(self.declare_parameter("labelspace_path", str(DEFAULT_LABELSPACE)))
        self.builder = SceneGraphBuilder(self.config, labelspace)
        self.frames = FrameAssembler(
            pose_tolerance_ns=int(self.declare_parameter("pose_tolerance_s", 0.05) * 1e9),
            label_timeout_ns=int(self.declare_parameter("label_timeout_s", 0.5) * 1e9),
        )
        self.map_frame = self.declare_parameter("map_frame", "odom")
        self.base_frame = self.declare_parameter("base_frame", "zed_camera_link")
        self.optical_frame = self.declare_parameter("optical_frame", "zed_left_camera_frame_optical")
        self.static: dict[str, tuple[str, np.ndarray]] = {}
        self.sequence = 0
        self.errors = 0
        self.rejected: Counter[str] = Counter()
        p = self.declare_parameter
        self.create_subscription("sensor_msgs/msg/Image", p("depth_topic", "zed/zed_node/depth/depth_registered"),
                                 self.on_depth, SENSOR_QOS)
        self.create_subscription("sensor_msgs/msg/CameraInfo", p("camera_info_topic", "zed/zed_node/rgb/color/rect/camera_info"),
                                 self.on_camera_info, SENSOR_QOS)
        self.create_subscription("nav_msgs/msg/Odometry", p("odom_topic", "zed/zed_node/odom"), self.on_odom, 50)
        self.create_subscription("tf2_msgs/msg/TFMessage", p("tf_static_topic", "/tf_static"), self.on_tf_static, LATCHED_QOS)
        self.create_subscription("sensor_msgs/msg/Image", p("semantics_topic", "localnav/semantics"), self.on_semantics, SENSOR_QOS)
        self.dsg_pub = self.create_publisher("hydra_msgs/msg/DsgUpdate", p("dsg_topic", "localnav/dsg"), 10)
        self.marker_pub = self.create_publisher("visualization_msgs/msg/MarkerArray",
                                                p("markers_topic", "localnav/scene_graph/markers"), 10)
        self.create_timer(1.0 / p("rate_hz", 5.0), self.on_tick)

    def on_camera_info(self, msg) -> None:  # noqa: ANN001 - sensor_msgs/CameraInfo
        try:
            self.frames.camera = PinholeCamera.from_matrix(np.asarray(msg.k), msg.width, msg.height)
        except SceneGraphError as error:
            self.get_logger().warning(f"camera_info ignored: {error}", once=True)

    def on_tf_static(self, msg) -> None:  # noqa: ANN001 - tf2_msgs/TFMessage
        for tf in msg.transforms:
            self.static[tf.child_frame_id] = (tf.header.frame_id, pose_msg_to_matrix(tf.transform))
        self.frames.T_base_optical = chain_static_transforms(self.static, self.base_frame, self.optical_frame)

    def on_odom(self, msg) -> None:  # noqa: ANN001 - nav_msgs/Odometry (pose of child_frame_id in odom)
        self.frames.add_pose(stamp_to_ns(msg.header.stamp), pose_msg_to_matrix(msg.pose.pose))

    def _reject(self, reason: str, error: object) -> None:
        self.rejected[reason] += 1
        self.get_logger().warning(f"{reason} ({self.rejected[reason]} so far): {error}")

    def on_semantics(self, msg) -> None:  # noqa: ANN001 - sensor_msgs/Image mono16 category image
        if msg.encoding not in LABEL_ENCODINGS:
            self._reject("bad_labels", f"label image encoding {msg.encoding!r} is not one of {LABEL_ENCODINGS}")
            return
        try:
            labels = image_to_numpy(msg)
        except MsgError as error:
            self._reject("bad_labels", error)
            return
        self.frames.add_labels(stamp_to_ns(msg.header.stamp), labels)
        self._integrate_ready()

    def on_depth(self, msg) -> None:  # noqa: ANN001 - sensor_msgs/Image 32FC1 metres or 16UC1 millimetres
        if self.frames.camera is None:
            self.get_logger().warning("no camera_info yet: depth frames are dropped until it arrives", once=True)
        elif self.frames.T_base_optical is None:
            self.get_logger().warning(
                f"no static transform {self.base_frame} -> {self.optical_frame} yet: waiting for /tf_static", once=True)
        # 32FC1 keeps +inf (too far), which carves free space up to max_range_m.
        try:
            depth_m = image_to_numpy(msg).astype(np.float32) if msg.encoding == "32FC1" else depth_to_metres(msg)
        except MsgError as error:
            self._reject("bad_depth", error)
            return
        self.frames.add_depth(stamp_to_ns(msg.header.stamp), depth_m)
        self._integrate_ready()

    def _integrate_ready(self) -> None:
        for frame in self.frames.pop_ready():
            try:
                self.builder.integrate(frame)
            except SceneGraphError as error:
                self.errors += 1
                self.get_logger().warning(f"frame at {frame.stamp_ns} ns dropped: {error}")

    def on_tick(self) -> None:
        if self.builder.map.frames_integrated == 0:
            return
        now_ns = self.get_clock().now().nanoseconds
        graph = self.builder.update(now_ns)
        tilt = self.builder.floor_tilt_rad
        if tilt is not None and math.degrees(tilt) > self.config.max_floor_tilt_deg:
            self.get_logger().warning(
                f"the floor is tilted {math.degrees(tilt):.1f} degrees in {self.map_frame}: the odometry frame is not "
                f"level, so far floor maps as obstacles (ZED: set pos_tracking.set_gravity_as_origin true)", once=True)
        deleted_objects, deleted_rooms = self.builder.take_deleted()
        deleted = node_symbol_values("O", deleted_objects) + node_symbol_values("R", deleted_rooms)
        self.sequence += 1
        self.dsg_pub.publish(make(
            "hydra_msgs/msg/DsgUpdate", header=header(now_ns, self.map_frame),
            layer_contents=np.frombuffer(to_dsg_bytes(graph), dtype=np.uint8),
            deleted_nodes=np.asarray(deleted, dtype=np.uint64), full_update=True, sequence_number=self.sequence,
        ))
        self.marker_pub.publish(to_marker_array(graph, self.map_frame))


def main(args=None) -> None:  # noqa: ANN001 - rclpy argv
    run_node(SceneGraphBuilderNode, args)


if __name__ == "__main__":
    main()
