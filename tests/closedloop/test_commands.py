"""The main job and the replay path, end to end through the real node graph."""

import json
from pathlib import Path

import pytest

from localnav_ros.bags import read_bag
from localnav_ros.cli import main
from localnav_ros.scene_graph.spark_io import from_dsg_bytes

BAGS = Path(__file__).resolve().parents[2] / "bags"


@pytest.mark.slow
def test_the_teacher_finds_the_chair_with_a_person_sitting_on_it_closed_loop(tmp_path):
    assert main(["run", "quadruped_person_chair", "--decider", "teacher", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    episode = summary["episodes"][0]
    assert episode["success"] is True and episode["spl"] > 0.0
    assert summary["aggregate"]["success"] == 1.0
    decisions = [m.decode() for m in read_bag(tmp_path / "outputs.mcap", topics={"/localnav/decision"})]
    assert len(decisions) == episode["queries"] and decisions[-1].action == "done"
    assert all(d.valid for d in decisions)


@pytest.mark.slow
def test_replaying_the_quadruped_bag_builds_a_graph_that_holds_the_goal(tmp_path):
    code = main(["replay", str(BAGS / "quadruped_person_chair"), "--nodes", "image_republisher,scene_graph_builder",
                 "--out", str(tmp_path)])
    assert code == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["published_from_bag"] == 786 and summary["callback_errors"] == {}
    last = [m for m in read_bag(tmp_path / "outputs.mcap", topics={"/localnav/dsg"})][-1].decode()
    graph = from_dsg_bytes(bytes(last.layer_contents))
    labels = {o.label for o in graph.objects.values()}
    assert {"chair", "person"} <= labels and len(graph.rooms) >= 2
