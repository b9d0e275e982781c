"""The migrations build exactly the models' schema, and go down and up again cleanly."""

from __future__ import annotations

import json

import pytest
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlalchemy import create_engine, inspect, text
from sqlalchemy.exc import IntegrityError

from app.migrate import downgrade, upgrade
from app.models import Base


def _diff(url: str) -> list:
    engine = create_engine(url)
    try:
        with engine.connect() as conn:
            context = MigrationContext.configure(conn, opts={"compare_type": True})
            return compare_metadata(context, Base.metadata)
    finally:
        engine.dispose()


def _tables(url: str) -> set[str]:
    engine = create_engine(url)
    try:
        return set(inspect(engine).get_table_names())
    finally:
        engine.dispose()


def test_models_match_migrations_and_downgrade_is_clean(database_url: str) -> None:
    assert _diff(database_url) == []
    assert set(Base.metadata.tables) <= _tables(database_url)
    downgrade(database_url, "base")
    assert _tables(database_url) <= {"alembic_version"}
    upgrade(database_url)
    assert _diff(database_url) == []


NOW = "2026-01-01 00:00:00"
#: The rows a database at revision 0003 holds for one rep kept and one excluded.
ROWS_0003 = (
    "INSERT INTO teams (id, name, created_at) VALUES (1, 'T', :now)",
    "INSERT INTO athletes (id, team_id, name, notes, created_at, test_count) "
    "VALUES (1, 1, 'A', '', :now, 1)",
    "INSERT INTO machines (id, team_id, name, ramp_angle_deg, chair_mass_kg, notes, created_at) "
    "VALUES (1, 1, 'M', 30, 0, '', :now)",
    "INSERT INTO test_sessions (id, team_id, athlete_id, machine_id, test_date, "
    "start_knee_angle_deg, notes, created_at, rep_count) "
    "VALUES (1, 1, 1, 1, '2026-01-05', 70, '', :now, 1)",
    "INSERT INTO recordings (id, session_id, original_filename, sha256, content, size_bytes, "
    "format, load_kg, message, created_at, rep_count) "
    "VALUES (1, 1, 'set.csv', :sha, :blob, 4, 'phyphox-csv', 100, '', :now, 1)",
    'INSERT INTO reps (recording_id, "index", start_s, end_s, peak_velocity_m_s, '
    "time_to_peak_s, mean_velocity_m_s, mean_propulsive_velocity_m_s, duration_s, "
    "displacement_m, t_s, v_m_s, excluded) VALUES "
    "(1, 0, 1, 2, 1, 0.4, 0.5, 0.5, 1, 0.5, :blob, :blob, :false), "
    "(1, 1, 3, 4, 1, 0.4, 0.5, 0.5, 1, 0.5, :blob, :blob, :true)",
)


def test_reps_stored_before_0004_read_as_sound_reps_from_rest(database_url: str) -> None:
    """Existing reps: from rest, no flags, confidence 1; their exclusions were the coach's."""
    downgrade(database_url, "0003")
    engine = create_engine(database_url)
    values = {"now": NOW, "sha": "0" * 64, "blob": b"\0" * 8, "false": False, "true": True}
    try:
        with engine.begin() as conn:
            for statement in ROWS_0003:
                conn.execute(text(statement), values)
        upgrade(database_url)
        with engine.connect() as conn:
            query = "SELECT excluded, start_kind, flags, confidence, coach_decided FROM reps"
            rows = conn.execute(text(query + " ORDER BY id")).all()
            units = conn.execute(text("SELECT units FROM recordings")).scalar_one()
        # the unit's CHECK holds on the table the reps still point to
        with pytest.raises(IntegrityError), engine.begin() as conn:
            conn.execute(text("UPDATE recordings SET units = 'furlongs'"))
    finally:
        engine.dispose()
    assert [(bool(r[0]), r[1], r[3], bool(r[4])) for r in rows] == [
        (False, "rest", 1.0, False),
        (True, "rest", 1.0, True),
    ]
    assert [json.loads(r[2]) if isinstance(r[2], str) else r[2] for r in rows] == [[], []]
    assert units is None
