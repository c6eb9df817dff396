"""A stand-in for the parts of ROS 2 `launch` / `launch_ros` our launch files use, to execute them here.

launch and launch_ros cannot be installed on this machine; this executes a launch file's Python
with the same class names, keyword arguments and the semantics our files rely on: launch
configurations are one unscoped namespace, an IncludeLaunchDescription sets its launch arguments
there before its file runs, DeclareLaunchArgument only fills in a default (and checks `choices`),
a scoped GroupAction restores configurations and remaps afterwards, conditions are evaluated at
execution, OpaqueFunction gets the context. It records what would start: Node and ExecuteProcess
actions with their resolved arguments. It is a model of launch, not launch: a file that runs here
can still fail on ROS (docs/DEPLOYMENT.md says what is checked where).
"""

from __future__ import annotations

import importlib.util
import sys
import types
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


class LaunchContext:
    def __init__(self) -> None:
        self.launch_configurations: dict[str, str] = {}
        self.remaps: list[tuple[str, str]] = []


def perform(value: Any, context: LaunchContext) -> Any:
    """A substitution, a list of them (concatenated) or a plain value, resolved."""
    if hasattr(value, "perform"):
        return value.perform(context)
    if isinstance(value, list):
        return "".join(str(perform(v, context)) for v in value)
    return value


class LaunchConfiguration:
    def __init__(self, variable_name: str, *, default: str | None = None) -> None:
        self.name, self.default = variable_name, default

    def perform(self, context: LaunchContext) -> str:
        if self.name not in context.launch_configurations and self.default is None:
            raise KeyError(f"launch configuration {self.name!r} is not set")
        return context.launch_configurations.get(self.name, self.default)


class PathJoinSubstitution:
    def __init__(self, substitutions: list) -> None:
        self.parts = substitutions

    def perform(self, context: LaunchContext) -> str:
        return "/".join(str(perform(p, context)) for p in self.parts)


class FindPackageShare:
    def __init__(self, package: str) -> None:
        self.package = package

    def perform(self, context: LaunchContext) -> str:
        return f"<share:{self.package}>"


class IfCondition:
    def __init__(self, predicate_expression: Any) -> None:
        self.predicate = predicate_expression

    def evaluate(self, context: LaunchContext) -> bool:
        value = str(perform(self.predicate, context)).strip().lower()
        if value not in ("true", "false", "1", "0"):
            raise ValueError(f"IfCondition expects true/false, got {value!r}")
        return value in ("true", "1")


@dataclass
class Action:
    condition: IfCondition | None = None


class DeclareLaunchArgument(Action):
    def __init__(self, name: str, *, default_value: Any = None, description: str = "", choices: list | None = None,
                 condition: IfCondition | None = None) -> None:
        super().__init__(condition)
        self.name, self.default_value, self.description, self.choices = name, default_value, description, choices


class OpaqueFunction(Action):
    def __init__(self, *, function: Any, args: list | None = None, kwargs: dict | None = None) -> None:
        super().__init__()
        self.function = function


class PythonLaunchDescriptionSource:
    def __init__(self, launch_file_path: Any) -> None:
        self.path = launch_file_path


AnyLaunchDescriptionSource = PythonLaunchDescriptionSource


class IncludeLaunchDescription(Action):
    def __init__(self, launch_description_source: PythonLaunchDescriptionSource, *, launch_arguments: Any = None,
                 condition: IfCondition | None = None) -> None:
        super().__init__(condition)
        self.source, self.arguments = launch_description_source, list(launch_arguments or [])


class GroupAction(Action):
    def __init__(self, actions: list, *, scoped: bool = True, forwarding: bool = True,
                 condition: IfCondition | None = None) -> None:
        super().__init__(condition)
        self.actions, self.scoped = actions, scoped


class SetRemap(Action):
    def __init__(self, src: str, dst: str, *, condition: IfCondition | None = None) -> None:
        super().__init__(condition)
        self.src, self.dst = src, dst


class ExecuteProcess(Action):
    def __init__(self, *, cmd: list, name: str | None = None, output: str = "log", condition: IfCondition | None = None,
                 emulate_tty: bool = False) -> None:
        super().__init__(condition)
        self.cmd, self.name = cmd, name


class Node(Action):
    def __init__(self, *, executable: str, package: str | None = None, name: str | None = None,
                 namespace: str | None = None, parameters: list | None = None, remappings: list | None = None,
                 arguments: list | None = None, output: str = "log", emulate_tty: bool = False,
                 condition: IfCondition | None = None) -> None:
        super().__init__(condition)
        self.executable, self.package, self.name = executable, package, name
        self.parameters, self.remappings, self.arguments = parameters or [], remappings or [], arguments or []


