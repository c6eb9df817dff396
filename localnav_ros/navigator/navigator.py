"""The navigator: the paper's action semantics as a pure, deterministic state machine.

Inputs are method calls with the time passed in (tasks, decisions, scene graphs, odometry,
planner status, a periodic tick); each returns the outputs it caused, in order. Nothing here
reads a clock or draws a random number, so the same inputs give the same outputs, and the node,
the simulator's closed-loop runner and the tests drive the very same object.

One task runs at a time; further tasks queue and reuse the scene graph. Per task: ask the
decider (DecisionRequest with the last outcome lines), turn its answer into point goals
(navigate, explore + look-around, find_new_rooms over frontiers) or end the task (done), judge
arrival from odometry, and report each outcome back in the next request. Invalid or impossible
answers are re-asked a bounded number of times, then a safe fallback acts without the decider.
Before done() ends a task, a target check (check_before_done) asks the decider whether the object
navigate() reached last is the goal; a "no" goes into the history and the search goes on. With
check_on_arrival the same question follows every navigate() that reaches an object not checked
before, and a "yes" ends the task as done() would.
"""

from __future__ import annotations

import logging
import math
import re
from collections import deque
from dataclasses import dataclass, field

from localnav_ros.geometry import wrap_angle
from localnav_ros.navigator.actions import Action, ActionPlanner
from localnav_ros.navigator.config import NavigatorConfig, NavigatorMode
from localnav_ros.navigator.goals import GoalRejected, PoseGoal, planar_distance_m
from localnav_ros.navigator.history import HistoryEntry, Outcome, recent_lines
from localnav_ros.navigator.types import (
    DecisionIn,
    DecisionRequestOut,
    NavigatorOutput,
    OperatorCommandOut,
    PointGoalOut,
    StatusOut,
    TaskResult,
    check_request_id,
)
from localnav_ros.scene_graph.types import SceneGraph, Vec3
from localnav_ros.vocab import ACTIONS, NavState, OperatorCommand, PlannerState

logger = logging.getLogger(__name__)

_NS = 1_000_000_000
_ID = re.compile(r"^\s*(?:\w*\(\s*)?(\d+)\s*\)?\s*$")


@dataclass
class _Task:
    task_id: str
    goal_text: str
    start_ns: int
    start_distance_m: float
    queries: int = 0
    repeats: int = 0
    history: list[HistoryEntry | str] = field(default_factory=list)
    visited_objects: set[int] = field(default_factory=set)
    explored_rooms: set[int] = field(default_factory=set)
    invalid_streak: int = 0
    lookaround_ns: tuple[int, int] | None = None
    request_id: str = ""
    request_ns: int = 0
    checks: int = 0
    arrival_checks: int = 0
    checked_objects: set[int] = field(default_factory=set)
    at_object: int | None = None
    checking: int | None = None
    checking_on_arrival: bool = False


