"""Fixtures of the service tests: a migrated database (SQLite, or PostgreSQL with the
``postgres`` marker), the app on it, teams with a logged-in coach and an API token,
and recordings made by the engine's synthetic phone."""

from __future__ import annotations

import os
import pathlib
import uuid
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import pytest
from fastapi.testclient import TestClient
from sqlalchemy import create_engine, text
from sqlalchemy.engine import make_url

from app import auth
from app.config import Settings
from app.db import Database
from app.main import create_app
from app.migrate import upgrade

PASSWORD = "a long enough password"


@pytest.fixture(scope="session")
def recordings() -> dict[float, bytes]:
    """Phone CSVs (phyphox) of 3-rep sets at three loads by one synthetic athlete."""
    from engine.params import Athlete, Lift, Machine
    from engine.synthetic import synthesize_set, write_recording

    athlete = Athlete(body_mass_kg=80, one_rm_kg=250, fast_fraction=0.5)
    out = {}
    for i, load in enumerate((110.0, 150.0, 190.0)):
        synthetic = synthesize_set(
            athlete, Machine(), Lift(load), n_reps=3, rng=np.random.default_rng(i)
        )
        out[load] = write_recording(synthetic, "phyphox-csv")
    return out


@pytest.fixture(scope="session")
def postgres_server_url() -> Iterator[str]:
    """A fresh PostgreSQL database for this test session (dropped at the end)."""
    base = os.environ.get("LEGPRESS_TEST_DATABASE_URL")
    if not base:
        pytest.skip("PostgreSQL tests need LEGPRESS_TEST_DATABASE_URL (set by .ci/run)")
    url = make_url(base)
    name = f"legpress_test_{uuid.uuid4().hex[:10]}"
    admin = create_engine(url, isolation_level="AUTOCOMMIT", pool_pre_ping=True)
    with admin.connect() as conn:
        conn.execute(text(f'CREATE DATABASE "{name}"'))
    try:
        yield url.set(database=name).render_as_string(hide_password=False)
    finally:
        with admin.connect() as conn:
            conn.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
        admin.dispose()


def _reset_postgres(url: str) -> None:
    engine = create_engine(url)
    with engine.begin() as conn:
        conn.execute(text("DROP SCHEMA public CASCADE"))
        conn.execute(text("CREATE SCHEMA public"))
    engine.dispose()


@pytest.fixture(params=["sqlite", pytest.param("postgres", marks=pytest.mark.postgres)])
def database_url(request: pytest.FixtureRequest, tmp_path: pathlib.Path) -> str:
    """A migrated, empty database: SQLite in tmp_path, or the session's PostgreSQL database."""
    if request.param == "sqlite":
        url = f"sqlite:///{tmp_path / 'legpress.db'}"
    else:
        url = request.getfixturevalue("postgres_server_url")
        _reset_postgres(url)
    upgrade(url)
    return url


def make_settings(tmp_path: pathlib.Path, database_url: str | None = None, **extra) -> Settings:
    return Settings(
        env="test",
        data_dir=tmp_path,
        database_url=database_url,
        huey_name=f"legpress-test-{uuid.uuid4().hex[:8]}",
        redis_url=None,
        **extra,
    )


@pytest.fixture
def settings(tmp_path: pathlib.Path, database_url: str) -> Settings:
    return make_settings(tmp_path, database_url)


@pytest.fixture
def app(settings: Settings) -> Iterator:
    application = create_app(settings)
    yield application
    application.state.db.dispose()


@dataclass
class TeamClients:
    """A team with a coach logged in (cookie + CSRF) and an API token."""

    team_id: int
    coach_id: int
    email: str
    browser: TestClient
    csrf: str
    api: TestClient
    token: str

    def cookie_headers(self) -> dict[str, str]:
        return {"X-CSRF-Token": self.csrf}


def make_team(app, name: str) -> TeamClients:
    database: Database = app.state.db
    email = f"{name.lower().replace(' ', '')}@example.org"
    with database.write() as db:
        team = auth.get_or_create_team(db, name)
        coach = auth.create_coach(db, team=team, email=email, password=PASSWORD)
        _row, token = auth.create_api_token(
            db, app.state.settings, team_id=team.id, name="tool", coach_id=coach.id
        )
        team_id, coach_id = team.id, coach.id
    browser = TestClient(app, base_url="https://testserver")
    response = browser.post("/api/v1/auth/login", json={"email": email, "password": PASSWORD})
    assert response.status_code == 200, response.text
    api = TestClient(
        app, base_url="https://testserver", headers={"Authorization": f"Bearer {token}"}
    )
    return TeamClients(team_id, coach_id, email, browser, response.json()["csrf_token"], api, token)


@pytest.fixture
def team_a(app) -> TeamClients:
    return make_team(app, "Team A")


@pytest.fixture
def team_b(app) -> TeamClients:
    return make_team(app, "Team B")


def seed_session(client: TestClient, headers: dict[str, str] | None = None) -> dict[str, int]:
    """A machine, a plan, an athlete and a session through the API; their ids."""
    headers = headers or {}
    machine = client.post("/api/v1/machines", json={"name": "Z"}, headers=headers)
    assert machine.status_code == 201, machine.text
    plan = client.post(
        "/api/v1/plans",
        json={
            "name": "Block",
            "start_date": "2026-01-05",
            "end_date": "2026-03-29",
            "phases": [{"name": "Base", "start_date": "2026-01-05", "end_date": "2026-02-01"}],
        },
        headers=headers,
    )
    assert plan.status_code == 201, plan.text
    athlete = client.post(
        "/api/v1/athletes",
        json={
            "name": "Ann",
            "sex": "female",
            "plan_id": plan.json()["id"],
            "anthropometrics": {"measured_on": "2026-01-01", "body_mass_kg": 80},
        },
        headers=headers,
    )
    assert athlete.status_code == 201, athlete.text
    session = client.post(
        "/api/v1/sessions",
        json={
            "athlete_id": athlete.json()["id"],
            "machine_id": machine.json()["id"],
            "test_date": "2026-01-12",
        },
        headers=headers,
    )
    assert session.status_code == 201, session.text
    return {
        "machine_id": machine.json()["id"],
        "plan_id": plan.json()["id"],
        "athlete_id": athlete.json()["id"],
        "measure_id": athlete.json()["anthropometrics"][0]["id"],
        "session_id": session.json()["id"],
    }


def upload(
    client: TestClient,
    session_id: int,
    data: bytes,
    load_kg: float,
    name: str = "set.csv",
    headers=None,
):
    return client.post(
        f"/api/v1/sessions/{session_id}/recordings",
        files={"file": (name, data, "text/csv")},
        data={"load_kg": str(load_kg)},
        headers=headers or {},
    )
