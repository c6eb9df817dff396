from localnav_ros.bags import BagWriter, Recorder, read_bag, replay_bag
from localnav_ros.msgs import make
from localnav_ros.runtime import InProcessRuntime, Node


class Doubler(Node):
    """A node under test: doubles every Int32 it hears."""

    def __init__(self, runtime, **overrides):
        super().__init__("doubler", runtime, overrides)
        self.pub = self.create_publisher("std_msgs/msg/Int32", "doubled", 10)
        self.create_subscription("std_msgs/msg/Int32", "numbers", self.on_number, 10)

    def on_number(self, msg):
        self.pub.publish(make("std_msgs/msg/Int32", data=2 * msg.data))


START_NS = 1_700_000_000_000_000_000


def write_numbers(path, topic="/numbers"):
    with BagWriter(path) as writer:
        for i in range(10):
            writer.write(topic, "std_msgs/msg/Int32", START_NS + i * 50_000_000, make("std_msgs/msg/Int32", data=i))


def run_graph(bag, out, remappings=None):
    runtime = InProcessRuntime()
    Doubler(runtime)
    with BagWriter(out) as writer:
        Recorder(runtime, writer, ["/doubled"])
        result = replay_bag(bag, runtime, remappings=remappings)
    return runtime, result


def test_a_two_node_graph_runs_from_a_bag_on_the_bag_clock(tmp_path):
    write_numbers(tmp_path / "in")
    runtime, result = run_graph(tmp_path / "in", tmp_path / "out")
    assert result.published == 10 and result.stopped_early == ""
    out = list(read_bag(tmp_path / "out"))
    assert [m.decode().data for m in out] == [2 * i for i in range(10)]
    assert [m.log_time_ns for m in out] == [START_NS + i * 50_000_000 for i in range(10)]
    assert runtime.stats().published["/doubled"] == 10


def test_replay_remaps_recorded_topics(tmp_path):
    write_numbers(tmp_path / "in", topic="/old/numbers")
    _, result = run_graph(tmp_path / "in", tmp_path / "out", remappings={"/old/numbers": "/numbers"})
    assert result.published == 10
    assert sum(1 for _ in read_bag(tmp_path / "out")) == 10


def test_a_bag_replayed_twice_gives_byte_identical_outputs(tmp_path):
    write_numbers(tmp_path / "in")
    run_graph(tmp_path / "in", tmp_path / "first" / "out")
    run_graph(tmp_path / "in", tmp_path / "second" / "out")
    for name in ("metadata.yaml", "out.mcap"):
        assert (tmp_path / "first" / "out" / name).read_bytes() == (tmp_path / "second" / "out" / name).read_bytes()


def test_replay_of_a_truncated_bag_publishes_the_readable_part_and_reports_the_stop(tmp_path):
    with BagWriter(tmp_path / "in") as writer:  # 30 kB a number: 6 chunks of 1 MiB
        for i in range(200):
            stamp = START_NS + i * 1_000_000
            writer.write("/numbers", "std_msgs/msg/Int32", stamp, make("std_msgs/msg/Int32", data=i))
            writer.write("/padding", "std_msgs/msg/String", stamp, make("std_msgs/msg/String", data=f"{i:06d}" * 5000))
    data = (tmp_path / "in" / "in.mcap").read_bytes()
    (tmp_path / "in" / "in.mcap").write_bytes(data[: len(data) * 2 // 3])
    runtime = InProcessRuntime()
    Doubler(runtime)
    result = replay_bag(tmp_path / "in", runtime)
    assert 0 < result.published < 400
    assert "stopped after" in result.stopped_early