class Navigator:
    """Action semantics for sequential object-goal tasks; see the module docstring.

    Drive it with add_task / on_graph / on_odometry / on_planner_status / on_decision / tick,
    each given the current time in nanoseconds, and publish what they return. A task starts
    once a scene graph and an odometry pose have arrived. `results` lists finished tasks.
    """

    def __init__(self, config: NavigatorConfig | None = None) -> None:
        """Start idle, with no task, graph or pose."""
        self.config = config or NavigatorConfig()
        self.results: list[TaskResult] = []
        self.ignored_decisions = 0
        self.odometry_jumps = 0
        self.bad_odometry = 0
        self._queue: deque[tuple[str, str]] = deque()
        self._task: _Task | None = None
        self._shown: _Task | None = None
        self._action: Action | None = None
        self._planner = ActionPlanner(self.config)
        self._graph: SceneGraph | None = None
        self._pose: tuple[Vec3, float] | None = None
        self._distance_m = 0.0
        self._state = NavState.IDLE
        self._status_key: tuple | None = None
        self._tasks_added = 0

    # -- inputs ---------------------------------------------------------------------------------
    def add_task(self, task_id: str, goal_text: str, now_ns: int) -> list[NavigatorOutput]:
        """Queue a task (an empty task_id becomes "task<n>"); it starts when the previous one ends."""
        self._tasks_added += 1
        self._queue.append((task_id or f"task{self._tasks_added}", goal_text))
        out: list[NavigatorOutput] = []
        self._start_next_task(now_ns, out)
        return self._with_status(out, now_ns)

    def on_graph(self, graph: SceneGraph, now_ns: int) -> list[NavigatorOutput]:
        """A new scene-graph snapshot (ids as the decider sees them); may end find_new_rooms."""
        self._graph = graph
        out: list[NavigatorOutput] = []
        if self._action is not None and self._action.new_room_id(graph) is not None:
            self._step_done(True, "", now_ns, out)
        self._start_next_task(now_ns, out)
        return self._with_status(out, now_ns)

    def on_odometry(self, position_m: Vec3, yaw_rad: float, now_ns: int) -> list[NavigatorOutput]:
        """The sensor's pose in the odom frame: travelled distance, arrival, look-around progress.
        A pose with a NaN or infinite value is dropped and counted in bad_odometry."""
        if not all(math.isfinite(v) for v in (*position_m, yaw_rad)):
            self.bad_odometry += 1
            logger.warning("dropped odometry %r, yaw %r at t=%d ns: not finite", position_m, yaw_rad, now_ns)
            return []
        pose = (tuple(float(v) for v in position_m), float(yaw_rad))
        out: list[NavigatorOutput] = []
        if self._pose is not None:
            step_m = planar_distance_m(self._pose[0], position_m)
            if step_m > self.config.odom_jump_m:
                self.odometry_jumps += 1
                logger.warning("odometry jumped %.2f m at t=%d ns; not counted as travel", step_m, now_ns)
                if self._action is not None:
                    self._action.carry(self._pose, pose)
                    self._action.last_sent_ns = now_ns
                    out.append(PointGoalOut(now_ns, self._action.goal))
            else:
                self._distance_m += step_m
        self._pose = pose
        self._check_progress(now_ns, out)
        self._start_next_task(now_ns, out)
        return self._with_status(out, now_ns)

    def on_planner_status(self, goal_id: str, state: int, now_ns: int) -> list[NavigatorOutput]:
        """The planner's state for goal_id (the goal's stamp in ns as text): REACHED for the current
        goal ends its step; BLOCKED or STALE, held planner_block_grace_s, fails it. Older goals'
        statuses are ignored."""
        out: list[NavigatorOutput] = []
        action = self._action
        if action is None or action.looking or not goal_id.isdigit() or int(goal_id) < action.first_sent_ns:
            return out
        if state == PlannerState.REACHED:
            self._step_done(True, "", now_ns, out)
        elif state in (PlannerState.BLOCKED, PlannerState.STALE):
            if action.blocked_since_ns is None:
                action.blocked_since_ns = now_ns
            if now_ns - action.blocked_since_ns >= self.config.planner_block_grace_s * _NS:
                self._step_done(False, "blocked" if state == PlannerState.BLOCKED else "planner stale", now_ns, out)
        else:
            action.blocked_since_ns = None
        return self._with_status(out, now_ns)

    def on_decision(self, decision: DecisionIn, now_ns: int) -> list[NavigatorOutput]:
        """The decider's answer to the pending request; any other answer is counted and ignored."""
        out: list[NavigatorOutput] = []
        task = self._task
        if task is None or self._state != NavState.DECIDING or decision.request_id != task.request_id:
            self.ignored_decisions += 1
            logger.info("ignored decision %r: the pending request is %r", decision.request_id,
                        task.request_id if task and self._state == NavState.DECIDING else None)
            return out
        if task.checking is not None:
            self._checked(decision, now_ns, out)
        else:
            self._execute(decision, now_ns, out)
        return self._with_status(out, now_ns)

    def tick(self, now_ns: int) -> list[NavigatorOutput]:
        """Periodic work: goal and decision timeouts, keeping the planner's goal fresh."""
        out: list[NavigatorOutput] = []
        task, action = self._task, self._action
        if task is not None and self._state == NavState.DECIDING:
            if now_ns - task.request_ns > self.config.decision_timeout_s * _NS:
                if task.checking is not None:
                    self._checked(DecisionIn(task.request_id, "", "", False, "decider timed out"), now_ns, out)
                else:
                    self._invalid("", "", "decider timed out", now_ns, out)
        elif action is not None:
            self._check_progress(now_ns, out)
            if self._action is action and now_ns - action.last_sent_ns >= self.config.goal_resend_s * _NS:
                action.last_sent_ns = now_ns
                out.append(PointGoalOut(now_ns, action.goal))
        return self._with_status(out, now_ns)

    def status(self, now_ns: int) -> StatusOut:
        """The current state, counts and distance of the running (or last) task."""
        task = self._shown
        return StatusOut(
            stamp_ns=now_ns, state=self._state, task_id=task.task_id if task else "",
            current_action=self._action.label if self._action else "",
            queries=task.queries if task else 0, repeats=task.repeats if task else 0,
            distance_travelled_m=self._distance_m - task.start_distance_m if task else 0.0,
        )

    # -- tasks and decisions --------------------------------------------------------------------
    def _start_next_task(self, now_ns: int, out: list[NavigatorOutput]) -> None:
        if self._task is not None or not self._queue or self._graph is None or self._pose is None:
            return
        task_id, goal_text = self._queue.popleft()
        self._task = self._shown = _Task(task_id, goal_text, now_ns, self._distance_m)
        logger.info("task %s started: find %r", task_id, goal_text)
        self._request(now_ns, out)

    def _request(self, now_ns: int, out: list[NavigatorOutput]) -> None:
        task = self._task
        assert task is not None
        if task.queries >= self.config.max_queries:
            self._end_task(False, f"query budget of {self.config.max_queries} spent", now_ns, out)
            return
        task.queries += 1
        task.request_id, task.request_ns = f"{task.task_id}-{task.queries}", now_ns
        self._state = NavState.DECIDING
        start_ns, end_ns = task.lookaround_ns or (0, 0)
        out.append(DecisionRequestOut(now_ns, task.request_id, task.task_id, task.goal_text,
                                      recent_lines(task.history, self.config.history_length), start_ns, end_ns))

    def _execute(self, decision: DecisionIn, now_ns: int, out: list[NavigatorOutput]) -> None:
        task, graph, agent = self._task, self._graph, self._current_position()
        assert task is not None and graph is not None
        action_name = decision.action.strip().lower()
        if not decision.valid:
            self._invalid(action_name, decision.argument, decision.invalid_reason or "unparsable answer", now_ns, out)
            return
        if action_name == "done":
            self._done(now_ns, out)
            return
        if action_name not in ACTIONS:
            self._invalid("", "", f"unknown action {decision.action!r}", now_ns, out)
            return
        target = None
        if action_name != "find_new_rooms":
            match = _ID.match(decision.argument)
            if match is None:
                self._invalid(action_name, decision.argument, f"bad id {decision.argument!r}", now_ns, out)
                return
            target = int(match.group(1))
        planned = self._planner.plan(action_name, target, graph, agent)
        if isinstance(planned, GoalRejected):
            self._invalid(action_name, self._planner.argument(action_name, target), planned.reason, now_ns, out)
            return
        if action_name == "navigate" and target in task.visited_objects:
            task.repeats += 1
        self._begin(planned, now_ns, out)

    def _done(self, now_ns: int, out: list[NavigatorOutput]) -> None:
        """done(): end the task, or first check its object (see NavigatorConfig.check_before_done)."""
        task = self._task
        assert task is not None
        if not self.config.check_before_done or task.checks >= self.config.max_checks:
            self._accept_done(now_ns, out)
            return
        task.checks += 1
        if task.at_object is None:
            task.history.append(HistoryEntry("done", "", Outcome.REJECTED, "no object reached; navigate() to it first"))
            logger.info("task %s: done() refused, no object reached since the last move", task.task_id)
            self._request(now_ns, out)
            return
        self._ask_check(task.at_object, False, now_ns, out)

    def _ask_check(self, object_id: int, on_arrival: bool, now_ns: int, out: list[NavigatorOutput]) -> None:
        task = self._task
        assert task is not None
        task.arrival_checks += on_arrival
        task.checked_objects.add(object_id)
        task.checking, task.checking_on_arrival = object_id, on_arrival
        task.request_id = check_request_id(task.task_id, task.checks + task.arrival_checks)
        task.request_ns = now_ns
        self._state = NavState.DECIDING
        out.append(DecisionRequestOut(now_ns, task.request_id, task.task_id, task.goal_text,
                                      recent_lines(task.history, self.config.history_length),
                                      check_object_id=object_id))

    def _checked(self, decision: DecisionIn, now_ns: int, out: list[NavigatorOutput]) -> None:
        """The target check's answer: "yes" ends the task, "no" goes on searching. Without a usable
        answer a done() stands and a check on arrival goes on searching: neither was confirmed."""
        task = self._task
        assert task is not None and task.checking is not None
        object_id, task.checking = task.checking, None
        answer = decision.action.strip().lower() if decision.valid else ""
        if answer == "no":
            task.at_object = None
            task.history.append(HistoryEntry("done", "", Outcome.REJECTED, f"O({object_id}) is not the goal"))
            logger.info("task %s: target check: O(%d) is not the goal", task.task_id, object_id)
            self._request(now_ns, out)
            return
        if answer != "yes":
            logger.warning("task %s: target check of O(%d) got no yes or no (%s); %s", task.task_id, object_id,
                           decision.invalid_reason or repr(decision.action),
                           "the search goes on" if task.checking_on_arrival else "done() stands")
            if task.checking_on_arrival:
                self._request(now_ns, out)
                return
        self._accept_done(now_ns, out)

    def _accept_done(self, now_ns: int, out: list[NavigatorOutput]) -> None:
        task = self._task
        assert task is not None
        task.history.append(HistoryEntry("done", "", Outcome.REACHED))
        self._end_task(True, "done", now_ns, out)

    def _invalid(self, action: str, argument: str, reason: str, now_ns: int, out: list[NavigatorOutput]) -> None:
        task = self._task
        assert task is not None
        reason = " ".join(reason.split())[:80]
        if action in ACTIONS:
            task.history.append(HistoryEntry(action, argument, Outcome.INVALID, reason))
        else:
            task.history.append(f"invalid answer ({reason})")
        task.invalid_streak += 1
        logger.info("task %s: invalid answer %d in a row: %s", task.task_id, task.invalid_streak, reason)
        if task.invalid_streak <= self.config.max_invalid_retries:
            self._request(now_ns, out)
            return
        assert self._graph is not None
        fallback = self._planner.fallback(self._graph, self._current_position(), task.explored_rooms)
        if isinstance(fallback, GoalRejected):
            self._end_task(False, f"no fallback: {fallback.reason}", now_ns, out)
            return
        logger.info("task %s: falling back to %s", task.task_id, fallback.label)
        self._begin(fallback, now_ns, out)

    def _begin(self, action: Action, now_ns: int, out: list[NavigatorOutput]) -> None:
        task = self._task
        assert task is not None
        task.invalid_streak = 0
        task.lookaround_ns = None
        task.at_object = None
        self._action = action
        self._send_goal(action.goal, OperatorCommand.WALK_TO, action.walk_text, now_ns, out)
        self._state = NavState.MOVING

    def _end_task(self, succeeded: bool, reason: str, now_ns: int, out: list[NavigatorOutput]) -> None:
        task = self._task
        assert task is not None
        distance_m = self._distance_m - task.start_distance_m
        lines = tuple(h.line() if isinstance(h, HistoryEntry) else h for h in task.history)
        self.results.append(TaskResult(task.task_id, task.goal_text, succeeded, reason, task.queries, task.repeats,
                                       distance_m, task.start_ns, now_ns, lines, task.checks + task.arrival_checks))
        logger.info("task %s %s (%s) after %d queries, %.1f m", task.task_id,
                    "ended" if succeeded else "failed", reason, task.queries, distance_m)
        self._action = None
        self._state = NavState.SUCCEEDED if succeeded else NavState.FAILED
        if self.config.mode is NavigatorMode.HANDHELD and self._pose is not None:
            out.append(OperatorCommandOut(now_ns, OperatorCommand.STOP, PoseGoal(*self._pose), "task over: stop here"))
        out.append(self.status(now_ns))
        self._status_key = self._key(out[-1])
        self._task = None
        self._start_next_task(now_ns, out)

    # -- motion ---------------------------------------------------------------------------------
    def _send_goal(self, goal: PoseGoal, command: OperatorCommand, text: str, now_ns: int,
                   out: list[NavigatorOutput]) -> None:
        action = self._action
        assert action is not None
        action.goal, action.step_start_ns, action.blocked_since_ns = goal, now_ns, None
        action.first_sent_ns = action.last_sent_ns = now_ns
        out.append(PointGoalOut(now_ns, goal))
        if self.config.mode is NavigatorMode.HANDHELD and text:
            out.append(OperatorCommandOut(now_ns, command, goal, text))

    def _check_progress(self, now_ns: int, out: list[NavigatorOutput]) -> None:
        action, cfg = self._action, self.config
        if action is None or self._pose is None:
            return
        position, yaw = self._pose
        elapsed_ns = now_ns - action.step_start_ns
        if action.looking:
            if abs(wrap_angle(yaw - action.goal.yaw_rad)) < cfg.heading_tolerance_rad:
                self._step_done(True, "", now_ns, out)
            elif elapsed_ns > cfg.heading_timeout_s * _NS:
                logger.info("look-around heading %.0f deg not reached in %.0f s; going on",
                            math.degrees(action.goal.yaw_rad), cfg.heading_timeout_s)
                self._step_done(True, "", now_ns, out)
        elif planar_distance_m(position, action.goal.position_m) < (
            cfg.approach_tolerance_m if action.name == "navigate" else cfg.goal_tolerance_m
        ):
            self._step_done(True, "", now_ns, out)
        elif elapsed_ns > cfg.goal_timeout_s * _NS:
            self._step_done(False, "timed out", now_ns, out)

    def _step_done(self, reached: bool, reason: str, now_ns: int, out: list[NavigatorOutput]) -> None:
        """The current goal ended; the action either sends its next goal or reports its outcome."""
        action, task = self._action, self._task
        assert action is not None and task is not None and self._graph is not None and self._pose is not None
        step = action.advance(reached, reason, self._graph, self._pose, now_ns)
        if step is not None:
            goal, command, text = step
            self._send_goal(goal, command, text, now_ns, out)
            self._state = NavState.LOOKING_AROUND if action.looking else NavState.MOVING
            return
        entry = action.outcome
        assert entry is not None
        if entry.outcome is Outcome.REACHED and action.name == "navigate":
            task.visited_objects.add(action.target)
            task.at_object = action.target
            if self.config.mode is NavigatorMode.HANDHELD:
                out.append(OperatorCommandOut(now_ns, OperatorCommand.TURN_TO, action.goal, action.face_text))
        if action.lookaround_ns is not None:
            task.lookaround_ns = action.lookaround_ns
            task.explored_rooms.add(action.target)
        task.history.append(entry)
        logger.info("task %s: %s", task.task_id, entry.line())
        if self.config.mode is NavigatorMode.ROBOT and entry.outcome is not Outcome.REACHED:
            # The planner keeps driving to a failed goal (a blocked one it turns on the spot for)
            # until told otherwise: a goal where the robot stands holds it still while the decider thinks.
            out.append(PointGoalOut(now_ns, PoseGoal(*self._pose)))
        self._action = None
        if (self.config.check_on_arrival and entry.outcome is Outcome.REACHED and action.name == "navigate"
                and action.target not in task.checked_objects):
            self._ask_check(action.target, True, now_ns, out)
            return
        self._request(now_ns, out)

    # -- helpers --------------------------------------------------------------------------------
    def _current_position(self) -> Vec3:
        assert self._pose is not None
        return self._pose[0]

    @staticmethod
    def _key(status: StatusOut) -> tuple:
        return (status.state, status.task_id, status.current_action, status.queries, status.repeats)

    def _with_status(self, out: list[NavigatorOutput], now_ns: int) -> list[NavigatorOutput]:
        """out, plus a status when state, task, action or counts changed since the last one."""
        status = self.status(now_ns)
        if self._key(status) != self._status_key:
            self._status_key = self._key(status)
            out.append(status)
        return out
