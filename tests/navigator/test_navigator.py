"""The navigator's action semantics on a small hand-built two-room home, driven step by step.

The home: room R(1) is a 4 x 3 grid of free places (x 0..3, y 0..2, 1 m apart), a door place at
(4, 1), room R(2) a 3 x 3 grid (x 5..7). A chair O(12) stands by R(1)'s far corner, a sofa O(7)
along R(2)'s back wall. Frontiers: one near a door in R(1) (small), one behind the agent's start
(nearest), one at R(2)'s far end (largest). The agent starts at (0, 0) facing +x.
"""

import math
from dataclasses import replace

import pytest

from localnav_ros.geometry import wrap_angle
from localnav_ros.navigator.config import NavigatorConfig, NavigatorMode
from localnav_ros.navigator.errors import NavigatorError
from localnav_ros.navigator.goals import PoseGoal
from localnav_ros.navigator.navigator import Navigator
from localnav_ros.navigator.types import DecisionIn, DecisionRequestOut, OperatorCommandOut, PointGoalOut, StatusOut
from localnav_ros.scene_graph.types import Frontier, ObjectNode, PlaceNode, RoomNode, SceneGraph, ground_distance_m
from localnav_ros.vocab import NavState, OperatorCommand, PlannerState

S = 1_000_000_000


def home() -> SceneGraph:
    graph = SceneGraph(stamp_ns=1)
    cells = [(x, y, 1) for x in range(4) for y in range(3)] + [(4, 1, None)] + [(x, y, 2) for x in (5, 6, 7) for y in range(3)]
    for pid, (x, y, room) in enumerate(cells, start=1):
        graph.places[pid] = PlaceNode(pid, (float(x), float(y), 0.0), room_id=room, distance_m=0.5)
    graph.place_edges = [(a, b) for a in graph.places for b in graph.places
                         if a < b and math.dist(graph.places[a].position_m, graph.places[b].position_m) < 1.01]
    graph.rooms = {1: RoomNode(1, (1.5, 1.0, 0.0), "living room", tuple(range(1, 13))),
                   2: RoomNode(2, (6.0, 1.0, 0.0), "bedroom", tuple(range(14, 23)))}
    graph.room_edges = [(1, 2)]
    graph.objects = {12: ObjectNode(12, "chair", (3.6, 2.6, 0.45), (3.35, 2.35, 0.0), (3.85, 2.85, 0.9), room_id=1),
                     7: ObjectNode(7, "sofa", (6.0, 2.9, 0.4), (5.2, 2.6, 0.0), (6.8, 3.2, 0.8), room_id=2)}
    graph.frontiers = {1: Frontier(1, (8.0, 1.0, 0.0), 300, room_id=2),
                       2: Frontier(2, (0.0, 2.9, 0.0), 50, near_door=True, room_id=1),
                       3: Frontier(3, (-0.9, 0.0, 0.0), 120, room_id=1)}
    return graph


class Run:
    """A navigator fed by hand: an agent that teleports to each goal when told to arrive.

    A teleport is an odometry step a walking robot never makes, so only with jumps=True does the
    navigator take steps over odom_jump_m for jumps of the odom frame. The target check on arrival
    is off unless arrival_checks=True, so that each test sees the requests it is about.
    """

    def __init__(self, config=None, graph=None, tasks=(("t1", "a chair"),), jumps=False, arrival_checks=False):
        config = replace(config or NavigatorConfig(), check_on_arrival=arrival_checks)
        self.nav = Navigator(config if jumps else replace(config, odom_jump_m=1e6))
        self.now, self.out = 0, []
        for task_id, goal in tasks:
            self.feed(self.nav.add_task(task_id, goal, self.now))
        self.feed(self.nav.on_graph(graph or home(), self.now))
        self.odom((0.0, 0.0, 0.5), 0.0)

    def feed(self, outputs):
        self.out.extend(outputs)
        return outputs

    def advance(self, seconds=0.1):
        self.now += int(seconds * S)

    def odom(self, position, yaw, seconds=0.1):
        self.advance(seconds)
        return self.feed(self.nav.on_odometry(position, yaw, self.now))

    def graph(self, graph):
        self.advance()
        return self.feed(self.nav.on_graph(graph, self.now))

    def decide(self, action, argument="", valid=True, reason=""):
        self.advance()
        request = self.last(DecisionRequestOut)
        return self.feed(self.nav.on_decision(DecisionIn(request.request_id, action, argument, valid, reason), self.now))

    def arrive(self):
        goal = self.last(PointGoalOut).goal
        return self.odom(goal.position_m, goal.yaw_rad)

    def all(self, kind):
        return [o for o in self.out if isinstance(o, kind)]

    def last(self, kind):
        return self.all(kind)[-1]


