"""The queries of the pages, every one scoped to the caller's team.

The service's queries (:mod:`app.queries`) as the pages use them; the team pages' read model
is :mod:`app.team.read_model`. Each takes an open SQLAlchemy session and a
``team_id`` and returns model rows or small dataclasses. An id of another
team is treated exactly like a missing id
(:class:`app.core.errors.NotFoundError`), so a page never shows whether
it exists.
"""

from __future__ import annotations

from sqlalchemy.orm import Session

from app import queries as service_queries
from app.models import (
    Anthropometrics,
    Athlete,
    Machine,
    TestSession,
    TrainingPlan,
)

# --- the service's queries, used as they are -----------------------------------------

athlete = service_queries.athlete
machine = service_queries.machine
plan = service_queries.plan


def athletes(db: Session, team_id: int) -> list[Athlete]:
    return list(db.scalars(service_queries.athletes(team_id)))


def machines(db: Session, team_id: int) -> list[Machine]:
    return list(db.scalars(service_queries.machines(team_id)))


def plans(db: Session, team_id: int) -> list[TrainingPlan]:
    return list(db.scalars(service_queries.plans(team_id)))


def latest_anthropometrics(a: Athlete) -> Anthropometrics | None:
    """The athlete's latest measures (those valid on a date: :func:`app.queries.anthropometrics_on`,
    the one rule the fit and the read model use)."""
    return a.anthropometrics[-1] if a.anthropometrics else None


# --- test sessions ------------------------------------------------------------


def sessions_of_athlete(db: Session, team_id: int, athlete_id: int) -> list[TestSession]:
    """An athlete's sessions, oldest first."""
    return service_queries.progress_sessions(db, team_id, athlete_id)


session = service_queries.session_with_reps
