"""Pooled R across an athlete's test days (issue 16, item 2): requested, run in the worker, read.

R is a fibre-type property that changes slowly, M* follows the training: the test days of a
window, fitted together (:func:`engine.pooled.fit_pooled`: one R, M* free per day, each day
with its own reps, body and machine), narrow R. The window is the athlete's training plan
(start..end) by default, or a range a coach chooses (API). It pools every test day of the
athlete in the window whose latest fit is done and good enough (:data:`NOT_POOLED`).

Lives beside the fit job (``app.sessions``, not ``app.athletes``): it is a job over test
sessions' fits, runs on the fit job's protocol (:func:`app.sessions.fitting.claim`,
:func:`~app.sessions.fitting.heartbeat`, the reaper's
:func:`~app.sessions.fitting.stale_condition`) and is re-requested by the same two events
as a day's summaries: a day's fit landing (:func:`app.sessions.fitting.run_fit_job`) and a
day's inputs changing (:func:`app.sessions.invalidation.inputs_changed`, the one place).

The pool starts from each day's stored fit (its ``fit_results`` row: the day result keeps
what pooling reads, :class:`engine.day.RProfile`), so a run re-fits no day; a day whose
stored fit is of other reps than it offers now (a rep excluded or included and the re-fit
left for later), or was stored before the R profile was kept, is fitted again in the run.

A ``pooled_fits`` row is one run: the latest row of an (athlete, window) is its state, the
latest done row its estimate, **stale** while a later row is queued, running or failed. A
run waits (stays queued, claims nothing) while a day of its window is being re-fitted: that
fit's landing enqueues it again.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import logging
import math
import uuid
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.core.config import Settings
from app.core.db import PENDING_POOLED_FITS, Database
from app.core.errors import UnfittableSessionError
from app.models import Athlete, PooledFit, TestSession, TrainingPlan, utcnow
from app.sessions import fitting, queries
from engine.day import DayLift, DayResult
from engine.errors import LegpressError
from engine.pooled import PooledDay, PooledResult, fit_pooled

log = logging.getLogger(__name__)

#: Verdicts of a day's fit that keep the day out of a pool (its R profile is not to be
#: trusted); "r_undetermined" days pool (their flat profile adds little, their M* is kept).
NOT_POOLED = frozenset({"poor_fit"})
#: Fewest test days a pool needs (one day's pool is that day's own fit).
MIN_DAYS = 2

Window = tuple[dt.date, dt.date]


# --- requesting ------------------------------------------------------------------------------


def plan_window(db: Session, athlete: Athlete) -> Window | None:
    """The default window: the athlete's training plan, start to end (None without a plan)."""
    if athlete.plan_id is None:
        return None
    plan = db.get(TrainingPlan, athlete.plan_id)
    return (plan.start_date, plan.end_date) if plan is not None else None


def latest(
    db: Session, athlete_id: int, window: Window, *, for_update: bool = False
) -> PooledFit | None:
    """The window's latest run (its state); ``for_update`` locks its row until the transaction
    ends (PostgreSQL), as a fit job reused by a request is locked."""
    query = _runs(athlete_id, window).order_by(PooledFit.id.desc()).limit(1)
    return db.scalars(query.with_for_update() if for_update else query).first()


def latest_done(db: Session, athlete_id: int, window: Window) -> PooledFit | None:
    """The window's latest finished run (its estimate)."""
    return db.scalars(
        _runs(athlete_id, window)
        .where(PooledFit.status == "done")
        .order_by(PooledFit.id.desc())
        .limit(1)
    ).first()


def _runs(athlete_id: int, window: Window) -> Any:
    return select(PooledFit).where(
        PooledFit.athlete_id == athlete_id,
        PooledFit.window_start == window[0],
        PooledFit.window_end == window[1],
    )


def request(db: Session, athlete_id: int, window: Window) -> PooledFit:
    """Ask for a pooled fit of the window (enqueued once the caller's transaction commits).

    A run still waiting in the queue reads its days when it starts, so a burst of changes
    (a day's invalidation, then its fit landing) shares it; its row is locked until the
    caller commits, so a worker claiming it meanwhile waits and reads this transaction's days.
    """
    run = latest(db, athlete_id, window, for_update=True)
    if run is None or run.status != "queued" or run.attempts > 0:
        run = PooledFit(athlete_id=athlete_id, window_start=window[0], window_end=window[1])
        db.add(run)
        db.flush()
    db.info.setdefault(PENDING_POOLED_FITS, []).append(run.id)
    return run


