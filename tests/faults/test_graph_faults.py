"""Graph faults on the real quadruped bag: a node bug, a slow decider, a dead depth stream and planner.

What must hold: a callback that raises is counted and the rest of the graph (and the task) goes
on; while the decider thinks the robot has no goal and the planner commands zero velocity; stale
depth stops the planner; a planner that dies makes the bridge send one StopMove.
"""

from __future__ import annotations

from typing import Any

import pytest

from localnav_ros.msgs import header, make
from localnav_ros.msgs.compressed import decompress
from localnav_ros.runtime import InProcessRuntime
from tests.faults.bag_streams import (
    DEPTH,
    DEPTH_COMPRESSED,
    RGB_COMPRESSED,
    Item,
    bag_time_s,
    first_seconds,
    retimed,
    run_graph,
    stamp_of,
)

pytestmark = pytest.mark.slow  # each test replays part of the bag through the graph

S = 1_000_000_000
DECISION = "/localnav/decision"
REQUEST = "/localnav/decision_request"
CMD_VEL = "/cmd_vel"
SPORT = "/api/sport/request"
STATUS = "/localnav/planner_status"
ROBOT_NODES = ("image_republisher", "scene_graph_builder", "prompt_composer", "vlm_decider", "navigator",
               "sru_planner", "a2_bridge")
# The bag's frames come every 0.6 s, so the planner's freshness gates must exceed that.
PLANNER = {"require_enable": False, "depth_timeout_s": 1.0, "odom_timeout_s": 1.0}


def is_zero(twist_stamped: Any) -> bool:
    t = twist_stamped.twist
    return (t.linear.x, t.linear.y, t.angular.z) == (0.0, 0.0, 0.0)


def test_a_callback_that_raises_is_counted_and_the_graph_and_the_task_go_on():
    failures = []

    def break_the_composer_once(_: InProcessRuntime, nodes: dict[str, Any]) -> None:
        composer = nodes["prompt_composer"].composer
        compose = composer.compose

        def compose_failing_once(*args: Any, **kwargs: Any) -> Any:
            if not failures:
                failures.append(True)
                raise RuntimeError("injected bug in the composer")
            return compose(*args, **kwargs)

        composer.compose = compose_failing_once

    run = run_graph(first_seconds(30.0), overrides={"navigator": {"decision_timeout_s": 5.0}},
                    prepare=break_the_composer_once, taps=(REQUEST, DECISION))
    failed = run.runtime.stats().callbacks["prompt_composer:/localnav/decision_request"]
    assert (failed.errors, failed.last_error) == (1, "RuntimeError: injected bug in the composer")
    assert run.runtime.stats().errors == 1
    first, second = run.taps[REQUEST]
    assert any(bag_time_s(u) > bag_time_s(first) for u in run.updates), "the builder kept publishing"
    # No prompt, so no decision: the navigator's decision timeout re-asks, saying why, and the
    # answer to the second request is acted on.
    assert bag_time_s(second) - bag_time_s(first) == pytest.approx(5.1, abs=0.11)
    assert list(second.history) == ["invalid answer (decider timed out)"]
    (decision,) = run.taps[DECISION]
    assert decision.request_id == second.request_id and decision.valid
    status = run.nodes["navigator"].navigator.status(run.runtime.now_ns)
    assert status.queries == 2 and status.state.name in ("MOVING", "LOOKING_AROUND", "SUCCEEDED")


