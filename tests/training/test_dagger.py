"""One DAgger round end to end: the embedded student in closed loop, the teacher's labels, SFT, the adapter GGUF."""

import dataclasses
import json

import pytest

from localnav_ros.decider import DeciderConfig, DecisionInput, LlamaCppConfig, make_backend
from localnav_ros.decider.llama_loading import EMBEDDED_ADAPTER_PATH
from localnav_ros.paths import CONFIG_DIR
from localnav_ros.training import (
    DaggerConfig,
    SftConfig,
    TrainingError,
    collect_traces,
    config_from_yaml,
    default_cache_dir,
    run_dagger,
)
from localnav_ros.training import traces as traces_module

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def dagger_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("dagger")
    collect_traces("train", 1, 0, "teacher", out / "teacher", episodes_per_home=1)
    config = DaggerConfig(rounds=1, episodes=1, episodes_per_home=1, seed=7, max_leg_s=30.0, max_steps=1)
    sft = dataclasses.replace(config_from_yaml(SftConfig, CONFIG_DIR / "training" / "sft_cpu.yaml"), save_steps=0)
    rounds = run_dagger(config, sft, [out / "teacher"], EMBEDDED_ADAPTER_PATH, out / "run", default_cache_dir())
    return out, config, sft, rounds


def test_a_round_keeps_every_student_prompt_answered_by_the_teacher(dagger_run):
    out, _, _, rounds = dagger_run
    (result,) = rounds
    manifest = json.loads((out / "run" / "round-1" / "traces" / "manifest.json").read_text())
    assert manifest["backend"] == "llama_cpp" and manifest["relabelled"] is True
    assert manifest["decider_parameters"] == {"llama_cpp.lora_path": str(EMBEDDED_ADAPTER_PATH)}
    rows = [json.loads(line) for line in (out / "run" / "round-1" / "traces" / "traces.jsonl").read_text().splitlines()]
    decisions = sum(e["decisions"] for e in manifest["episodes"])
    left_out = sum(manifest["dropped"].get(reason, 0) for reason in ("invalid_teacher_label", "bad_image"))
    assert len(rows) == result.records == decisions - left_out > 0
    assert {row["outcome"] for row in rows} == {"relabelled"}
    assert all(row["response_text"].startswith("<HISTORY>") for row in rows)


def test_the_new_adapter_loads_in_llama_cpp_and_answers_a_prompt_of_the_round(dagger_run):
    out, _, _, (result,) = dagger_run
    row = json.loads((out / "run" / "round-1" / "traces" / "traces.jsonl").read_text().splitlines()[0])
    backend = make_backend(DeciderConfig(backend="llama_cpp", llama_cpp=LlamaCppConfig(lora_path=result.adapter_gguf)))
    answer = backend.decide(DecisionInput(row["prompt_text"], frozenset(row["valid_object_ids"]),
                                          frozenset(row["valid_room_ids"]), request_id="dagger-0", seed=1))
    backend.close()
    assert answer.valid, answer.raw_text


def test_a_finished_round_is_not_run_again(dagger_run, monkeypatch):
    out, config, sft, rounds = dagger_run

    def no_collection(*args, **kwargs):
        raise AssertionError("a finished round collected episodes again")

    monkeypatch.setattr(traces_module, "collect_traces", no_collection)
    again = run_dagger(config, sft, [out / "teacher"], EMBEDDED_ADAPTER_PATH, out / "run", default_cache_dir())
    assert again == rounds


def test_dagger_needs_teacher_traces_and_a_round(tmp_path):
    sft = SftConfig()
    with pytest.raises(TrainingError, match="teacher's traces"):
        run_dagger(DaggerConfig(), sft, [], EMBEDDED_ADAPTER_PATH, tmp_path, default_cache_dir())
    with pytest.raises(TrainingError, match="at least one round"):
        run_dagger(DaggerConfig(rounds=0), sft, [tmp_path], EMBEDDED_ADAPTER_PATH, tmp_path, default_cache_dir())
