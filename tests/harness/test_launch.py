"""`localnav launch` on the DDS runtime: nodes as processes on loopback, supervised.

Each test takes its own DDS domain and keeps Cyclone on the loopback interface, so runs do not
cross each other or the network.
"""

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

pytest.importorskip("cyclonedds")

from localnav_ros.harness.launch import (  # noqa: E402
    PLAYER,
    PlayerSpec,
    Supervisor,
    describe_status,
    graph_children,
)
from localnav_ros.harness.regression import Tolerances, compare, extract_outputs, load_expected  # noqa: E402
from localnav_ros.harness.runner import OUTPUT_TOPICS  # noqa: E402
from localnav_ros.msgs import deserialize, serialize  # noqa: E402
from localnav_ros.paths import PROJECT_ROOT  # noqa: E402
from localnav_ros.runtime.api import QoS  # noqa: E402
from localnav_ros.runtime.dds_wire import RawReader, participant_config  # noqa: E402

BAG = PROJECT_ROOT / "bags" / "quadruped_person_chair"
STOP_MOVE = 1003


@pytest.fixture(autouse=True)
def loopback_only(monkeypatch: pytest.MonkeyPatch) -> None:
    """This process's participants and every child's (they inherit the environment) on lo."""
    monkeypatch.setenv("CYCLONEDDS_URI", participant_config("lo"))


def domain_for(test_name: str) -> int:
    return 10 + (hash((test_name, os.getpid())) % 80)


class Lines:
    """The supervisor's output lines, thread-safe, with a wait for one that matches."""

    def __init__(self) -> None:
        self.lines: list[str] = []
        self._lock = threading.Lock()

    def __call__(self, line: str) -> None:
        with self._lock:
            self.lines.append(line)

    def wait_for(self, text: str, timeout_s: float = 90.0) -> None:
        deadline = time.monotonic() + timeout_s
        while not any(text in line for line in list(self.lines)):
            assert time.monotonic() < deadline, f"no line with {text!r} in {timeout_s} s:\n" + "\n".join(self.lines)
            time.sleep(0.05)


def request_reader(domain: int) -> RawReader:
    """A plain reader of the robot's sport-request topic, as the robot has one."""
    from cyclonedds.domain import DomainParticipant

    return RawReader(DomainParticipant(domain), "/api/sport/request", "unitree_api/msg/Request", QoS(depth=100))


def api_ids(reader: RawReader) -> list[int]:
    return [deserialize(data, "unitree_api/msg/Request").header.identity.api_id for data in reader.take(1000)]


def run_supervisor(supervisor: Supervisor, stop: threading.Event) -> tuple[threading.Thread, list[int]]:
    code: list[int] = []
    thread = threading.Thread(target=lambda: code.append(supervisor.run(stop)), daemon=True)
    thread.start()
    return thread, code


def test_exit_statuses_in_words() -> None:
    assert describe_status(0) == "exit status 0"
    assert describe_status(-signal.SIGKILL) == "killed by SIGKILL"


def test_unknown_graph_or_node_names_the_choices() -> None:
    with pytest.raises(ValueError, match="choose from"):
        graph_children("boat")
    with pytest.raises(ValueError, match="no node 'planer'"):
        graph_children("quadruped", nodes=["planer"])


def test_a_killed_node_is_reported_and_the_rest_stop_cleanly(request: pytest.FixtureRequest,
                                                             caplog: pytest.LogCaptureFixture) -> None:
    domain = domain_for(request.node.name)
    reader = request_reader(domain)
    lines = Lines()
    children = graph_children("quadruped", domain, "lo", nodes=["a2_bridge", "navigator"])
    supervisor = Supervisor(children, lines, grace_s=10.0)
    thread, code = run_supervisor(supervisor, threading.Event())
    lines.wait_for("[a2_bridge] INFO", 90)
    lines.wait_for("node ready: navigator", 90)
    navigator = next(c for c in children if c.name == "navigator")
    navigator.process.kill()
    thread.join(timeout=60)
    assert code == [1]
    assert supervisor.exits["navigator"] == [-signal.SIGKILL]
    assert "node navigator ended (killed by SIGKILL); stopping the launch" in caplog.text
    assert supervisor.exits["a2_bridge"] == [0]  # stopped by SIGINT, destroy_node ran
    time.sleep(0.5)
    assert api_ids(reader)[-1:] == [STOP_MOVE]
    assert all(line.startswith("[") for line in lines.lines)


def test_restart_policy_brings_a_dead_node_back(request: pytest.FixtureRequest) -> None:
    domain = domain_for(request.node.name)
    lines = Lines()
    children = graph_children("quadruped", domain, "lo", nodes=["a2_bridge"])
    supervisor = Supervisor(children, lines, restart=True, max_restarts=1, grace_s=10.0)
    stop = threading.Event()
    thread, code = run_supervisor(supervisor, stop)
    lines.wait_for("node ready: a2_bridge", 90)
    first = children[0].process
    first.send_signal(signal.SIGTERM)  # a clean exit the launch did not ask for: still restarted
    deadline = time.monotonic() + 90
    while children[0].process is first or not children[0].ready.is_set():
        assert time.monotonic() < deadline, "the bridge was not restarted"
        time.sleep(0.05)
    stop.set()
    thread.join(timeout=60)
    assert code == [0] and supervisor.exits["a2_bridge"] == [0, 0]


