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
