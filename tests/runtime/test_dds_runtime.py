"""The DDS runtime on loopback: ROS 2 wire names and bytes, QoS latching, sim time from /clock.

The reader side of the wire tests is plain cyclonedds with hand-written IdlStruct types named as
rmw_cyclonedds_cpp names them, so they check the conventions, not the runtime against itself.
"""


import os
import time
from dataclasses import dataclass

import numpy as np
import pytest

cyclonedds = pytest.importorskip("cyclonedds")

from cyclonedds.core import InstanceState, SampleState, ViewState  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl import types as t  # noqa: E402
from cyclonedds.qos import Policy, Qos  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402

from localnav_ros.msgs import make, ns_to_stamp, serialize  # noqa: E402
from localnav_ros.runtime import LATCHED_QOS, Node, QoS, RuntimeGraphError  # noqa: E402
from localnav_ros.runtime.dds_backend import DdsRuntime, run_node  # noqa: E402
from localnav_ros.runtime.dds_wire import dds_topic_name, dds_type_name, participant_config  # noqa: E402

LOOPBACK = participant_config("lo")


@pytest.fixture(autouse=True)
def loopback_only(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every participant of these tests (the plain readers too) on the loopback interface only."""
    monkeypatch.setenv("CYCLONEDDS_URI", LOOPBACK)


def domain_for(test_name: str) -> int:
    """A domain id per test (and per process), so parallel runs and other tests do not cross."""
    return 100 + (hash((test_name, os.getpid())) % 100)


@dataclass
class Time_(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: t.int32
    nanosec: t.uint32


@dataclass
class Header_(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time_
    frame_id: str


@dataclass
class String_(IdlStruct, typename="std_msgs::msg::dds_::String_"):
    data: str


@dataclass
class Image_(IdlStruct, typename="sensor_msgs::msg::dds_::Image_"):
    header: Header_
    height: t.uint32
    width: t.uint32
    encoding: str
    is_bigendian: t.uint8
    step: t.uint32
    data: t.sequence[t.uint8]


class Talker(Node):
    """Publishes what it is given on one topic."""

    def __init__(self, runtime, typename: str, topic: str, qos: QoS) -> None:  # noqa: ANN001
        super().__init__("talker", runtime)
        self.pub = self.create_publisher(typename, topic, qos)


class Listener(Node):
    """Keeps what arrives on one topic."""

    def __init__(self, runtime, typename: str, topic: str, qos: QoS) -> None:  # noqa: ANN001
        super().__init__("listener", runtime)
        self.got: list = []
        self.create_subscription(typename, topic, self.got.append, qos)


def take_raw(reader: DataReader, timeout_s: float = 5.0) -> tuple[bytes, object]:
    """The first sample as it came over the wire, and the same sample decoded by cyclonedds."""
    deadline = time.monotonic() + timeout_s
    from cyclonedds._clayer import ddspy_take

    while time.monotonic() < deadline:
        taken = ddspy_take(reader._ref, SampleState.Any | ViewState.Any | InstanceState.Any, 1)
        if taken:
            data = bytes(taken[0][0])
            return data, reader.topic.data_type.deserialize(data)
        time.sleep(0.01)
    raise AssertionError(f"nothing arrived on {reader.topic.get_name()} within {timeout_s} s")


def publish_until_matched(runtime: DdsRuntime, talker: Talker, reader: DataReader, msg: object) -> None:
    """Wait until the plain reader matched the node's writer (discovery), then publish once."""
    deadline = time.monotonic() + 5.0
    while not reader.get_matched_publications():
        assert time.monotonic() < deadline, "the plain reader never matched the node's writer"
        time.sleep(0.01)
    assert talker.pub.get_subscription_count() >= 1  # what the builder asks before drawing its markers
    talker.pub.publish(msg)


def plain_reader(domain: int, topic: str, data_type: type) -> DataReader:
    participant = DomainParticipant(domain)
    qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(10))
    return DataReader(participant, Topic(participant, dds_topic_name(topic), data_type), qos=qos)


def test_wire_names_follow_rmw_cyclonedds() -> None:
    assert dds_topic_name("/api/sport/request") == "rt/api/sport/request"
    assert dds_type_name("unitree_api/msg/Request") == "unitree_api::msg::dds_::Request_"


def test_string_bytes_on_the_wire_equal_rosbags_cdr(request: pytest.FixtureRequest) -> None:
    domain = domain_for(request.node.name)
    runtime = DdsRuntime(domain_id=domain)
    talker = Talker(runtime, "std_msgs/msg/String", "/chatter", QoS(depth=10))
    reader = plain_reader(domain, "/chatter", String_)
    msg = make("std_msgs/msg/String", data="hello over DDS")
    publish_until_matched(runtime, talker, reader, msg)
    data, sample = take_raw(reader)
    assert reader.topic.get_type_name() == "std_msgs::msg::dds_::String_"
    assert data == serialize(msg, "std_msgs/msg/String")
    assert sample.data == "hello over DDS"
    talker.destroy_node()


