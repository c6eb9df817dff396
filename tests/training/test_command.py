"""`localnav train ...`: verbs parse, bad input fails with a message."""

import argparse

import pytest

from localnav_ros.commands import options, train
from localnav_ros.training import TrainingError


def parse(argv):
    parser = argparse.ArgumentParser()
    train.add_parser(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(["train", *argv])


def test_traces_with_no_episodes_or_a_bad_decider_param_fails_with_the_remedy(tmp_path, capsys):
    assert train.run(parse(["traces", "--episodes", "0", "--out", str(tmp_path)])) == 1
    assert "at least one episode" in capsys.readouterr().err
    assert train.run(parse(["traces", "--decider-param", "openai.model", "--out", str(tmp_path)])) == 1
    assert "write KEY=VALUE" in capsys.readouterr().err


def test_decider_params_keep_yaml_types():
    assert options.parse_decider_params(["openai.base_url=http://h:8080/v1", "sampling.temperature=0.2"]) == {
        "openai.base_url": "http://h:8080/v1", "sampling.temperature": 0.2,
    }


def test_sft_on_a_missing_trace_folder_fails_with_the_remedy(tmp_path, capsys, trace_folder):
    args = parse(["sft", "--traces", str(tmp_path / "none"), "--out", str(tmp_path / "out")])
    assert train.run(args) == 1
    assert "no trace file" in capsys.readouterr().err
    args = parse(["sft", "--traces", str(trace_folder), str(tmp_path / "second"), "--out", str(tmp_path / "out")])
    assert args.traces == [trace_folder, tmp_path / "second"]
    assert train.run(args) == 1
    assert f"no trace file at {tmp_path / 'second'}" in capsys.readouterr().err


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


@pytest.mark.slow
def test_import_adapter_gives_the_shipped_student_as_a_peft_folder(tmp_path, capsys):
    """The embedded SFT adapter GGUF back to peft: every linear layer of the 30 blocks, rank 16."""
    import json

    from safetensors import safe_open

    assert train.run(parse(["import-adapter", "--out", str(tmp_path / "sft")])) == 0
    assert f"adapter: {tmp_path / 'sft'}" in capsys.readouterr().out
    config = json.loads((tmp_path / "sft" / "adapter_config.json").read_text())
    assert (config["r"], config["lora_alpha"]) == (16, 16.0)
    assert sorted(config["target_modules"]) == ["down_proj", "gate_proj", "k_proj", "o_proj", "q_proj", "up_proj", "v_proj"]
    with safe_open(str(tmp_path / "sft" / "adapter_model.safetensors"), "pt") as f:
        assert len(list(f.keys())) == 30 * 7 * 2
