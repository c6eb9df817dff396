from pathlib import Path

import numpy as np
import pytest

from localnav_ros.bags import read_bag, summarize
from localnav_ros.harness.recording import record_scenario
from localnav_ros.harness.scenarios import load_scenarios, scenario
from localnav_ros.msgs import depth_to_metres, image_to_numpy, image_to_rgb
from localnav_ros.msgs.compressed import decompress

BAGS = Path(__file__).resolve().parents[2] / "bags"
RGB = "/zed/zed_node/rgb/color/rect/image/compressed"
DEPTH = "/zed/zed_node/depth/depth_registered/compressedDepth"


@pytest.mark.parametrize("name", ["handheld_four_targets", "quadruped_person_chair"])
def test_recorded_bags_last_a_minute_fit_in_25_mb_and_hold_the_zed_streams(name):
    info = summarize(BAGS / name)
    counts = {t.name: t.message_count for t in info.topics}
    assert info.duration_s >= 60.0 and info.size_bytes <= 25 * 1024 * 1024
    assert counts[RGB] == counts[DEPTH] == counts["/zed/zed_node/odom"] == counts["/localnav/semantics/compressed"]
    assert counts["/tf_static"] == 1
    assert counts["/localnav/task"] == len(scenario(name).goals)


def test_bag_frames_decode_to_zed_images_depth_and_labels():
    messages = {}
    for message in read_bag(BAGS / "quadruped_person_chair"):
        messages.setdefault(message.topic, message.decode())
    rgb = image_to_rgb(decompress(messages[RGB]))
    depth = depth_to_metres(decompress(messages[DEPTH]))
    labels = image_to_numpy(decompress(messages["/localnav/semantics/compressed"]))
    assert rgb.shape == (360, 640, 3) and depth.shape == (360, 640) and labels.shape == (360, 640)
    finite = depth[np.isfinite(depth)]
    assert finite.size > 0.5 * depth.size and 0.3 <= finite.min() and finite.max() <= 20.0
    assert labels.dtype == np.uint16 and labels.max() > 0
    assert [m.decode().goal_text for m in read_bag(BAGS / "quadruped_person_chair", topics={"/localnav/task"})] == [
        "chair with a person sitting on it"
    ]


def test_every_scenario_builds_a_home_holding_its_goals():
    for chosen in load_scenarios().values():
        home, task = chosen.build()
        assert [leg.goal_text for leg in task.legs] == list(chosen.goals)
        assert all(leg.goal_object_ids for leg in task.legs)
        assert home.room_at(task.start.xy).label == chosen.start_room


def _odom_and_depth(bag: Path) -> tuple[list[tuple[str, int]], np.ndarray, list[np.ndarray]]:
    """(topic, log time) of every message, odometry positions (N, 3) and depth frames in metres."""
    stamps, positions, depths = [], [], []
    for message in read_bag(bag):
        stamps.append((message.topic, message.log_time_ns))
        if message.topic == "/zed/zed_node/odom":
            p = message.decode().pose.pose.position
            positions.append((p.x, p.y, p.z))
        elif message.topic == DEPTH:
            depths.append(depth_to_metres(decompress(message.decode())))
    return stamps, np.asarray(positions), depths


@pytest.mark.slow
def test_the_quadruped_bag_regenerates_byte_identically_here_and_matches_the_committed_bag(tmp_path):
    """Recording is deterministic: twice on one machine gives the same bytes. Against the committed
    bag, made with other numpy/OpenCV builds, the float and codec bytes may differ (odometry by
    about 4e-9 m), so the comparison is of content: the same messages at the same times, odometry
    within a micrometre and depth within a centimetre on 99% of the pixels."""
    for run in ("a", "b"):
        record_scenario(scenario("quadruped_person_chair"), tmp_path / run / "quadruped_person_chair")
    for name in ("metadata.yaml", "quadruped_person_chair.mcap"):
        assert (tmp_path / "a" / "quadruped_person_chair" / name).read_bytes() == (
            tmp_path / "b" / "quadruped_person_chair" / name).read_bytes()
    stamps, positions, depths = _odom_and_depth(tmp_path / "a" / "quadruped_person_chair")
    stamps_ref, positions_ref, depths_ref = _odom_and_depth(BAGS / "quadruped_person_chair")
    assert stamps == stamps_ref
    np.testing.assert_allclose(positions, positions_ref, atol=1e-6)
    for depth, ref in zip(depths, depths_ref, strict=True):
        same = np.isclose(depth, ref, atol=0.01) | (np.isnan(depth) & np.isnan(ref))
        assert same.mean() >= 0.99
