"""The recorded bags through the graph reproduce the expected outputs stored next to them."""

import copy
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from localnav_ros.bags import BagWriter, read_bag
from localnav_ros.cli import main
from localnav_ros.harness.regression import ExpectedError, compare, extract_outputs, load_expected
from localnav_ros.harness.replay import check_expected
from localnav_ros.msgs import header, make
from localnav_ros.scene_graph import ObjectNode, SceneGraph, to_dsg_bytes

PROJECT = Path(__file__).resolve().parents[2]
BAGS = PROJECT / "bags"
QUADRUPED = BAGS / "quadruped_person_chair"
START_NS = 1_765_000_000_000_000_000
EXPECTED_FILES = sorted(BAGS.glob("*/expected/*.json"))


def replay(bag, out, *options):
    return main(["replay", str(bag), "--out", str(out), *options])


def copy_bag(source, target, until_s=None, rename=None):
    """source's messages up to until_s into a new bag; rename(topic, msg) may rewrite topic and message."""
    with BagWriter(target) as writer:
        for m in read_bag(source):
            if until_s is not None and m.log_time_ns > START_NS + until_s * 1e9:
                break
            if rename is None:
                writer.write_raw(m.topic, m.typename, m.log_time_ns, m.data)
            else:
                topic, msg = rename(m.topic, m.decode())
                writer.write(topic, m.typename, m.log_time_ns, msg)


# -- the stored files and the comparison --------------------------------------------------------

def test_every_bag_has_expected_files_for_the_replay_decider_and_the_embedded_model():
    names = {(p.parent.parent.name, p.stem) for p in EXPECTED_FILES}
    for bag in ("handheld_four_targets", "quadruped_person_chair"):
        assert {(bag, "replay"), (bag, "llama_cpp")} <= names
        assert (BAGS / bag / "expected" / "decisions.jsonl").is_file()


@pytest.mark.parametrize("path", EXPECTED_FILES, ids=lambda p: f"{p.parent.parent.name}/{p.name}")
def test_a_stored_expected_file_has_the_layout_the_code_reads_and_matches_itself(path):
    data = load_expected(path)
    outputs = data["outputs"]
    assert outputs["scene_graphs"] and outputs["prompts"] and outputs["decisions"]
    assert [s["t_s"] for s in outputs["scene_graphs"]][:2] == [10.0, 20.0]
    assert compare(outputs, outputs) == []


def test_a_perturbed_expected_file_is_reported_beyond_its_tolerances_only():
    outputs = load_expected(QUADRUPED / "expected" / "replay.json")["outputs"]
    within = copy.deepcopy(outputs)
    label = sorted(within["scene_graphs"][-1]["objects"])[0]
    within["scene_graphs"][-1]["objects"][label] += 1
    within["point_goals"][0]["x"] += 0.05
    assert compare(outputs, within) == []

    changed = copy.deepcopy(outputs)
    changed["scene_graphs"][-1]["objects"][label] += 2
    changed["scene_graphs"][0]["rooms"] += 3
    changed["prompts"][0]["text"][3] += " (edited)"
    changed["decisions"][-1]["action"] = "explore"
    changed["point_goals"][0]["x"] += 1.0
    changed["cmd_vel"]["count"] += 1
    del changed["point_goals"][-1]
    differences = compare(outputs, changed)
    joined = "\n".join(differences)
    assert len(differences) >= 7
    assert f"{label} objects" in joined and "rooms" in joined
    assert "prompts[0]" in joined and "line 4" in joined and "(edited)" in joined
    assert "action 'explore'" in joined and "point_goals[0]" in joined
    assert "cmd_vel" in joined and f"point_goals: {len(outputs['point_goals']) - 1} recorded" in joined


THIS_BUILD = {"llama_cpp_python": "0.3.38", "machine": "x86_64", "features": "CPU : AVX2 = 1", "n_threads": 2, "n_batch": 512}
OTHER_BUILD = {**THIS_BUILD, "machine": "aarch64", "features": "CPU : NEON = 1 | CUDA : ARCHS = 870"}


def stored_llama_file(build):
    return {**load_expected(QUADRUPED / "expected" / "llama_cpp.json"), "build": build}


