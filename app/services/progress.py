"""An athlete's progress over their test days, and the team overview.

Both read only precomputed summaries (the session's latest fit and rep means,
written by the fit task and by ingest), so they stay fast with a season of data.
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass, field

from sqlalchemy.orm import Session

from app import queries
from app.models import Athlete, TrainingPlan


@dataclass(frozen=True)
class Estimate:
    value: float | None
    low: float | None
    high: float | None


@dataclass(frozen=True)
class LoadVelocity:
    load_kg: float
    mean_velocity_m_s: float
    reps: int


@dataclass(frozen=True)
class ProgressPoint:
    session_id: int
    test_date: dt.date
    fit_status: str | None
    r: Estimate
    m_star_kg: Estimate
    e1rm_kg: float | None
    body_mass_kg: float | None
    mean_velocity_by_load: list[LoadVelocity] = field(default_factory=list)


@dataclass(frozen=True)
class Progress:
    athlete: Athlete
    plan: TrainingPlan | None
    points: list[ProgressPoint]


def athlete_progress(db: Session, team_id: int, athlete_id: int) -> Progress:
    """R, M* (with intervals), e1RM and mean concentric velocity per load, per test day."""
    athlete = queries.athlete(db, team_id, athlete_id)
    by_session: dict[int, list[LoadVelocity]] = {}
    for session_id, load, velocity, n in queries.velocity_by_load(db, athlete.id):
        by_session.setdefault(session_id, []).append(LoadVelocity(load, velocity, n))
    points = [
        ProgressPoint(
            session_id=row.id,
            test_date=row.test_date,
            fit_status=row.fit_status,
            r=Estimate(row.fit_r, row.fit_r_low, row.fit_r_high),
            m_star_kg=Estimate(row.fit_m_star_kg, row.fit_m_star_low_kg, row.fit_m_star_high_kg),
            e1rm_kg=row.e1rm_kg,
            body_mass_kg=row.body_mass_kg,
            mean_velocity_by_load=by_session.get(row.id, []),
        )
        for row in queries.progress_rows(db, athlete.id)
    ]
    plan = queries.plan(db, team_id, athlete.plan_id) if athlete.plan_id else None
    return Progress(athlete=athlete, plan=plan, points=points)


@dataclass(frozen=True)
class AthleteOverview:
    athlete_id: int
    name: str
    tests: int
    last_test_date: dt.date | None
    body_mass_kg: float | None
    r: Estimate
    m_star_kg: Estimate
    m_star_per_kg: float | None
    e1rm_kg: float | None
    previous_test_date: dt.date | None
    r_change: float | None
    m_star_change_kg: float | None
    mean_peak_velocity_m_s: float | None
    mean_time_to_peak_s: float | None


@dataclass(frozen=True)
class TeamOverview:
    team_id: int
    team_name: str
    athletes: list[AthleteOverview]


def team_overview(db: Session, team_id: int) -> TeamOverview:
    """Every athlete with their latest fitted test and the change since the one before."""
    team = queries.team(db, team_id)
    entries = []
    for row in queries.overview_rows(db, team_id):
        body_mass = row.body_mass_kg or row.current_body_mass_kg
        entries.append(
            AthleteOverview(
                athlete_id=row.athlete_id,
                name=row.name,
                tests=row.test_count,
                last_test_date=row.last_test_date,
                body_mass_kg=body_mass,
                r=Estimate(row.r, row.r_low, row.r_high),
                m_star_kg=Estimate(row.m_star_kg, row.m_star_low_kg, row.m_star_high_kg),
                m_star_per_kg=row.m_star_kg / body_mass if row.m_star_kg and body_mass else None,
                e1rm_kg=row.e1rm_kg,
                previous_test_date=row.previous_test_date,
                r_change=_change(row.r, row.previous_r),
                m_star_change_kg=_change(row.m_star_kg, row.previous_m_star_kg),
                mean_peak_velocity_m_s=row.mean_peak_velocity_m_s,
                mean_time_to_peak_s=row.mean_time_to_peak_s,
            )
        )
    return TeamOverview(team_id=team.id, team_name=team.name, athletes=entries)


def _change(now: float | None, before: float | None) -> float | None:
    return None if now is None or before is None else now - before
