"""The floors of the house (docs/ARCHITECTURE.md): every module imports only from its own floor or below.

The walk reads every import statement of every module, inside functions too (a lazy import is
still a dependency), and fails naming the file, the line and the import that goes up.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

FLOORS: tuple[tuple[str, ...], ...] = (
    ("geometry", "grid", "vocab", "paths", "checks"),
    ("msgs",),
    ("runtime", "bags"),
    ("scene_graph", "segmentation", "prompting", "decider", "navigator", "planner", "platform"),
    ("adapters", "viz"),
    ("sim",),
    ("nodes",),
    ("harness",),
    ("training",),
    ("commands", "cli"),
)
"""Lowest first; `nodes` is the top-level nodes/ package, the rest live under localnav_ros/."""

CORE = FLOORS[3]
CORE_MAY_NOT_IMPORT = ("msgs", "runtime", "sim", "nodes", "harness", "training")
APART = (("navigator", "planner"), ("planner", "navigator"))
"""Pairs of rooms on one floor that talk only through topics, as their nodes do."""

FLOOR_OF = {room: level for level, rooms in enumerate(FLOORS) for room in rooms}


def room_of(module: str) -> str | None:
    """The room of a dotted module name, or None for one outside the project."""
    parts = module.split(".")
    if parts[0] == "nodes":
        return "nodes"
    if parts[0] != "localnav_ros" or len(parts) < 2:
        return None
    return parts[1]


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(path: Path) -> list[tuple[int, str]]:
    """(line, dotted module) of every absolute import in a file; `from pkg import name` also
    counts as an import of pkg.name (it may be a submodule)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append((node.lineno, node.module))
            found += [(node.lineno, f"{node.module}.{alias.name}") for alias in node.names]
    return found


def violation(source_room: str, target_room: str) -> str | None:
    """Why an import from one room into another breaks the floors, or None when it does not."""
    if source_room == target_room:
        return None
    if target_room not in FLOOR_OF:
        return f"{target_room!r} is on no floor; add it to FLOORS and docs/ARCHITECTURE.md"
    if FLOOR_OF[target_room] > FLOOR_OF[source_room]:
        return f"{target_room} (floor {FLOOR_OF[target_room]}) is above {source_room} (floor {FLOOR_OF[source_room]})"
    if source_room in CORE and target_room in CORE_MAY_NOT_IMPORT:
        return f"the core stage {source_room} may not import {target_room}"
    if (source_room, target_room) in APART:
        return f"{source_room} and {target_room} talk through topics, not imports"
    return None


def project_modules() -> list[Path]:
    return sorted([*(ROOT / "localnav_ros").rglob("*.py"), *(ROOT / "nodes").rglob("*.py")])


def upward_imports() -> list[str]:
    problems = []
    for path in project_modules():
        source = room_of(module_name(path))
        if source is None:
            continue
        if source not in FLOOR_OF:
            problems.append(f"{path.relative_to(ROOT)}: the room {source!r} is on no floor")
            continue
        for line, target_module in imports_of(path):
            target = room_of(target_module)
            reason = violation(source, target) if target else None
            if reason:
                problems.append(f"{path.relative_to(ROOT)}:{line}: import {target_module}: {reason}")
    return problems


def test_no_module_imports_up_the_floors():
    problems = upward_imports()
    assert not problems, "imports that go up the floors:\n" + "\n".join(problems)


@pytest.mark.parametrize(("source", "target", "reason"), [
    ("planner", "sim", "above"),
    ("navigator", "planner", "talk through topics"),
    ("decider", "msgs", "core stage decider may not import msgs"),
    ("grid", "sim", "above"),
    ("scene_graph", "nodes", "above"),
])
def test_the_walk_names_an_upward_import_and_why(source, target, reason):
    assert reason in violation(source, target)


def test_imports_down_or_across_the_floor_pass():
    assert violation("harness", "nodes") is None
    assert violation("prompting", "navigator") is None
    assert violation("viz", "msgs") is None
    assert violation("vocab", "paths") is None


def test_no_command_imports_another():
    from localnav_ros.cli import SUBCOMMANDS

    commands = {f"localnav_ros.commands.{name}" for name in SUBCOMMANDS}
    found = [f"{path.relative_to(ROOT)}:{line}: import {module}"
             for path in sorted((ROOT / "localnav_ros" / "commands").glob("*.py"))
             for line, module in imports_of(path) if module in commands and module != module_name(path)]
    assert not found, "commands share code through the library or commands/options.py:\n" + "\n".join(found)


def test_rclpy_is_imported_in_one_file_only():
    allowed = ROOT / "localnav_ros" / "runtime" / "rclpy_backend.py"
    found = [f"{path.relative_to(ROOT)}:{line}: import {module}" for path in project_modules() if path != allowed
             for line, module in imports_of(path) if module.split(".")[0] in ("rclpy", "launch", "launch_ros")]
    assert not found, "ROS is imported at the edge only (runtime/rclpy_backend.py):\n" + "\n".join(found)
