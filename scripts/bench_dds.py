"""Benchmark: 640x360 RGB-D frames between two processes over Cyclone DDS, against in-process.

Three transports in one run, each sending frames of a bgra8 colour image and a 32FC1 depth image
(1.8 MB a frame):
- inprocess: two nodes on one InProcessRuntime (publish, spin, callback; no copy, no CDR);
- dds: two nodes on the DDS runtime in two processes (rosbags CDR, raw write and take);
- raw: plain cyclonedds DataWriter/DataReader with an IdlStruct sample (cyclonedds' own
  serialiser), the floor of what Python over Cyclone costs.
Latency is half the round trip of one frame to an echo that answers on the depth image with a
small ack; throughput is frames a second delivered with up to WINDOW frames unacknowledged.
Loopback only (CYCLONEDDS_URI on lo, 65500-byte RTPS messages: with Cyclone's default 14720
a frame is 125 datagrams and the reliable repair of a lost one costs a heartbeat period), a
domain of its own.
"""

import argparse
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from statistics import median

import numpy as np

from localnav_ros.msgs import header, make, numpy_to_image
from localnav_ros.runtime import InProcessRuntime, Node, QoS
from localnav_ros.runtime.dds_wire import participant_config

RGB, DEPTH, ACK = "/bench/rgb", "/bench/depth", "/bench/ack"
FRAME_MB = 640 * 360 * 8 / 1e6
QOS = QoS(depth=10)
WINDOWS = (1, 4)
"""Frames in flight at most during a throughput run (below the depth of 10, so none is dropped).
With 4 in flight (7 MB) Cyclone's default socket receive buffer overflows on loopback and the
reliable protocol repairs lost fragments a heartbeat later: the figure shows that cost."""
DOMAIN = 201


def frame(i: int) -> tuple[object, object]:
    bgra = np.full((360, 640, 4), i % 256, np.uint8)
    depth = np.full((360, 640), 1.0 + i, np.float32)
    stamp = time.time_ns()
    return (numpy_to_image(bgra, "bgra8", header(stamp, "cam")), numpy_to_image(depth, "32FC1", header(stamp, "cam")))


class Echo(Node):
    """Answers every depth image with its stamp and a running count."""

    def __init__(self, runtime) -> None:  # noqa: ANN001
        super().__init__("bench_echo", runtime)
        self.count = 0
        self.ack = self.create_publisher("std_msgs/msg/Header", ACK, QOS)
        self.create_subscription("sensor_msgs/msg/Image", RGB, lambda msg: None, QOS)
        self.create_subscription("sensor_msgs/msg/Image", DEPTH, self.on_depth, QOS)

    def on_depth(self, msg) -> None:  # noqa: ANN001
        self.count += 1
        self.ack.publish(make("std_msgs/msg/Header", stamp=msg.header.stamp, frame_id=str(self.count)))


class Sender(Node):
    """Publishes frames and keeps the acks (stamp of the frame, the echo's count, arrival)."""

    def __init__(self, runtime) -> None:  # noqa: ANN001
        super().__init__("bench_sender", runtime)
        self.rgb = self.create_publisher("sensor_msgs/msg/Image", RGB, QOS)
        self.depth = self.create_publisher("sensor_msgs/msg/Image", DEPTH, QOS)
        self.acks: list[tuple[int, int, int]] = []
        self.create_subscription("std_msgs/msg/Header", ACK, self.on_ack, QoS(depth=1000))

    def send(self, i: int) -> None:
        rgb, depth = frame(i)
        self.rgb.publish(rgb)
        self.depth.publish(depth)

    def on_ack(self, msg) -> None:  # noqa: ANN001
        self.acks.append((msg.stamp.sec * 1_000_000_000 + msg.stamp.nanosec, int(msg.frame_id), time.time_ns()))


@dataclass
class Figures:
    latency_ms: float
    frames_s: dict[int, float]


