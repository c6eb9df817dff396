"""`localnav train sru`: trains the planner and writes a checkpoint that names what made it."""

import argparse

import pytest

from localnav_ros.commands import train
from localnav_ros.paths import git_revision
from localnav_ros.planner.model import load_policy


def parse(argv):
    parser = argparse.ArgumentParser()
    train.add_parser(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(["train", *argv])


def test_a_quick_run_never_overwrites_the_shipped_weights(capsys):
    assert train.run(parse(["sru", "--quick"])) == 1
    assert "--quick needs --out elsewhere" in capsys.readouterr().err


@pytest.mark.slow
def test_a_quick_run_writes_a_checkpoint_with_its_seed_steps_and_revision(tmp_path, capsys):
    out = tmp_path / "sru.pt"
    assert train.run(parse(["sru", "--quick", "--seed", "3", "--out", str(out)])) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    _, info = load_policy(out)
    assert info.seed == 3 and info.step > 0 and info.source_revision == git_revision()
