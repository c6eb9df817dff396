"""The scene-graph builder node: depth + labels + odometry -> /localnav/dsg and RViz markers.

Thin: declares parameters (every SceneGraphConfig field, topic and frame names with ZED wrapper
v5.1 defaults), decodes messages, feeds localnav_ros.scene_graph.FrameAssembler and
SceneGraphBuilder, and publishes hydra_msgs/DsgUpdate (Spark-DSG binary, as Hydra does) plus a
visualization_msgs/MarkerArray at rate_hz. The colour image is not needed: labels come from the
segmenter on /localnav/semantics. An image that does not convert (a wrong encoding, a short
buffer) is logged and counted in `rejected`, never raised.

The graph is built and published in `map_frame`. By default that is odom, the frame of the
odometry poses. Set `map_frame: map` (and the navigator's) where a loop-closing estimator keeps
map -> odom on /tf (the ZED wrapper with publish_map_tf, Hydra): each frame's pose is then the
odometry pose composed with the newest map -> odom at or before its stamp, so loop closures
correct where new observations land. Frames before the first map -> odom wait, then are dropped
(`frames.drops["no_map_odom"]`).
"""

from __future__ import annotations

import math
from collections import Counter, deque

import numpy as np

from localnav_ros.adapters.markers import to_marker_array
from localnav_ros.msgs import MsgError, depth_to_metres, header, image_to_numpy, make, pose_msg_to_matrix, stamp_to_ns
from localnav_ros.runtime import LATCHED_QOS, SENSOR_QOS, Node, run_node
from localnav_ros.runtime.parameters import declare_config
from localnav_ros.scene_graph import (
    FrameAssembler,
    PinholeCamera,
    SceneGraphBuilder,
    SceneGraphConfig,
    SceneGraphError,
    chain_static_transforms,
    node_symbol_values,
    to_dsg_bytes,
)
from localnav_ros.vocab import DEFAULT_LABELSPACE, load_labelspace

LABEL_ENCODINGS = ("mono16", "16UC1", "mono8", "8UC1")
"""Category images are one integer label per pixel; anything else is rejected at the edge."""


PATH_STEP_M = 0.1
PATH_POINTS = 5000
"""The robot's path on the markers: a point every 0.1 m, the last 5000 (500 m)."""


class SceneGraphBuilderNode(Node):
    """Integrates every complete frame on arrival; extracts and publishes the graph on a timer."""

    def __init__(self, runtime, **parameter_overrides) -> None:  # noqa: ANN001 - a runtime.Runtime
        super().__init__("scene_graph_builder", runtime, parameter_overrides)
        # ROS parameters have no None: floor_z_m NaN means "estimate the floor from the map".
        self.config = declare_config(self.declare_parameter, SceneGraphConfig)
        labelspace = load_labelspace(self.declare_parameter("labelspace_path", str(DEFAULT_LABELSPACE)))
        self.builder = SceneGraphBuilder(self.config, labelspace)
        self.map_frame = self.declare_parameter("map_frame", "odom")
        self.odom_frame = self.declare_parameter("odom_frame", "odom")
        self.frames = FrameAssembler(
            pose_tolerance_ns=int(self.declare_parameter("pose_tolerance_s", 0.05) * 1e9),
            label_timeout_ns=int(self.declare_parameter("label_timeout_s", 0.5) * 1e9),
            needs_map_odom=self.map_frame != self.odom_frame,
        )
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
        tf_topic = p("tf_topic", "/tf")
        if self.frames.needs_map_odom:
            self.create_subscription("tf2_msgs/msg/TFMessage", tf_topic, self.on_tf, 100)
        self.create_subscription("sensor_msgs/msg/Image", p("semantics_topic", "localnav/semantics"), self.on_semantics, SENSOR_QOS)
        self.dsg_pub = self.create_publisher("hydra_msgs/msg/DsgUpdate", p("dsg_topic", "localnav/dsg"), 10)
        self.marker_pub = self.create_publisher("visualization_msgs/msg/MarkerArray",
                                                p("markers_topic", "localnav/scene_graph/markers"), 10)
        self.path: deque[tuple[float, float, float]] = deque(maxlen=PATH_POINTS)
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

    def on_tf(self, msg) -> None:  # noqa: ANN001 - tf2_msgs/TFMessage; only map_frame -> odom_frame is used
        for tf in msg.transforms:
            if tf.header.frame_id == self.map_frame and tf.child_frame_id == self.odom_frame:
                self.frames.add_map_odom(stamp_to_ns(tf.header.stamp), pose_msg_to_matrix(tf.transform))
        self._integrate_ready()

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
            layer_contents=np.frombuffer(to_dsg_bytes(graph, share=True), dtype=np.uint8),
            deleted_nodes=np.asarray(deleted, dtype=np.uint64), full_update=True, sequence_number=self.sequence,
        ))
        position = graph.agent_position_m
        if position is not None and (not self.path or math.dist(position, self.path[-1]) >= PATH_STEP_M):
            self.path.append(position)
        if self.marker_pub.get_subscription_count():  # RViz's view is built only while someone looks
            self.marker_pub.publish(to_marker_array(graph, self.map_frame, self.path))


def main(args=None) -> None:  # noqa: ANN001 - rclpy argv
    run_node(SceneGraphBuilderNode, args)


if __name__ == "__main__":
    main()
