"""`localnav record SCENARIO --out BAG`: a scripted simulator run to a rosbag2 MCAP bag."""

from __future__ import annotations

import argparse
from pathlib import Path

from localnav_ros.bags import summarize
from localnav_ros.harness.recording import RecordingConfig, record_scenario
from localnav_ros.harness.scenarios import scenario


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("record", help="record a scripted simulator run to a bag")
    parser.add_argument("scenario", help="a scenario of config/scenarios.yaml")
    parser.add_argument("--out", type=Path, required=True, help="bag folder to create")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--min-duration-s", type=float, default=60.0)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    count = record_scenario(scenario(args.scenario), args.out, args.seed, RecordingConfig(min_duration_s=args.min_duration_s))
    info = summarize(args.out)
    print(f"wrote {count} messages, {info.duration_s:.1f} s, {info.size_bytes / 1e6:.1f} MB to {args.out}")
    return 0
