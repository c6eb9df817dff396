"""Homes shared by the simulator tests (generation is deterministic, so sharing is safe)."""

import pytest

from localnav_ros.sim.home import Home, generate_home


@pytest.fixture(scope="session")
def homes() -> list[Home]:
    """Five single-floor homes of different seeds."""
    return [generate_home(seed) for seed in range(5)]


@pytest.fixture(scope="session")
def two_floor_home() -> Home:
    """A home with two floors joined by stairs."""
    return generate_home(11, two_floors=True)
