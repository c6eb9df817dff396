"""`localnav train traces|sft|rl|export|import-adapter|quantize|sru|sru-export`: the training pipelines' stages.

Each verb reads a YAML config from config/training/ (fields override by name), runs one
stage of localnav_ros.training and writes into --out with provenance. `traces` has no YAML:
it runs privileged closed-loop episodes of a split with the chosen decider and keeps the
successful ones' decisions (localnav_ros.training.traces).
"""

from __future__ import annotations

import argparse
import importlib
import json
import logging
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from localnav_ros.commands.options import add_executor_arguments, executor, parse_decider_params
from localnav_ros.decider.factory import BACKEND_FACTORIES
from localnav_ros.paths import CONFIG_DIR
from localnav_ros.training.errors import TrainingError

__all__ = ["add_parser", "main", "run"]

logger = logging.getLogger(__name__)

TRAINING_CONFIG_DIR = CONFIG_DIR / "training"


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register `train` and its verbs."""
    parser = subparsers.add_parser("train", help="traces, SFT, RL, GGUF export and quantization")
    parser.add_argument(
        "--cache-dir", type=Path, default=None,
        help="materialised bases and llama.cpp converter (default $LOCALNAV_CACHE_DIR or ~/.cache/localnav)",
    )
    verbs = parser.add_subparsers(dest="verb", required=True)

    traces = verbs.add_parser("traces", help="teacher traces from privileged closed-loop episodes")
    traces.add_argument("--episodes", type=int, default=100)
    traces.add_argument("--split", choices=("train", "val", "test"), default="train")
    traces.add_argument("--seed", type=int, default=0)
    traces.add_argument("--episodes-per-home", type=int, default=10, help="fewer gives more homes per episode count")
    traces.add_argument("--decider", choices=sorted(BACKEND_FACTORIES), default="teacher")
    traces.add_argument(
        "--decider-param", action="append", default=[], metavar="KEY=VALUE",
        help="a vlm_decider parameter (YAML value), e.g. openai.base_url=http://127.0.0.1:8080/v1; repeat",
    )
    traces.add_argument("--max-leg-s", type=float, default=400.0, help="sim seconds one episode may take")
    traces.add_argument("--check-negatives", type=int, default=0, metavar="N",
                        help="at each target check, N counterfactual checks of other objects, answered by the teacher")
    traces.add_argument("--out", type=Path, required=True)
    add_executor_arguments(traces, what="episodes")

    sft = verbs.add_parser("sft", help="LoRA SFT on a trace folder")
    sft.add_argument(
        "--traces", type=Path, nargs="+", required=True,
        help="trace folders or a public SFT set's JSONL; several are trained on as one set",
    )
    sft.add_argument("--config", type=Path, default=TRAINING_CONFIG_DIR / "sft_cpu.yaml")
    sft.add_argument(
        "--column-map", default="", help="source=field pairs, e.g. question=prompt_text,answer=response_text",
    )
    sft.add_argument("--max-steps", type=int, default=None, help="override the config's max_steps")
    sft.add_argument("--out", type=Path, required=True)

    dagger = verbs.add_parser("dagger", help="DAgger: the student's own states, answered by the teacher, then SFT")
    dagger.add_argument("--traces", type=Path, nargs="+", required=True, help="the teacher's trace folders (round 0)")
    dagger.add_argument("--adapter", default="embedded", help="the first student: 'embedded' (the shipped adapter) "
                                                              "or an adapter GGUF for the SFT config's base")
    dagger.add_argument("--config", type=Path, default=TRAINING_CONFIG_DIR / "dagger_cpu.yaml")
    dagger.add_argument("--sft-config", type=Path, default=TRAINING_CONFIG_DIR / "sft_cpu.yaml")
    dagger.add_argument("--rounds", type=int, default=None, help="override the config's rounds")
    dagger.add_argument("--episodes", type=int, default=None, help="override the config's episodes per round")
    dagger.add_argument("--max-steps", type=int, default=None, help="override the config's SFT steps per round")
    dagger.add_argument("--out", type=Path, required=True)
    add_executor_arguments(dagger, what="the student's episodes")

    rl = verbs.add_parser("rl", help="E-RLVR (GRPO) in forked closed-loop episodes")
    rl.add_argument(
        "--env", default="localnav_ros.training.sim_env:new_episode",
        help="MODULE:FUNCTION, a factory seed -> BranchingEnv (default: the simulator's train-split episodes)",
    )
    rl.add_argument("--config", type=Path, default=TRAINING_CONFIG_DIR / "rl_cpu.yaml")
    rl.add_argument("--reward", type=Path, default=TRAINING_CONFIG_DIR / "reward.yaml")
    rl.add_argument("--steps", type=int, default=None, help="override the config's steps")
    rl.add_argument("--out", type=Path, required=True)
    add_executor_arguments(rl, default_workers=1, what="each group's branches (forks pickled to the workers)")

    export = verbs.add_parser("export", help="merge adapters and write GGUF (model and adapter)")
    export.add_argument("--base", default="embedded", help="'embedded', a GGUF or a Hugging Face folder")
    export.add_argument(
        "--adapter", type=Path, action="append", default=[],
        help="peft adapter folder; repeat in order (sft, then rl)",
    )
    export.add_argument("--outtype", default="f16")
    export.add_argument(
        "--sdist", type=Path, default=None, help="local llama-cpp-python sdist instead of downloading it",
    )
    export.add_argument("--out", type=Path, required=True)

    imported = verbs.add_parser("import-adapter", help="an adapter GGUF back to a peft folder, to train on from it")
    imported.add_argument("--adapter", default="embedded", help="'embedded' (the shipped SFT adapter) or a GGUF")
    imported.add_argument("--base", default="embedded", help="'embedded', a GGUF or a Hugging Face folder")
    imported.add_argument("--out", type=Path, required=True)

    quantize = verbs.add_parser("quantize", help="quantize an F16 GGUF and measure KL and throughput")
    quantize.add_argument("--model", type=Path, required=True, help="the unquantized (F16) GGUF")
    quantize.add_argument(
        "--traces", type=Path, required=True, help="trace folder; its validation homes give the held-out prompts",
    )
    quantize.add_argument("--tokenizer", default="embedded", help="base whose chat template formats the prompts")
    quantize.add_argument("--config", type=Path, default=TRAINING_CONFIG_DIR / "quantize.yaml")
    quantize.add_argument(
        "--validation-fraction", type=float, default=0.1, help="as in the SFT config, so the prompts are held out",
    )
    quantize.add_argument("--seed", type=int, default=0, help="as in the SFT config")
    quantize.add_argument("--out", type=Path, required=True)

    sru = verbs.add_parser("sru", help="the SRU point-goal planner in the simulator (VAE, then DAgger imitation)")
    sru.add_argument("--out", type=Path, help="checkpoint path (default: the shipped weights)")
    sru.add_argument("--seed", type=int, help="default: the training config's (the shipped weights' seed)")
    sru.add_argument("--quick", action="store_true", help="tiny smoke run; never overwrites the shipped weights")

    sru_export = verbs.add_parser(
        "sru-export", help="an SRU checkpoint as ONNX, to run the planner on onnxruntime without torch",
        description="Export an SRU checkpoint (.pt) to one ONNX graph (depth 1x1x40x64, state 1x16, h, c -> "
                    "command 1x3, h, c) and check it against torch. Point the sru_planner's weights_path at "
                    "the .onnx file to run the planner on onnxruntime.")
    sru_export.add_argument("--weights", type=Path, help="checkpoint to export (default: the shipped weights)")
    sru_export.add_argument("--out", type=Path, required=True, help="the .onnx file to write")

    parser.set_defaults(run=run)


def parse_column_map(text: str) -> dict[str, str]:
    """'a=b,c=d' -> {'a': 'b', 'c': 'd'}.

    Raises:
        TrainingError: for a pair without '='.
    """
    pairs = [p for p in text.split(",") if p.strip()]
    bad = [p for p in pairs if "=" not in p]
    if bad:
        raise TrainingError(f"--column-map pairs {bad} lack '='; write source=field, e.g. question=prompt_text")
    return dict(tuple(s.strip() for s in p.split("=", 1)) for p in pairs)  # type: ignore[misc]


def load_factory(spec: str) -> Any:
    """Import MODULE:FUNCTION.

    Raises:
        TrainingError: for a malformed spec or a missing module or attribute.
    """
    module_name, _, attribute = spec.partition(":")
    if not module_name or not attribute:
        raise TrainingError(f"--env {spec!r} must be MODULE:FUNCTION, e.g. localnav_ros.training.sim_env:new_episode")
    try:
        return getattr(importlib.import_module(module_name), attribute)
    except (ImportError, AttributeError) as error:
        raise TrainingError(f"--env {spec!r} cannot be imported: {error}") from error


def run(args: argparse.Namespace) -> int:
    """Run the chosen verb; errors of the pipeline print one line and exit 1."""
    from localnav_ros.training.models import default_cache_dir

    cache_dir = args.cache_dir or default_cache_dir()
    try:
        return VERBS[args.verb](args, cache_dir)
    except TrainingError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1


def run_traces(args: argparse.Namespace, cache_dir: Path) -> int:
    """`train traces`."""
    from localnav_ros.training import collect_traces

    runner = executor(args)
    try:
        manifest = collect_traces(
            args.split, args.episodes, args.seed, args.decider, args.out, episodes_per_home=args.episodes_per_home,
            decider_parameters=parse_decider_params(args.decider_param), max_leg_s=args.max_leg_s,
            check_negatives=args.check_negatives, executor=runner,
        )
    finally:
        runner.close()
    print(f"traces: {args.out}")
    print(
        f"episodes {manifest.episodes_run}  SR {manifest.success_rate:.2f}  decisions kept {manifest.decisions_kept}  "
        f"homes {len(manifest.home_seeds)}  s/episode {manifest.wall_seconds / manifest.episodes_run:.1f}  "
        f"dropped {manifest.dropped}",
    )
    return 0


def run_sft_verb(args: argparse.Namespace, cache_dir: Path) -> int:
    """`train sft`."""
    import dataclasses

    from localnav_ros.training import SftConfig, config_from_yaml, sft_stage

    config = config_from_yaml(SftConfig, args.config)
    if args.max_steps is not None:
        config = dataclasses.replace(config, max_steps=args.max_steps)
    result = sft_stage(config, args.traces, args.out, cache_dir, parse_column_map(args.column_map) or None)
    print(f"adapter: {result.adapter_dir}")
    print(
        f"steps {result.steps}  train_loss {result.train_loss:.4f}  eval_loss {result.eval_loss:.4f}  "
        f"s/step {result.seconds_per_step:.2f}",
    )
    return 0


def run_dagger_verb(args: argparse.Namespace, cache_dir: Path) -> int:
    """`train dagger`."""
    import dataclasses

    from localnav_ros.decider.llama_loading import EMBEDDED_ADAPTER_PATH
    from localnav_ros.training import DaggerConfig, SftConfig, config_from_yaml, run_dagger

    config = config_from_yaml(DaggerConfig, args.config)
    overrides = {"rounds": args.rounds, "episodes": args.episodes, "max_steps": args.max_steps}
    config = dataclasses.replace(config, **{k: v for k, v in overrides.items() if v is not None})
    adapter = EMBEDDED_ADAPTER_PATH if args.adapter == "embedded" else Path(args.adapter)
    runner = executor(args)
    try:
        rounds = run_dagger(config, config_from_yaml(SftConfig, args.sft_config), list(args.traces), adapter, args.out,
                            cache_dir, runner)
    finally:
        runner.close()
    for result in rounds:
        print(f"round {result.round}: student SR {result.student_success_rate:.2f}, {result.records} relabelled "
              f"records, adapter {result.adapter_gguf}")
    return 0


def run_rl_verb(args: argparse.Namespace, cache_dir: Path) -> int:
    """`train rl`."""
    import dataclasses

    from localnav_ros.training import GrpoConfig, RewardConfig, config_from_yaml, outcome_scorer, rl_stage

    config = config_from_yaml(GrpoConfig, args.config)
    if args.steps is not None:
        config = dataclasses.replace(config, steps=args.steps)
    score = outcome_scorer(config_from_yaml(RewardConfig, args.reward))
    runner = executor(args)
    try:
        result = rl_stage(config, load_factory(args.env), score, args.out, cache_dir, runner)
    finally:
        runner.close()
    last = result.stats[-1]
    print(f"adapter: {result.adapter_dir}")
    print(
        f"steps {last.step}  reward {last.mean_reward:.3f}  kl {last.mean_kl:.4f}  tokens {last.mean_tokens:.1f}  "
        f"episodes {result.episodes}",
    )
    return 0


def run_export_verb(args: argparse.Namespace, cache_dir: Path) -> int:
    """`train export`."""
    from localnav_ros.training import ensure_converter, export_stage, resolve_base

    converter = ensure_converter(cache_dir, args.sdist)
    result = export_stage(converter, resolve_base(args.base, cache_dir), list(args.adapter), args.out, args.outtype)
    print(f"model: {result.model_gguf}")
    if result.adapter_gguf:
        print(f"adapter: {result.adapter_gguf}")
    return 0


def run_import_verb(args: argparse.Namespace, cache_dir: Path) -> int:
    """`train import-adapter`."""
    from localnav_ros.decider.llama_loading import EMBEDDED_ADAPTER_PATH
    from localnav_ros.training import import_lora_gguf, resolve_base

    adapter = EMBEDDED_ADAPTER_PATH if args.adapter == "embedded" else Path(args.adapter)
    print(f"adapter: {import_lora_gguf(adapter, resolve_base(args.base, cache_dir), args.out)}")
    return 0


def run_quantize_verb(args: argparse.Namespace, cache_dir: Path) -> int:
    """`train quantize`."""
    from localnav_ros.training import (
        QuantizeConfig,
        chat_prompts,
        config_from_yaml,
        quant_table,
        quantize_stage,
        resolve_base,
    )

    config = config_from_yaml(QuantizeConfig, args.config)
    prompts = chat_prompts(args.traces, resolve_base(args.tokenizer, cache_dir), args.validation_fraction, args.seed)
    reports = quantize_stage(args.model, prompts, args.out, config)
    print(quant_table(reports), end="")
    print(json.dumps({r.name: {"kl": r.kl_mean, "gen_tok_s": r.gen_tok_s} for r in reports}))
    return 0


def run_sru_verb(args: argparse.Namespace, cache_dir: Path) -> int:
    """`train sru` (the shipped weights' recipe takes 15-30 min on one CPU core; --quick about a minute)."""
    from localnav_ros.planner.model import DEFAULT_WEIGHTS
    from localnav_ros.training.sru.train import QUICK, TrainConfig, train_to_checkpoint

    out = args.out or DEFAULT_WEIGHTS
    if args.quick and out.resolve() == DEFAULT_WEIGHTS.resolve():
        raise TrainingError("--quick needs --out elsewhere than the shipped weights")
    config = TrainConfig() if args.seed is None else TrainConfig(seed=args.seed)
    config = replace(config, **(QUICK if args.quick else {}))
    t0 = time.monotonic()
    result = train_to_checkpoint(config, out)
    print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB): {result.steps} gradient steps on "
          f"{result.frames} frames, rollout success per round {[round(s, 2) for s in result.round_success]}, "
          f"{time.monotonic() - t0:.0f} s")
    return 0


