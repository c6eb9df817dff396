"""Shared fixtures: the third-party data folder beside the checkout."""

import os
from pathlib import Path

import pytest

PROJECT_ROOT = Path(__file__).resolve().parents[1]
REALDATA = PROJECT_ROOT.parent / "shared" / "realdata"


@pytest.fixture
def realdata() -> Path:
    """Path of ../shared/realdata; skips (saying why) only in a user's clone without it. CI always
    has it, so there its absence fails instead of skipping the tests that need it."""
    if not REALDATA.is_dir():
        if os.environ.get("CI") == "true":
            pytest.fail(f"third-party test data not found at {REALDATA}; CI must provide it")
        pytest.skip(f"third-party test data not found at {REALDATA} (CI always has it)")
    return REALDATA
