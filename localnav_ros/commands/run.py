"""`localnav run`: the whole graph closed-loop in the simulator, for a scenario or an episode set."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from tqdm import tqdm

from localnav_ros.bags import BagWriter, Recorder
from localnav_ros.closedloop.runner import OUTPUT_TOPICS, RunConfig, TaskRun
from localnav_ros.closedloop.scenarios import episode_tasks, scenario
from localnav_ros.decider.config import EMBEDDED_ADAPTER
from localnav_ros.sim.metrics import summary

GAP_NS = 1_000_000_000
"""Sim time between tasks in one output bag, so log times keep increasing."""
LORA_HELP = ("LoRA adapter GGUF on top of the model; 'embedded' (default): the SFT adapter shipped for the "
             "embedded model, none on another --model; '' for none (the untrained model)")


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("run", help="run the graph closed-loop in the simulator")
    add_run_arguments(parser)
    parser.add_argument("scenario", nargs="?", help="a scenario of config/scenarios.yaml (else an episode set)")
    parser.add_argument("--episodes", type=int, default=10, help="episodes of the set (no scenario given)")
    parser.add_argument("--split", choices=("train", "val", "test"), default="val")
    parser.set_defaults(run=run)


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    """Options shared by run and eval."""
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--mode", choices=("privileged", "lowlevel"), default="privileged")
    parser.add_argument("--platform", choices=("handheld", "quadruped"), help="default: the scenario's, else handheld")
    parser.add_argument("--decider", choices=("llama_cpp", "openai", "replay", "teacher"), default="llama_cpp")
    parser.add_argument("--model", default="", help="GGUF for llama_cpp (default: the embedded SmolLM2-135M-Instruct)")
    parser.add_argument("--lora", default=EMBEDDED_ADAPTER, help=LORA_HELP)
    parser.add_argument("--max-leg-s", type=float, default=400.0, help="sim seconds one goal may take")
    parser.add_argument("--max-queries", type=int, default=25, help="VLM queries one goal may take (navigator)")
    parser.add_argument("--out", type=Path, default=Path("out/run"), help="folder for summary.json and outputs.mcap")
    parser.add_argument("--rerun", type=Path, help="also write a rerun recording (.rrd) of the run")


def decider_overrides(decider: str, model: str = "", lora: str = EMBEDDED_ADAPTER) -> dict:
    """vlm_decider parameter overrides: the backend, and for llama_cpp a model and adapter GGUF ("" none)."""
    overrides: dict = {"backend": decider, "llama_cpp.lora_path": lora}
    if model:
        overrides["llama_cpp.model_path"] = model
    return overrides


def run_config(args: argparse.Namespace, platform: str) -> RunConfig:
    """The RunConfig that run and eval's options describe."""
    return RunConfig(platform=platform, mode=args.mode, decider=decider_overrides(args.decider, args.model, args.lora),
                     navigator={"max_queries": args.max_queries}, max_leg_s=args.max_leg_s, seed=args.seed)


def run_tasks(tasks: list, config: RunConfig, out: Path, rerun_path: Path | None = None) -> dict:
    """Run every (home, task) pair, recording outputs into out; returns the summary.json content."""
    out.mkdir(parents=True, exist_ok=True)
    bag_path = out / "outputs.mcap"
    if bag_path.exists():
        bag_path.unlink()
    results = []
    rerun = None
    start_ns = 0
    total = sum(len(task.legs) for _, task in tasks)
    with BagWriter(bag_path) as writer, tqdm(total=total, desc="goals", unit="goal") as bar:
        for home, task in tasks:
            def taps(runtime):
                nonlocal rerun
                Recorder(runtime, writer, OUTPUT_TOPICS)
                if rerun_path is not None:
                    from localnav_ros.viz import attach_rerun

                    rerun = attach_rerun(runtime, rerun_path)

            run = TaskRun(home, task, config, taps=taps, start_ns=start_ns)
            task_results = run.run(on_progress=bar.update)
            results += task_results
            successes = sum(r.success for r in results)
            bar.set_postfix(sr=f"{successes / len(results):.2f}")
            start_ns = run.runtime.now_ns + GAP_NS
    if rerun is not None:
        rerun.close()
    content = summary(results)
    (out / "summary.json").write_text(json.dumps(content, indent=2) + "\n")
    return content


def print_summary(content: dict, out: Path) -> None:
    print(f"{'episode':<34} {'goal':<34} {'ok':>3} {'spl':>5} {'queries':>7} {'repeats':>7} {'tokens':>7} {'decide_s':>8}")
    for entry in content["episodes"]:
        print(f"{entry['episode_id']:<34} {entry['goal'][:34]:<34} {'yes' if entry['success'] else 'no':>3} "
              f"{entry['spl']:5.2f} {entry['queries']:7d} {entry['repeats']:7d} {entry['tokens_per_query']:7.1f} "
              f"{entry['decision_seconds']:8.2f}")
    agg = content["aggregate"]
    print(f"SR {agg['success']:.2f}  SPL {agg['spl']:.2f}  queries {agg['queries']:.1f}  repeats {agg['repeats']:.2f}  "
          f"tokens/query {agg['tokens_per_query']:.1f} ({agg['generated_tokens_per_query']:.1f} generated)  "
          f"decision {agg['decision_seconds']:.2f} s  "
          f"over {int(agg['episodes'])} goals; wrote {out / 'summary.json'} and {out / 'outputs.mcap'}")


def run(args: argparse.Namespace) -> int:
    if args.scenario:
        chosen = scenario(args.scenario)
        tasks = [chosen.build(args.seed)]
        platform = args.platform or chosen.platform
    else:
        tasks = episode_tasks(args.split, args.episodes, args.seed)
        platform = args.platform or "handheld"
    content = run_tasks(tasks, run_config(args, platform), args.out, args.rerun)
    print_summary(content, args.out)
    return 0
