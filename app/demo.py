"""The demo team: a dozen athletes over a 12-week plan, recordings made by the engine, fitted.

Each test day is fitted as an upload is, by the worker's
:func:`app.sessions.fitting.run_fit_job` (so through :func:`engine.day.assess`, as
``legpress fit``), not by a path of its own; each athlete's test days of the plan are then
pooled (one R, :func:`app.sessions.pooling.run_pooled_fit`), as the worker does when a fit lands.

Idempotent: every row is looked up by a stable key before it is created, and
the recordings are generated from fixed seeds (so their sha256 repeats), so a
second run adds nothing and a run that was interrupted is completed.
"""

from __future__ import annotations

import concurrent.futures
import datetime as dt
import math
import os
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from sqlalchemy import select

from app.accounts import service as account_service
from app.athletes import service as athletes
from app.athletes.schemas import AnthropometricsIn, AthleteCreate
from app.core.config import Settings
from app.core.db import Database
from app.core.errors import ConflictError
from app.machines import service as machines
from app.machines.schemas import MachineCreate
from app.models import Athlete, FitJob, Machine, PooledFit, TestSession, TrainingPlan
from app.plans import service as plans
from app.plans.schemas import PhaseIn, PlanCreate
from app.sessions import fitting, ingest, pooling, summaries
from app.sessions import queries as session_queries
from engine import domain

DEMO_TEAM = "Demo team"
DEMO_EMAIL = "coach@demo.legpress.local"
DEMO_PASSWORD = "legpress-demo"
MACHINE_NAME = "Leg press (30° ramp)"
PLAN_NAME = "12-week strength block"
WEEKS = 12
TEST_WEEKS = (0, 3, 6, 9, 12)
LOAD_FRACTIONS = (0.45, 0.6, 0.75)


@dataclass(frozen=True)
class DemoAthlete:
    name: str
    sex: str
    birth_year: int
    body_mass_kg: float
    one_rm_kg: float
    fast_fraction: float
    strength_gain: float  # relative gain of M* over the 12 weeks
    mass_change_kg: float  # change of body mass over the 12 weeks


ROSTER = (
    DemoAthlete("Ada Okafor", "female", 2001, 64, 190, 0.62, 0.08, -1.0),
    DemoAthlete("Ben Lindqvist", "male", 1999, 88, 300, 0.45, 0.06, 1.5),
    DemoAthlete("Chloé Martin", "female", 2003, 58, 170, 0.70, 0.10, 0.5),
    DemoAthlete("Dev Patel", "male", 2000, 75, 260, 0.55, 0.05, 0.0),
    DemoAthlete("Ema Novak", "female", 1998, 70, 215, 0.35, 0.07, -2.0),
    DemoAthlete("Felix Braun", "male", 2002, 95, 330, 0.30, 0.04, 2.0),
    DemoAthlete("Grace Kim", "female", 2004, 55, 160, 0.50, 0.12, 0.5),
    DemoAthlete("Hugo Silva", "male", 1997, 82, 280, 0.65, 0.05, -0.5),
    DemoAthlete("Iris van Dijk", "female", 2000, 67, 200, 0.40, 0.09, 0.0),
    DemoAthlete("Jonas Weber", "male", 2001, 79, 270, 0.25, 0.06, 1.0),
    DemoAthlete("Kaia Larsen", "female", 2002, 61, 185, 0.58, 0.08, -0.5),
    DemoAthlete("Leo Rossi", "male", 1999, 90, 310, 0.48, 0.07, 1.5),
)


#: Athletes test on the Monday, Tuesday or Wednesday of a test week (by their place in the roster).
TEST_DAY_SPREAD = 3


def plan_start(today: dt.date | None = None) -> dt.date:
    """The Monday twelve weeks before the last test week: the week in which the last athletes
    to test (on a Wednesday) have done so by today, so that no test day lies in the future."""
    latest = (today or dt.date.today()) - dt.timedelta(days=TEST_DAY_SPREAD - 1)
    return latest - dt.timedelta(days=latest.weekday(), weeks=WEEKS)


def plan_end(start: dt.date) -> dt.date:
    """The Sunday of the last test week: the plan holds every test day (its pooled R all five)."""
    return start + dt.timedelta(weeks=WEEKS, days=6)


def day_of_test(start: dt.date, week: int, athlete_index: int) -> dt.date:
    """The day the roster's ``athlete_index``-th athlete tests in ``week`` of the plan."""
    return start + dt.timedelta(weeks=week, days=athlete_index % TEST_DAY_SPREAD)