def test_a_task_waits_for_graph_and_odometry_then_asks_with_an_empty_history():
    nav = Navigator()
    assert not any(isinstance(o, DecisionRequestOut) for o in nav.add_task("t1", "a chair", 0))
    assert not any(isinstance(o, DecisionRequestOut) for o in nav.on_graph(home(), 1))
    request = next(o for o in nav.on_odometry((0.0, 0.0, 0.5), 0.0, 2) if isinstance(o, DecisionRequestOut))
    assert (request.request_id, request.task_id, request.goal_text, request.history) == ("t1-1", "t1", "a chair", ())
    assert (request.lookaround_start_ns, request.lookaround_end_ns) == (0, 0)
    assert nav.status(3).state == NavState.DECIDING


def test_navigate_goal_is_a_free_place_within_success_distance_facing_the_object():
    run = Run()
    run.decide("navigate", "12")
    goal = run.last(PointGoalOut).goal
    chair = home().objects[12]
    assert goal.position_m == (3.0, 2.0, 0.5)
    assert 0.0 < ground_distance_m(chair, goal.position_m) <= 1.0
    assert goal.yaw_rad == pytest.approx(math.atan2(2.6 - 2.0, 3.6 - 3.0))
    assert run.nav.status(run.now).state == NavState.MOVING


def test_navigate_arrives_only_within_the_approach_tolerance_of_its_spot():
    run = Run()
    run.decide("navigate", "12")
    run.odom((2.6, 1.6, 0.5), 0.0)  # 0.57 m short: inside goal_tolerance_m, so short of the success zone
    assert len(run.all(DecisionRequestOut)) == 1
    run.odom((2.9, 1.9, 0.5), 0.0)  # 0.14 m short: inside the 0.25 m approach tolerance
    request = run.last(DecisionRequestOut)
    assert (request.request_id, request.history) == ("t1-2", ("navigate(O(12)): reached",))


def test_explore_arrives_within_goal_tolerance_of_the_room_centre():
    run = Run()
    run.decide("explore", "1")
    goal = run.last(PointGoalOut).goal.position_m
    run.odom((goal[0] - 0.6, goal[1], 0.5), 0.0)
    assert run.nav.status(run.now).state == NavState.LOOKING_AROUND


def test_a_planner_reporting_the_goal_reached_ends_the_step():
    run = Run()
    run.decide("navigate", "12")
    goal_id = str(run.last(PointGoalOut).stamp_ns)
    run.odom((2.3, 1.3, 0.5), 0.0)
    assert len(run.all(DecisionRequestOut)) == 1
    run.feed(run.nav.on_planner_status(goal_id, PlannerState.REACHED, run.now))
    assert run.last(DecisionRequestOut).history == ("navigate(O(12)): reached",)


def test_navigate_picks_the_candidate_nearest_by_path_among_several():
    run = Run()
    run.decide("navigate", "7")
    assert run.last(PointGoalOut).goal.position_m[:2] == (5.0, 2.0)


def test_navigating_to_a_visited_object_counts_a_repeat():
    run = Run()
    run.decide("navigate", "12")
    run.arrive()
    assert run.nav.status(run.now).repeats == 0
    run.decide("navigate", "12")
    run.arrive()
    assert run.nav.status(run.now).repeats == 1
    assert run.last(StatusOut).repeats == 1


def test_an_unknown_object_goes_back_to_the_decider_with_the_reason():
    run = Run()
    run.decide("navigate", "99")
    request = run.last(DecisionRequestOut)
    assert request.history == ("navigate(O(99)): invalid (no object 99)",)
    assert not run.all(PointGoalOut)


def test_an_unreachable_object_is_an_invalid_action():
    graph = home()
    graph.objects[5] = ObjectNode(5, "plant", (20.0, 20.0, 0.3), (19.8, 19.8, 0.0), (20.2, 20.2, 0.6))
    run = Run(graph=graph)
    run.decide("navigate", "5")
    assert run.last(DecisionRequestOut).history == ("navigate(O(5)): invalid (unreachable)",)


