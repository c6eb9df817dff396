"""ROS 2 parameter files: `node: {ros__parameters: {...}}`, with `/**` wildcards and nesting."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from localnav_ros.runtime.errors import RuntimeGraphError


def _flatten(values: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for key, value in values.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(_flatten(value, f"{name}."))
        else:
            flat[name] = value
    return flat


def load_parameter_file(path: Path | str) -> dict[str, dict[str, Any]]:
    """Parameters per node name from a ROS 2 parameter YAML file.

    Node keys may be plain names, fully qualified (`/ns/name`) or the wildcard `/**`; nested
    dictionaries become dotted names as rclpy reads them. Raises RuntimeGraphError naming the file
    when the layout is not a parameter file.
    """
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise RuntimeGraphError(f"cannot read parameter file {path}: {exc}") from exc
    if not isinstance(data, dict):
        raise RuntimeGraphError(f"parameter file {path} must map node names to ros__parameters")
    result: dict[str, dict[str, Any]] = {}
    for node_key, body in data.items():
        if not isinstance(body, dict) or "ros__parameters" not in body:
            raise RuntimeGraphError(f"{path}: entry {node_key!r} has no 'ros__parameters' mapping")
        name = "/**" if str(node_key) in ("/**", "**") else str(node_key).rsplit("/", 1)[-1]
        result.setdefault(name, {}).update(_flatten(body["ros__parameters"] or {}))
    return result


def parameters_for(files: dict[str, dict[str, Any]], node_name: str) -> dict[str, Any]:
    """The values that apply to node_name: wildcard entries first, then its own."""
    return {**files.get("/**", {}), **files.get(node_name, {})}


def coerce(name: str, value: Any, default: Any) -> Any:
    """A parameter value in the type of its default, as rclpy would accept it."""
    if default is None or value is None:
        return value
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise RuntimeGraphError(f"parameter {name!r} must be a bool, got {value!r}")
        return value
    if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if isinstance(default, (list, tuple)):
        return list(value)
    if not isinstance(value, type(default)):
        raise RuntimeGraphError(
            f"parameter {name!r} must be {type(default).__name__} like its default {default!r}, got {value!r}"
        )
    return value