def test_sigint_to_the_launch_command_stops_every_node_with_destroy(request: pytest.FixtureRequest) -> None:
    domain = domain_for(request.node.name)
    reader = request_reader(domain)
    command = [sys.executable, "-m", "localnav_ros.cli", "launch", "quadruped", "--nodes", "a2_bridge",
               "--domain", str(domain), "--interface", "lo"]
    process = subprocess.Popen(command, cwd=PROJECT_ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    output: list[str] = []
    for line in process.stdout:
        output.append(line)
        if "node ready: a2_bridge" in line:
            break
    process.send_signal(signal.SIGINT)
    rest, _ = process.communicate(timeout=60)
    text = "".join(output) + rest
    assert process.returncode == 0, text
    assert "[a2_bridge] INFO __main__: node ready: a2_bridge" in text
    assert "a2_bridge: exit statuses [0]" in text
    time.sleep(0.5)
    assert STOP_MOVE in api_ids(reader)


@pytest.mark.slow
def test_quadruped_bag_over_dds_gives_the_in_process_outputs(request: pytest.FixtureRequest, tmp_path: Path) -> None:
    """The six nodes as six processes over DDS, the bag from a lock-step player process, against
    the stored in-process replay (bags/quadruped_person_chair/expected/replay.json) with the
    regression suite's own tolerances: the same decisions and prompts, point goals within 0.1 m
    and 0.1 rad, the same /cmd_vel count and its speeds within 0.05, bag times within 0.5 s."""
    stored = load_expected(BAG / "expected" / "replay.json")
    domain = domain_for(request.node.name)
    outputs = tmp_path / "outputs.mcap"
    player = PlayerSpec(str(BAG), domain, "lo", "65500B", rate=4.0, tail_s=2.0, record=str(outputs),
                        record_topics=OUTPUT_TOPICS, lockstep=True)
    overrides = {"vlm_decider": {"backend": "replay", "replay.trace_path": str(BAG / "expected" / "decisions.jsonl")}}
    children = graph_children("replay", domain, "lo", stored["setup"]["config"], overrides,
                              stored["setup"]["nodes"], player, "65500B")
    lines = Lines()
    supervisor = Supervisor(children, lines, grace_s=20.0)
    assert supervisor.run(threading.Event()) == 0, "\n".join(lines.lines)
    assert {name: supervisor.exits[name] for name in [*stored["setup"]["nodes"], PLAYER]} == {
        name: [0] for name in [*stored["setup"]["nodes"], PLAYER]}
    assert not [line for line in lines.lines if "raised" in line or "did not settle" in line]
    actual = extract_outputs(outputs, 1_765_000_000_000_000_000)
    want = stored["outputs"]
    assert [(d["request_id"], d["action"], d["argument"]) for d in actual["decisions"]] == [
        (d["request_id"], d["action"], d["argument"]) for d in want["decisions"]]
    assert compare(want, actual, Tolerances()) == []


def test_the_bridge_drives_the_robot_topic_without_ros(request: pytest.FixtureRequest) -> None:
    """`a2_bridge --dds`: /cmd_vel in, Move samples of unitree_api::msg::dds_::Request_ on
    rt/api/sport/request out (what Unitree's SDK2 writes), one StopMove on SIGINT."""
    from localnav_ros.msgs import header, make
    from localnav_ros.runtime.dds_backend import DdsRuntime
    from localnav_ros.runtime.dds_wire import RawWriter

    domain = domain_for(request.node.name)
    reader = request_reader(domain)
    command = [sys.executable, "-m", "nodes.a2_bridge", "--dds", "--domain", str(domain), "--interface", "lo",
               "--params-file", str(PROJECT_ROOT / "config" / "quadruped.yaml")]
    process = subprocess.Popen(command, cwd=PROJECT_ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        cmd_vel = RawWriter(DdsRuntime(domain_id=domain).participant, "/cmd_vel", "geometry_msgs/msg/TwistStamped",
                            QoS(depth=10))
        got: list[int] = []
        deadline = time.monotonic() + 60
        while 1008 not in got:
            assert time.monotonic() < deadline and process.poll() is None, "no Move on rt/api/sport/request"
            twist = make("geometry_msgs/msg/Twist", linear=make("geometry_msgs/msg/Vector3", x=0.2))
            msg = make("geometry_msgs/msg/TwistStamped", header=header(time.time_ns(), "base_link"), twist=twist)
            cmd_vel.write(serialize(msg, "geometry_msgs/msg/TwistStamped"))
            time.sleep(0.05)
            got += api_ids(reader)
        assert reader.topic.get_name() == "rt/api/sport/request"
        assert reader.topic.get_type_name() == "unitree_api::msg::dds_::Request_"
    finally:
        process.send_signal(signal.SIGINT)
        output, _ = process.communicate(timeout=30)
    assert process.returncode == 0, output
    time.sleep(0.5)
    assert api_ids(reader)[-1:] == [STOP_MOVE]