def test_explore_drives_to_the_centre_then_turns_through_every_heading_then_sends_the_window():
    run = Run()
    run.decide("explore", "2")
    centre = run.last(PointGoalOut).goal
    assert centre.position_m == (6.0, 1.0, 0.5)
    run.arrive()
    assert run.nav.status(run.now).state == NavState.LOOKING_AROUND
    look_start = run.now
    headings = []
    for _ in range(6):
        goal = run.last(PointGoalOut).goal
        assert goal.position_m == (6.0, 1.0, 0.5)
        headings.append(goal.yaw_rad)
        run.arrive()
    turned = [round(math.degrees(h - centre.yaw_rad)) % 360 for h in headings]  # from the arrival heading
    assert turned == [60, 120, 180, 240, 300, 0]
    request = run.last(DecisionRequestOut)
    assert request.history == ("explore(R(2)): reached (looked around)",)
    assert (request.lookaround_start_ns, request.lookaround_end_ns) == (look_start, run.now)
    run.decide("find_new_rooms")
    run.advance()
    assert len(run.all(DecisionRequestOut)) == 2


def test_a_look_around_heading_not_reached_is_skipped_after_its_timeout():
    run = Run(NavigatorConfig(lookaround_steps=2, heading_timeout_s=3.0))
    run.decide("explore", "1")
    run.arrive()
    for second in range(1, 8):
        run.advance(1.0)
        run.feed(run.nav.tick(run.now))
    assert run.last(DecisionRequestOut).history == ("explore(R(1)): reached (looked around)",)


def test_handheld_mode_instructs_the_operator_and_still_publishes_point_goals():
    run = Run(NavigatorConfig(mode="handheld", lookaround_steps=4))
    run.decide("explore", "2")
    walk = run.last(OperatorCommandOut)
    assert walk.command == OperatorCommand.WALK_TO and "R(2)" in walk.text
    run.arrive()
    look = run.last(OperatorCommandOut)
    assert look.command == OperatorCommand.LOOK_AROUND and "around" in look.text
    for _ in range(4):
        run.arrive()
    commands = [o.command for o in run.all(OperatorCommandOut)]
    assert commands == [OperatorCommand.WALK_TO, OperatorCommand.LOOK_AROUND]
    assert len(run.all(PointGoalOut)) == 5
    run.decide("navigate", "12")
    run.arrive()
    assert run.last(OperatorCommandOut).command == OperatorCommand.TURN_TO


def test_find_new_rooms_prefers_a_frontier_near_a_door_over_nearer_and_larger_ones():
    run = Run()
    run.decide("find_new_rooms")
    assert run.last(PointGoalOut).goal.position_m[:2] == (0.0, 2.9)


def test_find_new_rooms_goes_on_to_the_next_frontier_until_a_new_room_enters_the_graph():
    run = Run()
    run.decide("find_new_rooms")
    run.arrive()
    assert run.last(PointGoalOut).goal.position_m[:2] == (-0.9, 0.0)  # nearest remaining
    assert len(run.all(DecisionRequestOut)) == 1
    grown = home()
    grown.rooms[3] = RoomNode(3, (-2.0, 0.0, 0.0), "hallway")
    run.graph(grown)
    assert run.last(DecisionRequestOut).history == ("find_new_rooms(): new room found (R(3))",)


def test_find_new_rooms_reports_when_no_frontier_is_left_after_looking_around_at_the_last():
    graph = home()
    graph.frontiers = {1: graph.frontiers[1]}
    run = Run(graph=graph)
    run.decide("find_new_rooms")
    run.arrive()
    for _ in range(NavigatorConfig().lookaround_steps):
        assert run.nav.status(run.now).state == NavState.LOOKING_AROUND
        run.arrive()
    assert run.last(DecisionRequestOut).history == ("find_new_rooms(): no new room found (no frontier left)",)


