"""The prompt composer node: scene graph + camera + decision request -> localnav_msgs/Prompt.

A request with `check` set gets the target check's question about its check_object_id instead.

Thin: declares parameters, converts messages, and calls localnav_ros.prompting (a FrameBuffer
pairing rgb/depth/odometry, a Composer keeping stable ids over every /localnav/dsg update).
The optical frame's pose is odometry (odom -> camera link, the map frame of our builder) times
a fixed link -> optical offset; bad input is logged and counted in `self.dropped`, never raised.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np

from localnav_ros.adapters.prompt_io import prompt_message
from localnav_ros.geometry import R_BODY_OPTICAL, make_transform
from localnav_ros.msgs import (
    MsgError,
    depth_to_metres,
    header,
    image_to_rgb,
    pose_msg_to_matrix,
    stamp_to_ns,
)
from localnav_ros.prompting import (
    Composer,
    ComposerConfig,
    FrameBuffer,
    FrameBufferConfig,
    LlamaTokenCounter,
    PromptError,
    estimate_tokens,
    smollm2_gguf_path,
)
from localnav_ros.runtime import SENSOR_QOS, Node, run_node
from localnav_ros.runtime.parameters import declare_config
from localnav_ros.scene_graph.errors import SceneGraphError
from localnav_ros.scene_graph.spark_io import from_dsg_bytes
from localnav_ros.scene_graph.types import SceneGraph
from localnav_ros.vocab import load_labelspace

COMPOSER_NAMES = {
    "text": "",
    "marks": "",
    "panorama": "panorama_",
    "stable_ids.object_radius_m": "object_match_radius_m",
    "stable_ids.object_min_iou": "object_match_min_iou",
    "stable_ids.room_min_place_overlap": "room_match_min_place_overlap",
    "stable_ids.room_radius_m": "room_match_radius_m",
}
"""The ComposerConfig's parameters as users know them: text and marks flat, panorama_*, *_match_*;
the colour check's as colours.*."""


