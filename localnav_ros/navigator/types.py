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
    """Ask for the next action; lookaround_*_ns are 0 unless the last action ended in a look-around.
    With check_object_id set it is a target check instead: is that object the goal (yes or no)?"""

    stamp_ns: int
    request_id: str
    task_id: str
    goal_text: str
    history: tuple[str, ...]
    lookaround_start_ns: int = 0
    lookaround_end_ns: int = 0
    check_object_id: int | None = None


def check_request_id(task_id: str, n: int) -> str:
    """The request id of a task's n-th target check; decision requests are "<task_id>-<n>"."""
    return f"{task_id}-check{n}"


def is_check_request(request_id: str) -> bool:
    """Whether a request id names a target check (see check_request_id)."""
    return request_id.rsplit("-", 1)[-1].startswith("check")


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
    checks: int = 0


NavigatorOutput = DecisionRequestOut | PointGoalOut | OperatorCommandOut | StatusOut
