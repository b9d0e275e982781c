"""Deleted ids are never handed out again (issue 14, item 9), on SQLite and PostgreSQL.

SQLite gave a new row ``max(rowid) + 1``: team A's newest athlete, once deleted, left its id
to team B's next athlete, and a tool of team A that kept the id then read "not found in your
team" for a row that existed: worse, any id-based cache, log or export pointed at another
team's data. Before migration 0006 the SQLite cases here failed (the id came back); the
PostgreSQL ones are a guard (identities never reuse).
"""

from __future__ import annotations

import pathlib
import sqlite3

from fastapi.testclient import TestClient
from sqlalchemy import create_engine, text

from app.main import create_app
from app.migrate import downgrade, upgrade
from app.models import Base
from tests.app.conftest import database_url  # noqa: F401 - SQLite, and PostgreSQL when set
from tests.hardening.conftest import dump_database, make_settings, make_team, seed_team

ATHLETE = {"name": "Ann", "anthropometrics": {"measured_on": "2026-01-01", "body_mass_kg": 80}}


def test_a_deleted_rows_id_never_goes_to_another_teams_new_row(
    tmp_path: pathlib.Path,
    database_url: str,  # noqa: F811
) -> None:
    app = create_app(make_settings(tmp_path, database_url))
    try:
        a, b = make_team(app, "Team A"), make_team(app, "Team B")
        for path, body in (
            ("/api/v1/athletes", ATHLETE),
            ("/api/v1/machines", {"name": "Sled"}),
            ("/api/v1/plans", {"name": "P", "start_date": "2026-01-05", "end_date": "2026-02-01"}),
        ):
            kept = a.api.post(path, json=body).json()["id"]
            assert a.api.delete(f"{path}/{kept}").status_code == 204
            new = b.api.post(path, json=body).json()["id"]
            assert new > kept, f"{path}: team B's new row took team A's deleted id {kept}"
            assert a.api.get(f"{path}/{kept}").status_code == 404
        # the same for a token, whose id a tool also keeps (revoking keeps the row: delete it)
        tokens = "/api/v1/tokens"
        token_id = a.browser.post(tokens, json={"name": "t2"}, headers=a.cookie_headers()).json()
        token_id = token_id["id"]
        with app.state.db.write() as db:
            db.execute(text("DELETE FROM api_tokens WHERE id = :id"), {"id": token_id})
        new = b.browser.post(tokens, json={"name": "t"}, headers=b.cookie_headers()).json()
        assert new["id"] > token_id
    finally:
        app.state.db.dispose()


def test_every_sqlite_table_counts_its_ids_up(sqlite_url: str) -> None:
    """A new table that forgets ``AUTOINCREMENT`` (model and migration) fails here."""
    path = sqlite_url.removeprefix("sqlite:///")
    with sqlite3.connect(path) as conn:
        sql = dict(conn.execute("SELECT name, sql FROM sqlite_master WHERE type = 'table'"))
    for table in Base.metadata.tables:
        assert "PRIMARY KEY AUTOINCREMENT" in sql[table], table
    for table in Base.metadata.tables.values():
        assert table.dialect_options["sqlite"]["autoincrement"], table.name


def test_migrating_a_filled_sqlite_database_keeps_every_row(
    tmp_path: pathlib.Path, recordings
) -> None:
    """0006 rebuilds every table with foreign keys off, down and up again: no cascade may
    fire, no row be lost, the foreign keys are on again afterwards, and ids keep growing past
    the old largest."""
    url = f"sqlite:///{tmp_path / 'legpress.db'}"
    upgrade(url)
    app = create_app(make_settings(tmp_path, url))
    try:
        seeded = seed_team(app, "Team A", recordings)
        before = dump_database(app)
        app.state.db.dispose()
        downgrade(url, "0005")
        with sqlite3.connect(url.removeprefix("sqlite:///")) as conn:
            query = "SELECT sql FROM sqlite_master WHERE name = 'teams'"
            (teams,) = conn.execute(query).fetchone()
        assert "AUTOINCREMENT" not in teams
        upgrade(url)
        assert dump_database(app) == before
        engine = create_engine(url)
        with engine.connect() as conn:
            assert conn.execute(text("PRAGMA foreign_key_check")).all() == []
        engine.dispose()
        with app.state.db.read() as db:
            assert db.execute(text("PRAGMA foreign_keys")).scalar_one() == 1
        api: TestClient = seeded.team.api
        athlete = seeded.ids["athlete_id"]
        assert api.delete(f"/api/v1/athletes/{athlete}").status_code == 204
        assert api.post("/api/v1/athletes", json=ATHLETE).json()["id"] > athlete
    finally:
        app.state.db.dispose()