class PromptComposerNode(Node):
    """Answers each DecisionRequest with one Prompt on the latest graph and camera frame."""

    def __init__(self, runtime, **parameter_overrides) -> None:  # noqa: ANN001 - a runtime.Runtime
        super().__init__("prompt_composer", runtime, parameter_overrides)
        p = self.declare_parameter
        config = declare_config(p, ComposerConfig, names=COMPOSER_NAMES)
        # "" counts tokens with the cheap estimate; "smollm2" or a GGUF path with that model's tokenizer.
        tokenizer = p("tokenizer_gguf_path", "")
        counter = estimate_tokens
        if tokenizer:
            counter = LlamaTokenCounter(smollm2_gguf_path() if tokenizer == "smollm2" else tokenizer)
        self.composer = Composer(config, counter)
        self.frames = FrameBuffer(declare_config(
            p, FrameBufferConfig, names={"keep_rate_hz": "frame_keep_rate_hz", "window_s": "frame_window_s"},
            given={"width_px": config.image_width_px, "height_px": config.image_height_px}))
        # ZED2i: the left optical frame sits 6 cm left of zed_camera_link (half the baseline).
        self.T_link_optical = make_transform(R_BODY_OPTICAL, tuple(p("optical_offset_m", [0.0, 0.06, 0.0])))
        labelspace_path = p("labelspace_path", "")
        self.labelspace = load_labelspace(Path(labelspace_path)) if labelspace_path else None
        self.map_frame = p("map_frame", "odom")
        self.graph = SceneGraph()
        self.agent_position_m: tuple[float, float, float] | None = None
        self.K: np.ndarray | None = None
        self.dropped: Counter[str] = Counter()
        self.published = 0
        self.prompt_pub = self.create_publisher("localnav_msgs/msg/Prompt", p("prompt_topic", "localnav/prompt"), 10)
        # The set-of-marks image (and the panorama) also as plain images, so RViz can show them.
        self.marks_pub = self.create_publisher("sensor_msgs/msg/Image", p("marks_image_topic", "localnav/prompt/image"), 10)
        self.panorama_pub = self.create_publisher("sensor_msgs/msg/Image",
                                                  p("panorama_image_topic", "localnav/prompt/panorama"), 10)
        self.create_subscription("hydra_msgs/msg/DsgUpdate", p("dsg_topic", "localnav/dsg"), self.on_dsg, 10)
        self.create_subscription("sensor_msgs/msg/Image", p("rgb_topic", "zed/zed_node/rgb/color/rect/image"),
                                 self.on_rgb, SENSOR_QOS)
        self.create_subscription("sensor_msgs/msg/Image", p("depth_topic", "zed/zed_node/depth/depth_registered"),
                                 self.on_depth, SENSOR_QOS)
        self.create_subscription("sensor_msgs/msg/CameraInfo",
                                 p("camera_info_topic", "zed/zed_node/rgb/color/rect/camera_info"),
                                 self.on_camera_info, 10)
        self.create_subscription("nav_msgs/msg/Odometry", p("odom_topic", "zed/zed_node/odom"), self.on_odom, 10)
        self.create_subscription("localnav_msgs/msg/DecisionRequest",
                                 p("request_topic", "localnav/decision_request"), self.on_request, 10)

    def _drop(self, reason: str, detail: object) -> None:
        self.dropped[reason] += 1
        self.get_logger().warning(f"{reason} ({self.dropped[reason]} so far): {detail}")

    def on_dsg(self, msg) -> None:  # noqa: ANN001 - hydra_msgs/DsgUpdate
        try:
            graph = from_dsg_bytes(bytes(np.asarray(msg.layer_contents, dtype=np.uint8)), self.labelspace)
        except SceneGraphError as exc:
            self._drop("bad_dsg", exc)
            return
        self.graph = graph
        self.composer.update_graph(graph)

    def on_camera_info(self, msg) -> None:  # noqa: ANN001 - sensor_msgs/CameraInfo
        K = np.asarray(msg.k, dtype=float).reshape(3, 3)
        if K[0, 0] > 0 and K[1, 1] > 0:
            self.K = K
        else:
            self._drop("bad_camera_info", f"K={K.tolist()}")

    def on_odom(self, msg) -> None:  # noqa: ANN001 - nav_msgs/Odometry
        T_odom_link = pose_msg_to_matrix(msg.pose.pose)
        if not np.all(np.isfinite(T_odom_link)):
            self._drop("bad_odom", "pose is not finite")
            return
        self.agent_position_m = tuple(float(v) for v in T_odom_link[:3, 3])
        self.frames.add_pose(stamp_to_ns(msg.header.stamp), T_odom_link @ self.T_link_optical)

    def on_depth(self, msg) -> None:  # noqa: ANN001 - sensor_msgs/Image
        try:
            self.frames.add_depth(stamp_to_ns(msg.header.stamp), depth_to_metres(msg))
        except MsgError as exc:
            self._drop("bad_depth", exc)

    def on_rgb(self, msg) -> None:  # noqa: ANN001 - sensor_msgs/Image
        if self.K is None:
            self.dropped["rgb_before_camera_info"] += 1
            if self.dropped["rgb_before_camera_info"] == 1:
                self.get_logger().warning("rgb arrives before camera_info; waiting for camera_info")
            return
        try:
            rgb = image_to_rgb(msg)
        except MsgError as exc:
            self._drop("bad_rgb", exc)
            return
        self.frames.add_rgb(stamp_to_ns(msg.header.stamp), rgb, self.K)

    def on_request(self, msg) -> None:  # noqa: ANN001 - localnav_msgs/DecisionRequest
        graph = self.graph
        if graph.agent_position_m is None and self.agent_position_m is not None:
            graph = replace(graph, agent_position_m=self.agent_position_m)
        start_ns, end_ns = stamp_to_ns(msg.lookaround_start), stamp_to_ns(msg.lookaround_end)
        panorama_frames = self.frames.between(start_ns, end_ns) if end_ns > 0 else []
        if end_ns > 0 and not panorama_frames:
            self._drop("no_lookaround_frames", f"no frames in [{start_ns}, {end_ns}] ns")
        try:
            if msg.check:
                prompt = self.composer.compose_check(graph, msg.goal_text, int(msg.check_object_id),
                                                     frame=self.frames.latest())
            else:
                prompt = self.composer.compose(graph, msg.goal_text, list(msg.history), frame=self.frames.latest(),
                                               panorama_frames=panorama_frames)
        except PromptError as exc:
            self._drop("prompt_failed", exc)
            return
        stamp = header(self.get_clock().now().nanoseconds, self.map_frame)
        out = prompt_message(prompt, stamp, msg.request_id, msg.task_id, bool(msg.check))
        self.prompt_pub.publish(out)
        if prompt.image is not None:
            self.marks_pub.publish(out.image)
        if prompt.panorama is not None:
            self.panorama_pub.publish(out.panorama)
        self.published += 1


def main(args=None) -> None:  # noqa: ANN001 - ROS argv
    """Run the node on rclpy."""
    run_node(PromptComposerNode, args)


if __name__ == "__main__":
    main()
