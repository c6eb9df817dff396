"""`localnav prompt`: the prompt for a saved graph, through the command's own parser."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from localnav_ros.commands import prompt as prompt_command


def run_command(argv: list[str]) -> int:
    parser = argparse.ArgumentParser()
    prompt_command.add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.run(args)


def test_the_prompt_of_hydras_apartment_names_its_labels(realdata: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = realdata / "spark_dsg"
    code = run_command(["prompt", "--dsg", str(folder / "apartment_dsg.json"), "--goal", "a lamp",
                        "--labelspace", str(folder / "uhumans2_apartment_label_space.yaml"), "--exact-tokens"])
    out, err = capsys.readouterr()
    assert code == 0
    assert out.startswith("ROLE:") and "Find and navigate to the closest: a lamp" in out
    assert "lamp_O(11)" in out and "chair_O(0)" in out and "Current Location: Unknown" in out
    assert "tokens (SmolLM2); objects [0, 11, 24, 33, 56, 61, 84]; rooms [0]" in err


def test_a_caveman_prompt_without_a_labelspace_uses_label_numbers(realdata: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = run_command(["prompt", "--dsg", str(realdata / "spark_dsg" / "apartment_dsg.json"), "--goal", "a lamp",
                        "--style", "caveman", "--history", "find_new_rooms(): no new room found"])
    out, _ = capsys.readouterr()
    assert code == 0
    assert "label_11_O(11)" in out and "closest: a lamp" in out and "the closest" not in out
    assert "- find_new_rooms(): no new room found" in out


def test_a_missing_graph_file_is_reported_not_raised(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = run_command(["prompt", "--dsg", str(tmp_path / "none.json"), "--goal", "a sofa"])
    assert code == 1
    assert "does not exist" in capsys.readouterr().err


def test_stdout_holds_only_the_prompt_while_spark_dsg_warns_on_stderr(realdata: Path,
                                                                     capfd: pytest.CaptureFixture[str]) -> None:
    code = run_command(["prompt", "--dsg", str(realdata / "spark_dsg" / "apartment_dsg.json"), "--goal", "a lamp"])
    out, err = capfd.readouterr()
    assert code == 0
    assert out.startswith("ROLE:") and "SPARK-DSG" not in out
    assert "outdated encoding" in err


def test_a_truncated_json_graph_is_reported_on_one_line(realdata: Path, tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "cut.json"
    path.write_bytes((realdata / "spark_dsg" / "apartment_dsg.json").read_bytes()[:4096])
    code = run_command(["prompt", "--dsg", str(path), "--goal", "a sofa"])
    out, err = capsys.readouterr()
    assert code == 1 and out == ""
    assert err.startswith(f"error: {path} is truncated or not JSON: ") and err.count("\n") == 1
