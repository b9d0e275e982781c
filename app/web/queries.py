"""Read models of the pages, every query scoped to the caller's team.

The service's queries (:mod:`app.queries`), composed into what the pages show
(the team's two latest fitted days per athlete). Each takes an open SQLAlchemy session and a
``team_id`` and returns model rows or small dataclasses. An id of another
team is treated exactly like a missing id
(:class:`app.services.errors.NotFoundError`), so a page never shows whether
it exists.
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass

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


# --- the team -----------------------------------------------------------------


@dataclass(frozen=True)
class AthleteSummary:
    """An athlete with their latest fitted test day and the one before it (app.web.views' team
    helpers; the team pages render :mod:`app.team.read_model`)."""

    athlete: Athlete
    latest: TestSession | None
    previous: TestSession | None
    last_test_date: dt.date | None
    body_mass_kg: float | None


def team_summaries(db: Session, team_id: int) -> list[AthleteSummary]:
    """Every athlete of the team with their two latest fitted sessions (three queries in all,
    whatever the length of the season: the athletes keep those sessions' ids)."""
    people = athletes(db, team_id)
    sessions = service_queries.summary_sessions(db, team_id, people)
    last_days = service_queries.last_test_dates(db, team_id)
    out = []
    for a in people:
        latest = sessions.get(a.latest_session_id) if a.latest_session_id else None
        previous = sessions.get(a.previous_session_id) if a.previous_session_id else None
        measures = latest_anthropometrics(a)
        mass = latest.body_mass_kg if latest and latest.body_mass_kg else None
        if mass is None and measures is not None:
            mass = measures.body_mass_kg
        out.append(
            AthleteSummary(
                athlete=a,
                latest=latest,
                previous=previous,
                last_test_date=last_days.get(a.id),
                body_mass_kg=mass,
            )
        )
    return out