def seed_demo(
    settings: Settings,
    *,
    fit: bool = True,
    athletes: int = len(ROSTER),
    progress: Callable[[str], None] = lambda _m: None,
) -> str:
    """Create (or complete) the demo team; return a one-line summary."""
    database = Database.from_settings(settings, on_fit_jobs=None if fit else _enqueue(settings))
    try:
        start = plan_start()
        team_id, machine_id, plan_id = _team_machine_plan(database, start)
        specs: list[RecordingSpec] = []
        for k, person in enumerate(ROSTER[:athletes]):
            athlete_id = _athlete(database, team_id, plan_id, person, start)
            for week in TEST_WEEKS:
                specs += _test_day(database, team_id, machine_id, athlete_id, k, start, week)
        created = fitted = pooled = 0
        if specs:
            progress(f"demo: generating {len(specs)} recordings with the engine")
        with concurrent.futures.ProcessPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
            for spec, data in zip(specs, pool.map(synthesize, specs, chunksize=4), strict=True):
                created += _ingest(database, settings, team_id, spec, data)
            job_ids = _pending_jobs(database, team_id) if fit else []
            if job_ids:
                progress(f"demo: fitting {len(job_ids)} test days")
            outcomes = pool.map(_fit_in_process, [(settings, j) for j in job_ids])
            fitted = sum(o == "done" for o in outcomes)
            # each fit that landed asked for its athlete's pooled R over the plan
            pooled_ids = _pending_pooled(database, team_id) if fit else []
            if pooled_ids:
                progress(f"demo: pooling the test days of {len(pooled_ids)} athletes")
            pooled = sum(
                o == "done" for o in pool.map(_pool_in_process, [(settings, p) for p in pooled_ids])
            )
    finally:
        database.dispose()
    return (
        f"demo team {DEMO_TEAM!r}: {athletes} athletes, {len(TEST_WEEKS)} test days each; "
        f"{created} recordings added, {fitted} sessions fitted, {pooled} pooled fits"
    )


def _enqueue(settings: Settings) -> Callable[[list[int]], None]:
    def enqueue(ids: list[int]) -> None:
        from app.sessions.tasks import get_queue

        get_queue(settings).enqueue_fits(ids)

    return enqueue


def _team_machine_plan(database: Database, start: dt.date) -> tuple[int, int, int]:
    with database.write() as db:
        team = account_service.get_or_create_team(db, DEMO_TEAM)
        if not account_service.coach_exists(db, DEMO_EMAIL):
            account_service.create_coach(
                db, team=team, email=DEMO_EMAIL, password=DEMO_PASSWORD, name="Demo Coach"
            )
        machine = db.scalar(
            select(Machine).where(Machine.team_id == team.id, Machine.name == MACHINE_NAME)
        )
        if machine is None:
            machine = machines.create_machine(
                db, team.id, MachineCreate(name=MACHINE_NAME, ramp_angle_deg=30, chair_mass_kg=0)
            )
        plan = db.scalar(
            select(TrainingPlan).where(
                TrainingPlan.team_id == team.id, TrainingPlan.name == PLAN_NAME
            )
        )
        if plan is None:
            week = dt.timedelta(weeks=1)
            day = dt.timedelta(days=1)
            plan = plans.create_plan(
                db,
                team.id,
                PlanCreate(
                    name=PLAN_NAME,
                    start_date=start,
                    end_date=plan_end(start),
                    goal="Raise the model 1RM M* by 5-10 % and keep the fast-twitch profile",
                    phases=[
                        PhaseIn(
                            name="Hypertrophy",
                            start_date=start,
                            end_date=start + 4 * week - day,
                            goal="volume",
                        ),
                        PhaseIn(
                            name="Strength",
                            start_date=start + 4 * week,
                            end_date=start + 8 * week - day,
                            goal="heavy sets",
                        ),
                        PhaseIn(
                            name="Power",
                            start_date=start + 8 * week,
                            end_date=plan_end(start),
                            goal="fast concentric",
                        ),
                    ],
                ),
            )
        return team.id, machine.id, plan.id


