import pytest

from localnav_ros.msgs import make
from localnav_ros.runtime import LATCHED_QOS, InProcessRuntime, Node, QoS, RuntimeGraphError
from localnav_ros.runtime.diagnostics import ERROR, OK, WARN


class Talker(Node):
    def __init__(self, runtime, **overrides):
        super().__init__("talker", runtime, overrides)
        self.rate_hz = self.declare_parameter("rate_hz", 2.0)
        self.topic = self.declare_parameter("topic", "chatter")
        self.pub = self.create_publisher("std_msgs/msg/String", self.topic, 10)
        self.count = 0
        self.create_timer(1.0 / self.rate_hz, self.on_tick)

    def on_tick(self):
        self.count += 1
        self.pub.publish(make("std_msgs/msg/String", data=f"{self.count}@{self.get_clock().now().nanoseconds}"))


class Listener(Node):
    def __init__(self, runtime, depth=10, fail_on=None, **overrides):
        super().__init__("listener", runtime, overrides)
        self.heard = []
        self.fail_on = fail_on
        self.create_subscription("std_msgs/msg/String", "chatter", self.on_message, depth)

    def on_message(self, msg):
        self.heard.append(msg.data)
        if msg.data == self.fail_on:
            raise ValueError("bad message")


def test_timers_fire_on_the_sim_clock_and_messages_arrive_in_order():
    rt = InProcessRuntime()
    talker, listener = Talker(rt, rate_hz=4.0), Listener(rt)
    rt.spin_until(1_000_000_000)
    assert listener.heard == ["1@250000000", "2@500000000", "3@750000000", "4@1000000000"]
    assert rt.now_ns == 1_000_000_000
    assert rt.stats().published["/chatter"] == 4
    assert talker.get_parameter("rate_hz").value == 4.0


def test_injected_messages_are_delivered_at_their_stamp_in_timestamp_order():
    rt = InProcessRuntime()
    listener = Listener(rt)
    rt.publish("/chatter", make("std_msgs/msg/String", data="late"), 300)
    rt.publish("/chatter", make("std_msgs/msg/String", data="early"), 100)
    rt.spin_until(200)
    assert listener.heard == ["early"]
    rt.spin_until(400)
    assert listener.heard == ["early", "late"]


def test_a_raising_callback_is_counted_and_the_graph_goes_on():
    rt = InProcessRuntime()
    Talker(rt, rate_hz=10.0)
    listener = Listener(rt, fail_on="2@200000000")
    rt.spin_until(500_000_000)
    assert len(listener.heard) == 5
    stats = rt.stats().callbacks["listener:/chatter"]
    assert (stats.calls, stats.errors) == (5, 1)
    assert "ValueError: bad message" in stats.last_error


def test_queue_depth_drops_the_oldest_messages_and_counts_them():
    rt = InProcessRuntime()
    listener = Listener(rt, depth=2)
    for i in range(5):
        rt.publish("chatter", make("std_msgs/msg/String", data=str(i)), 100)
    # All five are injected at t=100 before any delivery runs: the queue of depth 2 keeps the newest.
    rt.spin_until(100)
    assert listener.heard[-1] == "4"
    assert sum(rt.stats().dropped.values()) == 5 - len(listener.heard)


def test_latched_topics_reach_late_subscribers():
    rt = InProcessRuntime()
    node = Node("static", rt)
    pub = node.create_publisher("std_msgs/msg/String", "tf_like", LATCHED_QOS)
    pub.publish(make("std_msgs/msg/String", data="static"))
    rt.spin_until(10)
    heard = []
    late = Node("late", rt)
    late.create_subscription("std_msgs/msg/String", "tf_like", lambda m: heard.append(m.data), LATCHED_QOS)
    rt.spin_until(20)
    assert heard == ["static"]


def test_a_reliable_subscriber_gets_nothing_from_a_best_effort_publisher():
    rt = InProcessRuntime()
    heard = []
    Node("sub", rt).create_subscription("std_msgs/msg/String", "x", heard.append, QoS(depth=5, reliable=True))
    Node("pub", rt).create_publisher("std_msgs/msg/String", "x", QoS(depth=5, reliable=False)).publish(
        make("std_msgs/msg/String", data="a")
    )
    rt.spin_until(1)
    assert heard == []


def test_topic_remapping_and_type_conflicts():
    rt = InProcessRuntime(remappings={"/chatter": "/renamed"})
    Talker(rt)
    heard = []
    rt.subscribe("/renamed", lambda m: heard.append(m.data))
    rt.spin_until(500_000_000)
    assert heard == ["1@500000000"]
    with pytest.raises(RuntimeGraphError, match="already carries"):
        Node("other", rt).create_publisher("std_msgs/msg/Int32", "/renamed", 10)


def test_publishing_the_wrong_type_is_an_error():
    rt = InProcessRuntime()
    pub = Node("n", rt).create_publisher("std_msgs/msg/String", "s", 10)
    with pytest.raises(RuntimeGraphError, match="carries std_msgs/msg/String"):
        pub.publish(make("std_msgs/msg/Int32"))


