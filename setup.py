"""The ament_python entry point: `colcon build` runs this file (pip reads pyproject.toml).

The package's metadata, modules and console scripts stay in pyproject.toml, which setuptools
reads here as well. This file adds what a ROS package installs besides its modules, as data
files under the install prefix: the ament index marker, package.xml, and the launch files,
parameter files and message definitions under share/localnav_ros, where `ros2 launch
localnav_ros <file>`, the launch files' own `config/` paths and localnav_ros.paths find them.
A pip install puts the same files under <environment>/share/localnav_ros.
"""

from __future__ import annotations

from pathlib import Path

from setuptools import setup

PACKAGE = "localnav_ros"
SHARE = f"share/{PACKAGE}"
SHARED = {"launch": "*.launch.py", "config": "**/*", "msg_schemas": "*/msg/*.msg"}
"""Folder -> the files of it installed under share/localnav_ros, keeping their relative paths."""


def data_files(root: Path = Path(__file__).resolve().parent) -> list[tuple[str, list[str]]]:
    """(install folder, files relative to root) for everything installed besides Python modules.

    setuptools' data_files take one folder per entry, so a tree becomes one entry per folder.
    """
    found = [("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]), (SHARE, ["package.xml"])]
    for folder, pattern in SHARED.items():
        by_folder: dict[str, list[str]] = {}
        for path in sorted((root / folder).glob(pattern)):
            if path.is_file():
                relative = path.relative_to(root)
                by_folder.setdefault(f"{SHARE}/{relative.parent.as_posix()}", []).append(relative.as_posix())
        found += sorted(by_folder.items())
    return found


if __name__ == "__main__":
    setup(data_files=data_files())
