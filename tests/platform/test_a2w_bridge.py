"""The A2 bridge: Move at a fixed rate while commands are fresh, one StopMove when they go stale,
are not finite or the bridge shuts down; the limits and the bridge refuse settings out of range."""

import json

import pytest

from localnav_ros.adapters.sport_request import to_request_msg
from localnav_ros.msgs import deserialize, serialize
from localnav_ros.platform import PlatformError, PlatformLimits
from localnav_ros.platform.a2w_bridge import (
    MOVE_API_ID,
    STOP_MOVE_API_ID,
    BridgeConfig,
    BridgeState,
    bridge_tick,
    on_command,
    shutdown_request,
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


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), float("-inf")])
def test_a_non_finite_command_gives_stop_move_not_a_move_with_zeros(bad):
    config = BridgeConfig()
    moving = bridge_tick(config, on_command(BridgeState(), (0.5, 0.0, 0.0), now_ns=0), now_ns=50 * MS)[1]
    request, state = bridge_tick(config, on_command(moving, (0.5, bad, 0.2), now_ns=60 * MS), now_ns=100 * MS)
    assert request.api_id == STOP_MOVE_API_ID and state.stopped
    assert bridge_tick(config, state, now_ns=150 * MS)[0] is None  # one StopMove, then silence
    state = on_command(state, (0.3, 0.0, 0.0), now_ns=160 * MS)
    assert bridge_tick(config, state, now_ns=200 * MS)[0].api_id == MOVE_API_ID


def test_a_command_received_after_now_is_stale_because_the_clock_stepped_back():
    config = BridgeConfig()
    state = on_command(BridgeState(), (0.5, 0.0, 0.0), now_ns=1000 * MS)
    request, state = bridge_tick(config, state, now_ns=1050 * MS)
    assert request.api_id == MOVE_API_ID
    request, state = bridge_tick(config, state, now_ns=900 * MS)  # the clock went back 150 ms
    assert request.api_id == STOP_MOVE_API_ID


def test_shutdown_sends_one_stop_move_and_nothing_after_it():
    config = BridgeConfig()
    state = bridge_tick(config, on_command(BridgeState(), (0.5, 0.0, 0.0), now_ns=0), now_ns=50 * MS)[1]
    request, state = shutdown_request(state)
    assert request.api_id == STOP_MOVE_API_ID and state.shut_down
    assert shutdown_request(state) == (None, state)
    state = on_command(state, (0.5, 0.0, 0.0), now_ns=60 * MS)
    assert bridge_tick(config, state, now_ns=100 * MS)[0] is None


@pytest.mark.parametrize(("field", "value", "message"), [
    ("rate_hz", 0.0, r"rate_hz=0 is out of range: set it within \(0, 100\] Hz"),
    ("command_timeout_s", -0.5, r"command_timeout_s=-0.5 is out of range: set it within \(0, 1\] s"),
    ("command_timeout_s", 500.0, r"command_timeout_s=500 .*\(0, 1\] s"),  # milliseconds by mistake
])
def test_the_bridge_refuses_a_rate_or_timeout_out_of_range(field, value, message):
    with pytest.raises(PlatformError, match=message):
        BridgeConfig(**{field: value})


def test_limits_refuse_negative_or_nan_speeds_naming_the_field():
    with pytest.raises(PlatformError, match=r"max_backward_mps=-0.3 is out of range: set it within \[0, 5\] m/s"):
        PlatformLimits(1.5, -0.3, 1.0, 1.0, 2.0, 3.0)
    with pytest.raises(ValueError, match=r"max_yaw_rps=nan"):  # PlatformError is a ValueError
        PlatformLimits(1.5, 0.3, 1.0, float("nan"), 2.0, 3.0)