def test_jump_to_restarts_timers_without_firing_the_skipped_periods():
    rt = InProcessRuntime()
    talker = Talker(rt, rate_hz=5.0)
    rt.jump_to(1_000_000_000_000)
    rt.spin_until(1_000_000_000_000 + 400_000_000)
    assert talker.count == 2
    with pytest.raises(RuntimeGraphError, match="forward only"):
        rt.jump_to(0)


def test_parameter_files_set_values_and_overrides_win(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text(
        "/**:\n  ros__parameters:\n    topic: shared\n"
        "talker:\n  ros__parameters:\n    rate_hz: 5\n    nested:\n      value: 1\n"
    )
    rt = InProcessRuntime(parameter_files=[path])
    talker = Talker(rt)
    assert talker.rate_hz == 5.0 and isinstance(talker.rate_hz, float)
    assert talker.topic == "shared"
    assert Talker(rt, rate_hz=1.0).rate_hz == 1.0
    assert rt.parameter_files["talker"]["nested.value"] == 1


def test_a_parameter_of_the_wrong_type_is_refused(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text("talker:\n  ros__parameters:\n    rate_hz: fast\n")
    with pytest.raises(RuntimeGraphError, match="'rate_hz' must be float"):
        Talker(InProcessRuntime(parameter_files=[path]))


def test_a_misspelt_parameter_is_refused_naming_its_node_and_the_closest_declared_name(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text("/**:\n  ros__parameters:\n    use_sim_time: true\n"
                    "talker:\n  ros__parameters:\n    rate_hz: 5\n    rate_hzz: 5\n")
    rt = InProcessRuntime(parameter_files=[path])
    Talker(rt, topik="x")
    with pytest.raises(RuntimeGraphError) as error:
        rt.check_parameters()
    message = str(error.value)
    assert "node 'talker' has no parameter 'rate_hzz'; did you mean 'rate_hz'?" in message
    assert "no parameter 'topik'; did you mean 'topic'?" in message


def test_a_parameter_for_every_node_must_be_declared_by_one(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text("/**:\n  ros__parameters:\n    topic: shared\n    tpoic: x\n")
    rt = InProcessRuntime(parameter_files=[path])
    Talker(rt)
    with pytest.raises(RuntimeGraphError, match=r"no node has the parameter 'tpoic' given to every node"):
        rt.check_parameters()


def test_declared_parameters_and_sections_of_absent_nodes_pass(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text("talker:\n  ros__parameters:\n    rate_hz: 5\nlistener:\n  ros__parameters:\n    depth: 3\n")
    rt = InProcessRuntime(parameter_files=[path])
    Talker(rt)
    rt.check_parameters()


def test_a_malformed_parameter_file_names_itself(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("talker:\n  rate_hz: 5\n")
    with pytest.raises(RuntimeGraphError, match="bad.yaml.*no 'ros__parameters'"):
        InProcessRuntime(parameter_files=[path])


def test_a_tap_subscribed_before_any_node_does_not_fix_the_topic_type():
    rt = InProcessRuntime()
    heard = []
    rt.subscribe("/chatter", lambda m: heard.append(m.data))
    Talker(rt, rate_hz=2.0)
    rt.spin_until(500_000_000)
    assert heard == ["1@500000000"]


def diagnostics_by_node(reports) -> dict:
    """node name -> its DiagnosticStatus reports, in order."""
    by_node = {}
    for array in reports:
        for status in array.status:
            by_node.setdefault(status.name, []).append(status)
    return by_node


def test_every_node_reports_input_rate_errors_and_latency_on_diagnostics_once_a_second():
    rt = InProcessRuntime()
    Listener(rt, fail_on="3")
    reports = []
    rt.subscribe("/diagnostics", reports.append)
    for i in range(5):
        rt.publish("/chatter", make("std_msgs/msg/String", data=str(i)), 100_000_000 * (i + 1))
    rt.spin_until(2_000_000_000)
    first, second = diagnostics_by_node(reports)["listener"]
    values = {kv.key: kv.value for kv in first.values}
    assert first.level == ERROR and "latest on /chatter: ValueError: bad message" in first.message
    assert (values["/chatter: rate_hz"], values["/chatter: errors"], values["/chatter: dropped"]) == ("5.00", "1", "0")
    assert float(values["/chatter: mean_ms"]) >= 0.0 and values["timer _publish_diagnostics: errors"] == "0"
    assert second.level == OK and second.message == "ok"
    assert {kv.key: kv.value for kv in second.values}["/chatter: rate_hz"] == "0.00"
    assert rt.stats().published["/diagnostics"] == 2


def test_a_subscription_that_drops_messages_is_reported_as_a_warning():
    rt = InProcessRuntime()
    Listener(rt, depth=1)
    reports = []
    rt.subscribe("/diagnostics", reports.append)
    for i in range(3):
        rt.publish("/chatter", make("std_msgs/msg/String", data=str(i)), 100)
    rt.spin_until(1_000_000_000)
    (status,) = diagnostics_by_node(reports)["listener"]
    assert status.level == WARN and status.message.endswith("on /chatter")
    assert {kv.key: kv.value for kv in status.values}["/chatter: dropped"] == "2"
