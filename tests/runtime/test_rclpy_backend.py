"""The rclpy adapter, checked against the stand-in for rclpy in conftest.py (rclpy cannot be installed here).

Node code sees rosbags messages while rclpy is handed CDR bytes; callbacks that raise are
counted and logged, not fatal; Python logging reaches the rclpy logger at its level; every node
reports on /diagnostics; parameter changes are applied or refused with a reason; and the node's
destroy_node runs once, before the context shuts down, however the process ends.
"""

import logging
import signal

import pytest

from localnav_ros.msgs import deserialize, make, serialize
from localnav_ros.runtime import Node
from localnav_ros.runtime.diagnostics import DIAGNOSTICS_PERIOD_S, ERROR, OK, WARN


class Echo(Node):
    def __init__(self, runtime, **overrides):
        super().__init__("echo", runtime, overrides)
        self.prefix = self.declare_parameter("prefix", ">")
        self.gain = self.declare_parameter("gain", 1.0, on_change=self.set_gain)
        self.pub = self.create_publisher("std_msgs/msg/String", "out", 10)
        self.create_subscription("std_msgs/msg/String", "in", self.on_message, 10)

    def on_message(self, msg):
        if msg.data == "boom":
            raise ValueError("cannot echo boom")
        self.pub.publish(make("std_msgs/msg/String", data=self.prefix + msg.data))

    def set_gain(self, value):
        if value <= 0:
            raise ValueError(f"gain must be positive, got {value}")
        self.gain = value


class Stopper(Echo):
    """Sends one last message from destroy_node, as the A2-W bridge sends StopMove."""

    destroyed = 0

    def destroy_node(self):
        Stopper.destroyed += 1
        self.pub.publish(make("std_msgs/msg/String", data="stop"))
        super().destroy_node()


def feed(rclpy_node, data: str) -> None:
    """One message on the node's /in subscription, as rclpy would deliver it (raw bytes)."""
    (subscription,) = [s for s in rclpy_node.subscriptions if s.topic_name == "/in"]
    subscription.callback(serialize(make("std_msgs/msg/String", data=data)))


def test_rclpy_nodes_get_bytes_and_node_code_gets_rosbags_messages(fake_rclpy, rclpy_runtime):
    node = Echo(rclpy_runtime, prefix="echo:")
    rclpy_node = fake_rclpy.nodes[0]
    (subscription,) = [s for s in rclpy_node.subscriptions if s.topic_name == "/in"]
    assert (subscription.msg_class.__name__, subscription.raw) == ("String", True)
    assert subscription.qos["reliability"] == "reliable" and subscription.qos["depth"] == 10
    feed(rclpy_node, "hi")
    out_topic, data = rclpy_node.published[0]
    assert out_topic == "out" and deserialize(data, "std_msgs/msg/String").data == "echo:hi"
    assert node.get_clock().now().nanoseconds == 42
    assert fake_rclpy.context.init_args["signal_handler_options"] == "no"


def test_a_raising_callback_is_counted_and_logged_with_its_context_and_the_node_goes_on(fake_rclpy, rclpy_runtime):
    Echo(rclpy_runtime)
    rclpy_node = fake_rclpy.nodes[0]
    feed(rclpy_node, "boom")
    feed(rclpy_node, "ok")
    assert [deserialize(d, "std_msgs/msg/String").data for _, d in rclpy_node.published] == [">ok"]
    ((severity, message),) = [r for r in rclpy_node.logger.records if "raised" in r[1]]
    assert severity == 40
    assert "callback on /in raised (error 1 so far)" in message and "ValueError: cannot echo boom" in message
    assert "Traceback" in message


def test_python_logging_and_the_node_logger_go_to_the_rclpy_logger_at_its_level(fake_rclpy):
    from localnav_ros.runtime.rclpy_backend import RclpyRuntime

    fake_rclpy.log_level = 10  # --ros-args --log-level debug
    runtime = RclpyRuntime()
    node = Echo(runtime)
    library = logging.getLogger("localnav_ros.navigator.navigator")
    try:
        library.debug("a debug line")
        library.info("an info line")
        library.warning("a warning line")
        library.error("an error line")
        node.get_logger().warning("from the node", once=True)
        node.get_logger().warning("from the node", once=True)
        node.get_logger().info("node info")
    finally:
        runtime.shutdown()
    records = fake_rclpy.nodes[0].logger.records
    assert records == [(10, "[localnav_ros.navigator.navigator] a debug line"),
                       (20, "[localnav_ros.navigator.navigator] an info line"),
                       (30, "[localnav_ros.navigator.navigator] a warning line"),
                       (40, "[localnav_ros.navigator.navigator] an error line"),
                       (30, "from the node"), (20, "node info")]
    library.error("after shutdown")
    assert len(fake_rclpy.nodes[0].logger.records) == len(records)


def test_python_debug_records_are_not_forwarded_at_the_default_info_level(fake_rclpy, rclpy_runtime):
    Echo(rclpy_runtime)
    logging.getLogger("localnav_ros.scene_graph.builder").debug("hidden")
    logging.getLogger("localnav_ros.scene_graph.builder").info("shown")
    assert fake_rclpy.nodes[0].logger.records == [(20, "[localnav_ros.scene_graph.builder] shown")]