def days_changed(db: Session, sessions: Iterable[TestSession]) -> list[PooledFit]:
    """These test days' fits landed or their inputs changed: re-pool each window holding one.

    The windows of an athlete are their plan's and every range pooled before.
    """
    dates: dict[int, list[dt.date]] = {}
    for row in sessions:
        dates.setdefault(row.athlete_id, []).append(row.test_date)
    runs = []
    for athlete_id, days in sorted(dates.items()):
        athlete = db.get(Athlete, athlete_id)
        if athlete is None:
            continue
        for window in sorted(_windows(db, athlete)):
            if not any(window[0] <= day <= window[1] for day in days):
                continue
            never = latest(db, athlete_id, window) is None
            if never and _day_count(db, athlete_id, window) < MIN_DAYS:
                continue  # nothing to pool yet
            runs.append(request(db, athlete_id, window))
    return runs


def _day_count(db: Session, athlete_id: int, window: Window) -> int:
    return len(_sessions_in(db, athlete_id, window))


def _windows(db: Session, athlete: Athlete) -> set[Window]:
    pooled = db.execute(
        select(PooledFit.window_start, PooledFit.window_end)
        .where(PooledFit.athlete_id == athlete.id)
        .distinct()
    )
    windows = {(start, end) for start, end in pooled}
    if (plan := plan_window(db, athlete)) is not None:
        windows.add(plan)
    return windows


# --- running (in the worker) -----------------------------------------------------------------


@dataclass(frozen=True)
class PoolInputs:
    """The window's days as the engine takes them, each day's stored fit (None: fit it again,
    :func:`stored_fit`), and the record stored beside the result."""

    days: list[PooledDay]
    fits: list[DayResult | None]
    record: dict[str, Any]


def run_pooled_fit(database: Database, settings: Settings, pooled_id: int) -> str:
    """Run pooled fit ``pooled_id`` to its end; return what happened (for logs and tests).

    Idempotent like :func:`app.sessions.fitting.run_fit_job`: any number of calls, from any
    number of workers, leave one result. "waiting": a day of the window is being re-fitted.
    """
    with database.read() as db:
        if _days_being_fitted(db, pooled_id):
            return "waiting"
    token = uuid.uuid4().hex
    if not _claim(database, settings, pooled_id, token):
        return "skipped"
    try:
        with database.read() as db:
            inputs = _gather_inputs(db, pooled_id)
        with fitting.heartbeat(database, settings, PooledFit, pooled_id, token):
            result = fit_pooled(inputs.days, inputs.fits)
    except (LegpressError, UnfittableSessionError) as exc:  # the inputs' fault: no retry
        _finish(database, pooled_id, token, status="failed", error=str(exc), inputs=None)
        return "failed"
    except Exception as exc:
        log.exception("pooled fit %s crashed", pooled_id)
        _release(database, settings, pooled_id, token, f"{type(exc).__name__}: {exc}")
        raise
    return "done" if _store(database, pooled_id, token, inputs, result) else "lost-claim"


def _window_sessions(db: Session, run: PooledFit) -> list[TestSession]:
    return _sessions_in(db, run.athlete_id, (run.window_start, run.window_end))


def _sessions_in(db: Session, athlete_id: int, window: Window) -> list[TestSession]:
    """The athlete's test days in the window that have reps, oldest first."""
    return list(
        db.scalars(
            select(TestSession)
            .where(
                TestSession.athlete_id == athlete_id,
                TestSession.test_date >= window[0],
                TestSession.test_date <= window[1],
                TestSession.rep_count > 0,
            )
            .order_by(TestSession.test_date, TestSession.id)
        )
    )


def _days_being_fitted(db: Session, pooled_id: int) -> bool:
    run = db.get(PooledFit, pooled_id)
    if run is None or run.status != "queued":
        return False
    return any(row.fit_status in ("queued", "running") for row in _window_sessions(db, run))