def test_while_a_slow_decider_thinks_the_robot_has_no_goal_and_is_commanded_to_stand_still():
    delay_s = 3.0  # 15 planner ticks; the explore goal it brings is still 1.4 m ahead of the recorded robot

    items = first_seconds(40.0)
    answers: list[float] = []  # when decisions reach the navigator, in bag seconds

    def delay_decisions(runtime: InProcessRuntime, _: dict[str, Any]) -> None:
        """Decisions reach the navigator delay_s after the decider answered (a slow model)."""
        runtime.subscribe("/localnav/decision_slow",
                          lambda msg: runtime.publish(DECISION, msg, runtime.now_ns + int(delay_s * S)))
        runtime.subscribe(DECISION, lambda _: answers.append((runtime.now_ns - items[0].log_time_ns) / S))

    run = run_graph(items, nodes=ROBOT_NODES, prepare=delay_decisions,
                    overrides={"vlm_decider": {"decision_topic": "/localnav/decision_slow"},
                               "navigator": {"mode": "robot"}, "sru_planner": PLANNER},
                    taps=(REQUEST, "/localnav/point_goal", CMD_VEL, SPORT))
    assert run.callback_errors() == {}
    requests = [bag_time_s(m) for m in run.taps[REQUEST]]
    assert len(requests) >= 2 and answers[:2] == pytest.approx([r + delay_s for r in requests[:2]])
    goals = run.taps["/localnav/point_goal"]
    for asked, answered in zip(requests, answers):
        # The only goal while deciding is the robot's own position, sent as the last step ended.
        while_deciding = [g for g in goals if asked <= bag_time_s(g) < answered]
        assert all(bag_time_s(g) == asked for g in while_deciding), "no goal while deciding"
        # A command stamped at the request itself came from the planner tick whose status ended the step.
        waiting = [c for c in run.taps[CMD_VEL] if asked < bag_time_s(c) < answered]
        assert waiting and all(is_zero(c) for c in waiting)
    assert any(not is_zero(c) for c in run.taps[CMD_VEL] if bag_time_s(c) >= answers[0]), "the answer moves it"
    moves = [m for m in run.taps[SPORT] if m.header.identity.api_id == 1008]
    assert moves and moves[0].parameter == '{"x": 0.0, "y": 0.0, "z": 0.0}'


def test_stale_depth_stops_the_planner_and_a_dead_planner_makes_the_bridge_send_one_stop_move():
    items = first_seconds(12.0)
    start_ns = items[0].log_time_ns
    colour = {stamp_of(i): i.msg for i in items if i.topic == RGB_COMPRESSED}
    broken_from_s, dies_at_s = 4.0, 8.0
    # From 4 s the depth topic carries colour images (a misconfigured driver): none is depth.
    items = [Item(DEPTH, i.log_time_ns, decompress(colour[stamp_of(i)]))
             if i.topic == DEPTH_COMPRESSED and i.log_time_ns - start_ns >= broken_from_s * S else i for i in items]
    goal = make("geometry_msgs/msg/PoseStamped", header=header(start_ns + 2 * S, "odom"),
                pose=make("geometry_msgs/msg/Pose", position=make("geometry_msgs/msg/Point", x=10.0),
                          orientation=make("geometry_msgs/msg/Quaternion", w=1.0)))
    items = retimed(items + [Item("/localnav/point_goal", start_ns + 2 * S, goal)])

    def kill_the_planner(runtime: InProcessRuntime, nodes: dict[str, Any]) -> None:
        def on_cmd(_: Any) -> None:
            if runtime.now_ns - start_ns >= dies_at_s * S and "sru_planner" in nodes:
                nodes.pop("sru_planner").destroy_node()
        runtime.subscribe(CMD_VEL, on_cmd)

    run = run_graph(items, nodes=("image_republisher", "sru_planner", "a2_bridge"), prepare=kill_the_planner,
                    overrides={"sru_planner": PLANNER}, taps=(CMD_VEL, STATUS, SPORT), tail_s=3.0)
    assert run.callback_errors() == {}
    commands = [(bag_time_s(c), is_zero(c)) for c in run.taps[CMD_VEL]]
    assert any(not zero for t, zero in commands if 2.0 < t < broken_from_s), "fresh depth: it drives"
    stale_by_s = broken_from_s + PLANNER["depth_timeout_s"]
    assert all(zero for t, zero in commands if t > stale_by_s)
    assert {s.state for s in run.taps[STATUS] if stale_by_s < bag_time_s(s)} == {4}  # STALE
    assert max(t for t, _ in commands) == pytest.approx(dies_at_s, abs=0.21), "no command after the planner died"
    sport = [(m.header.identity.api_id, m.parameter) for m in run.taps[SPORT]]
    stops = [i for i, (api, _) in enumerate(sport) if api == 1003]
    assert len(stops) == 1 and stops[0] == len(sport) - 1, "one StopMove, then silence"
    assert all(parameter == '{"x": 0.0, "y": 0.0, "z": 0.0}' for api, parameter in sport[-10:-1])
