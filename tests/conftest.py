"""Shared test configuration.

PostgreSQL and Redis tests run when ``LEGPRESS_TEST_DATABASE_URL`` and
``LEGPRESS_TEST_REDIS_URL`` are set (``.ci/run`` sets both) and are skipped,
saying so, otherwise.
"""

from __future__ import annotations

import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
FIXTURES_REAL = ROOT.parent / "shared" / "fixtures" / "real"


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    needs = {
        "postgres": ("LEGPRESS_TEST_DATABASE_URL", "PostgreSQL"),
        "redis": ("LEGPRESS_TEST_REDIS_URL", "Redis"),
    }
    for marker, (variable, name) in needs.items():
        if os.environ.get(variable):
            continue
        skip = pytest.mark.skip(reason=f"{name} tests need {variable} (set by .ci/run)")
        for item in items:
            if marker in item.keywords:
                item.add_marker(skip)


@pytest.fixture(scope="session")
def real_fixtures() -> pathlib.Path:
    """The real phone exports in ``../shared/fixtures/real`` (not copied into the repo)."""
    if not FIXTURES_REAL.is_dir():
        pytest.skip(f"real fixtures not found at {FIXTURES_REAL}")
    return FIXTURES_REAL
