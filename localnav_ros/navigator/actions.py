"""One running action of the navigator: its goals in order and the outcome line it ends with.

navigate is one drive; explore is a drive to the room's centre and a look-around of in-place
headings; find_new_rooms drives to frontiers, best first, until a new room id appears in the
graph or no frontier is left (looking around once where all that are left are within reach).
ActionPlanner turns a decision (or the safe fallback) into an Action; Action.advance says what
comes after each goal. Pure: time and poses are passed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from localnav_ros.geometry import wrap_angle
from localnav_ros.navigator.config import NavigatorConfig
from localnav_ros.navigator.goals import (
    FreeSpace,
    GoalRejected,
    PoseGoal,
    carried_point,
    frontier_goal,
    object_goal,
    planar_distance_m,
    ranked_frontiers,
    room_goal,
)
from localnav_ros.navigator.history import HistoryEntry, Outcome
from localnav_ros.scene_graph.types import SceneGraph, Vec3
from localnav_ros.vocab import OperatorCommand

NextGoal = tuple[PoseGoal, OperatorCommand, str]
"""The next goal of an action, the operator command that announces it, and its text ('' = none)."""


@dataclass
class Action:
    """A running action and its progress (mutable: the navigator owns exactly one at a time).

    Attributes:
        name: navigate, explore or find_new_rooms.
        target: the object or room id (None for find_new_rooms).
        argument: the argument as history lines show it ("O(12)", "R(2)", "").
        goal: the goal being pursued now.
        walk_text / face_text: the handheld operator's instructions.
        fallback: chosen by the navigator after repeated invalid answers, not by the decider.
        looking: a look-around is under way (goal is a heading where the agent stands): explore's
            at the room's centre, or find_new_rooms' when every frontier left is within reach.
        looked_around: find_new_rooms has made its one look-around.
        outcome: set when the action has ended.
        lookaround_ns: (start, end) of the finished look-around, for the next request.
    """

    name: str
    target: int | None
    argument: str
    goal: PoseGoal
    config: NavigatorConfig
    walk_text: str = ""
    face_text: str = ""
    fallback: bool = False
    start_room_ids: frozenset[int] = frozenset()
    driven_frontiers_m: list[Vec3] = field(default_factory=list)
    looking: bool = False
    looked_around: bool = False
    headings_rad: list[float] = field(default_factory=list)
    look_start_ns: int = 0
    lookaround_ns: tuple[int, int] | None = None
    outcome: HistoryEntry | None = None
    step_start_ns: int = 0
    first_sent_ns: int = 0
    last_sent_ns: int = 0
    blocked_since_ns: int | None = None

    @property
    def label(self) -> str:
        """The action as a call, e.g. "explore(R(2))"."""
        return f"{self.name}({self.argument})"

    def new_room_id(self, graph: SceneGraph) -> int | None:
        """For find_new_rooms, the lowest room id that was not in the graph when it started."""
        if self.name != "find_new_rooms":
            return None
        return min(set(graph.rooms) - self.start_room_ids, default=None)

    def carry(self, before: tuple[Vec3, float], after: tuple[Vec3, float]) -> None:
        """Move the goal, the look-around's headings and the driven frontiers with a jump of the
        odom frame (a VIO reset or relocalisation), so they keep their places in the world."""
        turn = after[1] - before[1]
        self.goal = PoseGoal(carried_point(self.goal.position_m, before, after), wrap_angle(self.goal.yaw_rad + turn))
        self.headings_rad = [wrap_angle(h + turn) for h in self.headings_rad]
        self.driven_frontiers_m = [carried_point(p, before, after) for p in self.driven_frontiers_m]

    def _end(self, outcome: Outcome, detail: str = "") -> None:
        details = [d for d in (detail, "fallback" if self.fallback else "") if d]
        self.outcome = HistoryEntry(self.name, self.argument, outcome, ", ".join(details))

    def advance(self, reached: bool, reason: str, graph: SceneGraph, pose: tuple[Vec3, float],
                now_ns: int) -> NextGoal | None:
        """The current goal was reached (or failed for reason): the next goal, or None with outcome set."""
        position, yaw = pose
        if self.name == "navigate":
            self._end(Outcome.REACHED if reached else Outcome.FAILED, "" if reached else reason)
            return None
        if self.name == "explore":
            return self._advance_explore(reached, reason, position, yaw, now_ns)
        new_room = self.new_room_id(graph)
        if new_room is not None:
            self._end(Outcome.NEW_ROOM, f"R({new_room})")
            return None
        if self.looking:
            if self.headings_rad:
                return PoseGoal(position, self.headings_rad.pop(0)), OperatorCommand.TURN_TO, ""
            self.looking = False
        else:
            self.driven_frontiers_m.append(self.goal.position_m)
        if len(self.driven_frontiers_m) >= self.config.max_frontier_goals:
            self._end(Outcome.NO_NEW_ROOM, f"{len(self.driven_frontiers_m)} frontiers tried")
            return None
        free = FreeSpace(graph, position, self.config.place_link_radius_m)
        tolerance = self.config.goal_tolerance_m
        ranked = ranked_frontiers(graph, free, self.driven_frontiers_m, tolerance)
        # A frontier within the arrival tolerance is "reached" where the agent stands, so a drive
        # there would end at once. When the map's edge is that close (at the start it is the rim of
        # the first view) and no frontier beyond it is left, turn once around on the spot to see
        # past it, then rank again.
        beyond = [frontier for frontier, _ in ranked if planar_distance_m(frontier.position_m, position) >= tolerance]
        if beyond:
            goal = frontier_goal(beyond[0], free)
            return goal, OperatorCommand.WALK_TO, _frontier_text(goal)
        at_edge = any(planar_distance_m(f.position_m, position) < tolerance for f in graph.frontiers.values())
        if at_edge and not self.looked_around:
            self.looked_around = True
            return self._start_lookaround(position, yaw, now_ns)
        self._end(Outcome.NO_NEW_ROOM, "no frontier left")
        return None

    def _start_lookaround(self, position: Vec3, yaw: float, now_ns: int) -> NextGoal:
        """The first of lookaround_steps in-place headings that turn once around from yaw."""
        steps = self.config.lookaround_steps
        self.looking, self.look_start_ns = True, now_ns
        self.headings_rad = [wrap_angle(yaw + 2.0 * math.pi * k / steps) for k in range(1, steps + 1)]
        turn = f"turn left slowly once around on the spot ({steps} stops of {360 // steps} degrees)"
        return PoseGoal(position, self.headings_rad.pop(0)), OperatorCommand.LOOK_AROUND, turn

    def _advance_explore(self, reached: bool, reason: str, position: Vec3, yaw: float, now_ns: int) -> NextGoal | None:
        if not self.looking:
            if not reached:
                self._end(Outcome.FAILED, reason)
                return None
            return self._start_lookaround(position, yaw, now_ns)
        if self.headings_rad:
            return PoseGoal(position, self.headings_rad.pop(0)), OperatorCommand.TURN_TO, ""
        self.lookaround_ns = (self.look_start_ns, now_ns)
        self._end(Outcome.REACHED, "looked around")
        return None


def _frontier_text(goal: PoseGoal) -> str:
    x, y, _ = goal.position_m
    return f"walk to the unexplored edge at ({x:.1f}, {y:.1f})"


class ActionPlanner:
    """Builds Actions from decisions and picks the safe fallback."""

    def __init__(self, config: NavigatorConfig) -> None:
        self.config = config

    @staticmethod
    def argument(action: str, target: int | None) -> str:
        """The argument as history lines write it: O(id) for objects, R(id) for rooms."""
        if target is None:
            return ""
        return f"O({target})" if action == "navigate" else f"R({target})"

    def plan(self, action: str, target: int | None, graph: SceneGraph, agent_m: Vec3) -> Action | GoalRejected:
        """The Action for a valid answer, or why it is impossible (unknown id, unreachable, no frontier)."""
        free = FreeSpace(graph, agent_m, self.config.place_link_radius_m)
        argument = self.argument(action, target)
        if action == "navigate":
            assert target is not None
            goal = object_goal(graph, target, free, self.config)
            if isinstance(goal, GoalRejected):
                return goal
            x, y, _ = goal.position_m
            label = graph.objects[target].label
            return Action("navigate", target, argument, goal, self.config,
                          walk_text=f"walk to ({x:.1f}, {y:.1f}) beside the {label} {argument}",
                          face_text=f"face the {label} {argument}")
        if action == "explore":
            assert target is not None
            goal = room_goal(graph, target, free)
            if isinstance(goal, GoalRejected):
                return goal
            return Action("explore", target, argument, goal, self.config,
                          walk_text=f"walk to the middle of room {argument}")
        return self._find_new_rooms(graph, free, fallback=False)

    def _find_new_rooms(self, graph: SceneGraph, free: FreeSpace, fallback: bool) -> Action | GoalRejected:
        ranked = ranked_frontiers(graph, free)
        if not ranked:
            return GoalRejected("no frontier left")
        goal = frontier_goal(ranked[0][0], free)
        return Action("find_new_rooms", None, "", goal, self.config, walk_text=_frontier_text(goal),
                      fallback=fallback, start_room_ids=frozenset(graph.rooms))

    def fallback(self, graph: SceneGraph, agent_m: Vec3, explored_rooms: set[int]) -> Action | GoalRejected:
        """find_new_rooms if a frontier is reachable, else explore the nearest unexplored room by
        path, else GoalRejected (nothing safe is left to do)."""
        free = FreeSpace(graph, agent_m, self.config.place_link_radius_m)
        action = self._find_new_rooms(graph, free, fallback=True)
        if isinstance(action, Action):
            return action
        options = []
        for room_id in sorted(set(graph.rooms) - explored_rooms):
            goal = room_goal(graph, room_id, free)
            if isinstance(goal, PoseGoal):
                options.append((free.path_length_m(goal.position_m), room_id, goal))
        if not options:
            return GoalRejected("no frontier and every room explored")
        _, room_id, goal = min(options, key=lambda o: (o[0], o[1]))
        argument = self.argument("explore", room_id)
        return Action("explore", room_id, argument, goal, self.config, fallback=True,
                      walk_text=f"walk to the middle of room {argument}")
