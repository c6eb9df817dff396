"""The a2_bridge node on the in-process runtime: Moves, StopMoves, and exactly one StopMove on
every way the node is destroyed (after a raised callback, before its timer ran, twice, with the
whole graph)."""

import json
from pathlib import Path

import pytest
import torch

from localnav_ros.msgs import header, make
from localnav_ros.planner.model import save_checkpoint
from localnav_ros.planner.policy import SruPolicy, SruPolicyConfig
from localnav_ros.platform import PlatformError
from localnav_ros.runtime import InProcessRuntime
from nodes.a2_bridge import A2BridgeNode
from nodes.registry import build_nodes

MS = 1_000_000
MOVE, STOP_MOVE = 1008, 1003
SMALL = SruPolicyConfig(hidden_size=16, encoder_width=8, attention_dim=16, attention_heads=2,
                        attention_queries=2, actor_hidden=(16,))


def _cmd_vel(stamp_ns: int, vx: float, wz: float = 0.0):
    twist = make("geometry_msgs/msg/Twist", linear=make("geometry_msgs/msg/Vector3", x=vx),
                 angular=make("geometry_msgs/msg/Vector3", z=wz))
    return make("geometry_msgs/msg/TwistStamped", header=header(stamp_ns, "base_link"), twist=twist)


def _bridge(**overrides):
    rt = InProcessRuntime()
    node = A2BridgeNode(rt, **overrides)
    requests = []
    rt.subscribe("/api/sport/request", requests.append)
    return rt, node, requests


def _api(requests) -> list[int]:
    return [r.header.identity.api_id for r in requests]


def test_the_bridge_turns_cmd_vel_into_moves_then_one_stop_move_and_stops_on_shutdown():
    rt, node, requests = _bridge()
    rt.publish("/cmd_vel", _cmd_vel(0, 2.0, 0.3), 0)
    rt.spin_until(1000 * MS)
    api = _api(requests)
    assert api.count(MOVE) == 10 and api[-1] == STOP_MOVE and api.count(STOP_MOVE) == 1  # 20 Hz for 500 ms
    assert json.loads(requests[0].parameter) == {"x": 1.5, "y": 0.0, "z": 0.3}
    node.destroy_node()
    rt.spin_until(1100 * MS)
    assert requests[-1].header.identity.api_id == STOP_MOVE and len(requests) == 12


def test_a_nan_on_cmd_vel_stops_the_robot_instead_of_moving_it():
    rt, node, requests = _bridge()
    rt.publish("/cmd_vel", _cmd_vel(0, 0.5), 0)
    rt.publish("/cmd_vel", _cmd_vel(120 * MS, float("nan")), 120 * MS)
    rt.spin_until(400 * MS)
    assert _api(requests) == [MOVE, MOVE, STOP_MOVE]  # Moves at 50 and 100 ms, StopMove at 150 ms


def test_destroying_the_bridge_after_a_callback_raised_sends_one_stop_move_and_nothing_after():
    rt, node, requests = _bridge()
    rt.publish("/cmd_vel", _cmd_vel(0, 0.5), 0)
    rt.publish("/cmd_vel", _cmd_vel(100 * MS, "fast"), 100 * MS)  # float("fast") raises in on_cmd_vel
    rt.spin_until(200 * MS)
    assert rt.stats().callbacks["a2_bridge:/cmd_vel"].errors == 1 and _api(requests)[-1] == MOVE
    node.destroy_node()
    rt.spin_until(1000 * MS)
    assert _api(requests) == [MOVE] * 4 + [STOP_MOVE]


def test_destroying_the_bridge_before_its_timer_ran_sends_one_stop_move():
    rt, node, requests = _bridge()
    node.destroy_node()
    rt.spin_until(1000 * MS)
    assert _api(requests) == [STOP_MOVE] and node.sent == {"move": 0, "stop_move": 1}


def test_destroying_the_bridge_twice_sends_one_stop_move():
    rt, node, requests = _bridge()
    rt.publish("/cmd_vel", _cmd_vel(0, 0.5), 0)
    rt.spin_until(100 * MS)
    node.destroy_node()
    node.destroy_node()
    rt.spin_until(1000 * MS)
    assert _api(requests) == [MOVE, MOVE, STOP_MOVE]


@pytest.fixture
def weights(tmp_path) -> Path:
    torch.manual_seed(0)
    path = tmp_path / "policy.pt"
    save_checkpoint(path, SruPolicy(SMALL), seed=0, step=0, source_revision="test", train_config={})
    return path


def test_tearing_down_the_planner_and_bridge_graph_sends_one_stop_move_last(weights):
    rt = InProcessRuntime()
    nodes = build_nodes(rt, ["sru_planner", "a2_bridge"],
                        {"sru_planner": {"weights_path": str(weights), "require_enable": False}})
    requests = []
    rt.subscribe("/api/sport/request", requests.append)
    rt.spin_until(1000 * MS)  # the planner publishes /cmd_vel (zero: no goal) and the bridge Moves
    assert set(_api(requests)) == {MOVE}
    for node in nodes.values():
        node.destroy_node()
    rt.spin_until(2000 * MS)
    api = _api(requests)
    assert api[-1] == STOP_MOVE and api.count(STOP_MOVE) == 1


def test_a_bridge_timeout_out_of_range_is_refused_at_start_up():
    with pytest.raises(PlatformError, match=r"^command_timeout_s=0 is out of range: set it within \(0, 1\] s$"):
        A2BridgeNode(InProcessRuntime(), command_timeout_s=0.0)
