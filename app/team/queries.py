"""The read model's queries: progress rows, velocities, body masses, verdicts, the overview."""

from __future__ import annotations

from typing import Any

from sqlalchemy import Row, Select, String, bindparam, func, select, type_coerce
from sqlalchemy.orm import Session, aliased

from app.models import (
    Anthropometrics,
    Athlete,
    FitResult,
    Recording,
    Rep,
    TestSession,
)

_PROGRESS_ROWS = (
    select(
        TestSession.id,
        TestSession.test_date,
        TestSession.fit_status,
        TestSession.fit_r,
        TestSession.fit_r_low,
        TestSession.fit_r_high,
        TestSession.fit_m_star_kg,
        TestSession.fit_m_star_low_kg,
        TestSession.fit_m_star_high_kg,
        TestSession.e1rm_kg,
        TestSession.body_mass_kg,
        TestSession.fitted_at,
        TestSession.mean_peak_velocity_m_s,
        TestSession.mean_time_to_peak_s,
    )
    # By athlete only, so SQLite walks the (athlete_id, test_date) index; the caller has
    # checked the athlete is in the team (athlete_header).
    .where(TestSession.athlete_id == bindparam("athlete_id"))
    .order_by(TestSession.test_date, TestSession.id)
)


def progress_rows(db: Session, athlete_id: int) -> list[Row[Any]]:
    """An athlete's sessions, oldest first: the summary columns only."""
    return db.connection().execute(_PROGRESS_ROWS, {"athlete_id": athlete_id}).all()


_INCLUDED_VELOCITIES = (
    select(
        Recording.session_id,
        Recording.load_kg,
        Rep.mean_velocity_m_s,
        Rep.peak_velocity_m_s,
        Rep.time_to_peak_s,
    )
    .join(Rep, Rep.recording_id == Recording.id)
    .join(TestSession, TestSession.id == Recording.session_id)
    .where(TestSession.athlete_id == bindparam("athlete_id"), Rep.excluded.is_(False))
    .order_by(Recording.session_id, Recording.id, Rep.index)
)


def included_velocities(db: Session, athlete_id: int) -> list[Row[Any]]:
    """(session id, load, mean concentric velocity, peak velocity, time to peak) of each
    included rep of the athlete."""
    return db.connection().execute(_INCLUDED_VELOCITIES, {"athlete_id": athlete_id}).all()


_BODY_MASSES = (
    select(Anthropometrics.athlete_id, Anthropometrics.measured_on, Anthropometrics.body_mass_kg)
    .join(Athlete, Athlete.id == Anthropometrics.athlete_id)
    .where(Athlete.team_id == bindparam("team_id"))
    .order_by(Anthropometrics.athlete_id, Anthropometrics.measured_on)
)
_ATHLETE_BODY_MASSES = _BODY_MASSES.where(Athlete.id == bindparam("athlete_id"))


def body_masses(db: Session, team_id: int, athlete_id: int | None = None) -> list[Row[Any]]:
    """(athlete id, measured on, body mass) of every measure of the team (or of one of its
    athletes), oldest first."""
    if athlete_id is None:
        return db.connection().execute(_BODY_MASSES, {"team_id": team_id}).all()
    params = {"team_id": team_id, "athlete_id": athlete_id}
    return db.connection().execute(_ATHLETE_BODY_MASSES, params).all()


_AT_START = "one_rm_at_start_angle_kg"


def latest_verdicts(db: Session, session_ids: list[int]) -> dict[int, tuple[Any, ...]]:
    """(quality, message, 1RM at the start angle, its 95 % low, its high) of each session's
    latest stored fit (engine.day's verdict and strength at the fit's start angle, as stored;
    None where the stored form has none).

    The database parses each result's whole JSON (its curves too) to read them.
    """
    if not session_ids:
        return {}
    latest = (
        select(func.max(FitResult.job_id))
        .where(FitResult.session_id.in_(session_ids))
        .group_by(FitResult.session_id)
    )
    rows = db.execute(
        select(
            FitResult.session_id,
            FitResult.result["quality"].as_string(),
            FitResult.result["message"].as_string(),
            FitResult.result[(_AT_START, "estimate")].as_float(),
            FitResult.result[(_AT_START, "ci95", 0)].as_float(),
            FitResult.result[(_AT_START, "ci95", 1)].as_float(),
        ).where(FitResult.job_id.in_(latest))
    )
    return {session_id: tuple(rest) for session_id, *rest in rows}


