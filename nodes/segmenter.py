"""The segmenter node: RGB -> /localnav/semantics (mono16 label image in the builder's label space).

Thin: declares the SegmenterConfig fields and topics as parameters, loads a transformers
segmentation model (Mask2Former class, as the paper) from a local directory once, and answers
each colour frame with a label image carrying the frame's header, so the builder pairs it with
depth and odometry by stamp. Frames closer than 1 / max_rate_hz to the last one segmented are
skipped (the model runs slower than the camera); a frame that does not decode is logged and
counted, never passed on. Under the simulator the renderer's ground-truth labels replace this node.
"""

from __future__ import annotations

from collections import Counter
from typing import Any

from localnav_ros.msgs import MsgError, image_to_rgb, numpy_to_image, stamp_to_ns
from localnav_ros.runtime import Node, QoS, run_node
from localnav_ros.runtime.parameters import declare_config
from localnav_ros.segmentation import SegmentationError, SegmenterConfig, SemanticSegmenter


class SegmenterNode(Node):
    """Publishes one mono16 label image per segmented colour frame; counts skipped and dropped frames."""

    def __init__(self, runtime: Any, **parameter_overrides: Any) -> None:
        super().__init__("segmenter", runtime, parameter_overrides)
        p = self.declare_parameter
        # The model has no default location: "" until a parameter file names it (load says so).
        config = declare_config(p, SegmenterConfig, given={"model_path": p("model_path", "")})
        rate_hz = p("max_rate_hz", 2.0)
        self.min_period_ns = int(1e9 / rate_hz) if rate_hz > 0 else 0
        self.segmenter = SemanticSegmenter.load(config)
        self.last_stamp_ns: int | None = None
        self.counts: Counter[str] = Counter()
        self.labels_pub = self.create_publisher("sensor_msgs/msg/Image", p("semantics_topic", "localnav/semantics"), 10)
        # Depth 1, best effort: only the newest frame is worth the model's time.
        self.create_subscription("sensor_msgs/msg/Image", p("rgb_topic", "zed/zed_node/rgb/color/rect/image"),
                                 self.on_rgb, QoS(depth=1, reliable=False))
        self.get_logger().info(f"segmenting with {config.model_path} into {config.labelspace_path}")

    def on_rgb(self, msg: Any) -> None:  # sensor_msgs/Image bgra8/bgr8/rgb8
        stamp_ns = stamp_to_ns(msg.header.stamp)
        if self.last_stamp_ns is not None and 0 <= stamp_ns - self.last_stamp_ns < self.min_period_ns:
            self.counts["skipped"] += 1
            return
        try:
            labels = self.segmenter.segment(image_to_rgb(msg))
        except (MsgError, SegmentationError) as exc:
            self.counts["dropped"] += 1
            self.get_logger().warning(f"frame at {stamp_ns} ns dropped ({self.counts['dropped']} so far): {exc}")
            return
        self.last_stamp_ns = stamp_ns
        self.counts["published"] += 1
        self.labels_pub.publish(numpy_to_image(labels, "mono16", msg.header))


def main(args=None) -> None:  # noqa: ANN001 - ROS argv
    """Run the node on rclpy."""
    run_node(SegmenterNode, args)


if __name__ == "__main__":
    main()
