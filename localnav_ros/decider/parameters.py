"""DeciderConfig from ROS-style parameters: one declared parameter per config field.

The node declares `backend`, then `sampling.temperature`, `llama_cpp.model_path`, ... by
walking the frozen dataclasses, so every tunable is a declared parameter (nested YAML in a
parameter file) and adding a config field needs no node change.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, TypeVar

from localnav_ros.decider.config import DeciderConfig

__all__ = ["config_from_parameters"]

_Config = TypeVar("_Config")


def _declare(
    declare: Callable[[str, Any], Any], config_type: type[_Config], prefix: str
) -> _Config:
    values: dict[str, Any] = {}
    for spec in dataclasses.fields(config_type):
        default = (
            spec.default if spec.default is not dataclasses.MISSING else spec.default_factory()
        )
        name = prefix + spec.name
        if dataclasses.is_dataclass(default):
            values[spec.name] = _declare(declare, type(default), name + ".")
            continue
        # Both runtimes type-check a declared value against its default.
        value = declare(name, default)
        values[spec.name] = float(value) if isinstance(default, float) else value
    return config_type(**values)


def config_from_parameters(declare: Callable[[str, Any], Any]) -> DeciderConfig:
    """Declare every DeciderConfig field as a parameter and build the config from the values.

    Args:
        declare: `Node.declare_parameter`-like: (name, default) -> value.

    Raises:
        DeciderError: when a config check fails (the runtime rejects mistyped values).
    """
    return _declare(declare, DeciderConfig, "")