def test_find_new_rooms_looks_around_when_every_frontier_left_is_within_reach():
    graph = home()
    graph.frontiers = {3: Frontier(3, (-0.3, 0.0, 0.0), 120, room_id=1), 4: Frontier(4, (0.3, 0.4, 0.0), 80, room_id=1)}
    run = Run(NavigatorConfig(mode=NavigatorMode.HANDHELD), graph=graph)
    run.decide("find_new_rooms")
    run.arrive()  # the first frontier is where the agent stands
    assert run.last(OperatorCommandOut).command == OperatorCommand.LOOK_AROUND
    assert run.nav.status(run.now).state == NavState.LOOKING_AROUND
    for _ in range(NavigatorConfig().lookaround_steps - 1):
        run.arrive()
    grown = home()
    grown.frontiers = {**graph.frontiers, 5: Frontier(5, (3.0, 0.0, 0.0), 40, room_id=1)}
    run.graph(grown)
    run.arrive()  # the last heading: the view grew the map past the near frontiers
    assert run.last(PointGoalOut).goal.position_m[:2] == (3.0, 0.0)
    run.arrive()
    assert run.last(DecisionRequestOut).history == ("find_new_rooms(): no new room found (no frontier left)",)
    assert len(run.all(DecisionRequestOut)) == 2


def test_invalid_answers_are_re_asked_then_the_fallback_acts_without_a_query():
    run = Run(NavigatorConfig(max_invalid_retries=2))
    run.decide("", valid=False, reason="no <ACTION> tag")
    run.decide("explore", "9")
    assert run.last(DecisionRequestOut).history == ("invalid answer (no <ACTION> tag)", "explore(R(9)): invalid (no room 9)")
    run.decide("navigate", "x")
    assert len(run.all(DecisionRequestOut)) == 3
    assert run.last(PointGoalOut).goal.position_m[:2] == (0.0, 2.9)  # fallback: find_new_rooms
    assert run.nav.status(run.now).current_action == "find_new_rooms()"
    grown = home()
    grown.rooms[3] = RoomNode(3, (-2.0, 0.0, 0.0))
    run.graph(grown)
    assert run.last(DecisionRequestOut).history[-1] == "find_new_rooms(): new room found (R(3), fallback)"


def test_without_frontiers_the_fallback_explores_the_nearest_unexplored_room():
    graph = replace(home(), frontiers={})
    run = Run(NavigatorConfig(max_invalid_retries=0), graph=graph)
    run.decide("find_new_rooms")  # impossible: no frontier
    assert run.last(PointGoalOut).goal.position_m[:2] == (1.0, 1.0)  # R(1)'s most central place
    run.arrive()
    for _ in range(6):
        run.arrive()
    run.decide("done", valid=False, reason="bad")
    assert run.last(PointGoalOut).goal.position_m[:2] == (6.0, 1.0)  # R(1) explored: R(2) next


def test_the_task_fails_when_no_fallback_is_left():
    graph = replace(home(), frontiers={}, rooms={})
    run = Run(NavigatorConfig(max_invalid_retries=0), graph=graph)
    run.decide("find_new_rooms")
    result = run.nav.results[-1]
    assert not result.succeeded and "no fallback" in result.reason
    assert run.last(StatusOut).state == NavState.FAILED


def test_the_query_budget_ends_the_task_as_failed():
    run = Run(NavigatorConfig(max_queries=3))
    for _ in range(3):
        run.decide("navigate", "12")
        run.arrive()
    assert len(run.all(DecisionRequestOut)) == 3
    result = run.nav.results[-1]
    assert (result.succeeded, result.queries, result.reason) == (False, 3, "query budget of 3 spent")
    assert run.nav.status(run.now).state == NavState.FAILED


def test_done_succeeds_and_the_next_task_starts_on_the_same_graph():
    run = Run(tasks=(("t1", "a chair"), ("t2", "a sofa")))
    run.decide("navigate", "12")
    run.arrive()
    run.decide("done")
    run.decide("yes")  # the target check
    states = [(s.task_id, s.state) for s in run.all(StatusOut)]
    assert ("t1", NavState.SUCCEEDED) in states
    request = run.last(DecisionRequestOut)
    assert (request.request_id, request.goal_text, request.history) == ("t2-1", "a sofa", ())
    run.decide("navigate", "12")
    run.arrive()
    assert run.nav.status(run.now).repeats == 0  # visits are per task
    first = run.nav.results[0]
    assert (first.task_id, first.succeeded, first.queries) == ("t1", True, 2)
    assert first.history == ("navigate(O(12)): reached", "done(): reached")


