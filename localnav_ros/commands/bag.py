"""`localnav bag info BAG`: topics, types, counts, duration and size of any rosbag2 bag."""

from __future__ import annotations

import argparse
import sys

from localnav_ros.bags import BagError, summarize


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("bag", help="inspect rosbag2 bags")
    verbs = parser.add_subparsers(dest="verb", required=True)
    info = verbs.add_parser("info", help="topics, types, counts, duration, size")
    info.add_argument("bag", help="bag folder or storage file (.mcap, .db3)")
    info.set_defaults(run=run_info)


def run_info(args: argparse.Namespace) -> int:
    try:
        summary = summarize(args.bag)
    except BagError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    width = max([len(t.name) for t in summary.topics] + [5])
    print(f"bag:       {summary.path}")
    print(f"files:     {', '.join(f.name for f in summary.files)}")
    print(f"size:      {summary.size_bytes / 1e6:.3f} MB")
    print(f"duration:  {summary.duration_s:.3f} s")
    print(f"start:     {summary.start_ns} ns")
    print(f"messages:  {summary.message_count}")
    print(f"topics:    {len(summary.topics)}")
    for topic in summary.topics:
        print(f"  {topic.name:<{width}}  {topic.typename:<45} {topic.message_count:>8}")
    return 0