def measure(send, spin, acks, pings: int, burst: int) -> Figures:  # noqa: ANN001 - callables of one transport
    """Latency of pings single frames, then throughput of burst frames for each of WINDOWS."""
    rtts = []
    for i in range(pings):
        before = len(acks)
        send(i)
        deadline = time.monotonic() + 10
        while len(acks) == before:
            if time.monotonic() > deadline:
                raise RuntimeError(f"no ack for ping {i} within 10 s: is the echo process running?")
            spin()
        rtts.append(acks[-1][2] - acks[-1][0])
    return Figures(median(rtts) / 2 / 1e6, {window: throughput(send, spin, acks, pings, burst, window)
                                             for window in WINDOWS})


def throughput(send, spin, acks, first: int, burst: int, window: int) -> float:  # noqa: ANN001
    """Frames a second delivered (acknowledged) with at most window frames unacknowledged."""
    first_count = acks[-1][1]
    sent, start = 0, time.perf_counter()
    deadline = time.monotonic() + 60
    while acks[-1][1] < first_count + burst and time.monotonic() < deadline:
        if sent < burst and sent - (acks[-1][1] - first_count) < window:
            send(first + sent)
            sent += 1
            spin(0.0)
        else:
            spin()
    received = acks[-1][1] - first_count
    if received < burst:
        raise RuntimeError(f"the echo got {received} of {burst} frames within 60 s")
    return burst / (time.perf_counter() - start)


def in_process(pings: int, burst: int) -> Figures:
    runtime = InProcessRuntime()
    Echo(runtime)
    sender = Sender(runtime)
    return measure(sender.send, lambda timeout=0.0: runtime.spin_for(0.0), sender.acks, pings, burst)


def over_dds(pings: int, burst: int) -> Figures:
    from localnav_ros.runtime.dds_backend import DdsRuntime

    runtime = DdsRuntime(domain_id=DOMAIN)
    sender = Sender(runtime)
    wait_matched(lambda: runtime.spin_once(0.05), sender, lambda: sender.rgb.writer.writer)
    return measure(sender.send, lambda timeout=0.01: runtime.spin_once(timeout), sender.acks, pings, burst)


def wait_matched(spin, sender, writer) -> None:  # noqa: ANN001
    deadline = time.monotonic() + 30
    while len(writer().get_matched_subscriptions()) == 0:
        if time.monotonic() > deadline:
            raise RuntimeError("the echo process never matched (discovery on lo failed?)")
        spin()
    time.sleep(0.5)


def raw_types():  # noqa: ANN201 - IdlStruct classes, built here so cyclonedds is imported lazily
    from dataclasses import dataclass as idl_dataclass

    from cyclonedds.idl import IdlStruct
    from cyclonedds.idl import types as t

    @idl_dataclass
    class RawImage(IdlStruct, typename="bench::RawImage"):
        stamp_ns: t.int64
        height: t.uint32
        width: t.uint32
        encoding: str
        data: t.sequence[t.uint8]

    @idl_dataclass
    class RawAck(IdlStruct, typename="bench::RawAck"):
        stamp_ns: t.int64
        count: t.int64

    return RawImage, RawAck


def raw_endpoints(domain: int):  # noqa: ANN201
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.pub import DataWriter
    from cyclonedds.qos import Policy, Qos
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration

    image_type, ack_type = raw_types()
    participant = DomainParticipant(domain)
    qos = Qos(Policy.History.KeepLast(10), Policy.Reliability.Reliable(duration(seconds=1)))
    topics = {name: Topic(participant, f"bench_raw{name}", kind) for name, kind in
              ((RGB, image_type), (DEPTH, image_type), (ACK, ack_type))}
    return participant, topics, qos, image_type, ack_type, DataWriter, DataReader


