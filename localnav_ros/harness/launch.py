"""`localnav launch`'s library: the graph as OS processes on the DDS runtime, supervised.

One process per node (`python -m localnav_ros.harness.launch node SPEC`, which builds the node
class by name through nodes/registry.py on a `DdsRuntime` and spins it), plus for a replay one
bag player (`... player SPEC`) that publishes the bag's messages and /clock on the bag's time
and records the graph's outputs. Every node of a replay runs on use_sim_time (config/replay.yaml),
so its clock and timers follow the player's /clock; in lockstep the player also waits for the
nodes' progress reports before each step (runtime/dds_progress.py), which makes the outputs
those of the in-process replay.

The `Supervisor` prints each child's output lines prefixed with its name, reports a child that
exits with its status, and then either restarts it (`restart=True`, up to `max_restarts`) or
stops the launch. A stop (SIGINT/SIGTERM to the launch, a dead node, the player's end) sends
SIGINT to every child, so each node's destroy_node runs (the A2-W bridge's StopMove), and kills
what has not ended after `grace_s`.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import IO, Any

import yaml

from localnav_ros.bags import BagWriter, read_bag
from localnav_ros.msgs import deserialize, make, ns_to_stamp, serialize
from localnav_ros.paths import PROJECT_ROOT
from localnav_ros.runtime.api import QoS
from localnav_ros.runtime.dds_backend import CLOCK_TOPIC, CLOCK_TYPE, DdsRuntime, run_node
from localnav_ros.runtime.dds_progress import PROGRESS_TOPIC, PROGRESS_TYPE, Barrier
from localnav_ros.runtime.dds_wire import RawReader, RawWriter
from nodes.registry import NODE_CLASSES, REPLAY_NODES, node_class

__all__ = ["GRAPHS", "OUTPUT_TYPES", "READY", "Child", "Graph", "NodeSpec", "PlayerSpec", "Supervisor",
           "describe_status", "graph_children", "main", "play", "spin_in_process"]

logger = logging.getLogger(__name__)

READY = "node ready:"
"""What a node process logs once its node is built; a replay's player starts when all have."""
PLAYER = "player"
"""The name of a replay's bag-player process."""
OUTPUT_TYPES = {
    "/localnav/task": "localnav_msgs/msg/Task", "/localnav/dsg": "hydra_msgs/msg/DsgUpdate",
    "/localnav/scene_graph/markers": "visualization_msgs/msg/MarkerArray",
    "/localnav/decision_request": "localnav_msgs/msg/DecisionRequest", "/localnav/prompt": "localnav_msgs/msg/Prompt",
    "/localnav/decision": "localnav_msgs/msg/Decision", "/localnav/point_goal": "geometry_msgs/msg/PoseStamped",
    "/localnav/pose_command": "localnav_msgs/msg/PoseCommand", "/localnav/status": "localnav_msgs/msg/NavStatus",
    "/localnav/planner_status": "localnav_msgs/msg/PlannerStatus", "/cmd_vel": "geometry_msgs/msg/TwistStamped",
}
"""The type of each topic a player can record (harness.runner.OUTPUT_TOPICS): a DDS reader needs it
before the first sample, where the in-process tap takes any type."""


@dataclass(frozen=True)
class Graph:
    """A launchable graph: its nodes, in start order, and its parameter files (project-relative)."""

    nodes: tuple[str, ...]
    config: tuple[str, ...]


GRAPHS = {
    "handheld": Graph(("scene_graph_builder", "prompt_composer", "vlm_decider", "navigator"), ("config/handheld.yaml",)),
    "quadruped": Graph(("scene_graph_builder", "prompt_composer", "vlm_decider", "navigator", "sru_planner",
                        "a2_bridge"), ("config/quadruped.yaml",)),
    "replay": Graph(REPLAY_NODES, ("config/replay.yaml",)),
}
"""What `localnav launch <graph>` starts; the camera driver (ZED wrapper) is not ours to start."""


