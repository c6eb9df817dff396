"""The navigator's one configuration dataclass, with the paper's and the planner's defaults named.

Built from ROS parameters in nodes/navigator.py (every field is a declared parameter of the same
name) or directly by the simulator's closed-loop runner; passed down explicitly.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from localnav_ros.navigator.errors import NavigatorError


class NavigatorMode(str, enum.Enum):
    """Who moves the sensor: the robot's planner (point goals) or a person (pose commands too)."""

    ROBOT = "robot"
    HANDHELD = "handheld"


@dataclass(frozen=True)
class NavigatorConfig:
    """Tunables of the action semantics; distances in metres, times in seconds of sim/ROS time.

    Attributes:
        mode: "robot" publishes point goals only; "handheld" adds operator pose commands.
        success_distance_m: ObjectNav success radius around an object's footprint (paper: 1.0 m);
            navigate() picks a free spot this close to the object.
        goal_tolerance_m: planar distance at which a point goal counts as reached (the SRU
            planner's 0.75 m, so both agree on arrival).
        approach_tolerance_m: navigate()'s spot counts as reached only this close, or when the
            planner reports it reached: stopping goal_tolerance_m short of a spot near the rim of
            the success zone (a handheld operator, the privileged simulator) would end outside it.
        fallback_standoff_m: without a qualifying free place, the goal lies this far from the
            object's centre toward the agent.
        place_link_radius_m: a point joins the free-space places graph through places this close;
            farther away it is unreachable.
        lookaround_steps: in-place headings of the 360 degree look-around (6 x 60 degrees).
        heading_tolerance_rad: a look-around heading counts as reached this close to its target.
        heading_timeout_s: a look-around heading not reached in this time is skipped (the views
            still land in the panorama window); the look-around never fails.
        goal_timeout_s: a point goal not reached in this time is a failed outcome.
        goal_resend_s: the current point goal is re-published this often, keeping the planner's
            goal fresh (its stale-goal gate is 60 s).
        planner_block_grace_s: a BLOCKED or STALE planner status for the current goal that lasts
            this long fails the goal; shorter ones (a person walking past) are ridden out, so one
            5 Hz status tick cannot spend a VLM query. 0 fails on the first such status.
        max_frontier_goals: find_new_rooms gives up after driving to this many frontiers without a
            new room (frontiers can reappear as the map grows; this bounds the action).
        decision_timeout_s: a decision not answered in this time counts as an invalid answer.
        max_invalid_retries: re-asks after invalid or impossible answers in a row; the next
            invalid answer triggers the safe fallback.
        max_queries: decision requests per task; the task fails when they are spent.
        history_length: outcome lines sent with each decision request, newest last.
        odom_jump_m: odometry steps longer than this are jumps (relocalisation, VIO reset): not travel,
            and the running action's goals move with the frame.
        check_before_done: before done() ends a task, ask the decider one yes/no question about the
            object navigate() reached last ("is chair_O(15) a chair with a person on it?"); a "no",
            or a done() with no object reached since the last move, goes into the history and the
            search goes on. Half the failures of ObjectNav systems are stops at the wrong object.
        max_checks: target checks (asked or refused) on done() per task; the done() after the last
            one stands.
        check_on_arrival: ask the target check also when navigate() reaches an object not checked
            before in the task, and end the task on a "yes" as done() would; a "no" goes into the
            history as after done(). The embedded student rarely says done() at the goal it walked
            to, and its check adapter answers better than it decides: with this on it found 10 of
            12 val goals, 4 without (config/training/README.md, session 30). Checks do not count
            as queries.
    """

    mode: NavigatorMode = NavigatorMode.ROBOT
    success_distance_m: float = 1.0
    goal_tolerance_m: float = 0.75
    approach_tolerance_m: float = 0.25
    fallback_standoff_m: float = 0.8
    place_link_radius_m: float = 1.5
    lookaround_steps: int = 6
    heading_tolerance_rad: float = math.radians(15.0)
    heading_timeout_s: float = 10.0
    goal_timeout_s: float = 60.0
    goal_resend_s: float = 5.0
    planner_block_grace_s: float = 1.0
    max_frontier_goals: int = 8
    decision_timeout_s: float = 120.0
    max_invalid_retries: int = 3
    max_queries: int = 25
    history_length: int = 10
    odom_jump_m: float = 2.0
    check_before_done: bool = True
    max_checks: int = 2
    check_on_arrival: bool = True

    def __post_init__(self) -> None:
        """Reject values the state machine cannot work with, naming the field and the fix."""
        object.__setattr__(self, "mode", _mode(self.mode))
        positive = ("success_distance_m", "goal_tolerance_m", "approach_tolerance_m", "place_link_radius_m",
                    "heading_tolerance_rad", "heading_timeout_s", "goal_timeout_s", "goal_resend_s", "decision_timeout_s", "odom_jump_m")
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise NavigatorError(f"navigator {name}={value!r} must be a positive finite number")
        for name in ("fallback_standoff_m", "planner_block_grace_s"):
            if not getattr(self, name) >= 0:
                raise NavigatorError(f"navigator {name}={getattr(self, name)!r} must be zero or positive")
        if self.fallback_standoff_m >= self.success_distance_m:
            raise NavigatorError(
                f"fallback_standoff_m={self.fallback_standoff_m} must be below success_distance_m="
                f"{self.success_distance_m}, or the fallback goal misses the object"
            )
        minimums = {"lookaround_steps": 1, "max_frontier_goals": 1, "max_invalid_retries": 0, "max_queries": 1,
                    "history_length": 0, "max_checks": 0}
        for name, minimum in minimums.items():
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < minimum:
                raise NavigatorError(f"navigator {name}={value!r} must be an integer >= {minimum}")


def _mode(value: NavigatorMode | str) -> NavigatorMode:
    try:
        return NavigatorMode(value)
    except ValueError:
        choices = ", ".join(m.value for m in NavigatorMode)
        raise NavigatorError(f"navigator mode {value!r} is not one of {choices}") from None
