"""The paper's ablation and profile tables from per-episode metrics of several configurations.

Input is what `localnav eval` writes per episode (summary.json entries): success, spl,
queries, repeats, tokens_per_query (prompt + answer), generated_tokens_per_query (the answer
alone, what E-RLVR's brevity reward shortens), decision_seconds, runtime_s, and for the
profile table prompt_seconds and generation_seconds (the decider's llama.cpp timings summed
over the episode's queries). Each configuration names its model, whether SFT and RL adapters were
applied, and its quantization; the tables aggregate by mean over episodes (SR and SPL as
percentages) and render as Markdown or TSV; `ablation_plot` draws SR against answer tokens per
query, one point per configuration, as SVG.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from xml.sax.saxutils import escape

from localnav_ros.training.errors import TrainingError

__all__ = ["EvalConfig", "EvalRow", "ablation_plot", "ablation_table", "aggregate", "profile_table"]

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
        "answer tokens/query", "decision s", "runtime/episode s",
    ]
    rows = []
    for config, episodes in results.items():
        row = aggregate(config, episodes)
        rows.append(config_cells(config) + [
            str(row.episodes), f"{100 * row.success_rate:.1f}", f"{100 * row.spl:.1f}", f"{row.queries:.2f}",
            f"{row.repeats:.2f}", f"{row.tokens_per_query:.1f}", f"{row.generated_tokens_per_query:.1f}",
            f"{row.decision_seconds:.2f}", f"{row.runtime_s:.1f}",
        ])
    return render(header, rows, fmt)


def ablation_plot(results: Mapping[EvalConfig, Sequence[Mapping[str, float]]]) -> str:
    """SR against answer tokens per query, one labelled point per configuration, as an SVG document.

    The paper's trade: E-RLVR is to move a model left (shorter answers) without moving it down.
    Written by hand rather than with a plotting library, which the project does not depend on.
    """
    rows = [aggregate(config, episodes) for config, episodes in results.items()]
    width, height, margin = 640, 420, 70
    x_max = max([row.generated_tokens_per_query for row in rows] + [1.0]) * 1.15

    def x(tokens: float) -> float:
        return margin + (width - 2 * margin) * tokens / x_max

    def y(success_rate: float) -> float:
        return height - margin - (height - 2 * margin) * success_rate

    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif" '
        'font-size="12">',
        f'<line x1="{margin}" y1="{y(0)}" x2="{width - margin}" y2="{y(0)}" stroke="black"/>',
        f'<line x1="{margin}" y1="{y(0)}" x2="{margin}" y2="{y(1)}" stroke="black"/>',
    ]
    for percent in range(0, 101, 25):
        parts.append(f'<text x="{margin - 8}" y="{y(percent / 100) + 4:.1f}" text-anchor="end">{percent}</text>')
    for k in range(5):
        tokens = x_max * k / 4
        parts.append(f'<text x="{x(tokens):.1f}" y="{y(0) + 18}" text-anchor="middle">{tokens:.0f}</text>')
    parts += [
        f'<text x="{width / 2}" y="{height - 20}" text-anchor="middle">answer tokens per query</text>',
        f'<text x="20" y="{height / 2}" text-anchor="middle" transform="rotate(-90 20 {height / 2})">SR %</text>',
    ]
    for row in rows:
        cx, cy = x(row.generated_tokens_per_query), y(row.success_rate)
        label = escape(config_label(row.config))
        parts.append(f'<circle cx="{cx:.1f}" cy="{cy:.1f}" r="5" fill="steelblue"><title>{label}</title></circle>')
        parts.append(f'<text x="{cx + 8:.1f}" y="{cy - 8:.1f}">{label}</text>')
    return "\n".join(parts + ["</svg>"]) + "\n"


def config_label(config: EvalConfig) -> str:
    """A configuration in words: model, its training stages and quantization."""
    stages = "+".join(stage for stage, on in (("SFT", config.sft), ("RL", config.rl)) if on) or "untrained"
    return f"{config.model} {stages} {config.quant}"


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
