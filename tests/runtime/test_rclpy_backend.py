"""The rclpy adapter, checked against a stand-in for rclpy (rclpy cannot be installed here).

The stand-in has rclpy's call shapes only as far as the adapter uses them: it proves that node
code sees rosbags messages while rclpy is handed CDR bytes, and that parameters are declared on
the rclpy node.
"""

import sys
import types

import pytest

from localnav_ros.msgs import deserialize, make, serialize
from localnav_ros.runtime import Node


class FakeRclpyNode:
    def __init__(self, name, parameter_overrides):
        self.name = name
        self.overrides = {p.name: p.value for p in parameter_overrides}
        self.published, self.subscriptions = [], []

    def declare_parameter(self, name, default):
        return types.SimpleNamespace(value=self.overrides.get(name, default))

    def create_publisher(self, msg_class, topic, qos):
        return types.SimpleNamespace(publish=lambda data: self.published.append((topic, data)))

    def create_subscription(self, msg_class, topic, callback, qos, raw=False):
        self.subscriptions.append((msg_class, topic, callback, qos, raw))

    def create_timer(self, period, callback):
        return (period, callback)

    def get_clock(self):
        return types.SimpleNamespace(now=lambda: types.SimpleNamespace(nanoseconds=42))


@pytest.fixture
def fake_rclpy(monkeypatch):
    created = []
    rclpy = types.ModuleType("rclpy")
    rclpy.ok = lambda: True
    rclpy.create_node = lambda name, parameter_overrides: created.append(FakeRclpyNode(name, parameter_overrides)) or created[-1]
    parameter = types.ModuleType("rclpy.parameter")
    parameter.Parameter = lambda name, value: types.SimpleNamespace(name=name, value=value)
    qos = types.ModuleType("rclpy.qos")
    qos.QoSProfile = lambda **kw: kw
    qos.HistoryPolicy = types.SimpleNamespace(KEEP_LAST="keep_last")
    qos.ReliabilityPolicy = types.SimpleNamespace(RELIABLE="reliable", BEST_EFFORT="best_effort")
    qos.DurabilityPolicy = types.SimpleNamespace(TRANSIENT_LOCAL="transient_local", VOLATILE="volatile")
    std_msgs = types.ModuleType("std_msgs")
    std_msgs_msg = types.ModuleType("std_msgs.msg")
    std_msgs_msg.String = type("String", (), {})
    for name, module in {
        "rclpy": rclpy, "rclpy.parameter": parameter, "rclpy.qos": qos, "std_msgs": std_msgs, "std_msgs.msg": std_msgs_msg,
    }.items():
        monkeypatch.setitem(sys.modules, name, module)
    return created


class Echo(Node):
    def __init__(self, runtime, **overrides):
        super().__init__("echo", runtime, overrides)
        self.prefix = self.declare_parameter("prefix", ">")
        self.pub = self.create_publisher("std_msgs/msg/String", "out", 10)
        self.create_subscription("std_msgs/msg/String", "in", self.on_message, 10)

    def on_message(self, msg):
        self.pub.publish(make("std_msgs/msg/String", data=self.prefix + msg.data))


def test_rclpy_nodes_get_bytes_and_node_code_gets_rosbags_messages(fake_rclpy):
    from localnav_ros.runtime.rclpy_backend import RclpyRuntime

    node = Echo(RclpyRuntime(), prefix="echo:")
    rclpy_node = fake_rclpy[0]
    msg_class, topic, callback, qos, raw = rclpy_node.subscriptions[0]
    assert (msg_class.__name__, topic, raw) == ("String", "in", True)
    assert qos["reliability"] == "reliable" and qos["depth"] == 10
    callback(serialize(make("std_msgs/msg/String", data="hi")))
    out_topic, data = rclpy_node.published[0]
    assert out_topic == "out" and deserialize(data, "std_msgs/msg/String").data == "echo:hi"
    assert node.get_clock().now().nanoseconds == 42
