"""`localnav train ...`: verbs parse, traces says what it needs, bad input fails with a message."""

import argparse

import pytest

from localnav_ros.commands import train
from localnav_ros.training import TrainingError


def parse(argv):
    parser = argparse.ArgumentParser()
    train.add_parser(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(["train", *argv])


def test_traces_fails_saying_it_needs_the_closed_loop_runner(tmp_path, capsys):
    assert train.run(parse(["traces", "--out", str(tmp_path)])) == 1
    assert "needs the closed-loop runner" in capsys.readouterr().err


def test_sft_on_a_missing_trace_folder_fails_with_the_remedy(tmp_path, capsys):
    args = parse(["sft", "--traces", str(tmp_path / "none"), "--out", str(tmp_path / "out")])
    assert train.run(args) == 1
    assert "no trace file" in capsys.readouterr().err


def test_column_map_pairs_parse_and_a_bad_pair_is_named():
    assert train.parse_column_map("question=prompt_text, answer=response_text") == {
        "question": "prompt_text", "answer": "response_text",
    }
    with pytest.raises(TrainingError, match=r"\['answer'\] lack '='"):
        train.parse_column_map("question=prompt_text,answer")


def test_env_factory_spec_must_be_module_colon_function():
    assert train.load_factory("localnav_ros.training:group_advantages")([1.0, 1.0]) == [0.0, 0.0]
    with pytest.raises(TrainingError, match="MODULE:FUNCTION"):
        train.load_factory("localnav_ros.training")
    with pytest.raises(TrainingError, match="cannot be imported"):
        train.load_factory("localnav_ros.training:no_such_factory")
