"""An athlete's progress over their test days, and the team overview.

Both read only precomputed summaries (the session's latest fit and rep means,
written by the fit task and by ingest), so they stay fast with a season of data.
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass, field

from sqlalchemy.orm import Session

from app import queries
from app.models import Athlete, TestSession, TrainingPlan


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


def r_of(row: TestSession) -> Estimate:
    return Estimate(row.fit_r, row.fit_r_low, row.fit_r_high)


def m_star_of(row: TestSession) -> Estimate:
    return Estimate(row.fit_m_star_kg, row.fit_m_star_low_kg, row.fit_m_star_high_kg)


def athlete_progress(db: Session, team_id: int, athlete_id: int) -> Progress:
    """R, M* (with intervals), e1RM and mean concentric velocity per load, per test day."""
    athlete = queries.athlete(db, team_id, athlete_id)
    rows = queries.progress_sessions(db, team_id, athlete.id)
    by_session: dict[int, list[LoadVelocity]] = {}
    for session_id, load, velocity, n in queries.velocity_by_load(db, [r.id for r in rows]):
        by_session.setdefault(session_id, []).append(LoadVelocity(load, velocity, n))
    points = [
        ProgressPoint(
            session_id=row.id,
            test_date=row.test_date,
            fit_status=row.fit_status,
            r=r_of(row),
            m_star_kg=m_star_of(row),
            e1rm_kg=row.e1rm_kg,
            body_mass_kg=row.body_mass_kg,
            mean_velocity_by_load=by_session.get(row.id, []),
        )
        for row in rows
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
    for athlete, latest_two, tests in queries.overview_rows(db, team_id):
        last = latest_two[0] if latest_two else None
        previous = latest_two[1] if len(latest_two) > 1 else None
        body_mass = (last.body_mass_kg if last else None) or _current_body_mass(athlete)
        entries.append(
            AthleteOverview(
                athlete_id=athlete.id,
                name=athlete.name,
                tests=tests,
                last_test_date=last.test_date if last else None,
                body_mass_kg=body_mass,
                r=r_of(last) if last else Estimate(None, None, None),
                m_star_kg=m_star_of(last) if last else Estimate(None, None, None),
                m_star_per_kg=(
                    last.fit_m_star_kg / body_mass
                    if last and last.fit_m_star_kg is not None and body_mass
                    else None
                ),
                e1rm_kg=last.e1rm_kg if last else None,
                previous_test_date=previous.test_date if previous else None,
                r_change=_change(
                    last.fit_r if last else None, previous.fit_r if previous else None
                ),
                m_star_change_kg=_change(
                    last.fit_m_star_kg if last else None,
                    previous.fit_m_star_kg if previous else None,
                ),
                mean_peak_velocity_m_s=last.mean_peak_velocity_m_s if last else None,
                mean_time_to_peak_s=last.mean_time_to_peak_s if last else None,
            )
        )
    return TeamOverview(team_id=team.id, team_name=team.name, athletes=entries)


def _change(now: float | None, before: float | None) -> float | None:
    return None if now is None or before is None else now - before


def _current_body_mass(athlete: Athlete) -> float | None:
    return athlete.anthropometrics[-1].body_mass_kg if athlete.anthropometrics else None
