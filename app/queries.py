"""Every query of the service, in one place, each scoped to one team.

A row of another team is answered exactly like a row that does not exist
(:class:`NotFoundError`), so ids leak nothing across teams.
"""

from __future__ import annotations

import datetime as dt
from typing import Any, TypeVar

from sqlalchemy import Row, Select, bindparam, func, select
from sqlalchemy.orm import Session, aliased, selectinload, undefer

from app.core.errors import NotFoundError
from app.models import (
    Anthropometrics,
    Athlete,
    Base,
    FitJob,
    FitResult,
    Machine,
    Recording,
    Rep,
    Team,
    TestSession,
    TrainingPlan,
)

M = TypeVar("M", bound=Base)

MAX_PAGE = 500
MAX_DB_ID = 2**31 - 1  # PostgreSQL INTEGER


def _scoped_get(db: Session, model: type[M], team_id: int, row_id: int, label: str) -> M:
    row = db.get(model, row_id) if 1 <= row_id <= MAX_DB_ID else None
    if row is None or row.team_id != team_id:  # type: ignore[attr-defined]
        raise NotFoundError(f"no {label} {row_id} in your team")
    return row


def team(db: Session, team_id: int) -> Team:
    row = db.get(Team, team_id)
    if row is None:
        raise NotFoundError(f"no team {team_id}")
    return row


def athlete(db: Session, team_id: int, athlete_id: int) -> Athlete:
    return _scoped_get(db, Athlete, team_id, athlete_id, "athlete")


def machine(db: Session, team_id: int, machine_id: int) -> Machine:
    return _scoped_get(db, Machine, team_id, machine_id, "machine")


def plan(db: Session, team_id: int, plan_id: int) -> TrainingPlan:
    return _scoped_get(db, TrainingPlan, team_id, plan_id, "training plan")


def session(db: Session, team_id: int, session_id: int) -> TestSession:
    return _scoped_get(db, TestSession, team_id, session_id, "test session")


def recording(db: Session, team_id: int, recording_id: int) -> Recording:
    row = (
        None
        if not 1 <= recording_id <= MAX_DB_ID
        else db.scalar(
            select(Recording)
            .join(TestSession, TestSession.id == Recording.session_id)
            .where(Recording.id == recording_id, TestSession.team_id == team_id)
        )
    )
    if row is None:
        raise NotFoundError(f"no recording {recording_id} in your team")
    return row


def rep(db: Session, team_id: int, rep_id: int) -> Rep:
    row = (
        None
        if not 1 <= rep_id <= MAX_DB_ID
        else db.scalar(
            select(Rep)
            .join(Recording, Recording.id == Rep.recording_id)
            .join(TestSession, TestSession.id == Recording.session_id)
            .where(Rep.id == rep_id, TestSession.team_id == team_id)
        )
    )
    if row is None:
        raise NotFoundError(f"no rep {rep_id} in your team")
    return row


def page(db: Session, query: Select[Any], *, limit: int, offset: int) -> tuple[list[Any], int]:
    """One page of ``query`` and the total number of rows."""
    total = db.scalar(select(func.count()).select_from(query.order_by(None).subquery())) or 0
    rows = list(db.scalars(query.limit(min(limit, MAX_PAGE)).offset(offset)))
    return rows, total


def athletes(team_id: int) -> Select[tuple[Athlete]]:
    return select(Athlete).where(Athlete.team_id == team_id).order_by(Athlete.name, Athlete.id)


def machines(team_id: int) -> Select[tuple[Machine]]:
    return select(Machine).where(Machine.team_id == team_id).order_by(Machine.name, Machine.id)


def plans(team_id: int) -> Select[tuple[TrainingPlan]]:
    return (
        select(TrainingPlan)
        .where(TrainingPlan.team_id == team_id)
        .order_by(TrainingPlan.start_date.desc(), TrainingPlan.id)
    )


