"""An athlete's progress over their test days, and the team overview.

Both read only precomputed summaries (the session's latest fit and rep means,
written by the fit task and by ingest), so they stay fast with a season of data.
Team tools poll these two, so rows go straight into plain dicts and the response
schema validates the whole tree once, in pydantic's core, instead of one Python
object per interval.
"""

from __future__ import annotations

from typing import Any

from sqlalchemy.orm import Session

from app import queries
from app.schemas import OverviewOut, PlanOut, ProgressOut


def athlete_progress(db: Session, team_id: int, athlete_id: int) -> ProgressOut:
    """R, M* (with intervals), e1RM and mean concentric velocity per load, per test day."""
    athlete = queries.athlete_header(db, team_id, athlete_id)
    by_session: dict[int, list[dict[str, Any]]] = {}
    for session_id, load, velocity, reps in queries.velocity_by_load(db, athlete.id):
        by_session.setdefault(session_id, []).append(
            {"load_kg": load, "mean_velocity_m_s": velocity, "reps": reps}
        )
    points = [
        {
            "session_id": row.id,
            "test_date": row.test_date,
            "fit_status": row.fit_status,
            "r": _interval(row.fit_r, row.fit_r_low, row.fit_r_high),
            "m_star_kg": _interval(
                row.fit_m_star_kg, row.fit_m_star_low_kg, row.fit_m_star_high_kg
            ),
            "e1rm_kg": row.e1rm_kg,
            "body_mass_kg": row.body_mass_kg,
            "mean_velocity_by_load": by_session.get(row.id, []),
        }
        for row in queries.progress_rows(db, athlete.id)
    ]
    plan = queries.plan(db, team_id, athlete.plan_id) if athlete.plan_id else None
    return ProgressOut.model_validate(
        {
            "athlete_id": athlete.id,
            "name": athlete.name,
            "plan": PlanOut.model_validate(plan) if plan is not None else None,
            "points": points,
        }
    )


def team_overview(db: Session, team_id: int) -> OverviewOut:
    """Every athlete with their latest fitted test and the change since the one before."""
    team_name = queries.team_name(db, team_id)
    athletes = []
    # Unpacked by position: 200 rows by column name cost more than the query.
    for (
        athlete_id,
        name,
        tests,
        current_body_mass,
        last_test_date,
        test_body_mass,
        r,
        r_low,
        r_high,
        m_star,
        m_star_low,
        m_star_high,
        e1rm,
        mean_peak_velocity,
        mean_time_to_peak,
        previous_test_date,
        previous_r,
        previous_m_star,
    ) in queries.overview_rows(db, team_id):
        body_mass = test_body_mass or current_body_mass
        athletes.append(
            {
                "athlete_id": athlete_id,
                "name": name,
                "tests": tests,
                "last_test_date": last_test_date,
                "body_mass_kg": body_mass,
                "r": {"value": r, "low": r_low, "high": r_high},
                "m_star_kg": {"value": m_star, "low": m_star_low, "high": m_star_high},
                "m_star_per_kg": m_star / body_mass if m_star and body_mass else None,
                "e1rm_kg": e1rm,
                "previous_test_date": previous_test_date,
                "r_change": _change(r, previous_r),
                "m_star_change_kg": _change(m_star, previous_m_star),
                "mean_peak_velocity_m_s": mean_peak_velocity,
                "mean_time_to_peak_s": mean_time_to_peak,
            }
        )
    return OverviewOut.model_validate(
        {"team_id": team_id, "team_name": team_name, "athletes": athletes}
    )


def _interval(value: float | None, low: float | None, high: float | None) -> dict[str, Any]:
    return {"value": value, "low": low, "high": high}


def _change(now: float | None, before: float | None) -> float | None:
    return None if now is None or before is None else now - before