class LaunchDescription:
    def __init__(self, initial_entities: list | None = None) -> None:
        self.entities = list(initial_entities or [])


@dataclass
class Started:
    """What the launch would start (resolved)."""

    nodes: list[dict] = field(default_factory=list)
    processes: list[dict] = field(default_factory=list)
    includes: list[dict] = field(default_factory=list)


def _module(name: str, **members: Any) -> types.ModuleType:
    module = types.ModuleType(name)
    module.__dict__.update(members)
    return module


MODULES = {
    "launch": _module("launch", LaunchContext=LaunchContext, LaunchDescription=LaunchDescription),
    "launch.actions": _module("launch.actions", DeclareLaunchArgument=DeclareLaunchArgument, OpaqueFunction=OpaqueFunction,
                              IncludeLaunchDescription=IncludeLaunchDescription, ExecuteProcess=ExecuteProcess,
                              GroupAction=GroupAction),
    "launch.conditions": _module("launch.conditions", IfCondition=IfCondition),
    "launch.substitutions": _module("launch.substitutions", LaunchConfiguration=LaunchConfiguration,
                                    PathJoinSubstitution=PathJoinSubstitution),
    "launch.launch_description_sources": _module("launch.launch_description_sources",
                                                 PythonLaunchDescriptionSource=PythonLaunchDescriptionSource,
                                                 AnyLaunchDescriptionSource=AnyLaunchDescriptionSource),
    "launch_ros": _module("launch_ros"),
    "launch_ros.actions": _module("launch_ros.actions", Node=Node, SetRemap=SetRemap),
    "launch_ros.substitutions": _module("launch_ros.substitutions", FindPackageShare=FindPackageShare),
}


def _load(path: Path) -> Any:
    spec = importlib.util.spec_from_file_location(f"launch_file_{path.stem.replace('.', '_')}", path)
    module = importlib.util.module_from_spec(spec)
    saved = {name: sys.modules.get(name) for name in MODULES}
    sys.modules.update(MODULES)
    try:
        spec.loader.exec_module(module)
    finally:
        for name, old in saved.items():
            if old is None:
                sys.modules.pop(name, None)
            else:
                sys.modules[name] = old
    return module


def run_launch(path: Path, arguments: dict[str, str] | None = None) -> Started:
    """Execute the launch file at path with command-line arguments; what it would start."""
    context = LaunchContext()
    context.launch_configurations.update(arguments or {})
    started = Started()
    _visit(_load(path).generate_launch_description().entities, context, started)
    return started


def _visit(entities: list, context: LaunchContext, started: Started) -> None:
    for entity in entities:
        if entity.condition is not None and not entity.condition.evaluate(context):
            continue
        if isinstance(entity, DeclareLaunchArgument):
            if entity.name not in context.launch_configurations:
                if entity.default_value is None:
                    raise KeyError(f"required launch argument {entity.name!r} was not given")
                context.launch_configurations[entity.name] = str(perform(entity.default_value, context))
            value = context.launch_configurations[entity.name]
            if entity.choices is not None and value not in entity.choices:
                raise ValueError(f"{entity.name}:={value} is not one of {entity.choices}")
        elif isinstance(entity, OpaqueFunction):
            _visit(entity.function(context) or [], context, started)
        elif isinstance(entity, GroupAction):
            saved = (dict(context.launch_configurations), list(context.remaps))
            _visit(entity.actions, context, started)
            if entity.scoped:
                context.launch_configurations, context.remaps = saved
        elif isinstance(entity, SetRemap):
            context.remaps.append((entity.src, entity.dst))
        elif isinstance(entity, IncludeLaunchDescription):
            target = str(perform(entity.source.path, context))
            for key, value in entity.arguments:
                context.launch_configurations[key] = str(perform(value, context))
            started.includes.append({"target": target, "remaps": list(context.remaps),
                                     "arguments": {k: context.launch_configurations[k] for k, _ in entity.arguments}})
            if Path(target).is_file():
                _visit(_load(Path(target)).generate_launch_description().entities, context, started)
        elif isinstance(entity, Node):
            started.nodes.append({"executable": entity.executable, "package": entity.package, "name": entity.name,
                                  "parameters": [perform(p, context) if not isinstance(p, dict) else
                                                 {k: perform(v, context) for k, v in p.items()} for p in entity.parameters],
                                  "arguments": [str(perform(a, context)) for a in entity.arguments]})
        elif isinstance(entity, ExecuteProcess):
            started.processes.append({"name": entity.name, "cmd": [str(perform(c, context)) for c in entity.cmd]})
