"""The SRU point-goal planner as it runs on the robot: policy, safety layer, route, recovery.

`PlannerController` is one tick of the sru_planner node (ROS-free, time passed in); `SruPlanner`
is the deployable policy with its input/output contract; `policy` holds the network in one pure
file and `OnnxPolicy` runs its ONNX export. Nothing here imports the simulator or the training
code. Names load on first use, and torch only with a .pt checkpoint: a planner loaded from an
.onnx file runs on onnxruntime without it.
"""

from importlib import import_module
from typing import Any

_EXPORTS = {
    "ControllerConfig": "controller",
    "PlannerController": "controller",
    "PlannerOutput": "controller",
    "PlannerError": "errors",
    "OnnxPolicy": "onnx_policy",
    "SruPlanner": "model",
    "SafetyConfig": "safety",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(import_module(f"{__name__}.{_EXPORTS[name]}"), name)
