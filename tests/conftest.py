"""Shared test configuration.

PostgreSQL and Redis tests run when ``LEGPRESS_TEST_DATABASE_URL`` and
``LEGPRESS_TEST_REDIS_URL`` are set (``.ci/run`` sets both) and are skipped,
saying so, otherwise.

``make test`` runs the suite on every core (``pytest -n auto --dist loadgroup``, pytest-xdist).
Each test is put in an xdist group, and a group runs on one worker, test after test:

- a file's tests form one group, so a module-scoped fixture is built once;
- every browser test (``tests/e2e/``) is in group ``e2e``: they share one ``legpress serve``
  seeded with the demo (a session fixture; a second worker would seed a second demo);
- every test marked ``postgres`` is in group ``postgres``: they share the server, and
  ``tests/hardening/test_worker_faults.py`` restarts it in the middle of a test.

Under xdist the groups are also ordered longest first (browser, PostgreSQL, then files with
``slow`` tests, then by number of tests), so that no long group starts last and leaves one
worker running alone at the end. A plain ``pytest`` run keeps the files' order.
"""

from __future__ import annotations

import collections
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
FIXTURES_REAL = ROOT.parent / "shared" / "fixtures" / "real"


#: Figures the tests record (``FIGURES["upload fuzz cases run"] += n``), printed at the end of
#: the run as "hardening figures" for the issues' closing notes; under xdist each worker sends
#: its own to the controller, which adds them up.
FIGURES: collections.Counter[str] = collections.Counter()

#: xdist groups of the resources tests share (see the module docstring).
E2E_GROUP = "e2e"
POSTGRES_GROUP = "postgres"


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    _skip_without_services(items)
    _group_for_xdist(items)
    if hasattr(config, "workerinput"):  # an xdist worker: the controller queues its order
        _longest_groups_first(items)


def _skip_without_services(items: list[pytest.Item]) -> None:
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


def _xdist_group(item: pytest.Item) -> str:
    path = item.nodeid.split("::", 1)[0]
    if path.startswith("tests/e2e/"):
        return E2E_GROUP
    if item.get_closest_marker("postgres"):
        return POSTGRES_GROUP
    return path


def _group_for_xdist(items: list[pytest.Item]) -> None:
    for item in items:
        if not item.get_closest_marker("xdist_group"):  # a test's own group wins
            item.add_marker(pytest.mark.xdist_group(_xdist_group(item)))


def _longest_groups_first(items: list[pytest.Item]) -> None:
    """Reorder ``items`` so that xdist hands out the longest groups first; xdist's queue follows
    the collection's order (with ``--no-loadscope-reorder``). Within a group the order is kept."""
    groups: dict[str, list[pytest.Item]] = {}
    for item in items:
        groups.setdefault(item.get_closest_marker("xdist_group").args[0], []).append(item)

    def weight(name: str) -> tuple[bool, bool, int, int]:
        members = groups[name]
        slow = sum(1 for item in members if item.get_closest_marker("slow"))
        return (name == E2E_GROUP, name == POSTGRES_GROUP, slow, len(members))

    items[:] = [item for name in sorted(groups, key=weight, reverse=True) for item in groups[name]]


def pytest_sessionfinish(session: pytest.Session) -> None:
    workeroutput = getattr(session.config, "workeroutput", None)
    if workeroutput is not None:  # an xdist worker
        workeroutput["figures"] = dict(FIGURES)


@pytest.hookimpl(optionalhook=True)
def pytest_testnodedown(node, error) -> None:
    FIGURES.update(getattr(node, "workeroutput", {}).get("figures", {}))


def pytest_terminal_summary(terminalreporter) -> None:
    if FIGURES:
        terminalreporter.section("hardening figures")
        for name, value in sorted(FIGURES.items()):
            terminalreporter.write_line(f"{name}: {value}")
