"""Navigation: the navigator (action semantics), the SRU point-goal policy, its expert and
training, the safety layer, the A2 bridge.

The SRU side: `SruPlanner` (the deployable policy with its I/O contract), `PlannerController`
(one tick of the sru_planner node, ROS-free), `apply_safety` (limits, obstacle stop, stale
inputs, enable), and the Unitree sport-request bridge functions.
"""

from localnav_ros.navigation.bridge import (
    MOVE_API_ID,
    STOP_MOVE_API_ID,
    BridgeConfig,
    BridgeState,
    SportRequest,
    bridge_tick,
    on_command,
    shutdown_request,
    to_request_msg,
)
from localnav_ros.navigation.expert import Expert, ExpertConfig
from localnav_ros.navigation.safety import (
    HANDHELD_LIMITS,
    PLATFORM_LIMITS,
    QUADRUPED_LIMITS,
    PlatformLimits,
    SafetyConfig,
    SafetyInputs,
    SafetyReason,
    SafetyResult,
    SafetyState,
    apply_safety,
)
from localnav_ros.navigation.navigator import Navigator
from localnav_ros.navigation.navigator_config import NavigatorConfig, NavigatorMode, config_defaults
from localnav_ros.navigation.navigator_goals import FreeSpace, GoalRejected, PoseGoal, frontier_goal, object_goal, ranked_frontiers, room_goal
from localnav_ros.navigation.navigator_types import (
    DecisionIn,
    DecisionRequestOut,
    NavigatorOutput,
    NavState,
    OperatorCommand,
    OperatorCommandOut,
    PointGoalOut,
    StatusOut,
    TaskResult,
)
from localnav_ros.navigation.sru_controller import ControllerConfig, PlannerController, PlannerOutput, PlannerState
from localnav_ros.navigation.sru_errors import NavigationError
from localnav_ros.navigation.sru_model import DEFAULT_WEIGHTS, CheckpointInfo, SruPlanner, load_policy, save_checkpoint
from localnav_ros.navigation.sru_policy import COMMAND_SCALE, SruPolicy, SruPolicyConfig
from localnav_ros.navigation.sru_state import planner_state

__all__ = [
    "COMMAND_SCALE",
    "DEFAULT_WEIGHTS",
    "HANDHELD_LIMITS",
    "MOVE_API_ID",
    "PLATFORM_LIMITS",
    "QUADRUPED_LIMITS",
    "STOP_MOVE_API_ID",
    "BridgeConfig",
    "BridgeState",
    "CheckpointInfo",
    "ControllerConfig",
    "DecisionIn",
    "DecisionRequestOut",
    "Expert",
    "ExpertConfig",
    "FreeSpace",
    "GoalRejected",
    "NavState",
    "NavigationError",
    "Navigator",
    "NavigatorConfig",
    "NavigatorMode",
    "NavigatorOutput",
    "OperatorCommand",
    "OperatorCommandOut",
    "PlannerController",
    "PlannerOutput",
    "PlannerState",
    "PlatformLimits",
    "PointGoalOut",
    "PoseGoal",
    "SafetyConfig",
    "SafetyInputs",
    "SafetyReason",
    "SafetyResult",
    "SafetyState",
    "SportRequest",
    "SruPlanner",
    "SruPolicy",
    "SruPolicyConfig",
    "StatusOut",
    "TaskResult",
    "apply_safety",
    "bridge_tick",
    "config_defaults",
    "frontier_goal",
    "load_policy",
    "object_goal",
    "on_command",
    "planner_state",
    "ranked_frontiers",
    "room_goal",
    "save_checkpoint",
    "shutdown_request",
    "to_request_msg",
]