@dataclass(frozen=True)
class NodeSpec:
    """What a node process needs: which node, on which DDS domain and interface, with which parameters."""

    name: str
    domain_id: int = 0
    interface: str = ""
    max_message_size: str = ""
    parameter_files: tuple[str, ...] = ()
    overrides: dict[str, Any] = field(default_factory=dict)
    report_progress: bool = False


@dataclass(frozen=True)
class PlayerSpec:
    """A replay's player: the bag, the pace (real-time factor), the /clock step, the tail after
    the last message, where to record which topics ("" records nothing), how long to wait
    for discovery before the first message, and whether /clock waits for the nodes (lockstep,
    see `play`; graph_children fills lockstep_nodes) at most lockstep_timeout_s a step."""

    bag: str
    domain_id: int = 0
    interface: str = ""
    max_message_size: str = ""
    rate: float = 1.0
    clock_step_s: float = 0.01
    tail_s: float = 2.0
    record: str = ""
    record_topics: tuple[str, ...] = ()
    settle_s: float = 2.0
    lockstep: bool = False
    lockstep_nodes: tuple[str, ...] = ()
    lockstep_timeout_s: float = 5.0


@dataclass
class Child:
    """One supervised process: its name, its command line, and (while it runs) the process."""

    name: str
    command: list[str]
    process: subprocess.Popen | None = None
    restarts: int = 0
    ready: threading.Event = field(default_factory=threading.Event)


def _entry(kind: str, spec: NodeSpec | PlayerSpec) -> list[str]:
    return [sys.executable, "-m", "localnav_ros.harness.launch", kind, json.dumps(asdict(spec))]


def graph_children(graph: str, domain_id: int = 0, interface: str = "", extra_config: Iterable[str] = (),
                   overrides: dict[str, dict[str, Any]] | None = None, nodes: Iterable[str] | None = None,
                   player: PlayerSpec | None = None, max_message_size: str = "") -> list[Child]:
    """The processes of a graph: one per node (nodes overrides the graph's list), then the player;
    the DDS settings (domain, interface, max_message_size: see DdsRuntime) apply to every node.

    Raises:
        ValueError: an unknown graph or node name, naming the choices.
    """
    if graph not in GRAPHS:
        raise ValueError(f"no graph {graph!r}; choose from {sorted(GRAPHS)}")
    chosen = tuple(nodes) if nodes else GRAPHS[graph].nodes
    unknown = [name for name in chosen if name not in NODE_CLASSES]
    if unknown:  # fail here, naming the choices, not in a child process (and import no node module here)
        raise ValueError(f"no node {unknown[0]!r}; choose from {sorted(NODE_CLASSES)}")
    files = tuple(str(PROJECT_ROOT / c) for c in (*GRAPHS[graph].config, *extra_config))
    lockstep = player is not None and player.lockstep
    children = [Child(name, _entry("node", NodeSpec(name, domain_id, interface, max_message_size, files,
                                                    (overrides or {}).get(name, {}), lockstep)))
                for name in chosen]
    if player is not None:
        children.append(Child(PLAYER, _entry("player", replace(player, lockstep_nodes=chosen if lockstep else ()))))
    return children


def describe_status(code: int) -> str:
    """An exit status in words: 'exit status 1' or 'killed by SIGKILL'."""
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit status {code}"


