"""The paper's ablation and profile tables from per-episode metrics of several configurations.

Input is what `localnav eval` writes per episode (summary.json entries): success, spl,
queries, repeats, tokens_per_query (prompt + answer), generated_tokens_per_query (the answer
alone, what E-RLVR's brevity reward shortens), decision_seconds, runtime_s, and for the
profile table prompt_seconds and generation_seconds (the decider's llama.cpp timings summed
over the episode's queries). Each configuration names its model, whether SFT and RL adapters were
applied, and its quantization; the tables aggregate by mean over episodes (SR and SPL as
percentages) and render as Markdown or TSV.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from localnav_ros.training.errors import TrainingError

__all__ = ["EvalConfig", "EvalRow", "ablation_table", "aggregate", "profile_table"]

EPISODE_KEYS = (
    "success", "spl", "queries", "repeats", "tokens_per_query", "generated_tokens_per_query", "decision_seconds",
    "runtime_s",
)
PROFILE_KEYS = ("prompt_seconds", "generation_seconds")
FORMATS = ("markdown", "tsv")


@dataclass(frozen=True)
class EvalConfig:
    """One evaluated configuration: model, SFT and RL adapters applied or not, quantization."""

    model: str
    sft: bool
    rl: bool
    quant: str


@dataclass(frozen=True)
class EvalRow:
    """Means over one configuration's episodes (SR and SPL as fractions)."""

    config: EvalConfig
    episodes: int
    success_rate: float
    spl: float
    queries: float
    repeats: float
    tokens_per_query: float
    generated_tokens_per_query: float
    decision_seconds: float
    runtime_s: float
    prompt_share: float
    generation_share: float


def mean(values: Sequence[float]) -> float:
    """Arithmetic mean of a non-empty sequence."""
    return sum(values) / len(values)


def aggregate(config: EvalConfig, episodes: Sequence[Mapping[str, float]]) -> EvalRow:
    """Means over episodes; the profile shares are of total runtime (nan without timings).

    Raises:
        TrainingError: for no episodes or an episode missing a metric.
    """
    if not episodes:
        raise TrainingError(f"configuration {config} has no episodes; evaluate at least one")
    for index, episode in enumerate(episodes):
        missing = [k for k in EPISODE_KEYS if k not in episode]
        if missing:
            raise TrainingError(
                f"episode {index} of {config} lacks {missing}; summary.json entries must hold {EPISODE_KEYS}",
            )
    runtime_total = sum(float(e["runtime_s"]) for e in episodes)
    has_profile = all(all(k in e for k in PROFILE_KEYS) for e in episodes) and runtime_total > 0
    prompt_share = sum(float(e["prompt_seconds"]) for e in episodes) / runtime_total if has_profile else float("nan")
    generation_share = sum(
        float(e["generation_seconds"]) for e in episodes) / runtime_total if has_profile else float("nan",
    )
    return EvalRow(
        config=config,
        episodes=len(episodes),
        success_rate=mean([float(bool(e["success"])) for e in episodes]),
        spl=mean([float(e["spl"]) for e in episodes]),
        queries=mean([float(e["queries"]) for e in episodes]),
        repeats=mean([float(e["repeats"]) for e in episodes]),
        tokens_per_query=mean([float(e["tokens_per_query"]) for e in episodes]),
        generated_tokens_per_query=mean([float(e["generated_tokens_per_query"]) for e in episodes]),
        decision_seconds=mean([float(e["decision_seconds"]) for e in episodes]),
        runtime_s=mean([float(e["runtime_s"]) for e in episodes]),
        prompt_share=prompt_share,
        generation_share=generation_share,
    )


def render(header: Sequence[str], rows: Sequence[Sequence[str]], fmt: str) -> str:
    """A table as Markdown (numbers right-aligned) or TSV.

    Raises:
        TrainingError: for a format outside FORMATS.
    """
    if fmt == "tsv":
        return "\n".join("\t".join(cells) for cells in [header, *rows]) + "\n"
    if fmt != "markdown":
        raise TrainingError(f"table format {fmt!r} not in {FORMATS}")
    align = ["---" if i < 4 else "---:" for i in range(len(header))]
    lines = ["| " + " | ".join(cells) + " |" for cells in [header, align, *rows]]
    return "\n".join(lines) + "\n"


def config_cells(config: EvalConfig) -> list[str]:
    """The four configuration columns."""
    return [config.model, "yes" if config.sft else "no", "yes" if config.rl else "no", config.quant]


def ablation_table(results: Mapping[EvalConfig, Sequence[Mapping[str, float]]], fmt: str = "markdown") -> str:
    """The paper's ablation table: one row per configuration, in the given order."""
    header = [
        "model", "SFT", "RL", "quant", "episodes", "SR %", "SPL %", "queries", "repeats", "tokens/query",
        "answer tokens/query", "runtime/episode s",
    ]
    rows = []
    for config, episodes in results.items():
        row = aggregate(config, episodes)
        rows.append(config_cells(config) + [
            str(row.episodes), f"{100 * row.success_rate:.1f}", f"{100 * row.spl:.1f}", f"{row.queries:.2f}",
            f"{row.repeats:.2f}", f"{row.tokens_per_query:.1f}", f"{row.generated_tokens_per_query:.1f}",
            f"{row.runtime_s:.1f}",
        ])
    return render(header, rows, fmt)


def profile_table(results: Mapping[EvalConfig, Sequence[Mapping[str, float]]], fmt: str = "markdown") -> str:
    """The profile table: decision time per episode and prompt vs generation share of runtime.

    Raises:
        TrainingError: when a configuration's episodes lack prompt/generation timings.
    """
    header = ["model", "SFT", "RL", "quant", "runtime/episode s", "decision s", "prompt %", "generation %", "other %"]
    rows = []
    for config, episodes in results.items():
        row = aggregate(config, episodes)
        if row.prompt_share != row.prompt_share:
            raise TrainingError(
                f"episodes of {config} lack {PROFILE_KEYS} (or all runtimes are 0); the profile needs decider timings",
            )
        other = 1.0 - row.prompt_share - row.generation_share
        rows.append(config_cells(config) + [
            f"{row.runtime_s:.1f}", f"{row.decision_seconds:.1f}", f"{100 * row.prompt_share:.1f}",
            f"{100 * row.generation_share:.1f}", f"{100 * other:.1f}",
        ])
    return render(header, rows, fmt)
