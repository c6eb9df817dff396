"""The navigator's inputs and outputs as plain values: what the node turns into and out of messages.

Every output carries the stamp it was produced at (the navigator's caller passes time in), so
the node only converts: DecisionRequestOut -> localnav_msgs/DecisionRequest, PointGoalOut ->
geometry_msgs/PoseStamped, OperatorCommandOut -> localnav_msgs/PoseCommand, StatusOut ->
localnav_msgs/NavStatus. The closed-loop runner can consume them directly without messages.
"""

from __future__ import annotations

from dataclasses import dataclass

from localnav_ros.navigator.goals import PoseGoal
from localnav_ros.vocab import NavState, OperatorCommand


@dataclass(frozen=True)
class DecisionIn:
    """A decider answer (localnav_msgs/Decision): action and argument as the parser wrote them."""

    request_id: str
    action: str
    argument: str
    valid: bool = True
    invalid_reason: str = ""


@dataclass(frozen=True)
class DecisionRequestOut:
    """Ask for the next action; lookaround_*_ns are 0 unless the last action ended in a look-around."""

    stamp_ns: int
    request_id: str
    task_id: str
    goal_text: str
    history: tuple[str, ...]
    lookaround_start_ns: int = 0
    lookaround_end_ns: int = 0


@dataclass(frozen=True)
class PointGoalOut:
    """A point goal (with heading) for the planner, in the odom frame; stamp_ns is its goal id."""

    stamp_ns: int
    goal: PoseGoal


@dataclass(frozen=True)
class OperatorCommandOut:
    """A handheld operator instruction with a short text."""

    stamp_ns: int
    command: OperatorCommand
    goal: PoseGoal
    text: str


@dataclass(frozen=True)
class StatusOut:
    """The navigator's state for localnav_msgs/NavStatus."""

    stamp_ns: int
    state: NavState
    task_id: str
    current_action: str
    queries: int
    repeats: int
    distance_travelled_m: float


@dataclass(frozen=True)
class TaskResult:
    """How a task ended, for the closed-loop runner's summary (success itself is judged there)."""

    task_id: str
    goal_text: str
    succeeded: bool
    reason: str
    queries: int
    repeats: int
    distance_travelled_m: float
    start_ns: int
    end_ns: int
    history: tuple[str, ...]


NavigatorOutput = DecisionRequestOut | PointGoalOut | OperatorCommandOut | StatusOut