def test_a_blocked_planner_for_the_grace_period_fails_the_goal_and_older_goals_are_ignored():
    run = Run(NavigatorConfig(planner_block_grace_s=1.0))
    run.decide("navigate", "12")
    goal_id = str(run.last(PointGoalOut).stamp_ns)
    run.advance()
    assert not run.feed(run.nav.on_planner_status(str(int(goal_id) - 1), PlannerState.BLOCKED, run.now))
    run.feed(run.nav.on_planner_status(goal_id, PlannerState.BLOCKED, run.now))
    run.advance(0.5)
    run.feed(run.nav.on_planner_status(goal_id, PlannerState.MOVING, run.now))
    run.advance(0.5)
    run.feed(run.nav.on_planner_status(goal_id, PlannerState.STALE, run.now))
    assert len(run.all(DecisionRequestOut)) == 1
    run.advance(1.0)
    run.feed(run.nav.on_planner_status(goal_id, PlannerState.STALE, run.now))
    assert run.last(DecisionRequestOut).history == ("navigate(O(12)): failed (planner stale)",)


def test_a_goal_is_re_sent_to_stay_fresh_and_fails_after_its_timeout():
    run = Run(NavigatorConfig(goal_timeout_s=12.0, goal_resend_s=5.0))
    run.decide("navigate", "12")
    for _ in range(13):
        run.advance(1.0)
        run.feed(run.nav.tick(run.now))
    *sent, stop = run.all(PointGoalOut)
    assert len(sent) == 3 and len({g.goal for g in sent}) == 1
    assert run.last(DecisionRequestOut).history == ("navigate(O(12)): failed (timed out)",)
    # The planner is then held where the robot stands while the decider thinks.
    assert stop.goal == PoseGoal((0.0, 0.0, 0.5), 0.0) and stop.stamp_ns == run.last(DecisionRequestOut).stamp_ns


def test_a_handheld_navigator_sends_no_stop_goal_when_a_step_ends():
    run = Run(NavigatorConfig(mode=NavigatorMode.HANDHELD, goal_timeout_s=12.0, goal_resend_s=5.0))
    run.decide("navigate", "12")
    for _ in range(13):
        run.advance(1.0)
        run.feed(run.nav.tick(run.now))
    assert len({g.goal for g in run.all(PointGoalOut)}) == 1


def test_a_silent_decider_counts_as_an_invalid_answer():
    run = Run(NavigatorConfig(decision_timeout_s=30.0))
    run.advance(31.0)
    run.feed(run.nav.tick(run.now))
    request = run.last(DecisionRequestOut)
    assert (request.request_id, request.history) == ("t1-2", ("invalid answer (decider timed out)",))


def test_answers_to_another_request_are_ignored():
    run = Run()
    run.advance()
    assert run.nav.on_decision(DecisionIn("t1-7", "done", ""), run.now) == []
    assert run.nav.ignored_decisions == 1 and run.nav.status(run.now).state == NavState.DECIDING


def test_distance_travelled_sums_odometry_steps_but_not_jumps():
    run = Run(jumps=True)
    run.odom((1.0, 0.0, 0.5), 0.0)
    run.odom((1.0, 2.0, 0.9), 0.0)
    run.odom((30.0, 2.0, 0.5), 0.0)
    run.odom((math.nan, 2.0, 0.5), 0.0)
    assert run.nav.status(run.now).distance_travelled_m == pytest.approx(3.0)
    assert (run.nav.odometry_jumps, run.nav.bad_odometry) == (1, 1)


def test_a_jump_of_the_odom_frame_moves_the_running_goal_with_it_and_sends_it_at_once():
    run = Run(NavigatorConfig(odom_jump_m=5.0), jumps=True)  # over the 3.6 m teleport of arrive()
    run.decide("navigate", "12")  # goal (3, 2), facing the chair, from the start (0, 0) facing +x
    before = run.last(PointGoalOut).goal
    # A VIO reset while standing still: the odom frame restarts where the robot is, turned by 90 degrees.
    sent = run.odom((10.0, 0.0, 0.5), math.pi / 2)
    (goal,) = [o.goal for o in sent if isinstance(o, PointGoalOut)]
    assert goal.position_m == pytest.approx((10.0 - 2.0, 3.0, 0.5))  # 3 m ahead and 2 m to the left, as before
    assert goal.yaw_rad == pytest.approx(before.yaw_rad + math.pi / 2)
    run.arrive()
    request = run.last(DecisionRequestOut)
    assert (request.request_id, request.history) == ("t1-2", ("navigate(O(12)): reached",))


