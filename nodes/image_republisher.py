"""Decompresses recorded image topics, as `ros2 run image_transport republish` does on a robot.

Bags keep colour on `<topic>/compressed` and depth on `<topic>/compressedDepth`; this node
publishes the raw sensor_msgs/Image on `<topic>` so the graph reads bags and live cameras alike.
A frame that does not decode is logged and counted, never passed on.
"""

from __future__ import annotations

from typing import Any

from localnav_ros.msgs import MsgError
from localnav_ros.msgs.compressed import decompress
from localnav_ros.runtime import Node, run_node

DEFAULT_TOPICS = [
    "/zed/zed_node/rgb/color/rect/image",
    "/zed/zed_node/depth/depth_registered",
    "/localnav/semantics",
]


class ImageRepublisherNode(Node):
    """One raw topic per compressed input topic."""

    def __init__(self, runtime: Any, **overrides: Any) -> None:
        super().__init__("image_republisher", runtime, overrides)
        self.dropped = 0
        for base in self.declare_parameter("topics", DEFAULT_TOPICS):
            publisher = self.create_publisher("sensor_msgs/msg/Image", base, 10)
            for suffix in ("compressed", "compressedDepth"):
                self.create_subscription(
                    "sensor_msgs/msg/CompressedImage", f"{base}/{suffix}",
                    lambda msg, pub=publisher, topic=base: self._republish(msg, pub, topic), 10,
                )

    def _republish(self, msg: Any, publisher: Any, topic: str) -> None:
        try:
            publisher.publish(decompress(msg))
        except MsgError as exc:
            self.dropped += 1
            self.get_logger().warning(f"{topic}: dropped a frame that does not decode ({exc}); {self.dropped} so far")


def main(args=None) -> None:  # noqa: ANN001 - ROS argv
    """Run the node on rclpy."""
    run_node(ImageRepublisherNode, args)


if __name__ == "__main__":
    main()
