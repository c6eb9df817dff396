"""`localnav replay BAG`: a recorded bag through the node graph in-process, on the bag's clock.

With `--expected` the outputs are digested and compared with the bag's stored expected file
(`BAG/expected/<decider>.json`); `--update-expected` rewrites that file on purpose and prints what
changed. A plain replay writes only into `--out`. The expected file records the nodes and
parameter files it was made with, and both options replay with them unless `--nodes`/`--config`
say otherwise, so regenerating is one command per bag and decider.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from localnav_ros.bags import BagWriter, Recorder, read_bag, replay
from localnav_ros.closedloop.expected import (
    ExpectedError,
    ExpectedFile,
    Outputs,
    Setup,
    expected_dir,
    extract_outputs,
    load_expected,
    write_expected,
)
from localnav_ros.closedloop.expected_compare import compare
from localnav_ros.closedloop.graph import REPLAY_NODES, build_nodes
from localnav_ros.closedloop.runner import CONFIG_DIR, OUTPUT_TOPICS
from localnav_ros.decider import DeciderError
from localnav_ros.decider.replay_backend import read_bag_decisions, write_trace
from localnav_ros.runtime import InProcessRuntime

PROJECT_ROOT = CONFIG_DIR.parent
TRACE_NAME = "decisions.jsonl"
"""The teacher's answers (by request id) that the replay decider gives, in BAG/expected/."""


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
    parser.add_argument("--tail-s", type=float, default=2.0, help="sim seconds to run on after the last message")
    check = parser.add_mutually_exclusive_group()
    check.add_argument("--expected", nargs="?", const="", metavar="FILE",
                       help="compare with BAG/expected/<decider>.json (or FILE); exit 1 listing the differences")
    check.add_argument("--update-expected", action="store_true",
                       help="rewrite BAG/expected/<decider>.json (for --decider replay first the teacher's "
                            f"answers in {TRACE_NAME}) and print what changed")
    parser.set_defaults(run=run)


@dataclass(frozen=True)
class _Pass:
    """One replay's summary.json content, the input bag's start time and the outputs bag."""

    summary: dict[str, Any]
    start_ns: int
    outputs: Path


def _relative(path: Path) -> str:
    resolved = path.resolve()
    return str(resolved.relative_to(PROJECT_ROOT)) if resolved.is_relative_to(PROJECT_ROOT) else str(resolved)