def _claim(database: Database, settings: Settings, pooled_id: int, token: str) -> bool:
    now = utcnow()
    stale = now - dt.timedelta(seconds=settings.job_stale_after_s)
    with database.write() as db:
        run = db.get(PooledFit, pooled_id)
        if run is None or run.status in ("done", "failed"):
            return False
        if run.attempts >= settings.job_max_attempts:
            run.status, run.finished_at = "failed", now
            run.error = f"the pooled fit stopped {run.attempts} times before finishing"
            return False
        return fitting.claim(db, PooledFit, pooled_id, token, now, stale)


def _gather_inputs(db: Session, pooled_id: int) -> PoolInputs:
    run = db.get(PooledFit, pooled_id)
    assert run is not None
    days, fits, record = [], [], []
    for row in _window_sessions(db, run):
        result = queries.latest_result(db, row.id) if row.fit_status == "done" else None
        day = fitting.day_of(result)
        if result is None or day is None or day.quality in NOT_POOLED:
            continue
        inputs = fitting.session_inputs(db, row)
        days.append(
            PooledDay(
                label=row.test_date.isoformat(),
                lifts=tuple(lift.lift for lift in inputs.lifts),
                body_mass_kg=inputs.body.body_mass_kg,
                machine=inputs.machine,
                limb_length_m=inputs.body.limb_length_m,
                moment_arm_ratio=inputs.body.moment_arm_ratio,
            )
        )
        fits.append(stored_fit(day, inputs.lifts))
        record.append(
            {
                "session_id": row.id,
                "test_date": row.test_date.isoformat(),
                "fit_result_id": result.id,
                "reps": [lift.rep_id for lift in inputs.lifts],
                "body_mass_kg": inputs.body.body_mass_kg,
                "machine_id": row.machine_id,
            }
        )
    if len(days) < MIN_DAYS:
        raise UnfittableSessionError(
            f"{len(days)} test day(s) with a good-enough fit in "
            f"{run.window_start.isoformat()}..{run.window_end.isoformat()}: "
            f"a pooled R needs {MIN_DAYS}"
        )
    window = {"start": run.window_start.isoformat(), "end": run.window_end.isoformat()}
    return PoolInputs(days=days, fits=fits, record={"window": window, "days": record})


def stored_fit(day: DayResult, lifts: Sequence[DayLift]) -> DayResult | None:
    """The day's stored fit if it is a fit of the reps the day offers now (each fitted or left
    out by it), else None: the pool fits the day again. The engine checks the rest (the
    body mass, and that each fitted rep's samples are the day's, :func:`engine.pooled.fit_pooled`).
    """
    offered = Counter(lift.rep_id for lift in lifts)
    seen = Counter([*day.used_rep_ids, *(e.rep_id for e in day.reps_excluded)])
    return day if offered == seen else None


def _store(
    database: Database, pooled_id: int, token: str, inputs: PoolInputs, result: PooledResult
) -> bool:
    """Write the result and the run's end in one transaction, if the claim still holds."""
    r = result.fast_fraction
    return _finish(
        database,
        pooled_id,
        token,
        status="done",
        error=None,
        inputs=inputs.record,
        result=result.to_json(),
        model_version=result.model_version,
        r=r.estimate,
        r_low=r.ci95[0] if math.isfinite(r.ci95[0]) else None,
        r_high=r.ci95[1] if math.isfinite(r.ci95[1]) else None,
    )


def _finish(database: Database, pooled_id: int, token: str, *, status: str, **values: Any) -> bool:
    with database.write() as db:
        run = db.get(PooledFit, pooled_id)
        if run is None or run.claim_token != token or run.status != "running":
            return False
        now = utcnow()
        run.status, run.finished_at, run.heartbeat_at = status, now, now
        for name, value in values.items():
            setattr(run, name, value)
        return True


def _release(
    database: Database, settings: Settings, pooled_id: int, token: str, error: str
) -> None:
    """Hand a run back to the queue after an unexpected error (or fail it at its last attempt)."""
    with contextlib.suppress(Exception), database.write() as db:
        run = db.get(PooledFit, pooled_id)
        if run is None or run.claim_token != token:
            return
        run.error = error
        if run.attempts >= settings.job_max_attempts:
            run.status, run.finished_at = "failed", utcnow()
        else:
            run.status, run.claim_token = "queued", None


