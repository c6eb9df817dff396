"""The main job and the replay path, end to end through the real node graph."""

import json
from pathlib import Path

import pytest

from localnav_ros.bags import read_bag
from localnav_ros.cli import main
from localnav_ros.navigator.types import is_check_request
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
    actions = [d for d in decisions if not is_check_request(d.request_id)]
    assert len(actions) == episode["queries"] and actions[-1].action == "navigate"
    # Every chair reached is checked on arrival; the one with the person 0.3 m away (on the next
    # chair, O(41)) is turned down, and the one the person sits on ends the task.
    checks = [d.action for d in decisions if is_check_request(d.request_id)]
    assert checks[-1] == "yes" and set(checks[:-1]) == {"no"} and episode["checks"] == len(checks)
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


# -- a failed command loses nothing and says why in one line -----------------------------------------


@pytest.fixture
def previous_outputs(tmp_path):
    """An --out folder holding a previous run's outputs."""
    (tmp_path / "outputs.mcap").write_bytes(b"previous bag")
    (tmp_path / "summary.json").write_text('{"previous": true}\n')
    return tmp_path


def assert_untouched(out):
    assert (out / "outputs.mcap").read_bytes() == b"previous bag"
    assert json.loads((out / "summary.json").read_text()) == {"previous": True}
    assert sorted(p.name for p in out.iterdir()) == ["outputs.mcap", "summary.json"]


def one_error_line(capsys, command):
    """The error line (the last one on stderr, after any progress bar); no traceback anywhere."""
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if line.startswith(f"localnav {command}: error: ")]
    assert len(errors) == 1 and err.strip().endswith(errors[0]) and "Traceback" not in err, err
    return errors[0]


def test_a_replay_of_a_mistyped_bag_path_keeps_the_previous_outputs(previous_outputs, capsys):
    assert main(["replay", str(BAGS / "quadruped_person_chiar"), "--out", str(previous_outputs)]) == 1
    assert "no bag at" in one_error_line(capsys, "replay")
    assert_untouched(previous_outputs)


def test_a_replay_with_a_mistyped_node_keeps_the_previous_outputs(previous_outputs, capsys):
    code = main(["replay", str(BAGS / "quadruped_person_chair"), "--nodes", "scene_graph_bilder",
                 "--out", str(previous_outputs)])
    assert code == 1
    assert "no node 'scene_graph_bilder'" in one_error_line(capsys, "replay")
    assert_untouched(previous_outputs)


def test_a_run_with_a_missing_model_keeps_the_previous_outputs(previous_outputs, capsys, tmp_path):
    code = main(["run", "quadruped_person_chair", "--model", str(tmp_path / "missing.gguf"),
                 "--out", str(previous_outputs)])
    assert code == 1
    assert "missing.gguf does not exist" in one_error_line(capsys, "run")
    assert_untouched(previous_outputs)


def test_an_unknown_scenario_is_one_line_naming_the_scenarios(previous_outputs, capsys):
    assert main(["run", "no_such_scenario", "--out", str(previous_outputs)]) == 1
    assert "choose one of" in one_error_line(capsys, "run")
    assert_untouched(previous_outputs)


def test_zero_episodes_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["run", "--episodes", "0"])
    assert exit_info.value.code == 2 and "0 is not a positive integer" in capsys.readouterr().err


def test_debug_shows_the_traceback_instead(capsys):
    with pytest.raises(Exception, match="no scenario"):
        main(["--debug", "run", "no_such_scenario"])


def test_compressed_images_without_the_republisher_are_warned_about_once(tmp_path, caplog):
    assert main(["replay", str(BAGS / "quadruped_person_chair"), "--nodes", "navigator", "--tail-s", "0",
                 "--out", str(tmp_path)]) == 0
    warnings = [r.getMessage() for r in caplog.records if "image_republisher is not among the nodes" in r.getMessage()]
    assert len(warnings) == 1 and "/zed/zed_node/rgb/color/rect/image/compressed" in warnings[0]