def test_another_build_runs_the_portable_tier_and_says_why(tmp_path):
    stored = stored_llama_file(OTHER_BUILD)
    actual = copy.deepcopy(stored["outputs"])
    actual["decisions"][-1]["raw_text"] = ["<HISTORY>other tokens</HISTORY>", "<ACTION>done()</ACTION>"]
    actual["decisions"][-1]["action"] = "done"
    actual["point_goals"] = actual["point_goals"][:1]
    code, lines = check_expected(tmp_path / "f.json", stored, stored["setup"], actual, False, THIS_BUILD, [])
    assert code == 0, lines
    assert lines[0].startswith("tier: portable") and "'aarch64' there, 'x86_64' here" in lines[0]
    assert lines[-1].startswith("outputs match")


def test_the_portable_tier_still_fails_a_bad_decision_a_changed_first_prompt_and_callback_errors(tmp_path):
    stored = stored_llama_file(OTHER_BUILD)
    actual = copy.deepcopy(stored["outputs"])
    actual["decisions"][0].update(valid=False, invalid_reason="no ACTION tag")
    actual["prompts"][0]["text"][2] += " (edited)"
    code, lines = check_expected(tmp_path / "f.json", stored, stored["setup"], actual, False, THIS_BUILD,
                                 ["1 callback errors: {'navigator/on_tick': 'boom'}"])
    joined = "\n".join(lines)
    assert code == 1
    assert "is not an allowed action: no ACTION tag" in joined
    assert "prompt 0 (before the first decision) differs: line 3" in joined
    assert "1 callback errors" in joined


def test_the_same_build_compares_every_output(tmp_path):
    stored = stored_llama_file(THIS_BUILD)
    actual = copy.deepcopy(stored["outputs"])
    actual["decisions"][-1]["raw_text"] = ["<ACTION>done()</ACTION>"]
    code, lines = check_expected(tmp_path / "f.json", stored, stored["setup"], actual, False, THIS_BUILD, [])
    assert code == 1 and lines[0] == "tier: exact (same build)"


def test_an_update_from_a_replay_that_failed_writes_nothing(tmp_path):
    stored = stored_llama_file(THIS_BUILD)
    target = tmp_path / "llama_cpp.json"
    code, lines = check_expected(target, stored, stored["setup"], stored["outputs"], True, THIS_BUILD,
                                 ["the replay stopped early: bag truncated"])
    assert code == 1 and "not writing" in lines[0] and not target.exists()
    assert check_expected(target, stored, stored["setup"], stored["outputs"], True, THIS_BUILD, [])[0] == 0
    assert load_expected(target)["build"] == THIS_BUILD


def test_an_expected_file_of_another_layout_is_refused_with_the_fix(tmp_path):
    path = tmp_path / "replay.json"
    path.write_text(json.dumps({"format": 0, "outputs": {}}))
    with pytest.raises(ExpectedError, match="regenerate it with --update-expected"):
        load_expected(path)
    with pytest.raises(ExpectedError, match="no expected file"):
        load_expected(tmp_path / "missing.json")


