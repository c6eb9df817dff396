"""`localnav eval objectnav|ablation|decisions|compare`: held-out evaluation.

ObjectNav runs the whole graph on the test split (homes never used for training) and writes the
same summary.json as `localnav run`, plus episodes.jsonl, one line per episode as it finishes,
which `--resume` goes on from (localnav_ros/harness/evaluation.py); episodes run in --workers
processes or on a Ray cluster (--ray). Ablation evaluates every configuration of an ablation
file (config/training/ablation.yaml) on the same episodes the same way and prints the paper's
ablation and profile tables (localnav_ros/training/ablation.py). Decisions answers held-out trace
records offline and scores the actions against the teacher's (localnav_ros/training/agreement.py):
seconds a decision instead of minutes an episode. Compare pairs two ObjectNav runs on the same
episodes and prints each difference with its bootstrap interval (localnav_ros/sim/paired.py).
The PointGoal evaluation of the SRU planner is
`scripts/bench_planner.py`.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

from localnav_ros.commands.options import (
    LORA_HELP,
    add_executor_arguments,
    add_run_arguments,
    executor,
    parse_decider_params,
    positive_int,
    run_config,
)
from localnav_ros.decider.config import EMBEDDED_ADAPTER
from localnav_ros.harness.evaluation import EPISODES_FILE, episode_jobs, evaluate
from localnav_ros.harness.runner import decider_config, decider_overrides, summary_table
from localnav_ros.harness.scenarios import episode_tasks
from localnav_ros.paths import CONFIG_DIR

ABLATION_FILE = CONFIG_DIR / "training" / "ablation.yaml"
COMPARED = ("success", "spl", "false_stop", "queries", "checks", "generated_tokens_per_query", "runtime_s")


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("eval", help="evaluate on held-out homes")
    tasks = parser.add_subparsers(dest="task", required=True)
    objectnav = tasks.add_parser("objectnav", help="ObjectNav episodes of the test split through the whole graph")
    add_run_arguments(objectnav)
    add_executor_arguments(objectnav)
    objectnav.add_argument("--episodes", type=positive_int, default=100)
    objectnav.add_argument("--split", choices=("train", "val", "test"), default="test")
    objectnav.add_argument("--episodes-per-home", type=positive_int, default=10,
                           help="episodes drawn in each home (1: as many homes as episodes)")
    objectnav.add_argument("--resume", action="store_true",
                           help="go on with the episodes.jsonl in --out: run only the episodes not in it yet")
    objectnav.add_argument("--record", action="store_true",
                           help="also record each episode's graph outputs into --out/outputs/<episode>.mcap")
    objectnav.set_defaults(run=run_objectnav)
    ablation = tasks.add_parser("ablation", help="the paper's ablation and profile tables over configurations")
    ablation.add_argument("config", type=Path, nargs="?", default=ABLATION_FILE, help="ablation YAML (rows)")
    ablation.add_argument("--out", type=Path, default=Path("out/ablation"), help="results, one folder per row")
    ablation.add_argument("--rows", nargs="+", metavar="NAME", help="evaluate only these rows (default: all)")
    ablation.add_argument("--shard", default="0/1", metavar="K/N", help="evaluate episodes K, K+N, ... of each row")
    ablation.add_argument("--episodes", type=positive_int, help="override the file's episode count")
    ablation.add_argument("--table-only", action="store_true", help="evaluate nothing; render what is on disk")
    ablation.add_argument("--format", choices=("markdown", "tsv"), default="markdown")
    add_executor_arguments(ablation)
    ablation.set_defaults(run=run_ablation)
    decisions = tasks.add_parser("decisions", help="a decider's actions against the teacher's on held-out trace records")
    decisions.add_argument("--traces", type=Path, required=True, help="a trace folder of held-out homes (train traces --split val)")
    decisions.add_argument("--decider", choices=("llama_cpp", "openai", "replay", "teacher"), default="llama_cpp")
    decisions.add_argument("--model", default="", help="GGUF for llama_cpp (default: the embedded SmolLM2-135M-Instruct)")
    decisions.add_argument("--lora", default=EMBEDDED_ADAPTER, help=LORA_HELP)
    decisions.add_argument("--decider-param", action="append", default=[], metavar="KEY=VALUE",
                           help="a further vlm_decider parameter (YAML value); repeat")
    decisions.add_argument("--params", type=Path, default=CONFIG_DIR / "sim.yaml",
                           help="parameter file whose vlm_decider section applies (default: the closed loop's)")
    decisions.add_argument("--records", choices=("all", "decisions", "checks"), default="all",
                           help="score every record, only the decisions, or only the target checks")
    decisions.add_argument("--limit", type=int, help="score N records spread evenly over the folder's episodes")
    decisions.add_argument("--out", type=Path, help="also write the report as JSON")
    decisions.set_defaults(run=run_decisions)
    compare = tasks.add_parser("compare", help="two objectnav runs on the same episodes: B - A, paired, with intervals")
    compare.add_argument("a", type=Path, help="the first run's --out folder (its summary.json)")
    compare.add_argument("b", type=Path, help="the second run's --out folder")
    compare.add_argument("--fields", nargs="+", default=list(COMPARED), help="per-episode fields to compare")
    compare.add_argument("--out", type=Path, help="also write the differences as JSON")
    compare.set_defaults(run=run_compare)


def run_objectnav(args: argparse.Namespace) -> int:
    from localnav_ros.sim.errors import SimError

    tasks = episode_tasks(args.split, args.episodes, args.seed, args.episodes_per_home)
    jobs = episode_jobs(tasks, run_config(args, args.platform or "handheld"), args.out / "outputs" if args.record else None)
    try:
        runner = executor(args)
        try:
            content = evaluate(jobs, args.out, runner, resume=args.resume)
        finally:
            runner.close()
    except SimError as exc:
        print(f"localnav eval objectnav: {exc}", file=sys.stderr)
        return 1
    print(summary_table(content, [args.out / "summary.json", args.out / EPISODES_FILE]))
    return 0


def run_ablation(args: argparse.Namespace) -> int:
    from localnav_ros.training import (
        TrainingError,
        ablation_plot,
        ablation_tables,
        complete_rows,
        load_ablation,
        parse_shard,
    )
    from localnav_ros.training.ablation import evaluate_rows

    try:
        config = load_ablation(args.config)
        if args.episodes is not None:
            config = dataclasses.replace(config, episodes=args.episodes)
        shard = parse_shard(args.shard)
        unknown = sorted(set(args.rows or ()) - {row.name for row in config.rows})
        if unknown:
            raise TrainingError(f"no rows {unknown} in {args.config}")
    except TrainingError as exc:
        print(f"localnav eval ablation: {exc}", file=sys.stderr)
        return 2
    if not args.table_only:
        runner = executor(args)
        try:
            for line in evaluate_rows(config, args.out, tuple(args.rows or ()), shard, runner):
                print(line)
        finally:
            runner.close()
    try:
        results, left_out = complete_rows(config, args.out)
    except TrainingError as exc:
        print(f"localnav eval ablation: {exc}", file=sys.stderr)
        return 1
    for line in left_out:
        print(f"not in the table: {line}")
    if results:
        tables = ablation_tables(results, args.format)
        (args.out / f"ablation.{'md' if args.format == 'markdown' else 'tsv'}").write_text(tables)
        (args.out / "ablation.svg").write_text(ablation_plot(results))
        print(tables, end="")
        print(f"plot: {args.out / 'ablation.svg'}")
    return 0


def run_decisions(args: argparse.Namespace) -> int:
    from localnav_ros.decider import DeciderError, make_backend
    from localnav_ros.runtime.errors import RuntimeGraphError
    from localnav_ros.training import TrainingError, load_traces
    from localnav_ros.training.agreement import agreement_table, decision_agreement

    try:
        overrides = {**decider_overrides(args.decider, args.model, args.lora), **parse_decider_params(args.decider_param)}
        config, base_seed = decider_config(args.params, overrides)
        backend = make_backend(config)
        rows = load_traces(args.traces)
        if args.records != "all":
            rows = rows.filter(lambda row: row["check"] == (args.records == "checks"))
        if args.limit is not None and args.limit < len(rows):
            rows = rows.select(sorted({i * len(rows) // args.limit for i in range(args.limit)}))
        report = decision_agreement(rows, backend, base_seed)
    except (DeciderError, RuntimeGraphError, TrainingError) as exc:
        print(f"localnav eval decisions: {exc}", file=sys.stderr)
        return 1
    print(agreement_table(report), end="")
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(dataclasses.asdict(report), indent=2) + "\n")
    return 0


def run_compare(args: argparse.Namespace) -> int:
    from localnav_ros.sim.errors import SimError
    from localnav_ros.sim.paired import paired_difference

    try:
        runs = [json.loads((folder / "summary.json").read_text())["episodes"] for folder in (args.a, args.b)]
        rows = [paired_difference(*runs, field) for field in args.fields]
    except (OSError, ValueError, KeyError, SimError) as exc:
        print(f"localnav eval compare: {exc}", file=sys.stderr)
        return 1
    print(f"{'field':<28} {'A':>9} {'B':>9} {'B - A':>9}  95% interval        discordant (A only / B only, McNemar p)")
    for row in rows:
        discordant = f"{row.only_a} / {row.only_b}, p={row.mcnemar_p:.3f}" if row.only_a is not None else ""
        print(f"{row.field:<28} {row.mean_a:9.3f} {row.mean_b:9.3f} {row.difference:+9.3f}  "
              f"[{row.low:+.3f}, {row.high:+.3f}]   {discordant}")
    print(f"{rows[0].episodes} episodes in both; A = {args.a}, B = {args.b}")
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps([dataclasses.asdict(r) for r in rows], indent=2) + "\n")
    return 0
