"""Read models of the pages, every query scoped to the caller's team.

Web-side queries written while the service layer was landing; each takes an
open SQLAlchemy session and a ``team_id`` and returns model rows or small
dataclasses. An id of another team is treated exactly like a missing id
(:class:`app.services.errors.NotFoundError`), so a page never shows whether it exists.
"""

from __future__ import annotations

import datetime as dt
from collections import defaultdict
from dataclasses import dataclass

from sqlalchemy import select
from sqlalchemy.orm import Session, selectinload, undefer

from app.models import (
    Anthropometrics,
    ApiToken,
    Athlete,
    FitJob,
    FitResult,
    Machine,
    Recording,
    Rep,
    TestSession,
    TrainingPlan,
)
from app.services.errors import NotFoundError


def _one(row, what: str):
    if row is None:
        raise NotFoundError(f"no such {what} in your team")
    return row


# --- simple lists -------------------------------------------------------------


def athletes(db: Session, team_id: int) -> list[Athlete]:
    return list(
        db.scalars(select(Athlete).where(Athlete.team_id == team_id).order_by(Athlete.name))
    )


def athlete(db: Session, team_id: int, athlete_id: int) -> Athlete:
    row = db.scalar(select(Athlete).where(Athlete.id == athlete_id, Athlete.team_id == team_id))
    return _one(row, "athlete")


def machines(db: Session, team_id: int) -> list[Machine]:
    return list(
        db.scalars(select(Machine).where(Machine.team_id == team_id).order_by(Machine.name))
    )


def machine(db: Session, team_id: int, machine_id: int) -> Machine:
    row = db.scalar(select(Machine).where(Machine.id == machine_id, Machine.team_id == team_id))
    return _one(row, "machine")


def plans(db: Session, team_id: int) -> list[TrainingPlan]:
    query = select(TrainingPlan).where(TrainingPlan.team_id == team_id)
    return list(db.scalars(query.order_by(TrainingPlan.start_date.desc())))


def plan(db: Session, team_id: int, plan_id: int) -> TrainingPlan:
    query = select(TrainingPlan).where(TrainingPlan.id == plan_id, TrainingPlan.team_id == team_id)
    return _one(db.scalar(query), "training plan")


def tokens(db: Session, team_id: int) -> list[ApiToken]:
    query = select(ApiToken).where(ApiToken.team_id == team_id)
    return list(db.scalars(query.order_by(ApiToken.created_at.desc())))


def latest_anthropometrics(a: Athlete, on: dt.date | None = None) -> Anthropometrics | None:
    """The athlete's measures valid on ``on`` (latest on or before it), or the latest of all."""
    rows = [m for m in a.anthropometrics if on is None or m.measured_on <= on]
    return rows[-1] if rows else None


# --- test sessions ------------------------------------------------------------


def sessions_of_athlete(db: Session, team_id: int, athlete_id: int) -> list[TestSession]:
    query = (
        select(TestSession)
        .where(TestSession.team_id == team_id, TestSession.athlete_id == athlete_id)
        .order_by(TestSession.test_date, TestSession.id)
    )
    return list(db.scalars(query))


def session(db: Session, team_id: int, session_id: int, *, with_series: bool = False):
    """A test session with its recordings and reps (and the reps' velocity series if asked)."""
    rep_load = selectinload(TestSession.recordings).selectinload(Recording.reps)
    if with_series:
        rep_load = rep_load.options(undefer(Rep.t_s), undefer(Rep.v_m_s))
    query = (
        select(TestSession)
        .where(TestSession.id == session_id, TestSession.team_id == team_id)
        .options(rep_load)
    )
    return _one(db.scalar(query), "test session")


def latest_job(db: Session, session_id: int) -> FitJob | None:
    query = select(FitJob).where(FitJob.session_id == session_id).order_by(FitJob.id.desc())
    return db.scalars(query.limit(1)).first()


def latest_result(db: Session, session_id: int) -> FitResult | None:
    query = (
        select(FitResult).where(FitResult.session_id == session_id).order_by(FitResult.id.desc())
    )
    return db.scalars(query.limit(1)).first()


def recording_bytes(db: Session, team_id: int, recording_id: int) -> Recording:
    query = (
        select(Recording)
        .join(TestSession, TestSession.id == Recording.session_id)
        .where(Recording.id == recording_id, TestSession.team_id == team_id)
        .options(undefer(Recording.content))
    )
    return _one(db.scalar(query), "recording")


# --- the team -----------------------------------------------------------------


@dataclass(frozen=True)
class AthleteSummary:
    """An athlete with their latest fitted test day and the one before it."""

    athlete: Athlete
    latest: TestSession | None
    previous: TestSession | None
    last_test_date: dt.date | None
    body_mass_kg: float | None


def team_summaries(db: Session, team_id: int) -> list[AthleteSummary]:
    """Every athlete of the team with their two latest fitted sessions (two queries in all)."""
    people = athletes(db, team_id)
    query = (
        select(TestSession)
        .where(TestSession.team_id == team_id)
        .order_by(TestSession.athlete_id, TestSession.test_date, TestSession.id)
    )
    by_athlete: dict[int, list[TestSession]] = defaultdict(list)
    for s in db.scalars(query):
        by_athlete[s.athlete_id].append(s)
    out = []
    for a in people:
        all_days = by_athlete.get(a.id, [])
        fitted = [s for s in all_days if s.fit_r is not None and s.fit_m_star_kg is not None]
        latest = fitted[-1] if fitted else None
        previous = fitted[-2] if len(fitted) > 1 else None
        measures = latest_anthropometrics(a)
        mass = latest.body_mass_kg if latest and latest.body_mass_kg else None
        if mass is None and measures is not None:
            mass = measures.body_mass_kg
        out.append(
            AthleteSummary(
                athlete=a,
                latest=latest,
                previous=previous,
                last_test_date=all_days[-1].test_date if all_days else None,
                body_mass_kg=mass,
            )
        )
    return out