def test_each_node_reports_rates_drops_errors_and_latency_on_diagnostics(fake_rclpy, rclpy_runtime):
    Echo(rclpy_runtime)
    rclpy_node = fake_rclpy.nodes[0]
    publish_diagnostics = rclpy_node.timer(DIAGNOSTICS_PERIOD_S)
    for data in ("a", "b", "boom"):
        feed(rclpy_node, data)
    (subscription,) = [s for s in rclpy_node.subscriptions if s.topic_name == "/in"]
    subscription.event_callbacks.message_lost(type("Lost", (), {"total_count_change": 3})())
    fake_rclpy.now_ns += 2_000_000_000
    publish_diagnostics()
    topic, data = rclpy_node.published[-1]
    assert topic == "/diagnostics"
    (status,) = deserialize(data, "diagnostic_msgs/msg/DiagnosticArray").status
    values = {kv.key: kv.value for kv in status.values}
    assert status.name == "echo" and status.level == ERROR
    assert "latest on /in: ValueError: cannot echo boom" in status.message
    assert values["/in: rate_hz"] == "1.50" and values["/in: dropped"] == "3" and values["/in: errors"] == "1"
    assert float(values["/in: mean_ms"]) >= 0.0
    fake_rclpy.now_ns += 1_000_000_000
    publish_diagnostics()
    (status,) = deserialize(rclpy_node.published[-1][1], "diagnostic_msgs/msg/DiagnosticArray").status
    assert status.level == OK and {kv.key: kv.value for kv in status.values}["/in: rate_hz"] == "0.00"
    subscription.event_callbacks.message_lost(type("Lost", (), {"total_count_change": 1})())
    publish_diagnostics()
    (status,) = deserialize(rclpy_node.published[-1][1], "diagnostic_msgs/msg/DiagnosticArray").status
    assert status.level == WARN and "dropped" in status.message and "/in" in status.message


def test_a_middleware_without_lost_message_events_still_subscribes_and_reports_drops_as_unknown(
        fake_rclpy, rclpy_runtime):
    fake_rclpy.reports_lost_messages = False
    Echo(rclpy_runtime)
    rclpy_node = fake_rclpy.nodes[0]
    feed(rclpy_node, "hi")
    rclpy_node.timer(DIAGNOSTICS_PERIOD_S)()
    (status,) = deserialize(rclpy_node.published[-1][1], "diagnostic_msgs/msg/DiagnosticArray").status
    assert {kv.key: kv.value for kv in status.values}["/in: dropped"] == "n/a"


def test_a_parameter_set_is_refused_with_the_reason_unless_the_node_made_it_dynamic(fake_rclpy, rclpy_runtime):
    node = Echo(rclpy_runtime, prefix="echo:")  # declaring ran the callback: declarations pass
    rclpy_node = fake_rclpy.nodes[0]
    (refused,) = rclpy_node.set_parameters([type("P", (), {"name": "prefix", "value": "new:"})()])
    assert not refused.successful
    assert "prefix of node 'echo' is read at start-up; restart the node with the new value" in refused.reason
    assert node.prefix == "echo:" and rclpy_node.parameters["prefix"] == "echo:"
    (applied,) = rclpy_node.set_parameters([type("P", (), {"name": "gain", "value": 2.0})()])
    assert applied.successful and node.gain == 2.0 and node.get_parameter("gain").value == 2.0
    (invalid,) = rclpy_node.set_parameters([type("P", (), {"name": "gain", "value": -1.0})()])
    assert not invalid.successful and "gain must be positive, got -1.0" in invalid.reason and node.gain == 2.0


def _ending(kind: str):
    """What one spin does to end the process in the way named by kind."""
    def on_spin():
        if kind == "sigterm":
            signal.raise_signal(signal.SIGTERM)
        elif kind == "sigint":
            signal.raise_signal(signal.SIGINT)
        elif kind == "keyboard_interrupt":
            raise KeyboardInterrupt
        elif kind == "exception":
            raise RuntimeError("the executor failed")
    return on_spin


@pytest.mark.parametrize("kind", ["sigterm", "sigint", "keyboard_interrupt", "exception"])
def test_destroy_node_runs_once_while_the_context_is_valid_however_the_node_ends(fake_rclpy, kind):
    from localnav_ros.runtime.rclpy_backend import run_node

    Stopper.destroyed = 0
    fake_rclpy.on_spin = _ending(kind)
    handlers = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM))
    if kind == "exception":
        with pytest.raises(RuntimeError, match="the executor failed"):
            run_node(Stopper)
    else:
        run_node(Stopper)
    rclpy_node = fake_rclpy.nodes[0]
    assert Stopper.destroyed == 1
    assert deserialize(rclpy_node.published[-1][1], "std_msgs/msg/String").data == "stop"
    assert rclpy_node.destroyed_while_ok == [True]
    assert not fake_rclpy.context.ok()
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == handlers


def test_a_context_shut_down_elsewhere_ends_the_spin_and_destroy_node_still_runs_once(fake_rclpy):
    from localnav_ros.runtime.rclpy_backend import run_node

    Stopper.destroyed = 0
    fake_rclpy.on_spin = lambda: setattr(fake_rclpy.context, "initialised", fake_rclpy.spins < 3)
    with pytest.raises(Exception, match="context is invalid"):
        run_node(Stopper)  # the last message cannot go out any more, and that is reported
    assert Stopper.destroyed == 1 and fake_rclpy.nodes[0].destroyed_while_ok == [False]