def test_outputs_are_digested_from_an_outputs_bag(tmp_path):
    chair = ObjectNode(1, "chair", (1.0, 0.0, 0.5), (0.8, -0.2, 0.0), (1.2, 0.2, 1.0))
    bag = tmp_path / "outputs.mcap"
    with BagWriter(bag) as writer:
        for t_s, objects in ((4.0, {1: chair}), (9.0, {1: chair, 2: replace(chair, id=2)}), (12.0, {})):
            graph = SceneGraph(stamp_ns=START_NS + int(t_s * 1e9), objects=objects)
            payload = np.frombuffer(to_dsg_bytes(graph), np.uint8)
            msg = make("hydra_msgs/msg/DsgUpdate", layer_contents=payload, full_update=True)
            writer.write("/localnav/dsg", "hydra_msgs/msg/DsgUpdate", graph.stamp_ns, msg)
        writer.write("/localnav/prompt", "localnav_msgs/msg/Prompt", START_NS + 5 * 10**9,
                     make("localnav_msgs/msg/Prompt", request_id="t-1", text="ROLE: x\nGOAL: y", valid_object_ids=np.array([1], np.uint32)))
        for i, (vx, wz) in enumerate(((0.3, 0.0), (0.0, -0.4), (0.0, 0.0))):
            twist = make("geometry_msgs/msg/Twist", linear=make("geometry_msgs/msg/Vector3", x=vx, y=0.0, z=0.0),
                         angular=make("geometry_msgs/msg/Vector3", x=0.0, y=0.0, z=wz))
            writer.write("/cmd_vel", "geometry_msgs/msg/TwistStamped", START_NS + (6 + i) * 10**9,
                         make("geometry_msgs/msg/TwistStamped", header=header(0, "base_link"), twist=twist))
    outputs = extract_outputs(bag, START_NS)
    assert outputs["scene_graphs"] == [
        {"t_s": 10.0, "objects": {"chair": 2}, "rooms": 0, "frontiers": 0},
        {"t_s": 12.0, "objects": {}, "rooms": 0, "frontiers": 0},
    ]
    assert outputs["prompts"][0]["text"] == ["ROLE: x", "GOAL: y"] and outputs["prompts"][0]["image"] is False
    assert outputs["cmd_vel"] == {"count": 3, "mean_speed_mps": 0.1, "max_speed_mps": 0.3,
                                  "mean_abs_wz_radps": 0.1333, "max_abs_wz_radps": 0.4}
    assert outputs["duration_s"] == 12.0 and outputs["decisions"] == []


# -- the command: --expected, --update-expected, plain replays ---------------------------------

@pytest.fixture(scope="module")
def short_bag(tmp_path_factory):
    """The quadruped bag's first 22 s (its first teacher decision) in a folder of its own."""
    bag = tmp_path_factory.mktemp("short") / "quadruped_22s"
    copy_bag(QUADRUPED, bag, until_s=22.0)
    return bag


def snapshot(folder):
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.mark.slow
def test_update_expected_writes_the_files_and_a_plain_replay_or_a_check_touches_nothing(short_bag, tmp_path, capsys):
    assert replay(short_bag, tmp_path / "a", "--decider", "replay", "--expected") == 2
    assert "no expected file" in capsys.readouterr().err
    assert replay(short_bag, tmp_path / "a", "--decider", "replay", "--update-expected") == 0
    expected = short_bag / "expected"
    assert {p.name for p in expected.iterdir()} == {"replay.json", "decisions.jsonl"}
    assert len(load_expected(expected / "replay.json")["outputs"]["decisions"]) >= 1
    before = snapshot(short_bag)
    assert replay(short_bag, tmp_path / "b", "--decider", "replay") == 0
    assert replay(short_bag, tmp_path / "c", "--decider", "replay", "--expected") == 0
    assert "outputs match" in capsys.readouterr().out
    assert snapshot(short_bag) == before

    data = json.loads((expected / "replay.json").read_text())
    data["outputs"]["decisions"][0]["raw_text"][0] = "<HISTORY>perturbed</HISTORY>"
    (expected / "replay.json").write_text(json.dumps(data))
    assert replay(short_bag, tmp_path / "d", "--decider", "replay", "--expected") == 1
    assert "decisions[0]" in capsys.readouterr().out
    assert replay(short_bag, tmp_path / "e", "--decider", "replay", "--update-expected") == 0
    assert "1 changes" in capsys.readouterr().out
    assert snapshot(short_bag) == before


def test_expected_needs_a_decider_to_name_its_file(tmp_path, capsys):
    assert replay(QUADRUPED, tmp_path, "--expected") == 2
    assert "need --decider" in capsys.readouterr().err


def test_the_replay_decider_without_its_answers_is_refused_with_the_reason(tmp_path, capsys):
    assert replay(QUADRUPED, tmp_path, "--decider", "replay", "--trace", str(tmp_path / "none.jsonl")) == 2
    assert "none.jsonl does not exist" in capsys.readouterr().err


# -- the recorded bags ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def quadruped_replay(tmp_path_factory):
    out = tmp_path_factory.mktemp("quadruped_replay")
    return out, replay(QUADRUPED, out, "--decider", "replay", "--expected")


@pytest.mark.slow
def test_the_quadruped_bag_through_the_replay_decider_reproduces_its_expected_file(quadruped_replay):
    out, code = quadruped_replay
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["callback_errors"] == {} and summary["graph_published"]["/cmd_vel"] > 0