def _athlete(
    database: Database, team_id: int, plan_id: int, person: DemoAthlete, start: dt.date
) -> int:
    with database.write() as db:
        row = db.scalar(
            select(Athlete).where(Athlete.team_id == team_id, Athlete.name == person.name)
        )
        if row is None:
            row = athletes.create_athlete(
                db,
                team_id,
                AthleteCreate(
                    name=person.name,
                    sex=person.sex,  # type: ignore[arg-type]
                    birth_year=person.birth_year,
                    plan_id=plan_id,
                    anthropometrics=AnthropometricsIn(
                        measured_on=start, body_mass_kg=person.body_mass_kg
                    ),
                ),
            )
            athletes.add_anthropometrics(
                db,
                team_id,
                row.id,
                AnthropometricsIn(
                    measured_on=start + dt.timedelta(weeks=WEEKS // 2),
                    body_mass_kg=person.body_mass_kg + person.mass_change_kg,
                ),
            )
        return row.id


def _test_day(
    database: Database,
    team_id: int,
    machine_id: int,
    athlete_id: int,
    k: int,
    start: dt.date,
    week: int,
) -> list[RecordingSpec]:
    """Create one test day's session (if missing); return its recordings still to make."""
    person = ROSTER[k]
    day = day_of_test(start, week, k)
    with database.write() as db:
        row = db.scalar(
            select(TestSession).where(
                TestSession.athlete_id == athlete_id, TestSession.test_date == day
            )
        )
        if row is None:
            row = TestSession(
                team_id=team_id, athlete_id=athlete_id, machine_id=machine_id, test_date=day
            )
            db.add(row)
            db.flush()
            summaries.refresh_athlete(db, athlete_id)
        have = {rec.original_filename for rec in session_queries.recordings_of_session(db, row.id)}
    specs = []
    for j, fraction in enumerate(LOAD_FRACTIONS):
        load = round(person.one_rm_kg * fraction / 5) * 5
        name = f"week{week:02d}-{load:.0f}kg.csv"
        if name not in have:
            specs.append(RecordingSpec(row.id, k, week, j, float(load), name))
    return specs


@dataclass(frozen=True)
class RecordingSpec:
    session_id: int
    athlete_index: int
    week: int
    load_index: int
    load_kg: float
    filename: str


def synthesize(spec: RecordingSpec) -> bytes:
    """The phone export of one demo set (deterministic: seeded by athlete, week and load)."""
    from engine.params import Athlete as EngineAthlete
    from engine.params import Lift
    from engine.params import Machine as EngineMachine
    from engine.synthetic import SetTiming, synthesize_set, write_recording

    person = ROSTER[spec.athlete_index]
    progress_fraction = spec.week / WEEKS
    model = EngineAthlete(
        body_mass_kg=person.body_mass_kg + person.mass_change_kg * min(1.0, 2 * progress_fraction),
        one_rm_kg=person.one_rm_kg * (1 + person.strength_gain * progress_fraction),
        fast_fraction=min(1.0, person.fast_fraction + 0.03 * progress_fraction),
    )
    rng = np.random.default_rng([spec.athlete_index, spec.week, spec.load_index])
    # Each rep starts a few degrees off the set's knee angle, as real reps do: the fits then
    # carry the interval widths a coach meets on real tests, not a synthetic precision.
    synthetic = synthesize_set(
        model,
        EngineMachine(ramp_angle_rad=math.radians(30)),
        Lift(spec.load_kg, domain.KNEE_ANGLE_DEG),
        n_reps=3,
        rng=rng,
        timing=SetTiming(),
    )
    return write_recording(synthetic, "phyphox-csv")


def _ingest(
    database: Database, settings: Settings, team_id: int, spec: RecordingSpec, data: bytes
) -> bool:
    try:
        with database.write() as db:
            ingest.ingest_recording(
                db,
                settings,
                team_id,
                spec.session_id,
                data=data,
                filename=spec.filename,
                load_kg=spec.load_kg,
            )
    except ConflictError:  # there already
        return False
    return True


def _fit_in_process(args: tuple[Settings, int]) -> str:
    settings, job_id = args
    database = Database.from_settings(settings)
    try:
        return fitting.run_fit_job(database, settings, job_id)
    finally:
        database.dispose()


def _pool_in_process(args: tuple[Settings, int]) -> str:
    settings, pooled_id = args
    database = Database.from_settings(settings)
    try:
        return pooling.run_pooled_fit(database, settings, pooled_id)
    finally:
        database.dispose()


def _pending_pooled(database: Database, team_id: int) -> list[int]:
    with database.read() as db:
        return list(
            db.scalars(
                select(PooledFit.id)
                .join(Athlete, Athlete.id == PooledFit.athlete_id)
                .where(Athlete.team_id == team_id, PooledFit.status == "queued")
            )
        )


def _pending_jobs(database: Database, team_id: int) -> list[int]:
    with database.read() as db:
        return list(
            db.scalars(
                select(FitJob.id)
                .join(TestSession, TestSession.id == FitJob.session_id)
                .where(TestSession.team_id == team_id, FitJob.status == "queued")
            )
        )