def sessions(team_id: int, athlete_id: int | None = None) -> Select[tuple[TestSession]]:
    query = select(TestSession).where(TestSession.team_id == team_id)
    if athlete_id is not None:
        query = query.where(TestSession.athlete_id == athlete_id)
    return query.order_by(TestSession.test_date.desc(), TestSession.id.desc())


def recordings_of_session(db: Session, session_id: int) -> list[Recording]:
    query = select(Recording).where(Recording.session_id == session_id).order_by(Recording.id)
    return list(db.scalars(query))


def recording_by_sha(db: Session, session_id: int, sha256: str) -> Recording | None:
    return db.scalar(
        select(Recording).where(Recording.session_id == session_id, Recording.sha256 == sha256)
    )


def reps_for_fit(db: Session, session_id: int) -> list[tuple[Rep, Recording]]:
    """The reps a fit uses (not excluded) with their recordings, traces loaded."""
    query = (
        select(Rep, Recording)
        .join(Recording, Recording.id == Rep.recording_id)
        .where(Recording.session_id == session_id, Rep.excluded.is_(False))
        .options(undefer(Rep.t_s), undefer(Rep.v_m_s))
        .order_by(Recording.id, Rep.index)
    )
    return [(r, rec) for r, rec in db.execute(query)]


def latest_job(db: Session, session_id: int) -> FitJob | None:
    return db.scalar(
        select(FitJob).where(FitJob.session_id == session_id).order_by(FitJob.id.desc()).limit(1)
    )


def result_of_job(db: Session, job_id: int) -> FitResult | None:
    return db.scalar(select(FitResult).where(FitResult.job_id == job_id))


def latest_result(db: Session, session_id: int) -> FitResult | None:
    return db.scalar(
        select(FitResult)
        .where(FitResult.session_id == session_id)
        .order_by(FitResult.job_id.desc())
        .limit(1)
    )


def latest_sensitivity(db: Session, session_ids: list[int]) -> dict[int, Any]:
    """The sensitivity band (engine ``FitResult.to_dict()["sensitivity"]``) of each session's
    latest fit; sessions whose latest fit has none are left out."""
    if not session_ids:
        return {}
    latest = (
        select(func.max(FitResult.job_id))
        .where(FitResult.session_id.in_(session_ids))
        .group_by(FitResult.session_id)
    )
    rows = db.execute(
        select(FitResult.session_id, FitResult.result["sensitivity"]).where(
            FitResult.job_id.in_(latest)
        )
    )
    return {session_id: band for session_id, band in rows if band}


def anthropometrics_on(athlete_row: Athlete, day: dt.date) -> Any:
    """The athlete's latest measures on or before ``day`` (else the earliest ones)."""
    rows = athlete_row.anthropometrics
    if not rows:
        return None
    before = [a for a in rows if a.measured_on <= day]
    return before[-1] if before else rows[0]


def progress_sessions(db: Session, team_id: int, athlete_id: int) -> list[TestSession]:
    """An athlete's sessions as rows, oldest first (for pages that need the whole row)."""
    query = (
        select(TestSession)
        .where(TestSession.team_id == team_id, TestSession.athlete_id == athlete_id)
        .order_by(TestSession.test_date, TestSession.id)
    )
    return list(db.scalars(query))


def session_with_reps(
    db: Session, team_id: int, session_id: int, *, with_series: bool = False
) -> TestSession:
    """A test session with its recordings and reps (and the velocity series if asked)."""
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
    row = db.scalar(query) if 1 <= session_id <= MAX_DB_ID else None
    if row is None:
        raise NotFoundError(f"no test session {session_id} in your team")
    return row


def sessions_with_recordings(db: Session, team_id: int | None = None) -> list[tuple[int, int]]:
    """(session id, team id) of every session holding a recording (of one team, or all)."""
    query = (
        select(TestSession.id, TestSession.team_id)
        .where(TestSession.id.in_(select(Recording.session_id)))
        .order_by(TestSession.id)
    )
    if team_id is not None:
        query = query.where(TestSession.team_id == team_id)
    return [(row.id, row.team_id) for row in db.execute(query)]


