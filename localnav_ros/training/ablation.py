"""The ablation run: configurations evaluated on one held-out episode set, and their results on disk.

`localnav eval ablation config/training/ablation.yaml --out DIR` evaluates every row of the file on
the same ObjectNav episodes (the file's split, count and seed) into
DIR/<row>/shard-K-of-N/ (episodes.jsonl as each episode ends, summary.json when the shard is
complete), then renders the paper's ablation and profile tables from the rows whose episodes are
all there. Episodes run on the executor given (--workers processes, or --ray). A shard (`--shard
K/N`: episodes K, K+N, ...) lets machines without a Ray cluster share a row; a finished shard is
never run again and an interrupted one resumes from its episodes.jsonl.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import yaml

from localnav_ros.harness.executors import Executor, SerialExecutor
from localnav_ros.training.config import config_from_dict
from localnav_ros.training.errors import TrainingError
from localnav_ros.training.eval import EvalConfig, ablation_table, profile_table

__all__ = ["AblationConfig", "AblationRow", "ablation_tables", "complete_rows", "evaluate_rows", "load_ablation",
           "missing_artifacts", "parse_shard", "row_episodes", "shard_dir"]


@dataclass(frozen=True)
class AblationRow:
    """One configuration: its table cells and what the decider loads.

    Attributes:
        name: folder name of its results, unique in the file.
        model, sft, rl, quant: the table's configuration columns.
        backend: the vlm_decider backend (llama_cpp, or teacher for the reference row).
        model_path: GGUF for llama_cpp; "" is the embedded SmolLM2-135M-Instruct.
        lora_path: adapter GGUF on top of the model; "" for none.
    """

    name: str = ""
    model: str = "SmolLM2-135M"
    sft: bool = False
    rl: bool = False
    quant: str = "Q4_1"
    backend: str = "llama_cpp"
    model_path: str = ""
    lora_path: str = ""

    @property
    def eval_config(self) -> EvalConfig:
        return EvalConfig(self.model, self.sft, self.rl, self.quant)


@dataclass(frozen=True)
class AblationConfig:
    """The episode set every row is evaluated on, and the rows in table order.

    episodes_per_home trades episodes per home for more homes in a small set (as `train traces`
    does); the set for one count is not a prefix of the set for another.
    """

    episodes: int = 100
    split: str = "test"
    seed: int = 0
    episodes_per_home: int = 10
    mode: str = "privileged"
    max_queries: int = 25
    max_leg_s: float = 400.0
    rows: tuple[AblationRow, ...] = ()


def load_ablation(path: str | Path) -> AblationConfig:
    """The ablation file: episode-set keys and a list of rows (AblationRow fields).

    Raises:
        TrainingError: for a missing file, an unknown key, no rows or a repeated row name.
    """
    path = Path(path)
    if not path.is_file():
        raise TrainingError(f"ablation file {path} does not exist; see config/training/ablation.yaml")
    document = yaml.safe_load(path.read_text()) or {}
    rows = tuple(config_from_dict(AblationRow, row) for row in document.pop("rows", []))
    config = config_from_dict(AblationConfig, {**document, "rows": rows})
    names = [row.name for row in rows]
    if not rows or "" in names or len(set(names)) != len(names):
        raise TrainingError(f"{path}: rows need unique non-empty names, got {names}")
    if len({row.eval_config for row in rows}) != len(rows):
        raise TrainingError(f"{path}: two rows have the same model, sft, rl and quant; tell them apart in the table")
    return config


def parse_shard(text: str) -> tuple[int, int]:
    """'K/N' as (K, N) with 0 <= K < N.

    Raises:
        TrainingError: for anything else.
    """
    try:
        k, n = (int(part) for part in text.split("/"))
    except ValueError:
        raise TrainingError(f"shard {text!r} is not K/N (e.g. 0/1, or 1/4 for the second of four)") from None
    if not 0 <= k < n:
        raise TrainingError(f"shard {text!r} needs 0 <= K < N")
    return k, n


def shard_dir(out: Path, row: AblationRow, shard: tuple[int, int]) -> Path:
    """Where one shard of a row writes its summary.json and outputs.mcap."""
    return out / row.name / f"shard-{shard[0]}-of-{shard[1]}"


def missing_artifacts(row: AblationRow) -> list[str]:
    """The row's model or adapter files that do not exist (the stage that makes them has not run)."""
    return [path for path in (row.model_path, row.lora_path) if path and not Path(path).is_file()]


