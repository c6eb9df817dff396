"""Soak benchmark: a recorded bag looped through the replay graph for 30+ minutes of recorded time.

The graph is what `localnav replay` runs (image republisher, scene-graph builder, prompt composer,
vlm_decider on the scripted `teacher` backend, navigator), on one InProcessRuntime. Each loop
republishes every message of bags/quadruped_person_chair with all its stamps shifted, so time keeps
increasing, and starts a new navigation task. Between loops the bag clock jumps `--gap-s` ahead
(replay starts the clock at a loop's first message, as a paused `ros2 bag play` would): long
enough that the camera's return from the last pose to the first is plausible motion for the
builder's odometry gate, so later loops map the same space again (a VIO reset is a fault test, not
this). Per loop it prints current and peak resident memory, wall and CPU milliseconds per depth
frame, and the sizes a leak would show in (map voxels, objects, rooms, finished tasks).
Memory may grow on the first loop while the map fills; over the same space it should then stay
flat, and per-frame time should not drift. The last line is `BENCH soak key=value ...`.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import resource
import sys
import time
from collections import deque
from collections.abc import Iterator
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from localnav_ros.bags import BagMessage, read_bag, replay  # noqa: E402
from localnav_ros.msgs import ns_to_stamp, stamp_to_ns  # noqa: E402
from localnav_ros.paths import CONFIG_DIR, PROJECT_ROOT
from localnav_ros.runtime import InProcessRuntime  # noqa: E402
from localnav_ros.scene_graph.spark_io import from_dsg_bytes  # noqa: E402
from nodes.registry import REPLAY_NODES, build_nodes  # noqa: E402

BAG = PROJECT_ROOT / "bags" / "quadruped_person_chair"
DEPTH_TOPIC = "/zed/zed_node/depth/depth_registered/compressedDepth"


def shift_stamps(msg: Any, offset_ns: int) -> Any:
    """msg with every non-zero builtin_interfaces/Time inside it moved by offset_ns (in place)."""
    for f in dataclasses.fields(msg):
        value = getattr(msg, f.name)
        if getattr(value, "__msgtype__", "") == "builtin_interfaces/msg/Time":
            if stamp_to_ns(value):
                setattr(msg, f.name, ns_to_stamp(stamp_to_ns(value) + offset_ns))
        elif dataclasses.is_dataclass(value):
            shift_stamps(value, offset_ns)
        elif isinstance(value, list):
            for item in value:
                if dataclasses.is_dataclass(item):
                    shift_stamps(item, offset_ns)
    return msg


@dataclasses.dataclass(frozen=True)
class _Shifted:
    """A bag message republished offset_ns later, decoded with its stamps shifted and task renamed."""

    message: BagMessage
    offset_ns: int
    loop: int

    @property
    def topic(self) -> str:
        return self.message.topic

    @property
    def log_time_ns(self) -> int:
        return self.message.log_time_ns + self.offset_ns

    def decode(self) -> Any:
        msg = shift_stamps(self.message.decode(), self.offset_ns)
        if self.message.typename == "localnav_msgs/msg/Task":
            msg.task_id = f"{msg.task_id}-loop{self.loop}"
        return msg


def looped(messages: list[BagMessage], loop: int, period_ns: int) -> Iterator[_Shifted]:
    """The bag's messages as loop number `loop` (0-based) plays them."""
    for message in messages:
        yield _Shifted(message, loop * period_ns, loop)


def rss_mb() -> float:
    """Current resident set size of this process, in MB (Linux /proc)."""
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6