def reap_stale(database: Database, settings: Settings) -> list[int]:
    """Runs whose worker went silent, or that sat queued too long: back to the queue (ids)."""
    now = utcnow()
    stale = now - dt.timedelta(seconds=settings.job_stale_after_s)
    with database.write() as db:
        rows = list(db.scalars(select(PooledFit).where(fitting.stale_condition(PooledFit, stale))))
        for run in rows:
            if run.status == "running":
                run.status, run.claim_token = "queued", None
                run.error = "the worker stopped during the pooled fit; handed back to the queue"
            run.enqueued_at = now
        return [run.id for run in rows]


# --- reading ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class PooledState:
    """A window's pooled fit as the read model shows it: the latest estimate and its state."""

    athlete_id: int
    window: Window
    #: The latest run's status (queued, running, done, failed); None: never requested.
    status: str | None
    error: str | None
    run: PooledFit | None
    result: PooledResult | None

    @property
    def stale(self) -> bool:
        """An estimate is shown and a later run (of changed days) has not landed."""
        return self.result is not None and self.status != "done"


def state(db: Session, athlete_id: int, window: Window) -> PooledState:
    """The window's latest pooled estimate (None if none landed) and its latest run's state."""
    last = latest(db, athlete_id, window)
    done = last if last is not None and last.status == "done" else None
    if last is not None and done is None:
        done = latest_done(db, athlete_id, window)
    return PooledState(
        athlete_id=athlete_id,
        window=window,
        status=last.status if last is not None else None,
        error=last.error if last is not None else None,
        run=done,
        result=_result_of(done),
    )


def _result_of(run: PooledFit | None) -> PooledResult | None:
    if run is None or run.result is None:
        return None
    try:
        return PooledResult.from_json(run.result)
    except ValueError:
        log.warning("pooled fit %s holds no readable result", run.id, exc_info=True)
        return None


def plan_states(db: Session, team_id: int, athlete_id: int | None = None) -> dict[int, PooledState]:
    """Each athlete's pooled fit over their plan's window (athletes with a run of it only)."""
    window = (
        select(
            Athlete.id.label("athlete_id"),
            TrainingPlan.start_date.label("start"),
            TrainingPlan.end_date.label("end"),
        )
        .join(TrainingPlan, TrainingPlan.id == Athlete.plan_id)
        .where(Athlete.team_id == team_id)
    )
    if athlete_id is not None:
        window = window.where(Athlete.id == athlete_id)
    plans = window.subquery()
    in_plan = (
        select(func.max(PooledFit.id))
        .join(plans, plans.c.athlete_id == PooledFit.athlete_id)
        .where(PooledFit.window_start == plans.c.start, PooledFit.window_end == plans.c.end)
        .group_by(PooledFit.athlete_id)
    )
    ids = list(db.scalars(in_plan)) + list(db.scalars(in_plan.where(PooledFit.status == "done")))
    last: dict[int, PooledFit] = {}
    done: dict[int, PooledFit] = {}
    for run in db.scalars(select(PooledFit).where(PooledFit.id.in_(ids)).order_by(PooledFit.id)):
        last[run.athlete_id] = run
        if run.status == "done":
            done[run.athlete_id] = run
    return {
        athlete: PooledState(
            athlete_id=athlete,
            window=(run.window_start, run.window_end),
            status=run.status,
            error=run.error,
            run=done.get(athlete),
            result=_result_of(done.get(athlete)),
        )
        for athlete, run in last.items()
    }


def request_window(
    db: Session, team_id: int, athlete_id: int, window: Window | None = None
) -> PooledFit:
    """A coach asks for the pooled fit of a date range (the plan's by default)."""
    from app.athletes import queries as athlete_queries
    from app.core.errors import InvalidError, NotFoundError

    athlete_queries.athlete_header(db, team_id, athlete_id)  # another team's: not found
    athlete = db.get(Athlete, athlete_id)
    assert athlete is not None
    window = window or plan_window(db, athlete)
    if window is None:
        raise NotFoundError("the athlete has no training plan: give a start and an end")
    if window[0] > window[1]:
        raise InvalidError("the window's start is after its end")
    return request(db, athlete_id, window)