class Supervisor:
    """Starts children, prefixes their output lines with their names, and stops them in order.

    Args:
        children: node processes (started first) and at most one player, started once every
            node reported READY (or ready_timeout_s passed, which stops the launch).
        emit: where output lines go (one line, no newline); the command prints them.
        restart: restart a node that exits while the launch runs; else such an exit stops it.
        max_restarts: restarts per node before the launch stops anyway.
        grace_s: how long a stopping child may take after SIGINT before it is killed.
    """

    def __init__(self, children: list[Child], emit: Callable[[str], None], restart: bool = False,
                 max_restarts: int = 3, grace_s: float = 10.0, ready_timeout_s: float = 120.0) -> None:
        self.children, self._emit, self.restart = children, emit, restart
        self.max_restarts, self.grace_s, self.ready_timeout_s = max_restarts, grace_s, ready_timeout_s
        self.exits: dict[str, list[int]] = {}
        self._threads: list[threading.Thread] = []

    def _start(self, child: Child) -> None:
        child.ready.clear()
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        child.process = subprocess.Popen(child.command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                         env=env, cwd=PROJECT_ROOT, start_new_session=True)
        thread = threading.Thread(target=self._pump, args=(child, child.process.stdout), daemon=True)
        thread.start()
        self._threads.append(thread)

    def _pump(self, child: Child, stream: IO[str]) -> None:
        for line in stream:
            if READY in line:
                child.ready.set()
            self._emit(f"[{child.name}] {line.rstrip()}")

    def run(self, stop: threading.Event) -> int:
        """Run until stop is set (0), the player ends (its status) or a node dies unrestarted (1)."""
        nodes = [c for c in self.children if c.name != PLAYER]
        player = next((c for c in self.children if c.name == PLAYER), None)
        for child in nodes:
            self._start(child)
        started = time.monotonic()
        code = 0
        try:
            while not stop.is_set():
                if player is not None and player.process is None and all(c.ready.is_set() for c in nodes):
                    self._start(player)
                if player is not None and player.process is None and time.monotonic() - started > self.ready_timeout_s:
                    waiting = [c.name for c in nodes if not c.ready.is_set()]
                    logger.error("%s not ready after %.0f s; stopping the launch", ", ".join(waiting),
                                 self.ready_timeout_s)
                    return 1
                finished = self._poll(nodes, player)
                if finished is not None:
                    code = finished
                    return code
                stop.wait(0.1)
            return code
        finally:
            self.stop_all()

    def _poll(self, nodes: list[Child], player: Child | None) -> int | None:
        """The launch's exit code once it must end, else None (restarting what may restart)."""
        if player is not None and player.process is not None and player.process.poll() is not None:
            status = player.process.returncode
            self.exits.setdefault(player.name, []).append(status)
            (logger.info if status == 0 else logger.error)("player ended (%s)", describe_status(status))
            return status
        for child in nodes:
            status = child.process.poll() if child.process is not None else None
            if status is None:
                continue
            self.exits.setdefault(child.name, []).append(status)
            if self.restart and child.restarts < self.max_restarts:
                child.restarts += 1
                logger.error("node %s ended (%s); restarting it (%d of %d)", child.name, describe_status(status),
                             child.restarts, self.max_restarts)
                self._start(child)
                continue
            logger.error("node %s ended (%s); stopping the launch%s", child.name, describe_status(status),
                         f" ({self.max_restarts} restarts used)" if self.restart else "")
            child.process = None
            return 1
        return None

    def stop_all(self) -> None:
        """SIGINT to every running child (its destroy_node runs), SIGKILL after grace_s."""
        running = [c for c in self.children if c.process is not None and c.process.poll() is None]
        for child in running:
            child.process.send_signal(signal.SIGINT)
        deadline = time.monotonic() + self.grace_s
        for child in running:
            try:
                child.process.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                logger.error("node %s did not stop within %.0f s of SIGINT; killing it", child.name, self.grace_s)
                child.process.kill()
                child.process.wait()
            self.exits.setdefault(child.name, []).append(child.process.returncode)
        for thread in self._threads:
            thread.join(timeout=2.0)


def spin_in_process(graph: str, nodes: Iterable[str], extra_config: Iterable[str],
                    overrides: dict[str, dict[str, Any]], should_stop: Callable[[], bool],
                    step_s: float = 0.01) -> None:
    """The graph's nodes on one InProcessRuntime whose clock follows the wall clock, until
    should_stop(); then every node's destroy_node runs, in reverse start order."""
    from localnav_ros.runtime import InProcessRuntime
    from nodes.registry import build_nodes

    files = [PROJECT_ROOT / c for c in (*GRAPHS[graph].config, *extra_config)]
    runtime = InProcessRuntime(parameter_files=files, start_ns=time.time_ns())
    built = build_nodes(runtime, list(nodes), overrides)
    runtime.check_parameters()
    try:
        while not should_stop():
            runtime.spin_until(time.time_ns())
            time.sleep(step_s)
    finally:
        for node in reversed(list(built.values())):
            node.destroy_node()
        runtime.spin_until(runtime.now_ns)