def raw(pings: int, burst: int) -> Figures:
    from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet
    from cyclonedds.util import duration

    participant, topics, qos, image_type, _, writer_type, reader_type = raw_endpoints(DOMAIN)
    rgb_writer, depth_writer = writer_type(participant, topics[RGB], qos), writer_type(participant, topics[DEPTH], qos)
    ack_reader = reader_type(participant, topics[ACK], qos)
    waitset = WaitSet(participant)
    waitset.attach(ReadCondition(ack_reader, SampleState.Any | ViewState.Any | InstanceState.Any))
    acks: list[tuple[int, int, int]] = []
    rgb_bytes, depth_bytes = np.zeros(640 * 360 * 4, np.uint8).tobytes(), np.zeros(640 * 360 * 4, np.uint8).tobytes()

    def send(i: int) -> None:
        stamp = time.time_ns()
        rgb_writer.write(image_type(stamp, 360, 640, "bgra8", rgb_bytes))
        depth_writer.write(image_type(stamp, 360, 640, "32FC1", depth_bytes))

    def spin(timeout: float = 0.01) -> None:
        waitset.wait(duration(seconds=timeout))
        acks.extend((a.stamp_ns, a.count, time.time_ns()) for a in ack_reader.take(100))

    wait_matched(spin, None, lambda: rgb_writer)
    return measure(send, spin, acks, pings, burst)


def echo(kind: str, seconds: float) -> None:
    """The other process: answer frames for seconds (or until SIGTERM), over the DDS runtime or
    plain cyclonedds."""
    end = time.monotonic() + seconds
    stopped: list[int] = []
    signal.signal(signal.SIGTERM, lambda signum, _: stopped.append(signum))
    if kind == "dds":
        from localnav_ros.runtime.dds_backend import DdsRuntime

        runtime = DdsRuntime(domain_id=DOMAIN)
        Echo(runtime)
        while time.monotonic() < end and not stopped:
            runtime.spin_once(0.05)
        return
    from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet
    from cyclonedds.internal import InvalidSample
    from cyclonedds.util import duration

    participant, topics, qos, _, ack_type, writer_type, reader_type = raw_endpoints(DOMAIN)
    rgb_reader, depth_reader = reader_type(participant, topics[RGB], qos), reader_type(participant, topics[DEPTH], qos)
    ack_writer = writer_type(participant, topics[ACK], qos)
    waitset = WaitSet(participant)
    for reader in (rgb_reader, depth_reader):
        waitset.attach(ReadCondition(reader, SampleState.Any | ViewState.Any | InstanceState.Any))
    count = 0
    while time.monotonic() < end and not stopped:
        waitset.wait(duration(seconds=0.05))
        rgb_reader.take(100)
        for image in depth_reader.take(100):
            if isinstance(image, InvalidSample):  # the sender's writer went away: no frame
                continue
            count += 1
            ack_writer.write(ack_type(image.stamp_ns, count))


def with_echo(kind: str, run, seconds: float) -> Figures:  # noqa: ANN001
    process = subprocess.Popen([sys.executable, __file__, "--echo", kind, "--seconds", str(seconds)])
    try:
        return run()
    finally:
        process.terminate()
        process.wait(timeout=30)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer frames, well under a minute")
    parser.add_argument("--echo", choices=("dds", "raw"), help=argparse.SUPPRESS)
    parser.add_argument("--seconds", type=float, default=120.0, help=argparse.SUPPRESS)
    args = parser.parse_args()
    os.environ.setdefault("CYCLONEDDS_URI", participant_config("lo", max_message_size="65500B"))
    if args.echo:
        echo(args.echo, args.seconds)
        return
    pings, burst = (20, 50) if args.quick else (200, 500)
    results = {"inprocess": in_process(pings, burst),
               "dds": with_echo("dds", lambda: over_dds(pings, burst), 25 if args.quick else 120),
               "raw": with_echo("raw", lambda: raw(pings, burst), 25 if args.quick else 120)}
    print(f"cores: {os.cpu_count()}  frame: bgra8 + 32FC1 at 640x360 ({FRAME_MB:.2f} MB)  pings: {pings}  burst: {burst}")
    for name, figures in results.items():
        rates = "  ".join(f"{fps:7.1f} frames/s ({fps * FRAME_MB:7.1f} MB/s) with {w} in flight"
                          for w, fps in figures.frames_s.items())
        print(f"{name:>9}: latency {figures.latency_ms:8.3f} ms (median one-way)  {rates}")
    print("BENCH dds " + " ".join(f"{name}_latency_ms={f.latency_ms:.3f} "
                                  + " ".join(f"{name}_fps_w{w}={fps:.1f}" for w, fps in f.frames_s.items())
                                  for name, f in results.items()))


if __name__ == "__main__":
    main()
