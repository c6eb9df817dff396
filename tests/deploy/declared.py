"""What each node file declares, read from its source with ast: node name, parameters, topics, main().

Parameters come from two shapes found in nodes/*.py: `self.declare_parameter("name", default)`,
the same through an alias (`p = self.declare_parameter; p("name", default)`), and config
dataclasses declared with `declare_config(declare, Config, prefix=..., names=..., given=...)`,
whose parameters `config_parameters` lists from the same arguments (nested ones dotted, as
`llama_cpp.model_path`). Those arguments are literals, helpers imported from localnav_ros
(`degrees("x_deg")`) or module-level constants built of them; of `given` only the keys count.
The dataclasses are imported from localnav_ros to read their fields; node modules are never imported.
"""

from __future__ import annotations

import ast
import importlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from localnav_ros.runtime.parameters import config_parameters, declare_config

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


def _constants(tree: ast.Module) -> dict[str, ast.expr]:
    """Module-level `NAME = expression` assignments, by name."""
    return {target.id: node.value for node in tree.body if isinstance(node, ast.Assign)
            for target in node.targets if isinstance(target, ast.Name)}


def _static(node: ast.expr, imports: dict[str, tuple[str, str]], constants: dict[str, ast.expr]) -> Any:
    """The value of an argument built of literals, imported helpers and module constants."""
    if isinstance(node, ast.Name) and node.id in constants:
        return _static(constants[node.id], imports, constants)
    if isinstance(node, ast.Dict):
        return {_static(k, imports, constants): _static(v, imports, constants) for k, v in zip(node.keys, node.values)}
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in imports:
        return _resolve(imports, node.func.id)(*(_static(a, imports, constants) for a in node.args))
    return ast.literal_eval(node)


def _config_parameters(call: ast.Call, imports: dict[str, tuple[str, str]],
                       constants: dict[str, ast.expr]) -> dict[str, Any]:
    """Parameter name -> ROS default of one declare_config call, as config_parameters lists them."""
    arguments = dict(zip(("declare", "config_type", "prefix", "names", "given"), call.args))
    arguments.update({k.arg: k.value for k in call.keywords})
    given = arguments.get("given")
    if isinstance(given, ast.Name):
        given = constants[given.id]
    return {p.name: p.default for p in config_parameters(
        _resolve(imports, arguments["config_type"].id),
        _static(arguments["prefix"], imports, constants) if "prefix" in arguments else "",
        _static(arguments["names"], imports, constants) if "names" in arguments else None,
        [_static(k, imports, constants) for k in given.keys] if given is not None else ())}


def _is_declare(func: ast.expr, aliases: set[str]) -> bool:
    return (isinstance(func, ast.Attribute) and func.attr == "declare_parameter") or (
        isinstance(func, ast.Name) and func.id in aliases)


def read_node(path: Path) -> NodeSource:
    """The declarations of one node file."""
    tree = ast.parse(path.read_text(), filename=str(path))
    imports, constants = _imports(tree), _constants(tree)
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
        elif isinstance(func, ast.Name) and func.id in imports and _resolve(imports, func.id) is declare_config:
            result.parameters.update(_config_parameters(node, imports, constants))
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