def test_image_bytes_on_the_wire_equal_rosbags_cdr(request: pytest.FixtureRequest) -> None:
    domain = domain_for(request.node.name)
    runtime = DdsRuntime(domain_id=domain)
    talker = Talker(runtime, "sensor_msgs/msg/Image", "/zed/rgb", QoS(depth=2))
    reader = plain_reader(domain, "/zed/rgb", Image_)
    pixels = np.random.default_rng(0).integers(0, 255, size=(36, 64, 3), dtype=np.uint8)
    msg = make("sensor_msgs/msg/Image", header=make("std_msgs/msg/Header", stamp=ns_to_stamp(1_765_000_000_123_456_789),
                                                    frame_id="zed_left"),
               height=36, width=64, encoding="rgb8", step=64 * 3, data=pixels.reshape(-1))
    publish_until_matched(runtime, talker, reader, msg)
    data, sample = take_raw(reader)
    assert data == serialize(msg, "sensor_msgs/msg/Image")
    assert (sample.header.frame_id, sample.width, sample.header.stamp.nanosec) == ("zed_left", 64, 123_456_789)
    assert bytes(sample.data) == pixels.tobytes()
    talker.destroy_node()


def spin_until(runtime: DdsRuntime, done, timeout_s: float = 5.0) -> None:  # noqa: ANN001 - a predicate
    deadline = time.monotonic() + timeout_s
    while not done():
        assert time.monotonic() < deadline, "timed out spinning"
        runtime.spin_once(0.05)


def test_latched_topic_reaches_a_late_subscriber(request: pytest.FixtureRequest) -> None:
    domain = domain_for(request.node.name)
    talker_runtime = DdsRuntime(domain_id=domain)
    talker = Talker(talker_runtime, "std_msgs/msg/String", "/map_name", LATCHED_QOS)
    talker.pub.publish(make("std_msgs/msg/String", data="old"))
    talker.pub.publish(make("std_msgs/msg/String", data="latest"))
    time.sleep(0.3)  # the subscriber comes after both samples were written
    listener_runtime = DdsRuntime(domain_id=domain)
    listener = Listener(listener_runtime, "std_msgs/msg/String", "/map_name", LATCHED_QOS)
    spin_until(listener_runtime, lambda: listener.got)
    time.sleep(0.2)
    listener_runtime.spin_once(0.05)
    assert [m.data for m in listener.got] == ["latest"]  # depth 1: the last one only


def test_volatile_subscriber_gets_no_history(request: pytest.FixtureRequest) -> None:
    domain = domain_for(request.node.name)
    talker_runtime = DdsRuntime(domain_id=domain)
    talker = Talker(talker_runtime, "std_msgs/msg/String", "/map_name", LATCHED_QOS)
    talker.pub.publish(make("std_msgs/msg/String", data="before"))
    listener_runtime = DdsRuntime(domain_id=domain)
    listener = Listener(listener_runtime, "std_msgs/msg/String", "/map_name", QoS(depth=10))
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        listener_runtime.spin_once(0.05)
    assert listener.got == []


class Ticker(Node):
    """Counts the times its 0.1 s timer fired and when."""

    def __init__(self, runtime) -> None:  # noqa: ANN001
        super().__init__("ticker", runtime)
        self.ticks: list[int] = []
        self.create_timer(0.1, lambda: self.ticks.append(self.get_clock().now().nanoseconds))


def test_sim_time_follows_clock(request: pytest.FixtureRequest, tmp_path) -> None:  # noqa: ANN001
    domain = domain_for(request.node.name)
    params = tmp_path / "sim.yaml"
    params.write_text("/**:\n  ros__parameters:\n    use_sim_time: true\n")
    runtime = DdsRuntime(domain_id=domain, parameter_files=[params])
    ticker = Ticker(runtime)
    clock_runtime = DdsRuntime(domain_id=domain)
    clock = Talker(clock_runtime, "rosgraph_msgs/msg/Clock", "/clock", QoS(depth=1))
    start = 1_765_000_000_000_000_000
    for step in range(0, 6):
        now = start + step * 50_000_000  # 50 ms steps: the 0.1 s timer fires on every second one
        deadline = time.monotonic() + 5.0
        while ticker.get_clock().now().nanoseconds != now:
            assert time.monotonic() < deadline, f"/clock {now} never arrived"
            clock.pub.publish(make("rosgraph_msgs/msg/Clock", clock=ns_to_stamp(now)))
            runtime.spin_once(0.05)
    assert ticker.ticks == [start + 100_000_000, start + 200_000_000]


def test_a_raising_callback_is_counted_and_the_node_goes_on(request: pytest.FixtureRequest) -> None:
    domain = domain_for(request.node.name)
    runtime = DdsRuntime(domain_id=domain)
    talker = Talker(runtime, "std_msgs/msg/String", "/words", QoS(depth=10))
    listener = Listener(runtime, "std_msgs/msg/String", "/words", QoS(depth=10))

    def picky(msg) -> None:  # noqa: ANN001
        if msg.data == "bad":
            raise ValueError("bad word")
        listener.got.append(msg)

    listener._backend.subscriptions[0].callback = picky
    time.sleep(0.3)
    for word in ("bad", "good"):
        talker.pub.publish(make("std_msgs/msg/String", data=word))
    spin_until(runtime, lambda: listener.got)
    figures = listener._backend.callback_figures()
    assert [m.data for m in listener.got] == ["good"] and figures[0].errors == 1


def test_a_misspelt_parameter_stops_a_dds_node_naming_the_closest_one(request: pytest.FixtureRequest, tmp_path) -> None:  # noqa: ANN001
    domain = domain_for(request.node.name)
    params = tmp_path / "ticker.yaml"
    params.write_text("ticker:\n  ros__parameters:\n    perod_s: 0.1\n")
    with pytest.raises(RuntimeGraphError, match="node 'ticker' has no parameter 'perod_s'"):
        run_node(Ticker, DdsRuntime(domain_id=domain, parameter_files=[params]))
