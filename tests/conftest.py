"""Fixtures every test package shares."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
FULL = os.environ.get("DYNFX_FULL") == "1"


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """``../shared/data`` beside the checkout; tests that need it skip with a reason when absent."""
    data = SHARED / "data"
    if not data.is_dir():
        pytest.skip(f"real third-party data not found at {data} (../shared is absent)")
    return data


def full_size(ci: int, full: int) -> int:
    """A count for soak/fuzz/crash tests: small in CI, full with DYNFX_FULL=1."""
    return full if FULL else ci
