"""API fuzzing: schemathesis against the app's own OpenAPI (``/openapi.json``), authenticated
with a bearer token, every operation: no server error, every response matches its schema.

The app runs in this process on a seeded embedded database shared by all operations (one
module-scoped app); the number of operations and cases is printed at the end of the run.
"""

from __future__ import annotations

import os

import pytest
import schemathesis
from hypothesis import HealthCheck, given
from hypothesis import settings as hsettings
from schemathesis.checks import not_a_server_error
from schemathesis.specs.openapi.checks import (
    content_type_conformance,
    response_schema_conformance,
    status_code_conformance,
)
from sqlalchemy import update

from app.main import create_app
from app.migrate import upgrade
from app.models import ApiToken
from tests.hardening.conftest import FIGURES, make_settings, run_queued_fits, seed_team

CI = os.environ.get("CI", "").lower() in ("1", "true")
EXAMPLES_PER_OPERATION = 35 if CI else 20
CHECKS = [
    not_a_server_error,
    response_schema_conformance,
    status_code_conformance,
    content_type_conformance,
]


@pytest.fixture(scope="module")
def fuzz_target(tmp_path_factory, recordings):
    """The app on a seeded database, and a bearer token of its team."""
    tmp = tmp_path_factory.mktemp("api-fuzz")
    url = f"sqlite:///{tmp / 'legpress.db'}"
    upgrade(url)
    app = create_app(make_settings(tmp, url))
    app.state.db.on_fit_jobs = lambda ids: None  # fits are run here, not by a queue
    seeded = seed_team(app, "Fuzzers", recordings)
    for load in sorted(recordings)[1:]:
        from tests.hardening.conftest import upload

        upload(seeded.team.api, seeded.ids["session_id"], recordings[load], load)
    run_queued_fits(app)
    seed_team(app, "Others", recordings)  # another team's rows, for ids that must answer 404
    yield app, seeded.team
    app.state.db.dispose()


@pytest.fixture(scope="module")
def api_schema(fuzz_target):
    app, _team = fuzz_target
    return schemathesis.openapi.from_asgi("/openapi.json", app)


def _fuzz_operation(app, team, operation) -> int:
    """Run hypothesis over one operation's generated cases; return how many ran."""
    ran = 0

    @hsettings(
        max_examples=EXAMPLES_PER_OPERATION,
        deadline=None,
        suppress_health_check=list(HealthCheck),
        database=None,
    )
    @given(case=operation.as_strategy())
    def one_case(case) -> None:
        nonlocal ran
        ran += 1
        try:
            case.call_and_validate(headers={"Authorization": f"Bearer {team.token}"}, checks=CHECKS)
        finally:
            # A fuzzed DELETE /tokens/{id} may revoke the fuzzer's own token: give it back.
            if operation.path.startswith("/api/v1/tokens"):
                with app.state.db.write() as db:
                    db.execute(
                        update(ApiToken)
                        .where(ApiToken.team_id == team.team_id)
                        .values(revoked_at=None)
                    )

    one_case()
    return ran


@pytest.mark.slow
def test_every_operation_fuzzed(api_schema, fuzz_target) -> None:
    app, team = fuzz_target
    operations = [result.ok() for result in api_schema.get_all_operations()]
    cases = 0
    failures = {}
    for operation in operations:
        try:
            cases += _fuzz_operation(app, team, operation)
        except Exception as exc:  # every operation is fuzzed; all failures are reported
            failures[operation.label] = str(exc)[:1500]
    assert failures == {}, "\n\n".join(f"{k}:\n{v}" for k, v in failures.items())
    FIGURES["API operations fuzzed"] += len(operations)
    FIGURES["API fuzz cases run"] += cases
    print(f"API fuzz: {len(operations)} operations, {cases} cases")
    assert cases >= len(operations) * 5


def test_the_schema_lists_every_api_route(api_schema, fuzz_target) -> None:
    """Every ``/api/v1`` route of the router is in the OpenAPI document (so it is fuzzed)."""
    from tests.hardening.test_isolation import app_routes

    app, _team = fuzz_target
    documented = {
        (op.method.upper(), op.path)
        for result in api_schema.get_all_operations()
        for op in [result.ok()]
    }
    api_routes = {(m, p) for m, p in app_routes(app) if p.startswith("/api/")}
    assert api_routes - documented == set()
    assert len(documented) >= 30
