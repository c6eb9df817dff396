"""`localnav launch handheld|quadruped|replay`: the graph as processes on DDS, or in one process.

`--runtime dds` (default) starts one process per node on Cyclone DDS with ROS 2's wire
conventions (docs/DDS.md), supervised by harness/launch.py: output lines come prefixed with the
node's name, a node that ends is reported with its exit status and the launch stops (or, with
`--on-exit restart`, the node is restarted), and SIGINT/SIGTERM stop every node cleanly. A
replay adds a player process that publishes BAG with /clock. `--runtime inprocess` runs the same
nodes in this process: a replay as `localnav replay` does, a live graph on the wall clock.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

from localnav_ros.harness.launch import GRAPHS, PlayerSpec, Supervisor, graph_children, spin_in_process
from localnav_ros.harness.regression import expected_dir
from localnav_ros.harness.replay import TRACE_NAME, relative_to_root, replay_pass
from localnav_ros.harness.runner import OUTPUT_TOPICS


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("launch", help="start the node graph as processes on DDS (or in-process)")
    parser.add_argument("graph", choices=sorted(GRAPHS))
    parser.add_argument("bag", type=Path, nargs="?", help="the bag to play (replay only)")
    parser.add_argument("--runtime", choices=("dds", "inprocess"), default="dds")
    parser.add_argument("--domain", type=int, default=int(os.environ.get("ROS_DOMAIN_ID", "0") or 0),
                        help="DDS domain id (default: ROS_DOMAIN_ID, else 0, Unitree's)")
    parser.add_argument("--interface", default="",
                        help="network interface name or address for DDS (the A2-W's 192.168.123.x one, or lo); "
                             "default: CYCLONEDDS_URI's or Cyclone's choice")
    parser.add_argument("--max-message-size", default="",
                        help="largest RTPS message, e.g. 65500B for images on loopback (default: Cyclone's)")
    parser.add_argument("--config", type=Path, action="append", default=[],
                        help="extra parameter YAML on top of the graph's config/<graph>.yaml")
    graphs = "; ".join(f"{name}: {','.join(graph.nodes)}" for name, graph in GRAPHS.items())
    parser.add_argument("--nodes", help=f"comma-separated nodes instead of the graph's ({graphs})")
    parser.add_argument("--decider", choices=("llama_cpp", "openai", "replay", "teacher"),
                        help="decider backend (default: the config's)")
    parser.add_argument("--trace", type=Path, help=f"answers for --decider replay (default: BAG/expected/{TRACE_NAME})")
    parser.add_argument("--on-exit", choices=("stop", "restart"), default="stop",
                        help="what a node that ends does to the launch (default: stop every node)")
    parser.add_argument("--max-restarts", type=int, default=3, help="restarts per node with --on-exit restart")
    parser.add_argument("--grace-s", type=float, default=10.0, help="seconds a node may take to stop after SIGINT")
    parser.add_argument("--rate", type=float, default=1.0, help="replay pace (real-time factor, at most)")
    parser.add_argument("--lockstep", action=argparse.BooleanOptionalAction, default=True,
                        help="replay: /clock waits until every node has taken what was published "
                             "(the in-process replay's outputs; docs/DDS.md)")
    parser.add_argument("--tail-s", type=float, default=2.0, help="bag seconds to run on after the last message")
    parser.add_argument("--out", type=Path, default=Path("out/launch"), help="replay: folder for outputs.mcap")
    parser.set_defaults(run=run)


def _overrides(args: argparse.Namespace) -> dict[str, dict[str, Any]]:
    decider: dict[str, Any] = {"backend": args.decider} if args.decider else {}
    if args.decider == "replay":
        decider["replay.trace_path"] = str(args.trace or expected_dir(args.bag) / TRACE_NAME)
    return {"vlm_decider": decider} if decider else {}


def run(args: argparse.Namespace) -> int:
    if (args.graph == "replay") != (args.bag is not None):
        print("a bag goes with `launch replay BAG`, and only there", file=sys.stderr)
        return 2
    nodes = [n.strip() for n in args.nodes.split(",") if n.strip()] if args.nodes else None
    overrides = _overrides(args)
    config = [relative_to_root(c) for c in args.config]
    if args.runtime == "inprocess":
        return _in_process(args, nodes, config, overrides)
    player = None
    if args.bag is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        player = PlayerSpec(str(args.bag), args.domain, args.interface, args.max_message_size, rate=args.rate,
                            tail_s=args.tail_s, record=str(args.out / "outputs.mcap"), record_topics=OUTPUT_TOPICS,
                            lockstep=args.lockstep)
        (args.out / "outputs.mcap").unlink(missing_ok=True)
    children = graph_children(args.graph, args.domain, args.interface, config, overrides, nodes, player,
                              args.max_message_size)
    supervisor = Supervisor(children, lambda line: print(line, flush=True), restart=args.on_exit == "restart",
                            max_restarts=args.max_restarts, grace_s=args.grace_s)
    from localnav_ros.runtime.rclpy_backend import stop_on_signals

    with stop_on_signals() as stop:
        code = supervisor.run(stop)
    for name, statuses in supervisor.exits.items():
        print(f"{name}: exit statuses {statuses}")
    if player is not None:
        print(f"wrote {args.out / 'outputs.mcap'}")
    return code


def _in_process(args: argparse.Namespace, nodes: list[str] | None, config: list[str],
                overrides: dict[str, dict[str, Any]]) -> int:
    """The same graph in this process: a replay through harness.replay, a live graph on wall time."""
    chosen = nodes or list(GRAPHS[args.graph].nodes)
    if args.bag is None:
        from localnav_ros.runtime.rclpy_backend import stop_on_signals

        with stop_on_signals() as stop:
            spin_in_process(args.graph, chosen, config, overrides, stop.is_set)
        return 0
    setup = {"decider": args.decider or "", "nodes": chosen, "config": config}
    result = replay_pass(args.bag, args.out, setup, overrides.get("vlm_decider", {}), None, args.tail_s)
    print(f"replayed {result.summary['published_from_bag']} messages through {', '.join(chosen)}; "
          f"callback errors: {result.callback_errors}; wrote {result.outputs}")
    return 1 if result.problems() else 0
