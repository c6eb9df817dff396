"""Static readers of nodes/ and launch/ for the deployment checks (see declared.py, launch_source.py)."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "segmentation"))  # tiny_models

from declared import node_sources  # noqa: E402
from launch_source import launch_sources  # noqa: E402


@pytest.fixture(scope="session")
def nodes():
    """Every node file's declarations, by node name."""
    return node_sources()


@pytest.fixture(scope="session")
def launches():
    """Every launch file's names, by file name."""
    return launch_sources()