def stored_rep_count(db: Session, session_id: int) -> int:
    """Every rep stored for the session, excluded ones too."""
    query = (
        select(func.count(Rep.id))
        .join(Recording, Recording.id == Rep.recording_id)
        .where(Recording.session_id == session_id)
    )
    return int(db.scalar(query) or 0)


# The two reads team tools poll (progress, overview) run statements built once, at import,
# on the session's connection (Core rows, no ORM loading): building a select with aliases
# in Python costs more than SQLite takes to run it.

_ATHLETE_HEADER = select(Athlete.id, Athlete.name, Athlete.plan_id).where(
    Athlete.id == bindparam("athlete_id"), Athlete.team_id == bindparam("team_id")
)


def athlete_header(db: Session, team_id: int, athlete_id: int) -> Row[Any]:
    """An athlete's id, name and plan id (no ORM object, no anthropometrics)."""
    row = (
        db.connection()
        .execute(_ATHLETE_HEADER, {"athlete_id": athlete_id, "team_id": team_id})
        .first()
        if 1 <= athlete_id <= MAX_DB_ID
        else None
    )
    if row is None:
        raise NotFoundError(f"no athlete {athlete_id} in your team")
    return row


_TEAM_NAME = select(Team.name).where(Team.id == bindparam("team_id"))


def team_name(db: Session, team_id: int) -> str:
    name = db.connection().execute(_TEAM_NAME, {"team_id": team_id}).scalar()
    if name is None:
        raise NotFoundError(f"no team {team_id}")
    return name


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
    select(Recording.session_id, Recording.load_kg, Rep.mean_velocity_m_s)
    .join(Rep, Rep.recording_id == Recording.id)
    .join(TestSession, TestSession.id == Recording.session_id)
    .where(TestSession.athlete_id == bindparam("athlete_id"), Rep.excluded.is_(False))
    .order_by(Recording.session_id, Recording.id, Rep.index)
)


def included_velocities(db: Session, athlete_id: int) -> list[Row[Any]]:
    """(session id, load, mean concentric velocity) of each included rep of the athlete."""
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


def latest_verdicts(db: Session, session_ids: list[int]) -> dict[int, tuple[Any, Any]]:
    """(quality, message) of each session's latest stored fit (engine.day's verdict, as stored).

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
        ).where(FitResult.job_id.in_(latest))
    )
    return {session_id: (quality, message) for session_id, quality, message in rows}


def _overview_statement() -> Select[Any]:
    latest, previous = aliased(TestSession), aliased(TestSession)
    return (
        select(
            Athlete.id.label("athlete_id"),
            Athlete.name,
            Athlete.test_count,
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


def export_reps(db: Session, team_id: int, athlete_id: int | None = None) -> Any:
    query = (
        select(Athlete.name, TestSession, Recording, Rep)
        .join(TestSession, TestSession.athlete_id == Athlete.id)
        .join(Recording, Recording.session_id == TestSession.id)
        .join(Rep, Rep.recording_id == Recording.id)
        .where(TestSession.team_id == team_id)
        .order_by(Athlete.name, TestSession.test_date, Recording.id, Rep.index)
    )
    if athlete_id is not None:
        query = query.where(TestSession.athlete_id == athlete_id)
    return db.execute(query)


def export_fits(db: Session, team_id: int, athlete_id: int | None = None) -> Any:
    query = (
        select(Athlete.name, TestSession)
        .join(TestSession, TestSession.athlete_id == Athlete.id)
        .where(TestSession.team_id == team_id, TestSession.fit_status == "done")
        .order_by(Athlete.name, TestSession.test_date)
    )
    if athlete_id is not None:
        query = query.where(TestSession.athlete_id == athlete_id)
    return db.execute(query)
