"""`localnav run`: the whole graph closed-loop in the simulator, for a scenario or an episode set."""

from __future__ import annotations

import argparse
from pathlib import Path

from localnav_ros.commands.options import add_rerun_connect_argument, add_run_arguments, positive_int, run_config
from localnav_ros.harness.runner import run_tasks, summary_table
from localnav_ros.harness.scenarios import episode_tasks, scenario


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("run", help="run the graph closed-loop in the simulator")
    add_run_arguments(parser)
    parser.add_argument("--rerun", type=Path, help="also write a rerun recording (.rrd) of the run")
    add_rerun_connect_argument(parser)
    parser.add_argument("scenario", nargs="?", help="a scenario of config/scenarios.yaml (else an episode set)")
    parser.add_argument("--episodes", type=positive_int, default=10, help="episodes of the set (no scenario given)")
    parser.add_argument("--split", choices=("train", "val", "test"), default="val")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if args.scenario:
        chosen = scenario(args.scenario)
        tasks = [chosen.build(args.seed)]
        platform = args.platform or chosen.platform
    else:
        tasks = episode_tasks(args.split, args.episodes, args.seed)
        platform = args.platform or "handheld"
    content = run_tasks(tasks, run_config(args, platform), args.out, args.rerun, args.rerun_connect)
    print(summary_table(content, [args.out / "summary.json", args.out / "outputs.mcap"]))
    return 0