def _overview_statement() -> Select[Any]:
    latest, previous = aliased(TestSession), aliased(TestSession)
    return (
        select(
            Athlete.id.label("athlete_id"),
            Athlete.name,
            Athlete.test_count,
            Athlete.plan_id,
            latest.id.label("session_id"),
            latest.fitted_at.label("fitted_at"),
            latest.fit_status.label("fit_status"),
            latest.machine_id.label("machine_id"),
            latest.start_knee_angle_deg.label("start_knee_angle_deg"),
            latest.test_date.label("last_test_date"),
            latest.body_mass_kg.label("body_mass_kg"),
            latest.fit_r.label("r"),
            latest.fit_r_low.label("r_low"),
            latest.fit_r_high.label("r_high"),
            latest.fit_m_star_kg.label("m_star_kg"),
            latest.fit_m_star_low_kg.label("m_star_low_kg"),
            latest.fit_m_star_high_kg.label("m_star_high_kg"),
            latest.e1rm_kg.label("e1rm_kg"),
            latest.mean_peak_velocity_m_s.label("mean_peak_velocity_m_s"),
            latest.mean_time_to_peak_s.label("mean_time_to_peak_s"),
            previous.id.label("previous_session_id"),
            previous.fitted_at.label("previous_fitted_at"),
            previous.test_date.label("previous_test_date"),
            previous.fit_r.label("previous_r"),
            previous.fit_r_low.label("previous_r_low"),
            previous.fit_r_high.label("previous_r_high"),
            previous.fit_m_star_kg.label("previous_m_star_kg"),
            previous.fit_m_star_low_kg.label("previous_m_star_low_kg"),
            previous.fit_m_star_high_kg.label("previous_m_star_high_kg"),
        )
        .outerjoin(latest, latest.id == Athlete.latest_session_id)
        .outerjoin(previous, previous.id == Athlete.previous_session_id)
        .where(Athlete.team_id == bindparam("team_id"))
        .order_by(Athlete.name, Athlete.id)
    )


_OVERVIEW = _overview_statement()


def overview_rows(db: Session, team_id: int) -> list[Row[Any]]:
    """Each athlete with their latest and previous fitted sessions' summaries (one query)."""
    return db.connection().execute(_OVERVIEW, {"team_id": team_id}).all()


# read_model._seasons reads the first eight columns by position
_SEASON = (
    select(
        TestSession.athlete_id,
        TestSession.id.label("session_id"),
        TestSession.test_date,
        # as stored: only a key of the verdicts' cache here, and parsing each row's timestamp
        # into an aware datetime cost more than the rest of the team's overview
        type_coerce(TestSession.fitted_at, String).label("fitted_at"),
        TestSession.fit_r.label("r"),
        TestSession.fit_r_low.label("r_low"),
        TestSession.fit_r_high.label("r_high"),
        TestSession.fit_m_star_kg.label("m_star_kg"),
        TestSession.fit_m_star_low_kg.label("m_star_low_kg"),
        TestSession.fit_m_star_high_kg.label("m_star_high_kg"),
    )
    # by the team's (team_id, test_date) index: only the seasons' days are read
    .where(
        TestSession.team_id == bindparam("team_id"),
        TestSession.test_date >= bindparam("since"),
        TestSession.fit_r.is_not(None),
        TestSession.fit_m_star_kg.is_not(None),
    )
    .order_by(TestSession.athlete_id, TestSession.test_date, TestSession.id)
)


def fitted_days(db: Session, team_id: int, since: Any) -> list[Row[Any]]:
    """Every fitted test day of the team on or after ``since``, per athlete oldest first:
    the summary columns only (the team home's seasons)."""
    return db.connection().execute(_SEASON, {"team_id": team_id, "since": since}).all()
