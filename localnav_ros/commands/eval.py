"""`localnav eval objectnav|ablation`: held-out closed-loop evaluation.

ObjectNav runs the whole graph on the test split (homes never used for training) and writes the
same summary.json and outputs.mcap as `localnav run`. Ablation evaluates every configuration of
an ablation file (config/training/ablation.yaml) on the same episodes and prints the paper's
ablation and profile tables (localnav_ros/training/ablation.py). The PointGoal evaluation of the
SRU planner is `scripts/bench_planner.py`.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from localnav_ros.closedloop.runner import RunConfig
from localnav_ros.closedloop.scenarios import episode_tasks
from localnav_ros.commands.run import add_run_arguments, decider_overrides, print_summary, run_config, run_tasks

ABLATION_FILE = Path(__file__).resolve().parents[2] / "config" / "training" / "ablation.yaml"


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("eval", help="evaluate on held-out homes")
    tasks = parser.add_subparsers(dest="task", required=True)
    objectnav = tasks.add_parser("objectnav", help="ObjectNav episodes of the test split through the whole graph")
    add_run_arguments(objectnav)
    objectnav.add_argument("--episodes", type=int, default=100)
    objectnav.add_argument("--split", choices=("train", "val", "test"), default="test")
    objectnav.set_defaults(run=run_objectnav)
    ablation = tasks.add_parser("ablation", help="the paper's ablation and profile tables over configurations")
    ablation.add_argument("config", type=Path, nargs="?", default=ABLATION_FILE, help="ablation YAML (rows)")
    ablation.add_argument("--out", type=Path, default=Path("out/ablation"), help="results, one folder per row")
    ablation.add_argument("--rows", nargs="+", metavar="NAME", help="evaluate only these rows (default: all)")
    ablation.add_argument("--shard", default="0/1", metavar="K/N", help="evaluate episodes K, K+N, ... of each row")
    ablation.add_argument("--episodes", type=int, help="override the file's episode count")
    ablation.add_argument("--table-only", action="store_true", help="evaluate nothing; render what is on disk")
    ablation.add_argument("--format", choices=("markdown", "tsv"), default="markdown")
    ablation.set_defaults(run=run_ablation)


def run_objectnav(args: argparse.Namespace) -> int:
    tasks = episode_tasks(args.split, args.episodes, args.seed)
    content = run_tasks(tasks, run_config(args, args.platform or "handheld"), args.out, args.rerun)
    print_summary(content, args.out)
    return 0


def run_ablation(args: argparse.Namespace) -> int:
    from localnav_ros.training import (
        TrainingError,
        ablation_tables,
        load_ablation,
        missing_artifacts,
        parse_shard,
        shard_dir,
    )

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
        tasks = episode_tasks(config.split, config.episodes, config.seed)[shard[0]::shard[1]]
        for row in config.rows:
            out = shard_dir(args.out, row, shard)
            if (args.rows and row.name not in args.rows) or (out / "summary.json").is_file():
                continue
            missing = missing_artifacts(row)
            if missing:
                print(f"row {row.name}: skipped, {missing} not there yet (config/training/README.md makes them)")
                continue
            print(f"row {row.name}: {len(tasks)} episodes into {out}")
            row_config = RunConfig(
                mode=config.mode, decider=decider_overrides(row.backend, row.model_path, row.lora_path),
                navigator={"max_queries": config.max_queries}, max_leg_s=config.max_leg_s, seed=config.seed,
            )
            run_tasks(tasks, row_config, out)
    try:
        tables, left_out = ablation_tables(config, args.out, args.format)
    except TrainingError as exc:
        print(f"localnav eval ablation: {exc}", file=sys.stderr)
        return 1
    for line in left_out:
        print(f"not in the table: {line}")
    if tables:
        (args.out / f"ablation.{'md' if args.format == 'markdown' else 'tsv'}").write_text(tables)
        print(tables, end="")
    return 0
