"""Static readers of nodes/ and launch/ for the deployment checks (see declared.py, launch_source.py)."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "segmentation"))  # tiny_models

from declared import node_sources  # noqa: E402
from fake_launch import run_launch  # noqa: E402
from launch_source import LAUNCH_DIR, launch_sources  # noqa: E402

EVERYTHING = {"bag": "/bags/run1", **dict.fromkeys(
    ("with_builder", "with_segmenter", "with_planner", "with_bridge", "with_republisher"), "true")}
"""Launch arguments that switch every optional node on (and give replay its bag)."""


@pytest.fixture(scope="session")
def nodes():
    """Every node file's declarations, by node name."""
    return node_sources()


@pytest.fixture(scope="session")
def launches():
    """Every launch file's names, by file name."""
    return launch_sources()


@pytest.fixture(scope="session")
def started_everything():
    """What each launch file would start with every optional node on, by file name (see fake_launch.py)."""
    return {name: run_launch(LAUNCH_DIR / name, EVERYTHING) for name in launch_sources()}
