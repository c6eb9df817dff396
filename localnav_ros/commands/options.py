"""Options that several subcommands share (run and eval; train and eval), defined once.

Not a subcommand: it only adds arguments and reads them back.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import yaml

from localnav_ros.decider.config import EMBEDDED_ADAPTER
from localnav_ros.harness.executors import Executor, cores, make_executor
from localnav_ros.harness.runner import RunConfig, decider_overrides
from localnav_ros.paths import CONFIG_DIR
from localnav_ros.training.errors import TrainingError

LORA_HELP = ("LoRA adapter GGUF on top of the model; 'embedded' (default): the SFT adapter shipped for the "
             "embedded model, none on another --model; '' for none (the untrained model)")


def positive_int(text: str) -> int:
    """An argparse type: an integer of at least 1 (argparse turns the error into a usage line)."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} is not a positive integer")
    return value


def positive_float(text: str) -> float:
    """An argparse type: a finite number above 0."""
    value = float(text)
    if not 0.0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"{text} is not a positive finite number")
    return value


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    """Options shared by run and eval."""
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--mode", choices=("privileged", "lowlevel"), default="privileged")
    parser.add_argument("--platform", choices=("handheld", "quadruped"), help="default: the scenario's, else handheld")
    parser.add_argument("--decider", choices=("llama_cpp", "openai", "replay", "teacher"), default="llama_cpp")
    parser.add_argument("--model", default="", help="GGUF for llama_cpp (default: the embedded SmolLM2-135M-Instruct)")
    parser.add_argument("--lora", default=EMBEDDED_ADAPTER, help=LORA_HELP)
    parser.add_argument("--max-leg-s", type=positive_float, default=400.0, help="sim seconds one goal may take")
    parser.add_argument("--max-queries", type=positive_int, default=25, help="VLM queries one goal may take (navigator)")
    parser.add_argument("--out", type=Path, default=Path("out/run"), help="folder for summary.json and outputs.mcap")
    parser.add_argument("--params", type=Path, action="append", default=[], metavar="FILE",
                        help="a further ROS parameter file, over config/sim.yaml (e.g. config/prompt_cache_friendly.yaml); "
                             "repeat")


def add_executor_arguments(parser: argparse.ArgumentParser, default_workers: int | None = None, what: str = "episodes") -> None:
    """Where independent work runs: --workers N processes here (default: every core), or --ray on a cluster."""
    workers = default_workers or cores()
    parser.add_argument("--workers", type=positive_int, default=workers,
                        help=f"{what} run in this many processes (default: {workers}); "
                             "the results are those of --workers 1, one by one")
    parser.add_argument("--ray", metavar="ADDRESS",
                        help=f"send the {what} to the Ray cluster at ADDRESS (HOST:PORT), or 'local' for a Ray "
                             "instance on this machine (needs the [cluster] extra; --workers is then ignored)")


def executor(args: argparse.Namespace) -> Executor:
    """The executor that --workers and --ray describe."""
    return make_executor(args.workers, args.ray)


def viewer_address(text: str) -> str:
    """An argparse type: a rerun viewer's address as its gRPC URL (rerun loads only when it is given)."""
    from localnav_ros.viz import VizError, viewer_url

    try:
        return viewer_url(text)
    except VizError as error:
        raise argparse.ArgumentTypeError(str(error)) from error


def add_rerun_connect_argument(parser: argparse.ArgumentParser) -> None:
    """--rerun-connect, shared by run and replay (the commands that pass it on to attach_rerun)."""
    parser.add_argument(
        "--rerun-connect", type=viewer_address, metavar="ADDRESS",
        help="also stream the rerun recording live to the viewer at ADDRESS: HOST[:PORT] (port 9876 by default) or "
             "rerun+http://HOST:PORT/proxy; start `rerun` on that machine (the operator's laptop) first",
    )


def run_config(args: argparse.Namespace, platform: str) -> RunConfig:
    """The RunConfig that run and eval's options describe."""
    return RunConfig(platform=platform, mode=args.mode, decider=decider_overrides(args.decider, args.model, args.lora),
                     navigator={"max_queries": args.max_queries}, max_leg_s=args.max_leg_s, seed=args.seed,
                     parameter_files=(CONFIG_DIR / "sim.yaml", *args.params))


def parse_decider_params(pairs: list[str]) -> dict[str, Any]:
    """['a.b=1', 'c=x'] -> {'a.b': 1, 'c': 'x'}, values read as YAML so numbers stay numbers.

    Raises:
        TrainingError: for a pair without '='.
    """
    bad = [p for p in pairs if "=" not in p]
    if bad:
        raise TrainingError(f"--decider-param {bad} lack '='; write KEY=VALUE, e.g. openai.model=gpt-4o-mini")
    return {key.strip(): yaml.safe_load(value) for key, value in (p.split("=", 1) for p in pairs)}