def test_a_look_around_turns_the_same_headings_after_a_jump_of_the_odom_frame():
    run = Run(jumps=True)
    run.decide("explore", "1")
    arrival_yaw = run.last(PointGoalOut).goal.yaw_rad
    run.arrive()
    first = run.last(PointGoalOut).goal.yaw_rad
    sent = run.odom((20.0, 5.0, 0.5), arrival_yaw + math.pi)  # a relocalisation that turns the frame half around
    (goal,) = [o.goal for o in sent if isinstance(o, PointGoalOut)]
    assert goal.position_m == (20.0, 5.0, 0.5)
    assert goal.yaw_rad == pytest.approx(wrap_angle(first + math.pi))
    steps = NavigatorConfig().lookaround_steps
    turns = [goal.yaw_rad]
    for _ in range(steps - 1):
        run.arrive()
        turns.append(run.last(PointGoalOut).goal.yaw_rad)
    assert [wrap_angle(b - a) for a, b in zip(turns, turns[1:])] == pytest.approx([2 * math.pi / steps] * (steps - 1))
    run.arrive()
    assert run.last(DecisionRequestOut).history == ("explore(R(1)): reached (looked around)",)


def test_the_same_inputs_give_identical_outputs():
    def episode():
        run = Run(tasks=(("t1", "a chair"), ("t2", "a bed")))
        for action, argument in (("explore", "2"), ("navigate", "7"), ("find_new_rooms", ""), ("done", "")):
            run.decide(action, argument)
            for _ in range(7):
                if run.nav.status(run.now).state in (NavState.MOVING, NavState.LOOKING_AROUND):
                    run.arrive()
        return run.out

    assert repr(episode()) == repr(episode())


def test_a_config_that_cannot_work_is_rejected_with_the_field_name():
    with pytest.raises(NavigatorError, match="goal_tolerance_m=0"):
        NavigatorConfig(goal_tolerance_m=0)
    with pytest.raises(NavigatorError, match="fallback_standoff_m=1.2 must be below"):
        NavigatorConfig(fallback_standoff_m=1.2)
    with pytest.raises(NavigatorError, match="mode 'drone'"):
        NavigatorConfig(mode="drone")


def test_the_look_around_window_stays_for_re_asks_and_clears_with_the_next_action():
    run = Run(NavigatorConfig(lookaround_steps=2))
    run.decide("explore", "1")
    for _ in range(3):
        run.arrive()
    window = run.last(DecisionRequestOut).lookaround_start_ns, run.last(DecisionRequestOut).lookaround_end_ns
    assert 0 < window[0] < window[1]
    run.decide("navigate", "99")
    request = run.last(DecisionRequestOut)
    assert (request.lookaround_start_ns, request.lookaround_end_ns) == window
    run.decide("navigate", "12")
    run.arrive()
    request = run.last(DecisionRequestOut)
    assert (request.lookaround_start_ns, request.lookaround_end_ns) == (0, 0)
    assert request.history[-3:] == ("explore(R(1)): reached (looked around)", "navigate(O(99)): invalid (no object 99)",
                                    "navigate(O(12)): reached")


def test_the_history_sent_is_the_last_few_lines_only():
    run = Run(NavigatorConfig(history_length=2))
    for object_id in ("12", "7", "12"):
        run.decide("navigate", object_id)
        run.arrive()
    assert run.last(DecisionRequestOut).history == ("navigate(O(7)): reached", "navigate(O(12)): reached")


def test_find_new_rooms_gives_up_after_its_frontier_budget():
    run = Run(NavigatorConfig(max_frontier_goals=2))
    run.decide("find_new_rooms")
    run.arrive()
    run.arrive()
    assert run.last(DecisionRequestOut).history == ("find_new_rooms(): no new room found (2 frontiers tried)",)


def test_done_next_to_the_object_reached_asks_a_target_check_and_yes_ends_the_task():
    run = Run()
    run.decide("navigate", "12")
    run.arrive()
    run.decide("done")
    check = run.last(DecisionRequestOut)
    assert (check.request_id, check.check_object_id, check.history) == ("t1-check1", 12, ("navigate(O(12)): reached",))
    assert run.nav.status(run.now).state == NavState.DECIDING
    run.decide("yes")
    result = run.nav.results[0]
    assert (result.succeeded, result.queries, result.checks) == (True, 2, 1)
    assert result.history[-1] == "done(): reached"


