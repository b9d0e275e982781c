"""Test sessions: one athlete's test day on one machine."""

from __future__ import annotations

from sqlalchemy.orm import Session

from app import queries
from app.models import TestSession
from app.schemas import SessionCreate, SessionUpdate
from app.services import fitting, summaries


def create_session(db: Session, team_id: int, data: SessionCreate) -> TestSession:
    athlete = queries.athlete(db, team_id, data.athlete_id)
    machine = queries.machine(db, team_id, data.machine_id)
    row = TestSession(
        team_id=team_id,
        athlete_id=athlete.id,
        machine_id=machine.id,
        test_date=data.test_date,
        start_knee_angle_deg=data.start_knee_angle_deg,
        notes=data.notes,
    )
    db.add(row)
    db.flush()
    summaries.refresh_athlete(db, athlete.id)
    return row


def update_session(db: Session, team_id: int, session_id: int, data: SessionUpdate) -> TestSession:
    """Change a session; a change that alters the fit's inputs re-fits it."""
    row = queries.session(db, team_id, session_id)
    changes = {k: v for k, v in data.model_dump(exclude_unset=True).items() if v is not None}
    if "machine_id" in changes:
        queries.machine(db, team_id, changes["machine_id"])
    refit = any(
        getattr(row, name) != value
        for name, value in changes.items()
        if name in ("machine_id", "test_date", "start_knee_angle_deg")
    )
    for name, value in changes.items():
        setattr(row, name, value)
    db.flush()
    if "test_date" in changes:
        summaries.refresh_athlete(db, row.athlete_id)
    if refit and row.rep_count:
        fitting.request_fit(db, row)
    return row


def delete_session(db: Session, team_id: int, session_id: int) -> None:
    row = queries.session(db, team_id, session_id)
    athlete_id = row.athlete_id
    db.delete(row)
    summaries.refresh_athlete(db, athlete_id)