# -- inside a child process ----------------------------------------------------------------------

def run_node_process(spec: NodeSpec) -> None:
    """Build spec's node on the DDS runtime, log READY, and spin it until SIGINT or SIGTERM."""
    runtime = DdsRuntime(spec.domain_id, spec.interface, max_message_size=spec.max_message_size,
                         parameter_files=spec.parameter_files, report_progress=spec.report_progress)
    run_node(node_class(spec.name), runtime, spec.overrides,
             on_ready=lambda node: logger.info("%s %s on DDS domain %d", READY, spec.name, spec.domain_id))


def _bag_qos(bag: Path) -> dict[str, QoS]:
    """Each topic's offered QoS from the bag's metadata.yaml (transient local for /tf_static)."""
    metadata = bag / "metadata.yaml" if bag.is_dir() else bag.with_name("metadata.yaml")
    if not metadata.is_file():
        return {}
    info = yaml.safe_load(metadata.read_text())["rosbag2_bagfile_information"]
    found: dict[str, QoS] = {}
    for entry in info.get("topics_with_message_count", []):
        topic = entry["topic_metadata"]
        profiles = topic.get("offered_qos_profiles") or [{}]
        profiles = yaml.safe_load(profiles) if isinstance(profiles, str) else profiles
        latched = (profiles[0] or {}).get("durability") in ("transient_local", 1)
        found[topic["name"]] = QoS(depth=1, transient_local=True) if latched else QoS(depth=100)
    return found


def play(spec: PlayerSpec, should_stop: Callable[[], bool]) -> int:
    """Publish spec's bag on DDS on the bag's time, with /clock, recording the topics asked.

    The clock steps every clock_step_s of bag time (and to each message's time), one step per
    clock_step_s / rate of wall time; each message goes out just after /clock reaches its time,
    as `ros2 bag play --clock` does. In lockstep the clock also waits, after each step (and
    before the messages of the step: the timers due then run first, as in-process), until
    every node reported that it saw it and took every sample published so far on its topics
    (runtime.dds_progress): the graph's chain of reactions (builder -> composer -> decider ->
    navigator -> planner), which the in-process runtime runs at one sim instant, then runs at
    that instant here too. A step that does not settle within lockstep_timeout_s (a sample lost
    where DDS does not count it) goes on with a warning. Returns the number of messages published.
    """
    runtime = DdsRuntime(spec.domain_id, spec.interface, max_message_size=spec.max_message_size)
    qos = _bag_qos(Path(spec.bag))
    clock = RawWriter(runtime.participant, CLOCK_TOPIC, CLOCK_TYPE, QoS(depth=1))
    writers: dict[str, RawWriter] = {}
    readers = {topic: RawReader(runtime.participant, topic, typename, QoS(depth=1000)) for topic, typename in
               _record_types(spec)}
    barrier = Barrier(spec.lockstep_nodes) if spec.lockstep_nodes else None
    progress = RawReader(runtime.participant, PROGRESS_TOPIC, PROGRESS_TYPE, QoS(depth=1000)) if barrier else None
    messages = list(read_bag(spec.bag))
    for message in messages:
        if message.topic not in writers:
            writers[message.topic] = RawWriter(runtime.participant, message.topic, message.typename,
                                               qos.get(message.topic, QoS(depth=100)))
    time.sleep(spec.settle_s)  # discovery: the nodes' readers match the new writers
    if not messages:
        return 0
    step_ns = int(spec.clock_step_s * 1e9)
    start_ns, end_ns = messages[0].log_time_ns, messages[-1].log_time_ns + int(spec.tail_s * 1e9)
    recorder = BagWriter(Path(spec.record)) if spec.record else None
    now, index, wall_start = start_ns, 0, time.monotonic()
    try:
        while now <= end_ns and not should_stop():
            clock.write(serialize(make(CLOCK_TYPE, clock=ns_to_stamp(now)), CLOCK_TYPE))
            due = index < len(messages) and messages[index].log_time_ns <= now
            if barrier is not None and due:  # the timers due now and what they cause go first, as in-process
                _settle(barrier, progress, readers, recorder, now, spec.lockstep_timeout_s)
            while index < len(messages) and messages[index].log_time_ns <= now:
                writers[messages[index].topic].write(messages[index].data)
                if barrier is not None:
                    barrier.published[messages[index].topic] += 1
                index += 1
            _record(readers, recorder, now)
            if barrier is not None:
                _settle(barrier, progress, readers, recorder, now, spec.lockstep_timeout_s)
                wall_start = max(wall_start, time.monotonic() - (now - start_ns) / 1e9 / spec.rate)  # waits are not late
            following = now + step_ns - (now - start_ns) % step_ns
            now = min(following, messages[index].log_time_ns) if index < len(messages) else following
            delay = wall_start + (now - start_ns) / 1e9 / spec.rate - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        time.sleep(spec.clock_step_s / spec.rate)
        _record(readers, recorder, now)
    finally:
        if recorder is not None:
            recorder.close()
    logger.info("played %d of %d messages from %s", index, len(messages), spec.bag)
    return index