@pytest.mark.slow
def test_the_handheld_bag_through_the_replay_decider_reproduces_its_expected_file(tmp_path):
    assert replay(BAGS / "handheld_four_targets", tmp_path, "--decider", "replay", "--expected") == 0


@pytest.mark.slow
def test_a_bag_replayed_twice_gives_byte_identical_outputs(quadruped_replay, tmp_path):
    first, _ = quadruped_replay
    assert replay(QUADRUPED, tmp_path, "--decider", "replay", "--expected") == 0
    assert (first / "outputs.mcap").read_bytes() == (tmp_path / "outputs.mcap").read_bytes()


@pytest.mark.slow
@pytest.mark.parametrize("bag", ["quadruped_person_chair", "handheld_four_targets"])
def test_the_embedded_model_through_llama_cpp_reproduces_its_expected_file(bag, tmp_path):
    assert replay(BAGS / bag, tmp_path, "--decider", "llama_cpp", "--expected") == 0
    decisions = [m.decode() for m in read_bag(tmp_path / "outputs.mcap", topics={"/localnav/decision"})]
    assert decisions and {d.backend for d in decisions} == {"llama_cpp"}


# -- a user's ZED wrapper v4 bag -------------------------------------------------------------------

V5_TO_V4_TOPICS = {  # ZED ROS 2 wrapper v5.1 renamed these; depth and odometry kept their names
    "/zed/zed_node/rgb/color/rect/image/compressed": "/zed/zed_node/rgb/image_rect_color/compressed",
    "/zed/zed_node/rgb/color/rect/camera_info": "/zed/zed_node/rgb/camera_info",
}
V5_TO_V4_FRAMES = {"zed_left_camera_frame_optical": "zed_left_camera_optical_frame"}


def as_v4(topic, msg):
    """A v5 message as the v4 wrapper published it: topic and optical frame names."""
    for stamped in [msg, *getattr(msg, "transforms", [])]:
        if hasattr(stamped, "header"):
            stamped.header.frame_id = V5_TO_V4_FRAMES.get(stamped.header.frame_id, stamped.header.frame_id)
        if hasattr(stamped, "child_frame_id"):
            stamped.child_frame_id = V5_TO_V4_FRAMES.get(stamped.child_frame_id, stamped.child_frame_id)
    return V5_TO_V4_TOPICS.get(topic, topic), msg


@pytest.fixture(scope="module")
def v4_bag(tmp_path_factory):
    bag = tmp_path_factory.mktemp("v4") / "quadruped_v4"
    copy_bag(QUADRUPED, bag, rename=as_v4)
    return bag


def test_the_v4_bag_carries_only_v4_names(v4_bag):
    topics = {m.topic for m in read_bag(v4_bag)}
    assert set(V5_TO_V4_TOPICS.values()) <= topics and not set(V5_TO_V4_TOPICS) & topics
    tf_static = next(read_bag(v4_bag, topics={"/tf_static"})).decode()
    assert [t.child_frame_id for t in tf_static.transforms] == ["zed_left_camera_optical_frame"]


@pytest.mark.slow
def test_a_zed_v4_bag_through_the_preset_builds_the_same_graph_as_the_v5_bag(v4_bag, tmp_path):
    expected = QUADRUPED / "expected"
    v5 = load_expected(expected / "replay.json")
    code = replay(v4_bag, tmp_path / "v4", "--decider", "replay", "--trace", str(expected / "decisions.jsonl"),
                  "--config", str(expected / "params.yaml"), "--config", str(PROJECT / "config" / "zed_v4_preset.yaml"),
                  "--nodes", ",".join(v5["setup"]["nodes"]),
                  "--expected", str(expected / "replay.json"))
    assert code == 0
    # Without the preset the v5 defaults find neither the colour image nor the optical frame.
    assert replay(v4_bag, tmp_path / "plain", "--nodes", "image_republisher,scene_graph_builder") == 0
    plain = extract_outputs(tmp_path / "plain" / "outputs.mcap", START_NS)
    assert not any(s["objects"] for s in plain["scene_graphs"])
    assert any(d.startswith("scene_graphs") for d in compare(v5["outputs"], plain))
