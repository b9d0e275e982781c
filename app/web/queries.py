"""Read models of the pages, every query scoped to the caller's team.

The service's queries (:mod:`app.queries`) where they fit, plus the few the
pages alone need (a session with its reps' series, the team's two latest
fitted days per athlete). Each takes an open SQLAlchemy session and a
``team_id`` and returns model rows or small dataclasses. An id of another
team is treated exactly like a missing id
(:class:`app.services.errors.NotFoundError`), so a page never shows whether
it exists.
"""

from __future__ import annotations

import datetime as dt
from collections import defaultdict
from dataclasses import dataclass

from sqlalchemy import select
from sqlalchemy.orm import Session, selectinload, undefer

from app import queries as service_queries
from app.models import (
    Anthropometrics,
    Athlete,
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


# --- the service's queries, used as they are -----------------------------------------

athlete = service_queries.athlete
machine = service_queries.machine
plan = service_queries.plan
latest_job = service_queries.latest_job
latest_result = service_queries.latest_result


def athletes(db: Session, team_id: int) -> list[Athlete]:
    return list(db.scalars(service_queries.athletes(team_id)))


def machines(db: Session, team_id: int) -> list[Machine]:
    return list(db.scalars(service_queries.machines(team_id)))


def plans(db: Session, team_id: int) -> list[TrainingPlan]:
    return list(db.scalars(service_queries.plans(team_id)))


def latest_anthropometrics(a: Athlete, on: dt.date | None = None) -> Anthropometrics | None:
    """The athlete's measures valid on ``on`` (latest on or before it), or the latest of all."""
    rows = [m for m in a.anthropometrics if on is None or m.measured_on <= on]
    return rows[-1] if rows else None


# --- test sessions ------------------------------------------------------------


def sessions_of_athlete(db: Session, team_id: int, athlete_id: int) -> list[TestSession]:
    """An athlete's sessions, oldest first."""
    return service_queries.progress_sessions(db, team_id, athlete_id)


def session(db: Session, team_id: int, session_id: int, *, with_series: bool = False):
    """A test session with its recordings and reps (and the reps' velocity series if asked)."""
    recordings = selectinload(TestSession.recordings)
    rep_load = recordings.selectinload(Recording.reps)
    options = [rep_load]
    if with_series:
        options = [
            recordings.options(undefer(Recording.trace_t_s), undefer(Recording.trace_v_m_s)),
            rep_load.options(undefer(Rep.t_s), undefer(Rep.v_m_s)),
        ]
    query = (
        select(TestSession)
        .where(TestSession.id == session_id, TestSession.team_id == team_id)
        .options(*options)
    )
    in_range = 1 <= session_id < 2**31  # a larger id names no row (and overflows SQLite)
    return _one(db.scalar(query) if in_range else None, "test session")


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