def _record_types(spec: PlayerSpec) -> list[tuple[str, str]]:
    """(topic, type) of each recorded topic: the types the graph's nodes publish them with.

    Raises:
        ValueError: a topic whose type is not in OUTPUT_TYPES, naming the ones that are.
    """
    unknown = sorted(set(spec.record_topics) - set(OUTPUT_TYPES))
    if unknown:
        raise ValueError(f"cannot record {unknown}: no known type; recordable are {sorted(OUTPUT_TYPES)}")
    return [(topic, OUTPUT_TYPES[topic]) for topic in spec.record_topics]


def _record(readers: dict[str, RawReader], recorder: BagWriter | None, now_ns: int) -> int:
    """Write what arrived on the recorded topics, stamped with the player's clock; returns how many."""
    count = 0
    for topic, reader in readers.items():
        for data in reader.take(1000):
            count += 1
            if recorder is not None:
                recorder.write_raw(topic, reader.typename, now_ns, data)
    return count


def _settle(barrier: Barrier, progress: RawReader, readers: dict[str, RawReader], recorder: BagWriter | None,
            now_ns: int, timeout_s: float) -> None:
    """Record and read progress until barrier has settled at now_ns, or timeout_s passed (warned)."""
    deadline = time.monotonic() + timeout_s
    while True:
        for data in progress.take(1000):
            barrier.update(deserialize(data, PROGRESS_TYPE).data)
        if barrier.settled(now_ns):
            return
        if time.monotonic() > deadline:
            logger.warning("clock %d: the graph did not settle within %.1f s, going on; waiting on %s", now_ns,
                           timeout_s, ", ".join(barrier.waiting_on(now_ns)))
            return
        progress.condition_wait(0.002)
        _record(readers, recorder, now_ns)


def main(argv: list[str] | None = None) -> int:
    """The entry point of a child process: `node SPEC` or `player SPEC` (SPEC is JSON)."""
    parser = argparse.ArgumentParser(prog="python -m localnav_ros.harness.launch", description=main.__doc__)
    parser.add_argument("kind", choices=("node", "player"))
    parser.add_argument("spec", help="NodeSpec or PlayerSpec fields as JSON")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, stream=sys.stderr, format="%(levelname)s %(name)s: %(message)s")
    fields = json.loads(args.spec)
    if args.kind == "node":
        run_node_process(NodeSpec(**{**fields, "parameter_files": tuple(fields.get("parameter_files", ()))}))
        return 0
    from localnav_ros.runtime.rclpy_backend import stop_on_signals

    with stop_on_signals() as stop:
        play(PlayerSpec(**{**fields, "record_topics": tuple(fields.get("record_topics", ()))}), stop.is_set)
    return 0


if __name__ == "__main__":
    sys.exit(main())
