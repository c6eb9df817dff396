"""The pipeline's stages as functions of a config and folders, shared by the CLI and scripts.

Each stage reads its inputs from disk, writes its outputs with provenance into `out_dir`,
and returns a result dataclass; nothing here parses arguments or reads the environment.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from localnav_ros.harness.executors import Executor
from localnav_ros.paths import git_revision
from localnav_ros.training.checkpoint import CheckpointMeta, write_meta
from localnav_ros.training.config import GrpoConfig, QuantizeConfig, SftConfig, config_to_dict
from localnav_ros.training.converter import Converter
from localnav_ros.training.dataset import load_traces, repeat_by_action, split_by_home
from localnav_ros.training.errors import TrainingError
from localnav_ros.training.grpo import BranchingEnv, GrpoResult, Scorer, build_policy, run_grpo
from localnav_ros.training.quantize import QuantReport, measure_quantizations, quant_table
from localnav_ros.training.sft import SftResult, run_sft

__all__ = ["ExportResult", "chat_prompts", "export_stage", "quantize_stage", "rl_stage", "sft_stage"]

logger = logging.getLogger(__name__)


def sft_stage(
    config: SftConfig,
    traces: Sequence[Path],
    out_dir: Path,
    cache_dir: Path,
    column_map: Mapping[str, str] | None = None,
) -> SftResult:
    """Load the trace folders as one set (only its target checks for records: checks), split it by home,
    repeat the training records of the configured actions, then LoRA-fine-tune the configured base on it."""
    from datasets import concatenate_datasets

    from localnav_ros.training.models import load_model_and_tokenizer, resolve_base

    if not traces:
        raise TrainingError("SFT needs at least one trace folder")
    records = concatenate_datasets([load_traces(folder, column_map) for folder in traces])
    if config.records == "checks":
        records = records.filter(lambda row: row["check"])
        if not len(records):
            raise TrainingError(f"records: checks, but {', '.join(map(str, traces))} hold no target checks")
    splits = split_by_home(records, config.validation_fraction, config.seed)
    train = repeat_by_action(splits["train"], config.action_repeats) if config.action_repeats else splits["train"]
    base_dir = resolve_base(config.base_model, cache_dir)
    model, tokenizer = load_model_and_tokenizer(base_dir, config.dtype, config.vision)
    return run_sft(config, model, tokenizer, train, splits["validation"], out_dir, base_dir)


def rl_stage(
    config: GrpoConfig, new_episode: Callable[[int], BranchingEnv], score: Scorer, out_dir: Path, cache_dir: Path,
    executor: Executor | None = None,
) -> GrpoResult:
    """GRPO on top of the base (plus the SFT adapter, if configured) in the caller's episodes, the
    branches on executor (this process by default)."""
    from localnav_ros.training.models import load_model_and_tokenizer, resolve_base

    base_dir = resolve_base(config.base_model, cache_dir)
    model, tokenizer = load_model_and_tokenizer(base_dir, config.dtype)
    policy = build_policy(model, config, Path(config.sft_adapter) if config.sft_adapter else None)
    return run_grpo(config, policy, tokenizer, new_episode, score, out_dir, executor)


@dataclass(frozen=True)
class ExportResult:
    """Files an export wrote: the merged F16 model, and the adapter GGUF when there was one adapter."""

    model_gguf: Path
    adapter_gguf: Path | None


def export_stage(
    converter: Converter, base_dir: Path, adapters: list[Path], out_dir: Path, outtype: str = "f16"
) -> ExportResult:
    """Merge adapters into the base and write it as GGUF; a single adapter also as adapter GGUF.

    An RL adapter trained on a merged SFT model is only meaningful on top of it, so the
    adapter GGUF is written only for one adapter (on the plain base).
    """
    from localnav_ros.training.export import export_lora_gguf, export_model_gguf, merge_adapters

    merged_dir = merge_adapters(base_dir, adapters, out_dir / "merged") if adapters else base_dir
    model_gguf = export_model_gguf(converter, merged_dir, out_dir / f"model-{outtype.upper()}.gguf", outtype)
    adapter_gguf = None
    if len(adapters) == 1:
        adapter_gguf = export_lora_gguf(
            converter, adapters[0], base_dir, out_dir / f"adapter-{outtype.upper()}.gguf", outtype,
        )
    return ExportResult(model_gguf, adapter_gguf)


def chat_prompts(traces: Path, tokenizer_dir: Path, validation_fraction: float, seed: int) -> list[str]:
    """The validation split's (prompt, response) pairs under the chat template, as held-out text."""
    from transformers import AutoTokenizer

    tokenizer = AutoTokenizer.from_pretrained(tokenizer_dir)
    validation = split_by_home(load_traces(traces), validation_fraction, seed)["validation"]
    return [
        tokenizer.apply_chat_template(
            [{"role": "user", "content": row["prompt_text"]}, {"role": "assistant", "content": row["response_text"]}],
            tokenize=False,
        )
        for row in validation
    ]


def quantize_stage(reference: Path, prompts: list[str], out_dir: Path, config: QuantizeConfig) -> list[QuantReport]:
    """Quantize the F16 reference, measure KL and throughput, write quant.md and quant.json."""
    if not prompts:
        raise TrainingError("no held-out prompts; the validation split of the traces is empty")
    reports = measure_quantizations(reference, out_dir, prompts, config)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "quant.md").write_text(quant_table(reports))
    rows = [{**r.__dict__, "path": str(r.path)} for r in reports]
    (out_dir / "quant.json").write_text(json.dumps(rows, indent=2) + "\n")
    extra = {"reference": str(reference), "held_out_prompts": len(prompts), "reports": rows}
    write_meta(out_dir, CheckpointMeta("quantize", 0, 0, git_revision(), config_to_dict(config), extra))
    return reports
