"""Scripted simulator runs recorded as rosbag2 MCAP bags, the way a ZED2i rig records them.

Each goal of a scenario is played as the paper's runs go: walk to the room that holds the goal,
look around, walk to a spot that sees the goal object, face it and stop. Images are stored as
image_transport publishes them compressed (`<topic>/compressed` jpeg, `<topic>/compressedDepth`
png), so a minute of 640x360 RGB-D stays within the bags' 25 MB budget; everything else (camera
info, odometry, tf, /tf_static, the task messages) is stored raw. The same scenario, seed and
code give a byte-identical bag.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from localnav_ros.bags import BagWriter
from localnav_ros.harness.scenarios import Scenario
from localnav_ros.msgs import make
from localnav_ros.msgs.compressed import compress_colour, compress_depth
from localnav_ros.sim.episodes import shortest_route
from localnav_ros.sim.simulation import Simulation, SimulationConfig

START_NS = 1_765_000_000_000_000_000
"""Log time of a recording's first message (fixed, so regenerated bags are byte-identical)."""


@dataclass(frozen=True)
class RecordingConfig:
    """Frame period and pauses of a scripted run (0.6 s frames keep 90 s of RGB-D under 25 MB)."""

    frame_period_s: float = 0.6
    pause_s: float = 2.0
    min_duration_s: float = 60.0
    jpeg_quality: int = 80


def _compressed(out_topic: str, msg) -> tuple[str, str, object]:  # noqa: ANN001 - sensor_msgs/Image
    if msg.encoding in ("32FC1", "16UC1") and "semantics" not in out_topic:
        return f"{out_topic}/compressedDepth", "sensor_msgs/msg/CompressedImage", compress_depth(msg)
    fmt = "png" if msg.encoding == "mono16" else "jpeg"
    return f"{out_topic}/compressed", "sensor_msgs/msg/CompressedImage", compress_colour(msg, fmt)


class ScriptedRun:
    """Drives a Simulation through a scenario's goals and yields (topic, type, stamp, msg)."""

    def __init__(self, scenario: Scenario, seed: int, config: RecordingConfig = RecordingConfig()) -> None:
        self.scenario, self.config = scenario, config
        self.home, self.task = scenario.build(seed)
        mode = "lowlevel" if scenario.platform == "handheld" else "privileged"
        sim_config = SimulationConfig(platform=scenario.platform, mode=mode, seed=seed,
                                      frame_period_s=config.frame_period_s, step_m=0.25, turn_step_deg=30.0)
        self.sim = Simulation(self.home, self.task.start, sim_config)
        self.now_ns = START_NS

    def _frames_until_idle(self, extra_s: float = 0.0) -> Iterator[tuple[str, str, int, object]]:
        """Frames while the carrier moves, then extra_s of standing still."""
        still = int(round(extra_s / self.config.frame_period_s))
        while self.sim.busy or still > 0:
            if not self.sim.busy:
                still -= 1
            self.sim.step()
            self.now_ns += int(self.config.frame_period_s * 1e9)
            for out in self.sim.frame(self.now_ns):
                if out.typename == "sensor_msgs/msg/Image":
                    topic, typename, msg = _compressed(out.topic, out.msg)
                    yield topic, typename, self.now_ns, msg
                else:
                    yield out.topic, out.typename, self.now_ns, out.msg

    def messages(self) -> Iterator[tuple[str, str, int, object]]:
        """Every message of the run in log-time order."""
        for out in self.sim.zed.static_messages(self.now_ns):
            yield out.topic, out.typename, self.now_ns, out.msg
        for leg in self.task.legs:
            yield "/localnav/task", "localnav_msgs/msg/Task", self.now_ns, make(
                "localnav_msgs/msg/Task", task_id=leg.episode_id, goal_text=leg.goal_text)
            target = self.home.object(leg.goal_object_ids[0])
            room = self.home.room(target.room_id)
            centre = self.sim.grids[room.floor].nearest_free(((room.min_xy_m[0] + room.max_xy_m[0]) / 2,
                                                              (room.min_xy_m[1] + room.max_xy_m[1]) / 2))
            self.sim.go_to_map(centre, None)
            yield from self._frames_until_idle()
            self.sim.look_around()
            yield from self._frames_until_idle()
            spot = shortest_route(self.home, self.sim.grids, self.sim.pose, leg.view_points_m)[-1]
            self.sim.go_to_map((spot[0], spot[1]), None)
            yield from self._frames_until_idle()
            facing = math.atan2(target.position_m[1] - self.sim.pose.y_m, target.position_m[0] - self.sim.pose.x_m)
            self.sim.turn_to_map(facing)
            yield from self._frames_until_idle(self.config.pause_s)
        remaining = self.config.min_duration_s - (self.now_ns - START_NS) / 1e9
        if remaining > 0:
            self.sim.look_around()
            yield from self._frames_until_idle(remaining)


def record_scenario(scenario: Scenario, out: Path, seed: int = 0, config: RecordingConfig = RecordingConfig()) -> int:
    """Record a scenario's scripted run into a bag at out; returns the number of messages."""
    count = 0
    with BagWriter(out) as writer, tqdm(desc=f"recording {scenario.name}", unit="msg", disable=None) as bar:
        for topic, typename, stamp_ns, msg in ScriptedRun(scenario, seed, config).messages():
            writer.write(topic, typename, stamp_ns, msg)
            count += 1
            bar.update()
    return count
