"""The A2 bridge: Move at a fixed rate while commands are fresh, one StopMove when they go stale."""

import json

from localnav_ros.msgs import deserialize, serialize
from localnav_ros.navigation.bridge import (
    MOVE_API_ID,
    STOP_MOVE_API_ID,
    BridgeConfig,
    BridgeState,
    bridge_tick,
    on_command,
    shutdown_request,
    to_request_msg,
)

MS = 1_000_000


def test_a_fresh_command_becomes_a_clamped_move_with_x_y_z_parameters():
    state = on_command(BridgeState(), (3.0, -0.2, -2.0), now_ns=1000 * MS)
    request, state = bridge_tick(BridgeConfig(), state, now_ns=1100 * MS)
    assert request.api_id == MOVE_API_ID == 1008
    assert json.loads(request.parameter) == {"x": 1.5, "y": -0.2, "z": -1.0}
    assert not state.stopped


def test_a_command_older_than_500_ms_gives_one_stop_move_then_silence():
    config = BridgeConfig()
    state = on_command(BridgeState(), (0.5, 0.0, 0.0), now_ns=0)
    request, state = bridge_tick(config, state, now_ns=500 * MS)
    assert request.api_id == MOVE_API_ID
    request, state = bridge_tick(config, state, now_ns=501 * MS)
    assert request.api_id == STOP_MOVE_API_ID == 1003
    assert bridge_tick(config, state, now_ns=600 * MS)[0] is None
    state = on_command(state, (0.2, 0.0, 0.0), now_ns=700 * MS)
    assert bridge_tick(config, state, now_ns=750 * MS)[0].api_id == MOVE_API_ID


def test_no_command_ever_sends_nothing_and_shutdown_always_stops():
    state = BridgeState()
    assert bridge_tick(BridgeConfig(), state, now_ns=10 * MS)[0] is None
    request, state = shutdown_request(state)
    assert request.api_id == STOP_MOVE_API_ID and state.stopped


def test_request_ids_increase_and_the_message_round_trips_through_cdr():
    state = on_command(BridgeState(), (0.4, 0.1, 0.3), now_ns=0)
    first, state = bridge_tick(BridgeConfig(), state, now_ns=50 * MS)
    second, state = bridge_tick(BridgeConfig(), state, now_ns=100 * MS)
    assert second.request_id == first.request_id + 1
    msg = to_request_msg(second)
    back = deserialize(serialize(msg, "unitree_api/msg/Request"), "unitree_api/msg/Request")
    assert back.header.identity.api_id == 1008
    assert back.header.identity.id == second.request_id
    assert json.loads(back.parameter) == {"x": 0.4, "y": 0.1, "z": 0.3}
    assert len(back.binary) == 0


def test_non_finite_commands_are_sent_as_zero():
    state = on_command(BridgeState(), (float("nan"), float("inf"), 0.2), now_ns=0)
    request, _ = bridge_tick(BridgeConfig(), state, now_ns=1)
    assert json.loads(request.parameter) == {"x": 0.0, "y": 0.0, "z": 0.2}