def peak_rss_mb() -> float:
    """Peak resident set size so far, in MB (ru_maxrss is in KiB on Linux)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 / 1e6


def node_seconds(runtime: InProcessRuntime) -> dict[str, float]:
    """Wall seconds spent in each node's callbacks so far (keys are 'node:topic' or 'node:timer:...')."""
    totals: dict[str, float] = {}
    for key, stats in runtime.stats().callbacks.items():
        node = key.split(":", 1)[0]
        totals[node] = totals.get(node, 0.0) + stats.seconds
    return totals


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=30.0, help="recorded minutes to replay (at least)")
    parser.add_argument("--quick", action="store_true", help="about 3 recorded minutes, for a smoke run")
    parser.add_argument("--gap-s", type=float, default=3.0, help="sim seconds between loops")
    parser.add_argument("--bag", type=Path, default=BAG)
    args = parser.parse_args()
    minutes = 3.0 if args.quick else args.minutes

    messages = list(read_bag(args.bag))
    start_ns, end_ns = messages[0].log_time_ns, messages[-1].log_time_ns
    bag_s = (end_ns - start_ns) / 1e9
    period_ns = end_ns - start_ns + int(args.gap_s * 1e9)
    loops = max(2, -(-int(minutes * 60e9) // int(bag_s * 1e9)))
    frames_per_loop = sum(1 for m in messages if m.topic == DEPTH_TOPIC)

    runtime = InProcessRuntime(parameter_files=[CONFIG_DIR / "replay.yaml"])
    # The recorded robot does not follow the graph's goals, so a goal it never reaches fails after
    # 10 s and a task ends after 6 queries: every loop's task ends and the decider keeps working.
    nodes = build_nodes(runtime, REPLAY_NODES, {"vlm_decider": {"backend": "teacher"},
                                                "navigator": {"goal_timeout_s": 10.0, "max_queries": 6}})
    builder, navigator = nodes["scene_graph_builder"], nodes["navigator"].navigator
    last_dsg: deque = deque(maxlen=1)
    runtime.subscribe("/localnav/dsg", last_dsg.append)
    print(f"cores: {os.cpu_count()}  bag: {args.bag.name}, {bag_s:.1f} s, {len(messages)} messages, "
          f"{frames_per_loop} depth frames; {loops} loops = {loops * bag_s / 60:.1f} recorded minutes")
    print("loop  rss_mb  peak_mb  frame_ms  frame_cpu_ms  voxels  objects  rooms  tasks_ended  errors  "
          "ms/frame per node (wall)")
    rows = []
    for loop in range(loops):
        wall0, cpu0, nodes0 = time.perf_counter(), time.process_time(), node_seconds(runtime)
        result = replay(looped(messages, loop, period_ns), runtime)
        wall_s, cpu_s = time.perf_counter() - wall0, time.process_time() - cpu0
        if result.stopped_early or result.published != len(messages):
            raise SystemExit(f"loop {loop}: published {result.published}/{len(messages)} {result.stopped_early}")
        graph = from_dsg_bytes(bytes(last_dsg[-1].layer_contents))
        row = {
            "rss": rss_mb(), "peak": peak_rss_mb(), "frame_ms": 1e3 * wall_s / frames_per_loop,
            "frame_cpu_ms": 1e3 * cpu_s / frames_per_loop, "voxels": int(builder.builder.map.logodds.size),
            "objects": len(graph.objects), "rooms": len(graph.rooms), "tasks": len(navigator.results),
            "errors": runtime.stats().errors,
        }
        rows.append(row)
        per_node = {n: 1e3 * (t - nodes0.get(n, 0.0)) / frames_per_loop for n, t in node_seconds(runtime).items()}
        print(f"{loop:>4}  {row['rss']:6.0f}  {row['peak']:7.0f}  {row['frame_ms']:8.1f}  {row['frame_cpu_ms']:12.1f}  "
              f"{row['voxels']:>6}  {row['objects']:>7}  {row['rooms']:>5}  {row['tasks']:>11}  {row['errors']:>6}  "
              + " ".join(f"{n}={ms:.1f}" for n, ms in sorted(per_node.items())), flush=True)
    first, second, last = rows[0], rows[1], rows[-1]
    succeeded = sum(r.succeeded for r in navigator.results)
    decisions = runtime.stats().published.get("/localnav/decision", 0)
    print(f"memory after loop 1 -> last: {second['rss']:.0f} -> {last['rss']:.0f} MB (peak {last['peak']:.0f} MB); "
          f"per-frame time first -> last loop: {first['frame_ms']:.1f} -> {last['frame_ms']:.1f} ms wall, "
          f"{first['frame_cpu_ms']:.1f} -> {last['frame_cpu_ms']:.1f} ms CPU; {decisions} decisions, "
          f"{len(navigator.results)} of {loops} tasks ended, {succeeded} with done(); callback errors {last['errors']}")
    print(
        f"BENCH soak recorded_min={loops * bag_s / 60:.1f} loops={loops} rss_first_mb={first['rss']:.0f} "
        f"rss_second_mb={second['rss']:.0f} rss_last_mb={last['rss']:.0f} "
        f"rss_growth_mb={last['rss'] - second['rss']:.0f} peak_rss_mb={last['peak']:.0f} "
        f"frame_ms_first={first['frame_ms']:.1f} frame_ms_last={last['frame_ms']:.1f} "
        f"frame_ms_ratio={last['frame_ms'] / first['frame_ms']:.2f} "
        f"frame_ms_ratio_vs_second={last['frame_ms'] / second['frame_ms']:.2f} "
        f"frame_cpu_ms_ratio={last['frame_cpu_ms'] / first['frame_cpu_ms']:.2f} "
        f"decisions={decisions} tasks_ended={len(navigator.results)} tasks_done={succeeded} "
        f"callback_errors={last['errors']}"
    )


if __name__ == "__main__":
    main()
