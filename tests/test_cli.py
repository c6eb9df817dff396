from localnav_ros.cli import main


def test_bag_info_prints_topics_types_counts_and_duration(realdata, capsys):
    assert main(["bag", "info", str(realdata / "evo_nav2_tf/test/data/nav2_turtlebot.mcap")]) == 0
    out = capsys.readouterr().out
    assert "duration:  97.355 s" in out
    assert "/odom" in out and "nav_msgs/msg/Odometry" in out and "2639" in out


def test_bag_info_on_a_missing_bag_fails_with_a_message(tmp_path, capsys):
    assert main(["bag", "info", str(tmp_path / "missing")]) == 1
    assert "no bag at" in capsys.readouterr().err


def test_every_design_command_shape_is_a_subcommand(capsys):
    import pytest

    for command in ("bag", "record", "run", "replay", "prompt", "eval", "train", "bench"):
        with pytest.raises(SystemExit) as exit_info:
            main([command, "--help"])
        assert exit_info.value.code == 0
        assert f"localnav {command}" in capsys.readouterr().out


def test_eval_compare_pairs_two_runs_and_writes_the_differences(tmp_path, capsys):
    import json

    def run(folder, successes):
        folder.mkdir()
        episodes = [{"episode_id": f"e{i}", "success": s, "spl": 0.5 * s, "queries": 5} for i, s in enumerate(successes)]
        (folder / "summary.json").write_text(json.dumps({"episodes": episodes}))
        return str(folder)

    a, b = run(tmp_path / "a", [True, False, False]), run(tmp_path / "b", [True, True, False])
    assert main(["eval", "compare", a, b, "--fields", "success", "queries", "--out", str(tmp_path / "d.json")]) == 0
    out = capsys.readouterr().out
    assert "3 episodes in both" in out and "0 / 1, p=1.000" in out
    rows = json.loads((tmp_path / "d.json").read_text())
    assert [(r["field"], round(r["difference"], 3)) for r in rows] == [("success", 0.333), ("queries", 0.0)]
    assert main(["eval", "compare", a, str(tmp_path / "missing")]) == 1
