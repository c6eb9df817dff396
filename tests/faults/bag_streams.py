"""The recorded quadruped bag as a message stream a fault test can perturb, and the graph it feeds.

Each fault test takes the real bag (bags/quadruped_person_chair: one task, "chair with a person
sitting on it", found by the scripted teacher at about 20 s), changes what a faulty sensor or
driver would change, and replays it with the real `replay()` through the nodes `localnav replay`
runs. Depth that must keep values the compressedDepth codec cannot carry (+-inf) is decompressed
here with the republisher's own codec and published raw, as a camera driver would publish it;
every other image still goes through the image republisher.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from localnav_ros.bags import BagMessage, ReplayResult, read_bag, replay
from localnav_ros.msgs import (
    image_to_numpy,
    make,
    matrix_to_pose_msg,
    numpy_to_image,
    pose_msg_to_matrix,
    stamp_to_ns,
)
from localnav_ros.msgs.compressed import decompress
from localnav_ros.paths import CONFIG_DIR
from localnav_ros.runtime import InProcessRuntime
from localnav_ros.scene_graph.spark_io import from_dsg_bytes
from localnav_ros.scene_graph.types import SceneGraph
from nodes.registry import REPLAY_NODES, build_nodes

BAG = Path(__file__).resolve().parents[2] / "bags" / "quadruped_person_chair"
DEPTH = "/zed/zed_node/depth/depth_registered"
DEPTH_COMPRESSED = DEPTH + "/compressedDepth"
RGB = "/zed/zed_node/rgb/color/rect/image"
RGB_COMPRESSED = RGB + "/compressed"
CAMERA_INFO = "/zed/zed_node/rgb/color/rect/camera_info"
ODOM = "/zed/zed_node/odom"
SEMANTICS = "/localnav/semantics"
SEMANTICS_COMPRESSED = SEMANTICS + "/compressed"
TF = "/tf"
TF_STATIC = "/tf_static"
GOAL_LABELS = {"chair", "person"}


@dataclass(eq=False)
class Item:
    """One message to publish at log_time_ns; quacks like a BagMessage for replay()."""

    topic: str
    log_time_ns: int
    msg: Any

    def decode(self) -> Any:
        return self.msg


@functools.cache
def _recorded() -> tuple[BagMessage, ...]:
    return tuple(read_bag(BAG))


def bag_items() -> list[Item]:
    """Every message of the bag, freshly decoded (tests may change them in place)."""
    return [Item(m.topic, m.log_time_ns, m.decode()) for m in _recorded()]


def first_seconds(seconds: float) -> list[Item]:
    """The messages of the bag's first `seconds`."""
    items = bag_items()
    return [i for i in items if i.log_time_ns - items[0].log_time_ns < seconds * 1e9]


def stamp_of(item: Item) -> int:
    """The header stamp of a stamped message, in ns."""
    return stamp_to_ns(item.msg.header.stamp)


def bag_time_s(msg: Any) -> float:
    """A stamped message's header stamp in seconds after the bag's first message."""
    return (stamp_to_ns(msg.header.stamp) - _recorded()[0].log_time_ns) / 1e9


def with_raw_depth(items: list[Item]) -> list[Item]:
    """The stream with compressedDepth replaced by the raw 32FC1 image a ZED driver publishes."""
    return [Item(DEPTH, i.log_time_ns, decompress(i.msg)) if i.topic == DEPTH_COMPRESSED else i for i in items]


def map_depth(items: list[Item], change: Callable[[int, np.ndarray], np.ndarray | None]) -> list[Item]:
    """Raw depth frames replaced by change(frame_index, metres); None keeps the frame as it is."""
    out, index = [], 0
    for item in with_raw_depth(items):
        if item.topic == DEPTH:
            new = change(index, image_to_numpy(item.msg).copy())
            index += 1
            if new is not None:
                item = Item(DEPTH, item.log_time_ns, numpy_to_image(new, "32FC1", item.msg.header))
        out.append(item)
    return out


