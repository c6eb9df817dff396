"""Shared fixtures: the third-party data folder beside the checkout."""

from pathlib import Path

import pytest

PROJECT_ROOT = Path(__file__).resolve().parents[1]
REALDATA = PROJECT_ROOT.parent / "shared" / "realdata"


@pytest.fixture
def realdata() -> Path:
    """Path of ../shared/realdata; skips (saying why) only in a user's clone without it."""
    if not REALDATA.is_dir():
        pytest.skip(f"third-party test data not found at {REALDATA} (CI always has it)")
    return REALDATA
