"""Benchmark: replay throughput of 640x360 RGB-D bags through the in-process runtime.

- The shipped bags (bags/), compressed as a ZED2i recording is (jpeg colour, compressedDepth png
  depth): replayed through the image_republisher node, as `localnav replay` does, into a node
  that converts every frame to numpy. Prints decoded RGB-D frames per second against the ZED's
  15 Hz (their frames come every 0.6 s, so recorded seconds per wall second would flatter them).
- A raw bag (bgra8 colour + 32FC1 depth at 15 Hz, as `ros2 bag record` of the raw topics writes
  it), written here: recorded seconds per wall second (real time = 1.0) and MB/s, for writing,
  reading and replaying.
All measured in this run.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from localnav_ros.bags import BagWriter, read_bag, replay_bag
from localnav_ros.msgs import depth_to_metres, header, image_to_rgb, numpy_to_image
from localnav_ros.paths import PROJECT_ROOT
from localnav_ros.runtime import InProcessRuntime, Node
from nodes.image_republisher import ImageRepublisherNode

RGB_TOPIC = "/zed/zed_node/rgb/color/rect/image"
DEPTH_TOPIC = "/zed/zed_node/depth/depth_registered"
RATE_HZ = 15.0
SHIPPED_BAGS = ("handheld_four_targets", "quadruped_person_chair")


class FrameConsumer(Node):
    """Decodes every colour and depth frame, as the scene-graph builder's edge does."""

    def __init__(self, runtime):
        super().__init__("frame_consumer", runtime)
        self.frames = 0
        self.create_subscription("sensor_msgs/msg/Image", RGB_TOPIC, self.on_rgb, 10)
        self.create_subscription("sensor_msgs/msg/Image", DEPTH_TOPIC, self.on_depth, 10)

    def on_rgb(self, msg):
        image_to_rgb(msg)

    def on_depth(self, msg):
        depth_to_metres(msg)
        self.frames += 1


def write_bag(path: Path, seconds: float, seed: int = 0) -> int:
    rng = np.random.default_rng(seed)
    v, u = np.mgrid[0:360, 0:640]
    base_depth = (2.0 + 3.0 * v / 360.0).astype(np.float32)
    frames = int(seconds * RATE_HZ)
    with BagWriter(path) as writer:
        for i in range(frames):
            stamp = 1_700_000_000_000_000_000 + int(i * 1e9 / RATE_HZ)
            bgra = np.empty((360, 640, 4), np.uint8)
            bgra[..., 0] = (u + i) % 256
            bgra[..., 1] = v % 256
            bgra[..., 2] = rng.integers(0, 40, (360, 640), dtype=np.uint8)
            bgra[..., 3] = 255
            depth = base_depth + rng.normal(0.0, 0.01, base_depth.shape).astype(np.float32)
            writer.write(RGB_TOPIC, "sensor_msgs/msg/Image", stamp, numpy_to_image(bgra, "bgra8", header(stamp, "cam")))
            writer.write(DEPTH_TOPIC, "sensor_msgs/msg/Image", stamp, numpy_to_image(depth, "32FC1", header(stamp, "cam")))
    return frames


def replay_compressed(bag: Path) -> tuple[int, float]:
    """RGB-D frames decoded and wall seconds for one replay of a compressed bag."""
    runtime = InProcessRuntime()
    republisher = ImageRepublisherNode(runtime)
    consumer = FrameConsumer(runtime)
    t0 = time.perf_counter()
    replay_bag(bag, runtime)
    seconds = time.perf_counter() - t0
    assert consumer.frames > 0 and republisher.dropped == 0
    return consumer.frames, seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="recorded seconds in the bag")
    parser.add_argument("--quick", action="store_true", help="a 2 s bag, for a smoke run")
    args = parser.parse_args()
    seconds = 2.0 if args.quick else args.seconds
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "rgbd"
        t0 = time.perf_counter()
        frames = write_bag(bag, seconds)
        write_s = time.perf_counter() - t0
        raw_mb = frames * 640 * 360 * 8 / 1e6
        file_mb = sum(f.stat().st_size for f in bag.iterdir()) / 1e6
        t0 = time.perf_counter()
        count = sum(1 for _ in read_bag(bag))
        read_s = time.perf_counter() - t0
        runtime = InProcessRuntime()
        consumer = FrameConsumer(runtime)
        t0 = time.perf_counter()
        result = replay_bag(bag, runtime)
        replay_s = time.perf_counter() - t0
    assert consumer.frames == frames and count == 2 * frames and result.published == 2 * frames
    compressed_frames, compressed_s = 0, 0.0
    for name in SHIPPED_BAGS:
        bag_frames, bag_s = replay_compressed(PROJECT_ROOT / "bags" / name)
        print(f"{name} (compressed, through image_republisher): {bag_frames} RGB-D frames in {bag_s:.2f} s, "
              f"{bag_frames / bag_s:.1f} frames/s")
        compressed_frames, compressed_s = compressed_frames + bag_frames, compressed_s + bag_s
    compressed_fps = compressed_frames / compressed_s
    print(f"compressed bags: {compressed_fps:.1f} decoded RGB-D frames/s, {compressed_fps / RATE_HZ:.2f}x the ZED's "
          f"{RATE_HZ:.0f} Hz")
    print(f"cores: {os.cpu_count()}  raw bag: {frames} RGB-D pairs at 640x360, {seconds:.1f} s recorded")
    print(f"bag: {raw_mb:.1f} MB of pixels, {file_mb:.1f} MB on disk (zstd)")
    print(f"write:  {raw_mb / write_s:7.1f} MB/s  {seconds / write_s:6.2f} x real time")
    print(f"read:   {raw_mb / read_s:7.1f} MB/s  {seconds / read_s:6.2f} x real time")
    print(f"replay: {raw_mb / replay_s:7.1f} MB/s  {seconds / replay_s:6.2f} x real time (decode + numpy per frame)")
    print(
        f"BENCH replay compressed_fps={compressed_fps:.1f} compressed_x_zed={compressed_fps / RATE_HZ:.2f} "
        f"frames={frames} write_mb_s={raw_mb / write_s:.1f} read_mb_s={raw_mb / read_s:.1f} "
        f"replay_mb_s={raw_mb / replay_s:.1f} replay_x_realtime={seconds / replay_s:.2f}"
    )


if __name__ == "__main__":
    main()
