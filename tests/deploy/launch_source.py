"""What a ROS 2 Python launch file names, read with ast (launch and launch_ros cannot be installed here).

The executables of other packages, config/launch paths built as `CONFIG / "..."`, topic names,
declared launch arguments and the arguments passed to included launch files. Docstrings are
skipped, so usage examples in them do not count as names the file uses. Our own executables are
chosen at launch time (graph.launch.py's OpaqueFunction): fake_launch.py runs the files for those.
"""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass, field
from pathlib import Path

from declared import PROJECT_ROOT

LAUNCH_DIR = PROJECT_ROOT / "launch"
ROOTS = {"CONFIG": PROJECT_ROOT / "config", "LAUNCH": PROJECT_ROOT / "launch", "ROOT": PROJECT_ROOT}
PACKAGE = "localnav_ros"
TOPIC = re.compile(r"^/(localnav|zed|hydra|cmd_vel|api|tf)[A-Za-z0-9_/]*$")


@dataclass
class Include:
    """An IncludeLaunchDescription: the file it names (if a literal) and the argument names it passes."""

    target: str
    arguments: set[str]


@dataclass
class LaunchSource:
    path: Path
    tree: ast.Module
    external_nodes: list[tuple[str | None, str]] = field(default_factory=list)
    paths: list[Path] = field(default_factory=list)
    topics: set[str] = field(default_factory=set)
    declared_arguments: set[str] = field(default_factory=set)
    includes: list[Include] = field(default_factory=list)
    literals: dict[str, object] = field(default_factory=dict)


def _constants(tree: ast.AST) -> list[str]:
    docstrings = {id(n.value) for n in ast.walk(tree) if isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant)}
    return [n.value for n in ast.walk(tree)
            if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in docstrings]


def _path(node: ast.expr) -> Path | None:
    """The path of `CONFIG / "zed" / "x.yaml"`, or None when node is not such a chain."""
    parts: list[str] = []
    while isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div) and isinstance(node.right, ast.Constant):
        parts.insert(0, node.right.value)
        node = node.left
    if isinstance(node, ast.Name) and node.id in ROOTS and parts:
        return ROOTS[node.id].joinpath(*parts)
    return None


def _keyword(call: ast.Call, name: str) -> ast.expr | None:
    return next((k.value for k in call.keywords if k.arg == name), None)


def _call_name(call: ast.Call) -> str:
    func = call.func
    return func.id if isinstance(func, ast.Name) else func.attr if isinstance(func, ast.Attribute) else ""


def read_launch(path: Path) -> LaunchSource:
    """Everything the launch file at path names."""
    tree = ast.parse(path.read_text(), filename=str(path))
    source = LaunchSource(path, tree)
    constants = _constants(tree)
    source.topics = {c for c in constants if TOPIC.match(c)}
    for node in ast.walk(tree):
        if isinstance(node, ast.BinOp) and (found := _path(node)) is not None:
            if not any(found == p or str(p).startswith(str(found) + "/") for p in source.paths):
                source.paths = [p for p in source.paths if not str(found).startswith(str(p) + "/")] + [found]
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            try:
                source.literals[node.targets[0].id] = ast.literal_eval(node.value)
            except ValueError:
                if isinstance(node.value, ast.Dict):  # keys literal, values computed (paths)
                    source.literals[node.targets[0].id] = dict.fromkeys(
                        k.value for k in node.value.keys if isinstance(k, ast.Constant))
        if not isinstance(node, ast.Call):
            continue
        name = _call_name(node)
        if name == "Node":
            executable, package = _keyword(node, "executable"), _keyword(node, "package")
            if isinstance(package, ast.Constant) and package.value != PACKAGE:
                source.external_nodes.append((package.value, executable.value if isinstance(
                    executable, ast.Constant) else None))
        elif name == "DeclareLaunchArgument" and node.args and isinstance(node.args[0], ast.Constant):
            source.declared_arguments.add(node.args[0].value)
        elif name == "IncludeLaunchDescription":
            target = next((c for c in _constants(node.args[0]) if c.endswith((".launch.py", ".launch.yaml"))), "")
            arguments = _keyword(node, "launch_arguments")
            passed: set[str] = set()
            if isinstance(arguments, ast.Call) and isinstance(arguments.func, ast.Attribute):
                mapping = arguments.func.value
                if isinstance(mapping, ast.Dict):
                    passed = {k.value for k in mapping.keys if isinstance(k, ast.Constant)}
            source.includes.append(Include(target, passed))
    for node in ast.walk(tree):
        if isinstance(node, (ast.GeneratorExp, ast.ListComp)):
            source.declared_arguments |= _declared_by_loop(node, source.literals)
    return source


def _declared_by_loop(loop: ast.GeneratorExp | ast.ListComp, literals: dict[str, object]) -> set[str]:
    """Names declared by `DeclareLaunchArgument(name, ...) for name, ... in TABLE.items()` over a literal dict."""
    element, (generator, *_) = loop.elt, loop.generators
    if not (isinstance(element, ast.Call) and _call_name(element) == "DeclareLaunchArgument"):
        return set()
    table = generator.iter.func.value if isinstance(generator.iter, ast.Call) and isinstance(
        generator.iter.func, ast.Attribute) else generator.iter
    if isinstance(table, ast.Name) and isinstance(literals.get(table.id), dict):
        return set(literals[table.id])
    return set()


def launch_sources() -> dict[str, LaunchSource]:
    """Every launch file in launch/, by file name."""
    return {p.name: read_launch(p) for p in sorted(LAUNCH_DIR.glob("*.launch.py"))}
