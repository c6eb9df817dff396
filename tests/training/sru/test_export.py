"""`localnav train sru-export`: a checkpoint as an ONNX planner, written only when it agrees with torch."""

import argparse

import pytest
import torch

from localnav_ros.commands import train
from localnav_ros.planner.model import SruPlanner, save_checkpoint
from localnav_ros.planner.policy import SruPolicy, SruPolicyConfig
from localnav_ros.training.errors import TrainingError
from localnav_ros.training.sru import export

SMALL = SruPolicyConfig(hidden_size=16, encoder_width=8, attention_dim=16, attention_heads=2,
                        attention_queries=2, actor_hidden=(16,))


def parse(argv):
    parser = argparse.ArgumentParser()
    train.add_parser(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(["train", *argv])


@pytest.fixture
def checkpoint(tmp_path):
    torch.manual_seed(0)
    path = tmp_path / "small.pt"
    save_checkpoint(path, SruPolicy(SMALL), seed=7, step=42, source_revision="abc123", train_config={"lr": 1e-3})
    return path


def test_sru_export_writes_an_onnx_planner_that_names_its_checkpoint(checkpoint, tmp_path, capsys):
    out = tmp_path / "planner" / "small.onnx"
    assert train.run(parse(["sru-export", "--weights", str(checkpoint), "--out", str(out)])) == 0
    printed = capsys.readouterr().out
    assert printed.startswith(f"wrote {out} (") and "onnxruntime and torch differ by at most" in printed
    info = SruPlanner.load(out).info
    assert (info.seed, info.step, info.source_revision, info.config) == (7, 42, "abc123", SMALL.to_dict())


def test_sru_export_refuses_an_out_path_the_planner_would_not_run_on_onnxruntime(tmp_path, capsys):
    assert train.run(parse(["sru-export", "--out", str(tmp_path / "planner.pt")])) == 1
    assert "must end in .onnx" in capsys.readouterr().err


def test_an_export_that_disagrees_with_torch_is_not_written(checkpoint, tmp_path, monkeypatch):
    monkeypatch.setattr(export, "max_abs_difference", lambda a, b: 0.5)
    out = tmp_path / "small.onnx"
    with pytest.raises(TrainingError, match=r"differs from torch by 5.00e-01 \(> 1e-04\); nothing was written"):
        export.export_onnx(checkpoint, out)
    assert list(tmp_path.iterdir()) == [checkpoint]
