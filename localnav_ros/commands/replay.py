"""`localnav replay BAG`: a recorded bag through the node graph in-process, on the bag's clock.

With `--expected` the outputs are digested and compared with the bag's stored expected file
(`BAG/expected/<decider>.json`); `--update-expected` rewrites that file on purpose and prints what
changed. A plain replay writes only into `--out`. The expected file records the nodes and
parameter files it was made with, and both options replay with them unless `--nodes`/`--config`
say otherwise, so regenerating is one command per bag and decider.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from localnav_ros.commands.options import add_rerun_connect_argument
from localnav_ros.decider import DeciderError
from localnav_ros.harness.regression import ExpectedError, expected_dir, extract_outputs, load_expected
from localnav_ros.harness.replay import (
    TRACE_NAME,
    ReplayPass,
    check_expected,
    replay_build,
    replay_pass,
    replay_setup,
    write_teacher_trace,
)
from nodes.registry import REPLAY_NODES


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("replay", help="replay a bag through the graph")
    parser.add_argument("bag", type=Path)
    parser.add_argument("--config", type=Path, action="append", default=[],
                        help="extra parameter YAML on top of config/replay.yaml (e.g. config/zed_v4_preset.yaml)")
    parser.add_argument("--nodes", help=f"comma-separated nodes to run (default: {','.join(REPLAY_NODES)})")
    parser.add_argument("--decider", choices=("llama_cpp", "openai", "replay", "teacher"),
                        help="decider backend (default: the config's)")
    parser.add_argument("--trace", type=Path, help=f"answers for --decider replay (default: BAG/expected/{TRACE_NAME})")
    parser.add_argument("--out", type=Path, default=Path("out/replay"), help="folder for summary.json and outputs.mcap")
    parser.add_argument("--rerun", type=Path, help="also write a rerun recording (.rrd)")
    add_rerun_connect_argument(parser)
    parser.add_argument("--tail-s", type=float, default=2.0, help="sim seconds to run on after the last message")
    check = parser.add_mutually_exclusive_group()
    check.add_argument("--expected", nargs="?", const="", metavar="FILE",
                       help="compare with BAG/expected/<decider>.json (or FILE); exit 1 listing the differences")
    check.add_argument("--update-expected", action="store_true",
                       help="rewrite BAG/expected/<decider>.json (for --decider replay first the teacher's "
                            f"answers in {TRACE_NAME}) and print what changed")
    parser.set_defaults(run=run)


def _print_pass(result: ReplayPass, nodes: list[str], out: Path) -> None:
    summary = result.summary
    print(f"replayed {summary['published_from_bag']} messages ({summary['duration_s']:.1f} s) through {', '.join(nodes)}")
    for topic, count in summary["graph_published"].items():
        print(f"  {topic:<34} {count:>6}")
    if summary["stopped_early"]:
        print(f"stopped early: {summary['stopped_early']}")
    print(f"callback errors: {result.callback_errors}; wrote {out / 'summary.json'} and {result.outputs}")


def run(args: argparse.Namespace) -> int:
    checking = args.expected is not None or args.update_expected
    if checking and args.decider is None:
        print("--expected and --update-expected need --decider (e.g. replay or llama_cpp): it names the file",
              file=sys.stderr)
        return 2
    target = None
    if checking:
        target = Path(args.expected) if args.expected else expected_dir(args.bag) / f"{args.decider}.json"
    try:
        stored = load_expected(target) if target is not None and (not args.update_expected or target.is_file()) else None
    except ExpectedError as error:
        print(error, file=sys.stderr)
        return 2
    nodes = [n.strip() for n in args.nodes.split(",") if n.strip()] if args.nodes else []
    setup = replay_setup(args.decider or "", nodes, args.config, stored)
    if stored is not None:
        print(f"replaying with nodes {','.join(setup['nodes'])} and config {setup['config'] or 'none'} ({target})")
    decider: dict[str, Any] = {"backend": args.decider} if args.decider else {}
    trace = args.trace or expected_dir(args.bag) / TRACE_NAME
    # An update writes the teacher's answers and the expected file together or not at all.
    new_trace = trace.with_name(f".{trace.stem}.partial{trace.suffix}") if args.update_expected else trace
    try:
        if args.decider == "replay":
            if args.update_expected:
                answers = write_teacher_trace(args.bag, args.out, setup, new_trace, args.tail_s)
                print(f"wrote {answers} teacher answers for {trace}")
            decider["replay.trace_path"] = str(new_trace)
        result = replay_pass(args.bag, args.out, setup, decider, args.rerun, args.tail_s, args.rerun_connect)
        _print_pass(result, setup["nodes"], args.out)
        if target is None:
            return 1 if result.summary["stopped_early"] else 0
        code, lines = check_expected(target, stored, setup, extract_outputs(result.outputs, result.start_ns),
                                     args.update_expected, replay_build(setup), result.problems())
        for line in lines:
            print(line)
        if args.update_expected and code == 0 and new_trace.exists():
            new_trace.replace(trace)
        return code or (1 if result.summary["stopped_early"] else 0)
    except DeciderError as error:  # the decider cannot start (no trace, no model): say why, no traceback
        print(f"decider: {error}", file=sys.stderr)
        return 2
    finally:
        if new_trace != trace:
            new_trace.unlink(missing_ok=True)
