"""The ablation file, its results on disk by shard, and `localnav eval ablation` on a handful of real episodes."""

import json
from pathlib import Path

import pytest
import yaml

from localnav_ros.cli import main
from localnav_ros.training import (
    AblationRow,
    TrainingError,
    ablation_tables,
    complete_rows,
    load_ablation,
    missing_artifacts,
    parse_shard,
    row_episodes,
    shard_dir,
)

SHIPPED = Path(__file__).resolve().parents[2] / "config" / "training" / "ablation.yaml"


def entry(episode_id, success=True, prompt_s=1.0):
    return {"episode_id": episode_id, "success": success, "spl": 0.5 if success else 0.0, "queries": 4, "repeats": 0,
            "tokens_per_query": 300.0, "generated_tokens_per_query": 30.0, "decision_seconds": 2.0, "runtime_s": 10.0,
            "prompt_seconds": prompt_s, "generation_seconds": 7.0 * prompt_s}


def write_shard(out, row, shard, entries):
    folder = shard_dir(out, row, shard)
    folder.mkdir(parents=True)
    (folder / "summary.json").write_text(json.dumps({"episodes": entries}))


def write_config(tmp_path, rows, **keys):
    path = tmp_path / "ablation.yaml"
    path.write_text(yaml.safe_dump({**keys, "rows": rows}))
    return path


def test_the_shipped_file_names_the_paper_ablation_rows():
    config = load_ablation(SHIPPED)
    assert (config.episodes, config.split, config.mode) == (100, "test", "privileged")
    rows = {row.name: row for row in config.rows}
    assert rows["untrained"].eval_config.sft is False and rows["untrained"].model_path == ""
    assert rows["sft"].sft and rows["sft"].lora_path.endswith(".gguf")
    assert {rows[name].quant for name in ("sft-f16", "sft-q8_0", "sft-q4_k_m", "sft-iq4_xs")} == {
        "F16", "Q8_0", "Q4_K_M", "IQ4_XS"}
    assert rows["sft-rl"].rl and rows["teacher"].backend == "teacher"


def test_bad_files_are_refused_with_the_reason(tmp_path):
    with pytest.raises(TrainingError, match="unique non-empty names"):
        load_ablation(write_config(tmp_path, [{"name": "a"}, {"name": "a", "sft": True}]))
    with pytest.raises(TrainingError, match="same model, sft, rl and quant"):
        load_ablation(write_config(tmp_path, [{"name": "a"}, {"name": "b"}]))
    with pytest.raises(TrainingError, match="unknown AblationRow keys"):
        load_ablation(write_config(tmp_path, [{"name": "a", "adapter": "x.gguf"}]))
    with pytest.raises(TrainingError, match="unknown AblationConfig keys"):
        load_ablation(write_config(tmp_path, [{"name": "a"}], homes=3))
    with pytest.raises(TrainingError, match="does not exist"):
        load_ablation(tmp_path / "missing.yaml")


@pytest.mark.parametrize("text", ["1", "2/2", "-1/3", "a/b", "1/2/3"])
def test_a_shard_is_k_of_n(text):
    with pytest.raises(TrainingError):
        parse_shard(text)


def test_a_shard_parses():
    assert parse_shard("0/1") == (0, 1) and parse_shard("3/4") == (3, 4)


def test_missing_artifacts_are_the_paths_not_on_disk(tmp_path):
    (tmp_path / "model.gguf").write_bytes(b"")
    row = AblationRow(name="r", model_path=str(tmp_path / "model.gguf"), lora_path=str(tmp_path / "adapter.gguf"))
    assert missing_artifacts(row) == [str(tmp_path / "adapter.gguf")]
    assert missing_artifacts(AblationRow(name="embedded")) == []


def test_shards_of_a_row_merge_and_incomplete_rows_are_named(tmp_path):
    config = load_ablation(write_config(tmp_path, [{"name": "base"}, {"name": "tuned", "sft": True}], episodes=3))
    base, tuned = config.rows
    write_shard(tmp_path, base, (0, 2), [entry("e0"), entry("e2", success=False)])
    write_shard(tmp_path, base, (1, 2), [entry("e1")])
    write_shard(tmp_path, tuned, (0, 2), [entry("e0"), entry("e2")])
    assert [e["episode_id"] for e in row_episodes(tmp_path, base)] == ["e0", "e1", "e2"]
    results, left_out = complete_rows(config, tmp_path)
    assert left_out == [f"tuned: 2 of 3 episodes in {tmp_path / 'tuned'}"]
    tables = ablation_tables(results)
    lines = tables.splitlines()
    assert lines[2] == "| SmolLM2-135M | no | no | Q4_1 | 3 | 66.7 | 33.3 | 4.00 | 0.00 | 300.0 | 30.0 | 2.00 | 10.0 |"
    assert "prompt %" in tables and "| 10.0 | 70.0 | 20.0 |" in tables  # 1 s prompt, 7 s generation of 10 s
    write_shard(tmp_path, tuned, (1, 2), [entry("e9")])
    with pytest.raises(TrainingError, match="other episodes"):
        complete_rows(config, tmp_path)


def test_rows_without_decider_timings_are_left_out_of_the_profile(tmp_path):
    config = load_ablation(write_config(tmp_path, [{"name": "teacher", "backend": "teacher"}], episodes=1))
    write_shard(tmp_path, config.rows[0], (0, 1), [entry("e0", prompt_s=0.0)])
    results, left_out = complete_rows(config, tmp_path)
    tables = ablation_tables(results)
    assert left_out == [] and "| 1 | 100.0 |" in tables and "prompt %" not in tables


@pytest.mark.slow
def test_eval_ablation_runs_the_teacher_and_the_embedded_model_on_the_same_episodes(tmp_path, capsys):
    rows = [{"name": "teacher", "model": "scripted teacher", "quant": "-", "backend": "teacher"},
            {"name": "untrained"},
            {"name": "sft", "sft": True, "lora_path": str(tmp_path / "no-adapter.gguf")}]
    config = write_config(tmp_path, rows, episodes=2, episodes_per_home=1, max_queries=3, max_leg_s=120.0)
    out = tmp_path / "out"
    assert main(["eval", "ablation", str(config), "--out", str(out), "--shard", "1/2"]) == 0
    assert "row sft: skipped" in capsys.readouterr().out
    assert main(["eval", "ablation", str(config), "--out", str(out), "--shard", "0/2", "--rows", "teacher",
                 "untrained"]) == 0
    printed = capsys.readouterr().out
    assert "not in the table: sft: 0 of 2 episodes" in printed
    table = (out / "ablation.md").read_text()
    assert table.count("| 2 |") == 2 and "| scripted teacher | no | no | - |" in table
    untrained = row_episodes(out, load_ablation(config).rows[1])
    assert all(0 < e["queries"] <= 3 and e["runtime_s"] > 0 for e in untrained)
    assert len({e["episode_id"].rsplit("-", 1)[0] for e in untrained}) == 2  # one episode per home
    assert all(e["prompt_seconds"] > 0 and e["generation_seconds"] > 0 for e in untrained)
    assert "generation %" in table  # the profile table: only the llama.cpp row has timings
    assert (out / "ablation.svg").read_text().count("<circle") == 2  # one point for each complete row
    before = (out / "untrained" / "shard-0-of-2" / "summary.json").stat().st_mtime_ns
    assert main(["eval", "ablation", str(config), "--out", str(out), "--shard", "0/2"]) == 0
    assert (out / "untrained" / "shard-0-of-2" / "summary.json").stat().st_mtime_ns == before  # resumed, not rerun
