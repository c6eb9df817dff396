"""What each node file declares, read from its source with ast: node name, parameters, topics, main().

Parameters come from three shapes found in nodes/*.py: `self.declare_parameter("name", default)`,
the same through an alias (`p = self.declare_parameter; p("name", default)`), and config
dataclasses walked field by field, either in the node (`fields(SceneGraphConfig)`) or in a
function it calls that walks them (`config_defaults()`, `config_from_parameters(self.declare_parameter)`);
nested dataclasses give dotted names (`llama_cpp.model_path`) as the decider declares them. The
dataclasses are imported from localnav_ros to read their fields; node modules are never imported.
"""

from __future__ import annotations

import ast
import dataclasses
import enum
import importlib
import inspect
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

PROJECT_ROOT = Path(__file__).resolve().parents[2]
NODES_DIR = PROJECT_ROOT / "nodes"
UNKNOWN = object()
"""The default of a parameter whose default is not a literal."""
ROS_BUILTIN_PARAMETERS = {"use_sim_time"}
"""Declared by rclpy itself on every node."""


@dataclass
class NodeSource:
    """One nodes/*.py file as its source says."""

    path: Path
    class_name: str = ""
    node_name: str = ""
    parameters: dict[str, Any] = field(default_factory=dict)
    has_main: bool = False


def _imports(tree: ast.Module) -> dict[str, tuple[str, str]]:
    """Local name -> (module, attribute) for every `from localnav_ros... import X`."""
    names = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("localnav_ros"):
            for alias in node.names:
                names[alias.asname or alias.name] = (node.module, alias.name)
    return names


def _resolve(imports: dict[str, tuple[str, str]], name: str) -> Any:
    module, attribute = imports[name]
    return getattr(importlib.import_module(module), attribute)


def _ros_value(value: Any) -> Any:
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, tuple):
        return list(value)
    return value


def dataclass_parameters(config_type: type, prefix: str = "") -> dict[str, Any]:
    """Every field of a config dataclass as a parameter name -> default, nested ones dotted."""
    out: dict[str, Any] = {}
    for spec in dataclasses.fields(config_type):
        if spec.default is not dataclasses.MISSING:
            default = spec.default
        elif spec.default_factory is not dataclasses.MISSING:
            default = spec.default_factory()
        else:
            default = UNKNOWN
        if dataclasses.is_dataclass(default):
            out.update(dataclass_parameters(type(default), f"{prefix}{spec.name}."))
        else:
            out[f"{prefix}{spec.name}"] = _ros_value(default)
    return out


def _walked_configs(function: Any) -> list[type]:
    """Config dataclasses a function names in its source (it walks them with dataclasses.fields)."""
    source = inspect.getsource(function)
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Name):
            value = function.__globals__.get(node.id)
            if isinstance(value, type) and dataclasses.is_dataclass(value) and value not in found:
                found.append(value)
    return found


def _is_declare(func: ast.expr, aliases: set[str]) -> bool:
    return (isinstance(func, ast.Attribute) and func.attr == "declare_parameter") or (
        isinstance(func, ast.Name) and func.id in aliases)


def read_node(path: Path) -> NodeSource:
    """The declarations of one node file."""
    tree = ast.parse(path.read_text(), filename=str(path))
    imports = _imports(tree)
    result = NodeSource(path)
    result.has_main = any(isinstance(n, ast.FunctionDef) and n.name == "main" for n in tree.body)
    aliases = {target.id for node in ast.walk(tree) if isinstance(node, ast.Assign)
               and isinstance(node.value, ast.Attribute) and node.value.attr == "declare_parameter"
               for target in node.targets if isinstance(target, ast.Name)}
    for node in ast.walk(tree):
        if isinstance(node, ast.ClassDef) and any(isinstance(b, ast.Name) and b.id == "Node" for b in node.bases):
            result.class_name = node.name
        if not isinstance(node, ast.Call):
            continue
        func = node.func
        if (isinstance(func, ast.Attribute) and func.attr == "__init__" and isinstance(func.value, ast.Call)
                and isinstance(func.value.func, ast.Name) and func.value.func.id == "super"
                and node.args and isinstance(node.args[0], ast.Constant)):
            result.node_name = node.args[0].value
        elif _is_declare(func, aliases) and node.args and isinstance(node.args[0], ast.Constant):
            try:
                default = ast.literal_eval(node.args[1]) if len(node.args) > 1 else UNKNOWN
            except ValueError:
                default = UNKNOWN
            result.parameters[node.args[0].value] = default
        elif isinstance(func, ast.Name) and func.id == "fields" and node.args and isinstance(node.args[0], ast.Name):
            result.parameters.update(dataclass_parameters(_resolve(imports, node.args[0].id)))
        elif isinstance(func, ast.Name) and func.id in imports:
            passes_declare = any(_is_declare(arg, aliases) for arg in node.args)
            target = _resolve(imports, func.id)
            if inspect.isfunction(target) and (passes_declare or "fields(" in inspect.getsource(target)):
                for config_type in _walked_configs(target):
                    result.parameters.update(dataclass_parameters(config_type))
    return result


def node_sources() -> dict[str, NodeSource]:
    """Every node file with a Node subclass, by node name."""
    sources = [read_node(path) for path in sorted(NODES_DIR.glob("*.py"))]
    return {s.node_name: s for s in sources if s.class_name and s.node_name}


def topic_defaults(source: NodeSource) -> set[str]:
    """Absolute names of the topics a node uses by default (its *_topic / topics parameters)."""
    topics: set[str] = set()
    for name, default in source.parameters.items():
        values = default if isinstance(default, list) else [default]
        if name.endswith("topic") or name == "topics":
            topics.update(v if v.startswith("/") else f"/{v}" for v in values if isinstance(v, str) and v)
    return topics