def row_episodes(out: Path, row: AblationRow) -> list[dict]:
    """Every episode entry of the row's shards on disk, one per episode id, in id order."""
    by_id: dict[str, dict] = {}
    for summary in sorted((out / row.name).glob("shard-*-of-*/summary.json")):
        for entry in json.loads(summary.read_text())["episodes"]:
            by_id[entry["episode_id"]] = entry
    return [by_id[key] for key in sorted(by_id)]


def complete_rows(config: AblationConfig, out: Path) -> tuple[dict[EvalConfig, list[dict]], list[str]]:
    """The episodes of every row that has all of them, by configuration, and why the others are left out.

    Raises:
        TrainingError: when complete rows were evaluated on different episodes.
    """
    results: dict[EvalConfig, list[dict]] = {}
    left_out = []
    reference: list[str] | None = None
    for row in config.rows:
        episodes = row_episodes(out, row)
        if len(episodes) != config.episodes:
            left_out.append(f"{row.name}: {len(episodes)} of {config.episodes} episodes in {out / row.name}")
            continue
        ids = [entry["episode_id"] for entry in episodes]
        if reference is not None and ids != reference:
            raise TrainingError(f"row {row.name} was evaluated on other episodes than the rows before it; "
                                f"remove {out / row.name} and evaluate it again")
        reference = ids
        results[row.eval_config] = episodes
    return results, left_out


def ablation_tables(results: dict[EvalConfig, list[dict]], fmt: str = "markdown") -> str:
    """The ablation table of complete rows, and the profile table of those with decider timings."""
    tables = ablation_table(results, fmt)
    timed = {key: value for key, value in results.items() if any(e.get("prompt_seconds", 0) > 0 for e in value)}
    if timed:
        tables += "\n" + profile_table(timed, fmt)
    return tables


def evaluate_rows(config: AblationConfig, out: Path, only: tuple[str, ...] = (), shard: tuple[int, int] = (0, 1),
                  executor: Executor | None = None) -> Iterator[str]:
    """Evaluate every row (or those named in only) on this shard's episodes into out, on executor
    (default: this process), yielding one line per row saying what happened; a row whose shard is
    on disk already is not run again, one begun goes on from its episodes.jsonl."""
    from localnav_ros.harness.evaluation import episode_jobs, evaluate
    from localnav_ros.harness.runner import RunConfig, decider_overrides
    from localnav_ros.harness.scenarios import episode_tasks

    tasks = episode_tasks(config.split, config.episodes, config.seed, config.episodes_per_home)[shard[0]::shard[1]]
    for row in config.rows:
        row_out = shard_dir(out, row, shard)
        if (only and row.name not in only) or (row_out / "summary.json").is_file():
            continue
        missing = missing_artifacts(row)
        if missing:
            yield f"row {row.name}: skipped, {missing} not there yet (config/training/README.md makes them)"
            continue
        yield f"row {row.name}: {len(tasks)} episodes into {row_out}"
        row_config = RunConfig(
            mode=config.mode, decider=decider_overrides(row.backend, row.model_path, row.lora_path),
            navigator={"max_queries": config.max_queries}, max_leg_s=config.max_leg_s, seed=config.seed,
        )
        evaluate(episode_jobs(tasks, row_config), row_out, executor or SerialExecutor(), resume=True)