def drop(items: list[Item], rate: float, topics: set[str], seed: int) -> tuple[list[Item], int]:
    """The stream without a seeded random `rate` share of the messages on `topics`; and how many went."""
    rng = np.random.default_rng(seed)
    kept = [i for i in items if i.topic not in topics or rng.random() >= rate]
    return kept, len(items) - len(kept)


def shift_pose(item: Item, T_new_old: np.ndarray) -> None:
    """Re-express an odometry or tf message's odom-frame pose through T_new_old (in place)."""
    if item.topic == ODOM:
        item.msg.pose.pose = matrix_to_pose_msg(T_new_old @ pose_msg_to_matrix(item.msg.pose.pose))
    elif item.topic == TF:
        for tf in item.msg.transforms:
            if tf.header.frame_id == "odom":
                pose = matrix_to_pose_msg(T_new_old @ pose_msg_to_matrix(tf.transform))
                p = pose.position
                tf.transform.translation = make("geometry_msgs/msg/Vector3", x=p.x, y=p.y, z=p.z)
                tf.transform.rotation = pose.orientation


def restamp(item: Item, log_time_ns: int) -> Item:
    """The same message arriving at another time (its header stamp unchanged)."""
    return Item(item.topic, log_time_ns, item.msg)


def retimed(items: Iterable[Item]) -> list[Item]:
    """Items sorted by arrival time, ties in their given order (replay() expects log-time order)."""
    return sorted(items, key=lambda i: i.log_time_ns)


@dataclass
class GraphRun:
    """A finished replay: the nodes, what the replay reported, and every DsgUpdate published."""

    runtime: InProcessRuntime
    nodes: dict[str, Any]
    result: ReplayResult
    updates: list[Any] = field(default_factory=list)
    taps: dict[str, list[Any]] = field(default_factory=dict)

    def graph(self, index: int = -1) -> SceneGraph:
        return from_dsg_bytes(bytes(self.updates[index].layer_contents))

    def labels(self, index: int = -1) -> set[str]:
        return {o.label for o in self.graph(index).objects.values()}

    def callback_errors(self) -> dict[str, str]:
        return {key: s.last_error for key, s in self.runtime.stats().callbacks.items() if s.errors}

    @property
    def builder(self) -> Any:
        return self.nodes["scene_graph_builder"]

    def tasks(self) -> list[Any]:
        return self.nodes["navigator"].navigator.results


def run_graph(items: Iterable[Item], nodes: tuple[str, ...] = REPLAY_NODES, builder_rate_hz: float = 0.5,
              overrides: dict[str, dict[str, Any]] | None = None, taps: tuple[str, ...] = (),
              prepare: Callable[[InProcessRuntime, dict[str, Any]], None] | None = None,
              tail_s: float = 2.0) -> GraphRun:
    """Replay items through `nodes` (default: what `localnav replay` runs, teacher deciding).

    `taps` are topics recorded into `GraphRun.taps`; `prepare(runtime, nodes)` runs before the
    replay (a test's way to inject a fault or act mid-replay through a tap). The builder publishes
    every 2 s instead of 0.5 s: the graph's content is what the tests check, and the update is
    most of the replay's cost.
    """
    runtime = InProcessRuntime(parameter_files=[CONFIG_DIR / "replay.yaml"])
    params = {"scene_graph_builder": {"rate_hz": builder_rate_hz}, "vlm_decider": {"backend": "teacher"}}
    for name, values in (overrides or {}).items():
        params[name] = {**params.get(name, {}), **values}
    built = build_nodes(runtime, list(nodes), params)
    run = GraphRun(runtime, built, ReplayResult(), taps={t: [] for t in taps})
    runtime.subscribe("/localnav/dsg", run.updates.append)
    for topic in taps:
        runtime.subscribe(topic, run.taps[topic].append)
    if prepare is not None:
        prepare(runtime, built)
    run.result = replay(items, runtime, tail_s=tail_s)
    return run
