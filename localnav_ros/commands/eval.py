"""`localnav eval objectnav --episodes N --seed S ... --out DIR`: held-out closed-loop evaluation.

ObjectNav runs the whole graph on the test split (homes never used for training) and writes the
same summary.json and outputs.mcap as `localnav run`. The PointGoal evaluation of the SRU planner
is `scripts/bench_planner.py`.
"""

from __future__ import annotations

import argparse

from localnav_ros.closedloop.scenarios import episode_tasks
from localnav_ros.commands.run import add_run_arguments, print_summary, run_tasks


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("eval", help="evaluate on held-out homes")
    tasks = parser.add_subparsers(dest="task", required=True)
    objectnav = tasks.add_parser("objectnav", help="ObjectNav episodes of the test split through the whole graph")
    add_run_arguments(objectnav)
    objectnav.add_argument("--episodes", type=int, default=100)
    objectnav.add_argument("--split", choices=("train", "val", "test"), default="test")
    objectnav.set_defaults(run=run_objectnav)


def run_objectnav(args: argparse.Namespace) -> int:
    content = run_tasks(episode_tasks(args.split, args.episodes, args.seed), args, args.platform or "handheld")
    print_summary(content, args.out)
    return 0