def test_a_no_goes_into_the_history_and_the_search_goes_on_until_the_checks_are_spent():
    run = Run()
    run.decide("navigate", "12")
    run.arrive()
    run.decide("done")
    run.decide("no")
    request = run.last(DecisionRequestOut)
    assert (request.request_id, request.check_object_id) == ("t1-3", None)
    assert request.history[-1] == "done(): rejected (O(12) is not the goal)"
    run.decide("done")  # again, without moving: the same object, refused without asking
    request = run.last(DecisionRequestOut)
    assert request.request_id == "t1-4"
    assert request.history[-1] == "done(): rejected (no object reached; navigate() to it first)"
    assert not run.nav.results
    run.decide("done")  # max_checks (2) spent: this done() stands
    assert [(r.succeeded, r.checks, r.queries) for r in run.nav.results] == [(True, 2, 4)]


def test_done_before_reaching_any_object_is_refused_and_moving_away_forgets_the_object():
    run = Run()
    run.decide("done")
    assert run.last(DecisionRequestOut).history == ("done(): rejected (no object reached; navigate() to it first)",)
    run.decide("navigate", "12")
    run.arrive()
    run.decide("explore", "2")  # walks away from the chair
    run.decide("done")
    assert run.last(DecisionRequestOut).check_object_id is None and not run.nav.results


def test_with_check_on_arrival_reaching_an_object_asks_the_check_and_yes_ends_the_task():
    run = Run(arrival_checks=True)
    run.decide("navigate", "12")
    run.arrive()
    check = run.last(DecisionRequestOut)
    assert (check.request_id, check.check_object_id, check.history) == ("t1-check1", 12, ("navigate(O(12)): reached",))
    run.decide("yes")
    result = run.nav.results[0]
    assert (result.succeeded, result.queries, result.checks) == (True, 1, 1)
    assert result.history[-1] == "done(): reached"


def test_a_no_on_arrival_goes_on_searching_and_that_object_is_not_asked_about_again():
    run = Run(arrival_checks=True)
    run.decide("navigate", "12")
    run.arrive()
    run.decide("no")
    request = run.last(DecisionRequestOut)
    assert (request.request_id, request.check_object_id) == ("t1-2", None)
    assert request.history[-1] == "done(): rejected (O(12) is not the goal)"
    run.decide("navigate", "7")
    run.arrive()
    assert run.last(DecisionRequestOut).request_id == "t1-check2"  # a new object: asked
    run.decide("no")
    run.decide("navigate", "12")
    run.arrive()
    request = run.last(DecisionRequestOut)
    assert (request.request_id, request.check_object_id) == ("t1-4", None)  # checked before: not asked again
    run.decide("done")  # the done() check still asks, and a yes there ends the task
    assert run.last(DecisionRequestOut).request_id == "t1-check3"
    run.decide("yes")
    assert [(r.succeeded, r.checks, r.queries) for r in run.nav.results] == [(True, 3, 4)]


def test_an_arrival_check_without_an_answer_goes_on_searching():
    run = Run(NavigatorConfig(decision_timeout_s=5.0), arrival_checks=True)
    run.decide("navigate", "12")
    run.arrive()
    run.advance(6.0)
    run.feed(run.nav.tick(run.now))
    request = run.last(DecisionRequestOut)
    assert (request.request_id, request.check_object_id, run.nav.results) == ("t1-2", None, [])
    assert request.history == ("navigate(O(12)): reached",)


def test_without_the_check_done_ends_the_task_at_once():
    run = Run(NavigatorConfig(check_before_done=False))
    run.decide("done")
    assert [(r.succeeded, r.checks) for r in run.nav.results] == [(True, 0)]


@pytest.mark.parametrize("answer", [dict(action="", valid=False, reason="unparsable"), dict(action="maybe")])
def test_a_check_without_a_yes_or_no_lets_done_stand(answer):
    run = Run()
    run.decide("navigate", "12")
    run.arrive()
    run.decide("done")
    run.advance()
    request = run.last(DecisionRequestOut)
    run.feed(run.nav.on_decision(DecisionIn(request.request_id, answer["action"], "", answer.get("valid", True),
                                            answer.get("reason", "")), run.now))
    assert [(r.succeeded, r.checks) for r in run.nav.results] == [(True, 1)]


def test_an_unanswered_check_times_out_and_done_stands():
    run = Run(NavigatorConfig(decision_timeout_s=5.0))
    run.decide("navigate", "12")
    run.arrive()
    run.decide("done")
    run.advance(6.0)
    run.feed(run.nav.tick(run.now))
    assert [(r.succeeded, r.checks) for r in run.nav.results] == [(True, 1)]
