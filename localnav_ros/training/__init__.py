"""Training the LocalNav student: traces -> LoRA SFT -> E-RLVR (GRPO with brevity) -> GGUF.

The stages share one dataset format (dataset), one reward (rewards), provenance on every
checkpoint (checkpoint) and llama.cpp's converters fetched into a cache (converter). Heavy
dependencies (torch, transformers, peft, trl, datasets, llama_cpp) are imported inside the
functions that need them, so importing this package stays cheap; they come with the
`training` extra: pip install 'localnav-ros[training]'.
"""

from localnav_ros.training.ablation import (
    AblationConfig,
    AblationRow,
    ablation_tables,
    complete_rows,
    load_ablation,
    missing_artifacts,
    parse_shard,
    row_episodes,
    shard_dir,
)
from localnav_ros.training.checkpoint import CHECKPOINT_META, CheckpointMeta, read_meta, write_meta
from localnav_ros.training.config import (
    EMBEDDED_MODEL,
    GrpoConfig,
    LoraSettings,
    QuantizeConfig,
    SftConfig,
    config_from_dict,
    config_from_yaml,
    config_to_dict,
)
from localnav_ros.training.converter import Converter, ensure_converter
from localnav_ros.training.dagger import DaggerConfig, DaggerRound, run_dagger
from localnav_ros.training.dataset import (
    TRACES_FILE,
    TraceRecord,
    load_traces,
    repeat_by_action,
    split_by_home,
    to_chat_examples,
    write_traces,
)
from localnav_ros.training.errors import TrainingError
from localnav_ros.training.eval import EvalConfig, EvalRow, ablation_plot, ablation_table, aggregate, profile_table
from localnav_ros.training.export import export_lora_gguf, export_model_gguf, import_lora_gguf, merge_adapters
from localnav_ros.training.grpo import (
    BranchingEnv,
    Completion,
    GrpoResult,
    GrpoStepStats,
    build_policy,
    group_advantages,
    outcome_scorer,
    run_grpo,
)
from localnav_ros.training.models import default_cache_dir, load_model_and_tokenizer, resolve_base
from localnav_ros.training.quantize import (
    QUANT_TYPES,
    QuantReport,
    kl_divergence,
    load_gguf,
    measure_quantizations,
    measure_throughput,
    quant_table,
    quantize_gguf,
)
from localnav_ros.training.rewards import (
    RewardComponents,
    RewardConfig,
    StepOutcome,
    brevity_reward,
    done_reward,
    exploration_reward,
    group_rewards,
    navigation_reward,
    score_outcome,
    short_success_terms,
)
from localnav_ros.training.sft import SftResult, build_sft_trainer, lora_config, run_sft
from localnav_ros.training.stages import ExportResult, chat_prompts, export_stage, quantize_stage, rl_stage, sft_stage
from localnav_ros.training.traces import MANIFEST_FILE, TraceManifest, TraceTap, collect_traces

__all__ = [
    "AblationConfig",
    "AblationRow",
    "CHECKPOINT_META",
    "EMBEDDED_MODEL",
    "MANIFEST_FILE",
    "QUANT_TYPES",
    "TRACES_FILE",
    "BranchingEnv",
    "CheckpointMeta",
    "Completion",
    "Converter",
    "DaggerConfig",
    "DaggerRound",
    "EvalConfig",
    "EvalRow",
    "ExportResult",
    "GrpoConfig",
    "GrpoResult",
    "GrpoStepStats",
    "LoraSettings",
    "QuantReport",
    "QuantizeConfig",
    "RewardComponents",
    "RewardConfig",
    "SftConfig",
    "SftResult",
    "StepOutcome",
    "TraceManifest",
    "TraceRecord",
    "TraceTap",
    "TrainingError",
    "ablation_plot",
    "ablation_table",
    "ablation_tables",
    "aggregate",
    "brevity_reward",
    "build_policy",
    "build_sft_trainer",
    "chat_prompts",
    "collect_traces",
    "complete_rows",
    "config_from_dict",
    "config_from_yaml",
    "config_to_dict",
    "default_cache_dir",
    "done_reward",
    "ensure_converter",
    "export_lora_gguf",
    "export_model_gguf",
    "export_stage",
    "import_lora_gguf",
    "exploration_reward",
    "group_rewards",
    "group_advantages",
    "kl_divergence",
    "load_ablation",
    "load_gguf",
    "load_model_and_tokenizer",
    "load_traces",
    "lora_config",
    "measure_quantizations",
    "measure_throughput",
    "merge_adapters",
    "missing_artifacts",
    "navigation_reward",
    "outcome_scorer",
    "parse_shard",
    "profile_table",
    "quant_table",
    "quantize_gguf",
    "quantize_stage",
    "read_meta",
    "repeat_by_action",
    "resolve_base",
    "row_episodes",
    "run_dagger",
    "rl_stage",
    "run_grpo",
    "run_sft",
    "score_outcome",
    "short_success_terms",
    "sft_stage",
    "shard_dir",
    "split_by_home",
    "to_chat_examples",
    "write_meta",
    "write_traces",
]
