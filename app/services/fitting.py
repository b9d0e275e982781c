"""Fitting a test session: requesting a fit, running it (in the worker), reading its state.

The ``fit_jobs`` row is the truth about a fit. :func:`run_fit_job` is
idempotent: it claims the job with a conditional update, computes without
holding a write lock, and stores the result in one transaction only if its claim
still holds, so a job run twice (a re-enqueue, a duplicate delivery) leaves one
result. A worker killed mid-fit leaves a stale heartbeat; :func:`reap_stale_jobs`
hands such jobs back to the queue.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import logging
import math
import threading
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from sqlalchemy import delete, or_, select, update
from sqlalchemy.orm import Session

from app import queries
from app.config import Settings
from app.db import PENDING_FIT_JOBS, Database
from app.models import FitJob, FitResult, Recording, Rep, TestSession, utcnow
from app.services import summaries, verdict
from engine.errors import LegpressError

log = logging.getLogger(__name__)


# --- requesting ------------------------------------------------------------------------------


def request_fit(db: Session, session_row: TestSession) -> FitJob:
    """Ask for a fit of the session (enqueued once the caller's transaction commits).

    A fit that is still waiting in the queue reads its inputs when it starts, so a
    burst of uploads to one session shares that one job.
    """
    job = queries.latest_job(db, session_row.id)
    if job is None or job.status != "queued" or job.attempts > 0:
        job = FitJob(session_id=session_row.id, status="queued")
        db.add(job)
        db.flush()
    session_row.fit_status = "queued"
    db.info.setdefault(PENDING_FIT_JOBS, []).append(job.id)
    return job


# The session's copy of its latest fit, cleared when no rep is left to fit.
FIT_SUMMARY_COLUMNS = (
    "fit_status",
    "fit_r",
    "fit_r_low",
    "fit_r_high",
    "fit_m_star_kg",
    "fit_m_star_low_kg",
    "fit_m_star_high_kg",
    "e1rm_kg",
    "body_mass_kg",
    "fitted_at",
)


def fit_or_clear(db: Session, session_row: TestSession) -> FitJob | None:
    """After the session's reps changed: fit what is left, or show no estimate if nothing is.

    An estimate of reps that were deleted or excluded would be a wrong answer on every
    page and in the API; the results already computed stay stored, as history.
    """
    if session_row.rep_count:
        return request_fit(db, session_row)
    # A waiting job has nothing left to fit; its queued task finds no job and skips.
    db.execute(delete(FitJob).where(FitJob.session_id == session_row.id, FitJob.status == "queued"))
    for name in FIT_SUMMARY_COLUMNS:
        setattr(session_row, name, None)
    db.flush()
    summaries.refresh_athlete(db, session_row.athlete_id)
    return None


def refit(db: Session, team_id: int, session_id: int) -> FitJob:
    """Re-fit a session (e.g. after correcting body mass)."""
    from app.services.errors import ConflictError

    row = queries.session(db, team_id, session_id)
    if row.rep_count == 0:
        raise ConflictError("this session has no reps to fit yet: upload a recording first")
    return request_fit(db, row)


@dataclass(frozen=True)
class FitState:
    session: TestSession
    job: FitJob | None
    result: FitResult | None


def fit_state(db: Session, team_id: int, session_id: int) -> FitState:
    """The session's latest fit job and the latest result it has (none once no rep is left)."""
    row = queries.session(db, team_id, session_id)
    if row.fit_status is None:  # never fitted, or cleared by fit_or_clear
        return FitState(session=row, job=None, result=None)
    job = queries.latest_job(db, row.id)
    result = queries.latest_result(db, row.id)
    return FitState(session=row, job=job, result=result)


# --- running (in the worker) -----------------------------------------------------------------


@dataclass(frozen=True)
class FitInputs:
    lifts: list[Any]
    body_mass_kg: float
    limb_length_m: float
    moment_arm_ratio: float
    machine: Any
    record: dict[str, Any]
    loads_kg: list[float]
    mean_velocities_m_s: list[float]
    #: Each lift's quality flags (a coach may include a flagged rep).
    flags: list[list[str]]


def run_fit_job(database: Database, settings: Settings, job_id: int) -> str:
    """Run fit job ``job_id`` to its end; return what happened (for logs and tests).

    Safe to call any number of times, from any number of workers.
    """
    token = uuid.uuid4().hex
    if not _claim(database, settings, job_id, token):
        return "skipped"
    try:
        with database.read() as db:
            inputs = _gather_inputs(db, job_id)
        with _heartbeat(database, settings, job_id, token):
            outcome = _compute(inputs)
    except LegpressError as exc:
        _finish_failed(database, job_id, token, str(exc))
        return "failed"
    except Exception as exc:
        log.exception("fit job %s crashed", job_id)
        _release(database, settings, job_id, token, f"{type(exc).__name__}: {exc}")
        raise
    return "done" if _store(database, job_id, token, inputs, outcome) else "lost-claim"


def _claim(database: Database, settings: Settings, job_id: int, token: str) -> bool:
    now = utcnow()
    stale = now - dt.timedelta(seconds=settings.job_stale_after_s)
    with database.write() as db:
        job = db.get(FitJob, job_id)
        if job is None or job.status in ("done", "failed"):
            return False
        if job.attempts >= settings.job_max_attempts:
            job.status, job.finished_at = "failed", now
            job.error = (
                f"the fit stopped {job.attempts} times before finishing (the worker died or the "
                "database was unreachable); press re-fit to try again"
            )
            _set_session_status(db, job, "failed")
            return False
        claimed = db.execute(
            update(FitJob)
            .where(
                FitJob.id == job_id,
                or_(
                    FitJob.status == "queued",
                    (FitJob.status == "running") & (FitJob.heartbeat_at < stale),
                ),
            )
            .values(
                status="running",
                attempts=FitJob.attempts + 1,
                claim_token=token,
                started_at=now,
                heartbeat_at=now,
            )
            .execution_options(synchronize_session=False)
        ).rowcount
        if claimed != 1:
            return False
        db.refresh(job)
        _set_session_status(db, job, "running")
        return True


def _set_session_status(db: Session, job: FitJob, status: str) -> None:
    """Show the status on the session when ``job`` is the session's latest job."""
    latest = queries.latest_job(db, job.session_id)
    if latest is not None and latest.id == job.id:
        db.execute(
            update(TestSession)
            # A session left without reps shows no fit at all (fit_or_clear).
            .where(TestSession.id == job.session_id, TestSession.rep_count > 0)
            .values(fit_status=status)
        )


@contextlib.contextmanager
def _heartbeat(database: Database, settings: Settings, job_id: int, token: str) -> Iterator[None]:
    stop = threading.Event()

    def beat() -> None:
        while not stop.wait(settings.job_heartbeat_s):
            try:
                with database.write() as db:
                    db.execute(
                        update(FitJob)
                        .where(FitJob.id == job_id, FitJob.claim_token == token)
                        .values(heartbeat_at=utcnow())
                    )
            except Exception:  # a missed beat is fine; the next one may pass
                log.warning("heartbeat of fit job %s failed", job_id, exc_info=True)

    thread = threading.Thread(target=beat, name=f"heartbeat-{job_id}", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join(timeout=5)


def _gather_inputs(db: Session, job_id: int) -> FitInputs:
    from engine.fit import MeasuredLift
    from engine.params import Machine as EngineMachine

    job = db.get(FitJob, job_id)
    assert job is not None
    session_row = db.get(TestSession, job.session_id)
    assert session_row is not None
    athlete = session_row.athlete
    measures = queries.anthropometrics_on(athlete, session_row.test_date)
    if measures is None:
        raise _fit_error("the athlete has no body measures: add body mass, then re-fit")
    machine = session_row.machine
    reps = queries.reps_for_fit(db, session_row.id)
    if not reps:
        raise _fit_error("no reps to fit: upload a recording, or include an excluded rep")
    lifts = [
        MeasuredLift(
            load_kg=rec.load_kg,
            knee_angle_deg=session_row.start_knee_angle_deg,
            t_s=np.asarray(rep.t_s),
            v_m_s=np.asarray(rep.v_m_s),
        )
        for rep, rec in reps
    ]
    record = {
        "session_id": session_row.id,
        "test_date": session_row.test_date.isoformat(),
        "anthropometrics": {
            "measured_on": measures.measured_on.isoformat(),
            "body_mass_kg": measures.body_mass_kg,
            "limb_length_m": measures.limb_length_m,
            "moment_arm_ratio": measures.moment_arm_ratio,
        },
        "machine": {
            "id": machine.id,
            "name": machine.name,
            "ramp_angle_deg": machine.ramp_angle_deg,
            "chair_mass_kg": machine.chair_mass_kg,
            "friction_n": machine.friction_n,
        },
        "start_knee_angle_deg": session_row.start_knee_angle_deg,
        "lifts": [
            {
                "recording_id": rec.id,
                "rep_id": rep.id,
                "rep_index": rep.index,
                "load_kg": rec.load_kg,
                "flags": list(rep.flags or ()),
            }
            for rep, rec in reps
        ],
    }
    return FitInputs(
        lifts=lifts,
        body_mass_kg=measures.body_mass_kg,
        limb_length_m=measures.limb_length_m,
        moment_arm_ratio=measures.moment_arm_ratio,
        machine=EngineMachine(
            ramp_angle_rad=math.radians(machine.ramp_angle_deg),
            chair_mass_kg=machine.chair_mass_kg,
            friction_n=machine.friction_n,
        ),
        record=record,
        loads_kg=[rec.load_kg for _rep, rec in reps],
        mean_velocities_m_s=[rep.mean_velocity_m_s for rep, _rec in reps],
        flags=[list(rep.flags or ()) for rep, _rec in reps],
    )


def _fit_error(message: str) -> LegpressError:
    from engine.errors import FitError

    return FitError(message)


@dataclass(frozen=True)
class FitOutcome:
    result: dict[str, Any]
    model_version: str
    summary: dict[str, float | None]
    e1rm_kg: float | None
    profile: dict[str, Any] | None


def _compute(inputs: FitInputs) -> FitOutcome:
    from engine.fit import fit_lifts

    result = fit_lifts(
        inputs.lifts,
        body_mass_kg=inputs.body_mass_kg,
        limb_length_m=inputs.limb_length_m,
        moment_arm_ratio=inputs.moment_arm_ratio,
        machine=inputs.machine,
    )
    profile = _profile(inputs)
    as_dict = _jsonable(result.to_dict())
    # The verdict every reader shows (never "good" with a flagged rep); the engine's is kept.
    as_dict["engine_verdict"] = {"quality": as_dict["quality"], "message": as_dict["message"]}
    as_dict["quality"], as_dict["message"] = verdict.judge(result, inputs.flags)
    _name_reps_of_angles(as_dict, result, inputs.record)
    return FitOutcome(
        result=as_dict,
        model_version=result.model_version,
        summary=summarize_result(result),
        e1rm_kg=profile["one_rm_kg"] if profile else None,
        profile=profile,
    )


def _name_reps_of_angles(as_dict: dict[str, Any], result: Any, record: dict[str, Any]) -> None:
    """Give each start-angle estimate its rep's id: the engine lists them in the order of the
    lifts it used, the lifts given less the reps it left out."""
    angles = as_dict.get("start_angles")
    if not angles:
        return
    left_out = {e.index for e in result.excluded}
    used = [lift for i, lift in enumerate(record["lifts"]) if i not in left_out]
    for lift, angle in zip(used, angles["reps"], strict=True):
        angle["rep_id"] = lift["rep_id"]


def _store_rep_angles(db: Session, session_id: int, result: dict[str, Any]) -> None:
    """Each rep's start angle as this fit estimated it; none for the reps it did not use."""
    recordings = select(Recording.id).where(Recording.session_id == session_id)
    db.execute(
        update(Rep)
        .where(Rep.recording_id.in_(recordings))
        .values(start_knee_angle_deg=None, start_knee_angle_sd_deg=None)
        .execution_options(synchronize_session=False)
    )
    for angle in (result.get("start_angles") or {}).get("reps", []):
        db.execute(
            update(Rep)
            .where(Rep.id == angle["rep_id"])
            .values(
                start_knee_angle_deg=angle["estimate_deg"],
                start_knee_angle_sd_deg=angle["sd_deg"],  # None (JSON's nan) at the protocol's
            )
            .execution_options(synchronize_session=False)
        )


def _profile(inputs: FitInputs) -> dict[str, Any] | None:
    """The load-velocity profile of the session's reps, when there are two loads or more."""
    from engine.errors import FitError
    from engine.profile import load_velocity_profile

    if len(set(inputs.loads_kg)) < 2:
        return None
    try:
        return load_velocity_profile(inputs.loads_kg, inputs.mean_velocities_m_s).to_dict()
    except FitError as exc:
        return {"one_rm_kg": None, "error": str(exc)}


def summarize_result(result: Any) -> dict[str, float | None]:
    """R and M* with their 95 % intervals from the engine's ``FitResult``."""
    r, m_star = result.fast_fraction, result.one_rm_kg
    return {
        "r": float(r.estimate),
        "r_low": _finite(r.ci95_low),
        "r_high": _finite(r.ci95_high),
        "m_star_kg": float(m_star.estimate),
        "m_star_low_kg": _finite(m_star.ci95_low),
        "m_star_high_kg": _finite(m_star.ci95_high),
    }


def _finite(value: Any) -> float | None:
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def _jsonable(value: Any) -> Any:
    """Plain JSON types (numpy arrays and scalars, nan → None)."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return _jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _store(
    database: Database, job_id: int, token: str, inputs: FitInputs, outcome: FitOutcome
) -> bool:
    """Write the result, the job's end and the session's summary in one transaction."""
    with database.write() as db:
        job = db.get(FitJob, job_id)
        if job is None or job.claim_token != token or job.status != "running":
            return False
        if queries.result_of_job(db, job_id) is not None:
            return False
        summary = outcome.summary
        db.add(
            FitResult(
                job_id=job_id,
                session_id=job.session_id,
                model_version=outcome.model_version,
                result=outcome.result | {"load_velocity_profile": outcome.profile},
                inputs=inputs.record,
                e1rm_kg=outcome.e1rm_kg,
                **summary,
            )
        )
        now = utcnow()
        job.status, job.finished_at, job.heartbeat_at, job.error = "done", now, now, None
        latest = queries.latest_job(db, job.session_id)
        session_row = db.get(TestSession, job.session_id)
        assert session_row is not None and latest is not None
        if not session_row.rep_count:  # its reps went while it ran (fit_or_clear): history only
            return True
        if latest.id == job_id:
            session_row.fit_status = "done"
        session_row.fit_r = summary["r"]
        session_row.fit_r_low = summary["r_low"]
        session_row.fit_r_high = summary["r_high"]
        session_row.fit_m_star_kg = summary["m_star_kg"]
        session_row.fit_m_star_low_kg = summary["m_star_low_kg"]
        session_row.fit_m_star_high_kg = summary["m_star_high_kg"]
        session_row.e1rm_kg = outcome.e1rm_kg
        session_row.body_mass_kg = inputs.body_mass_kg
        session_row.fitted_at = now
        _store_rep_angles(db, session_row.id, outcome.result)
        summaries.refresh_athlete(db, session_row.athlete_id)
        return True


def _finish_failed(database: Database, job_id: int, token: str, message: str) -> None:
    with database.write() as db:
        job = db.get(FitJob, job_id)
        if job is None or job.claim_token != token:
            return
        job.status, job.finished_at, job.error = "failed", utcnow(), message
        _set_session_status(db, job, "failed")


def _release(database: Database, settings: Settings, job_id: int, token: str, error: str) -> None:
    """Hand a job back to the queue after an unexpected error (or fail it at its last attempt)."""
    with contextlib.suppress(Exception), database.write() as db:
        job = db.get(FitJob, job_id)
        if job is None or job.claim_token != token:
            return
        job.error = error
        if job.attempts >= settings.job_max_attempts:
            job.status, job.finished_at = "failed", utcnow()
            _set_session_status(db, job, "failed")
        else:
            job.status, job.claim_token = "queued", None


# --- the reaper ------------------------------------------------------------------------------


def reap_stale_jobs(database: Database, settings: Settings) -> list[int]:
    """Jobs whose worker went silent, or that sat queued too long: back to the queue.

    Returns the ids to enqueue again (the caller enqueues them).
    """
    now = utcnow()
    stale = now - dt.timedelta(seconds=settings.job_stale_after_s)
    with database.write() as db:
        rows = list(
            db.scalars(
                select(FitJob).where(
                    or_(
                        (FitJob.status == "running") & (FitJob.heartbeat_at < stale),
                        (FitJob.status == "queued") & (FitJob.enqueued_at < stale),
                    )
                )
            )
        )
        for job in rows:
            if job.status == "running":
                job.status, job.claim_token = "queued", None
                job.error = "the worker stopped during the fit; it was handed back to the queue"
            job.enqueued_at = now
        return [job.id for job in rows]