def run_sru_export_verb(args: argparse.Namespace, cache_dir: Path) -> int:
    """`train sru-export`."""
    from localnav_ros.planner.model import DEFAULT_WEIGHTS
    from localnav_ros.training.sru.export import CHECK_STEPS, export_onnx

    if args.out.suffix != ".onnx":
        raise TrainingError(f"--out {args.out} must end in .onnx: the planner picks onnxruntime by the suffix")
    weights = args.weights or DEFAULT_WEIGHTS
    for name in ("onnxscript", "onnx_ir"):  # the exporter logs each of its graph passes at INFO
        logging.getLogger(name).setLevel(logging.WARNING)
    result = export_onnx(weights, args.out)
    print(f"wrote {result.path} ({result.megabytes:.2f} MB) from {weights}: onnxruntime and torch differ by at most "
          f"{result.max_abs_difference:.1e} over {CHECK_STEPS} steps")
    return 0


VERBS = {
    "traces": run_traces,
    "sft": run_sft_verb,
    "dagger": run_dagger_verb,
    "rl": run_rl_verb,
    "export": run_export_verb,
    "import-adapter": run_import_verb,
    "quantize": run_quantize_verb,
    "sru": run_sru_verb,
    "sru-export": run_sru_export_verb,
}


def main(argv: list[str]) -> int:
    """`localnav train ARGV...` on its own, for scripts/train_*.py."""
    parser = argparse.ArgumentParser(prog="localnav")
    add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["train", *argv])
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    return run(args)