def _replay_pass(bag: Path, out: Path, setup: Setup, decider: dict[str, Any], rerun_path: Path | None,
                 tail_s: float) -> _Pass:
    """Replay bag through setup's nodes into out/outputs.mcap; decider holds vlm_decider overrides."""
    runtime = InProcessRuntime(parameter_files=[CONFIG_DIR / "replay.yaml", *(PROJECT_ROOT / c for c in setup["config"])])
    out.mkdir(parents=True, exist_ok=True)
    bag_out = out / "outputs.mcap"
    if bag_out.exists():
        bag_out.unlink()
    rerun = None
    with BagWriter(bag_out) as writer:
        Recorder(runtime, writer, OUTPUT_TOPICS)
        if rerun_path is not None:
            from localnav_ros.viz import attach_rerun

            rerun = attach_rerun(runtime, rerun_path)
        nodes = build_nodes(runtime, setup["nodes"], {"vlm_decider": decider} if decider else {})
        result = replay(tqdm(read_bag(bag), desc="replay", unit="msg"), runtime, tail_s=tail_s)
    if rerun is not None:
        rerun.close()
    stats = runtime.stats()
    navigator = nodes.get("navigator")
    summary = {
        "bag": str(bag),
        "published_from_bag": result.published,
        "undecodable": result.undecodable,
        "stopped_early": result.stopped_early,
        "duration_s": (result.end_ns - result.start_ns) / 1e9,
        "graph_published": {t: n for t, n in sorted(stats.published.items()) if t in OUTPUT_TOPICS},
        "dropped": stats.dropped,
        "callback_errors": {k: v.last_error for k, v in stats.callbacks.items() if v.errors},
        "tasks": [vars(r) | {"history": list(r.history)} for r in navigator.navigator.results] if navigator else [],
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(f"replayed {result.published} messages ({summary['duration_s']:.1f} s) through {', '.join(setup['nodes'])}")
    for topic, count in summary["graph_published"].items():
        print(f"  {topic:<34} {count:>6}")
    if result.stopped_early:
        print(f"stopped early: {result.stopped_early}")
    errors = sum(v.errors for v in stats.callbacks.values())
    print(f"callback errors: {errors}; wrote {out / 'summary.json'} and {bag_out}")
    return _Pass(summary, result.start_ns, bag_out)


def _write_teacher_trace(args: argparse.Namespace, setup: Setup, trace: Path) -> None:
    """A teacher pass over the bag; its answers become the replay decider's trace."""
    teacher = _replay_pass(args.bag, args.out / "teacher", {**setup, "decider": "teacher"},
                           {"backend": "teacher"}, None, args.tail_s)
    try:
        answers = read_bag_decisions(teacher.outputs, "/localnav/decision")
    except DeciderError:  # the graph asked nothing (a bag without a task): nothing to answer either
        answers = {}
    trace.parent.mkdir(parents=True, exist_ok=True)
    write_trace(trace, list(answers.values()))
    print(f"wrote {len(answers)} teacher answers to {trace}")


def _setup(args: argparse.Namespace, stored: ExpectedFile | None) -> Setup:
    """The command line's nodes and parameter files, else the stored file's, else the defaults."""
    if args.nodes:
        nodes = [n.strip() for n in args.nodes.split(",") if n.strip()]
    else:
        nodes = stored["setup"]["nodes"] if stored else list(REPLAY_NODES)
    if args.config:
        config = [_relative(c) for c in args.config]
    else:
        config = stored["setup"]["config"] if stored else []
    return {"decider": args.decider or "", "nodes": nodes, "config": config}


def _print(lines: list[str]) -> None:
    for line in lines:
        print(f"  {line}")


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
    setup = _setup(args, stored)
    if stored is not None:
        print(f"replaying with nodes {','.join(setup['nodes'])} and config {setup['config'] or 'none'} ({target})")
    decider: dict[str, Any] = {"backend": args.decider} if args.decider else {}
    try:
        if args.decider == "replay":
            trace = args.trace or expected_dir(args.bag) / TRACE_NAME
            if args.update_expected:
                _write_teacher_trace(args, setup, trace)
            decider["replay.trace_path"] = str(trace)
        result = _replay_pass(args.bag, args.out, setup, decider, args.rerun, args.tail_s)
    except DeciderError as error:  # the decider cannot start (no trace, no model): say why, no traceback
        print(f"decider: {error}", file=sys.stderr)
        return 2
    if target is None:
        return 1 if result.summary["stopped_early"] else 0
    code = _check(target, stored, setup, extract_outputs(result.outputs, result.start_ns), args.update_expected)
    return code or (1 if result.summary["stopped_early"] else 0)


def _check(target: Path, stored: ExpectedFile | None, setup: Setup, actual: Outputs, update: bool) -> int:
    """Compare with the stored file (1 if they differ) or rewrite it, printing the differences."""
    if stored is None:  # only --update-expected gets here without a stored file
        write_expected(target, setup, actual)
        print(f"created {target}")
        return 0
    differences = compare(stored["outputs"], actual)
    setup_change = f"setup {stored['setup']} -> {setup}" if stored["setup"] != setup else ""
    if update:
        differences = [setup_change, *differences] if setup_change else differences
        write_expected(target, setup, actual)
        print(f"updated {target}: " + (f"{len(differences)} changes" if differences else "no changes"))
        _print(differences)
        return 0
    if setup_change:  # a deliberate --nodes/--config: the outputs are still compared
        print(f"note: {setup_change}")
    _print(differences)
    print(f"{len(differences)} differences from {target}" if differences else f"outputs match {target}")
    return 1 if differences else 0
