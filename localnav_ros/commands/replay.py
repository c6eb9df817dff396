"""`localnav replay BAG`: a recorded bag through the node graph in-process, on the bag's clock."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from tqdm import tqdm

from localnav_ros.bags import BagWriter, Recorder, read_bag, replay
from localnav_ros.closedloop.graph import REPLAY_NODES, build_nodes
from localnav_ros.closedloop.runner import CONFIG_DIR, OUTPUT_TOPICS
from localnav_ros.runtime import InProcessRuntime


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("replay", help="replay a bag through the graph")
    parser.add_argument("bag", type=Path)
    parser.add_argument("--config", type=Path, action="append", default=[],
                        help="extra parameter YAML on top of config/replay.yaml (e.g. config/zed_v4_preset.yaml)")
    parser.add_argument("--nodes", default=",".join(REPLAY_NODES), help="comma-separated nodes to run")
    parser.add_argument("--decider", choices=("llama_cpp", "openai", "replay", "teacher"),
                        help="decider backend (default: the config's)")
    parser.add_argument("--out", type=Path, default=Path("out/replay"), help="folder for summary.json and outputs.mcap")
    parser.add_argument("--rerun", type=Path, help="also write a rerun recording (.rrd)")
    parser.add_argument("--tail-s", type=float, default=2.0, help="sim seconds to run on after the last message")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    runtime = InProcessRuntime(parameter_files=[CONFIG_DIR / "replay.yaml", *args.config])
    names = [n.strip() for n in args.nodes.split(",") if n.strip()]
    overrides = {"vlm_decider": {"backend": args.decider}} if args.decider else {}
    args.out.mkdir(parents=True, exist_ok=True)
    bag_out = args.out / "outputs.mcap"
    if bag_out.exists():
        bag_out.unlink()
    rerun = None
    with BagWriter(bag_out) as writer:
        Recorder(runtime, writer, OUTPUT_TOPICS)
        if args.rerun is not None:
            from localnav_ros.viz import attach_rerun

            rerun = attach_rerun(runtime, args.rerun)
        nodes = build_nodes(runtime, names, overrides)
        result = replay(tqdm(read_bag(args.bag), desc="replay", unit="msg"), runtime, tail_s=args.tail_s)
    if rerun is not None:
        rerun.close()
    stats = runtime.stats()
    navigator = nodes.get("navigator")
    summary = {
        "bag": str(args.bag),
        "published_from_bag": result.published,
        "undecodable": result.undecodable,
        "stopped_early": result.stopped_early,
        "duration_s": (result.end_ns - result.start_ns) / 1e9,
        "graph_published": {t: n for t, n in sorted(stats.published.items()) if t in OUTPUT_TOPICS},
        "dropped": stats.dropped,
        "callback_errors": {k: v.last_error for k, v in stats.callbacks.items() if v.errors},
        "tasks": [vars(r) | {"history": list(r.history)} for r in navigator.navigator.results] if navigator else [],
    }
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(f"replayed {result.published} messages ({summary['duration_s']:.1f} s) through {', '.join(names)}")
    for topic, count in summary["graph_published"].items():
        print(f"  {topic:<34} {count:>6}")
    if result.stopped_early:
        print(f"stopped early: {result.stopped_early}")
    print(f"callback errors: {sum(v.errors for v in stats.callbacks.values())}; wrote {args.out / 'summary.json'} and {bag_out}")
    return 1 if result.stopped_early else 0
