"""A migrated SQLite database with two teams, and the app over it, for the page tests."""

from __future__ import annotations

import datetime as dt
import math
import re
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
from fastapi.testclient import TestClient

from app.accounts import service as account_service
from app.core.config import Settings
from app.models import (
    Anthropometrics,
    Athlete,
    FitJob,
    FitResult,
    Machine,
    PlanPhase,
    Recording,
    Rep,
    TestSession,
    TrainingPlan,
)
from app.sessions.summaries import refresh_athletes
from engine.day import (
    SCHEMA_VERSION,
    DayInputs,
    DayResult,
    IntervalEstimate,
    LoadVelocityLine,
    RepCurve,
    Verdict,
)

PASSWORD = "correct horse battery"


def make_app(settings):
    """The service's app over a freshly migrated database."""
    from app.main import create_app
    from app.migrate import upgrade

    upgrade(settings.effective_database_url)
    return create_app(settings)


def _rep(index: int, start: float, load: float, *, excluded: bool = False) -> Rep:
    t = np.linspace(0.0, 0.8, 41)
    peak = 1.4 - load / 200
    v = peak * np.sin(np.pi * t / 0.8)
    return Rep(
        index=index,
        start_s=start,
        end_s=start + 0.8,
        peak_velocity_m_s=peak,
        time_to_peak_s=0.4,
        mean_velocity_m_s=float(v.mean()),
        mean_propulsive_velocity_m_s=float(v.mean()),
        duration_s=0.8,
        displacement_m=float(v.mean() * 0.8),
        t_s=t,
        v_m_s=v,
        excluded=excluded,
    )


def seed(db, name: str, email: str, *, r_values=(0.45, 0.55)) -> dict:
    """One team: a coach, a plan with two phases, a machine, an athlete with two fitted days."""
    team = account_service.get_or_create_team(db, name)
    coach = account_service.create_coach(
        db, team=team, email=email, password=PASSWORD, name="Coach"
    )
    start = dt.date(2026, 1, 5)
    plan = TrainingPlan(
        team_id=team.id, name="Winter block", start_date=start, end_date=start + dt.timedelta(83)
    )
    plan.phases = [
        PlanPhase(name="Hypertrophy", start_date=start, end_date=start + dt.timedelta(41)),
        PlanPhase(
            name="Strength",
            start_date=start + dt.timedelta(42),
            end_date=start + dt.timedelta(83),
        ),
    ]
    machine = Machine(team_id=team.id, name="Sled 30", ramp_angle_deg=30.0)
    db.add_all([plan, machine])
    db.flush()
    athlete = Athlete(team_id=team.id, name=f"{name} Ann", sex="female", plan_id=plan.id)
    athlete.anthropometrics = [
        Anthropometrics(
            measured_on=start, body_mass_kg=70.0, limb_length_m=0.48, moment_arm_ratio=0.075
        )
    ]
    db.add(athlete)
    db.flush()
    sessions = []
    for week, r in zip((0, 6), r_values, strict=True):
        s = TestSession(
            team_id=team.id,
            athlete_id=athlete.id,
            machine_id=machine.id,
            test_date=start + dt.timedelta(weeks=week),
            rep_count=4,
            mean_peak_velocity_m_s=1.0,
            mean_time_to_peak_s=0.4,
            fit_status="done",
            fit_r=r,
            fit_r_low=r - 0.05,
            fit_r_high=r + 0.05,
            fit_m_star_kg=150.0 + 20 * week,
            fit_m_star_low_kg=145.0 + 20 * week,
            fit_m_star_high_kg=155.0 + 20 * week,
            e1rm_kg=140.0 + 20 * week,
            body_mass_kg=70.0,
        )
        for load in (60.0, 100.0):
            rec = Recording(
                original_filename=f"set-{load:g}kg.csv",
                sha256=f"{week}-{load}".ljust(64, "0"),
                content=b"t,a\n",
                size_bytes=4,
                format="phyphox",
                sample_rate_hz=100.0,
                load_kg=load,
            )
            rec.reps = [_rep(0, 1.0, load), _rep(1, 3.0, load, excluded=load == 100.0)]
            s.recordings.append(rec)
        db.add(s)
        db.flush()
        job = FitJob(session_id=s.id, status="done")
        db.add(job)
        db.flush()
        model_t = list(np.linspace(0, 0.8, 21))
        db.add(
            FitResult(
                job_id=job.id,
                session_id=s.id,
                model_version="test",
                result=_day_result(r, s.fit_m_star_kg, model_t).to_json(),
                inputs={},
                r=r,
                m_star_kg=s.fit_m_star_kg,
                e1rm_kg=s.e1rm_kg,
            )
        )
        sessions.append(s)
    db.flush()
    # Rows written directly: keep the athletes' summary as the services do.
    refresh_athletes(db, team_id=team.id)
    return {
        "team": team.id,
        "coach": coach.email,
        "athlete": athlete.id,
        "machine": machine.id,
        "plan": plan.id,
        "sessions": [s.id for s in sessions],
        "rep": sessions[0].recordings[0].reps[0].id,
    }


def _day_result(r: float, m_star_kg: float, model_t: list[float]) -> DayResult:
    """A stored day result as the worker writes it, with three curves and a profile."""
    reps = tuple(
        RepCurve(
            None, load, 70.0, 0.01, (*model_t,), (v,) * 21, (v,) * 21, (*model_t,), (v + 0.01,) * 21
        )
        for load, v in ((60.0, 0.9), (60.0, 0.92), (100.0, 0.7))
    )
    loads = tuple(rep.load_kg for rep in reps)
    return DayResult(
        schema_version=SCHEMA_VERSION,
        model_version="test",
        fast_fraction=IntervalEstimate(r, (r - 0.05, r + 0.05)),
        one_rm_kg=IntervalEstimate(m_star_kg, (m_star_kg - 10, m_star_kg + 10)),
        one_rm_at_start_angle_kg=IntervalEstimate(1.3 * m_star_kg, (math.nan, math.nan)),
        start_knee_angle_deg=70.0,
        rms_residual_m_s=0.01,
        reps_used=len(reps),
        reps_excluded=(),
        quality="good",
        message="Good fit: the model follows every rep.",
        engine_verdict=Verdict("good", "Good fit: the model follows every rep."),
        inputs=DayInputs(
            70.0, 0.48, 0.075, math.radians(30), 0.0, 0.0, loads, (70.0,) * 3, (21,) * 3
        ),
        load_velocity_profile=LoadVelocityLine(-0.005, 1.1, math.nan, 3, 2, 0.21, 178.0, 220.0),
        load_velocity_error=None,
        start_angles=None,
        sensitivity=None,
        goodness_of_fit=None,
        reps=reps,
        r_profile=None,
    )


def login_form_token(client) -> str:
    """The CSRF token of the login form (its page sets the pre-login cookie it belongs to)."""
    return csrf_of(client.get("/login").text)


def login(client, email: str) -> str:
    """Log in through the page; return the CSRF token the next forms carry."""
    response = client.post(
        "/login",
        data={"email": email, "password": PASSWORD, "csrf_token": login_form_token(client)},
        follow_redirects=False,
    )
    assert response.status_code == 303, re.findall(r"(?s)<main.*?</main>", response.text)
    return csrf_of(client.get("/manage/tokens").text)


def csrf_of(html: str) -> str:
    match = re.search(r'name="csrf_token" value="([^"]+)"', html)
    assert match, "no CSRF token in the page"
    return match.group(1)


@contextmanager
def signed_in(tmp_path) -> Iterator[tuple]:
    """An app on a fresh database with team Falcons, and a client logged in as its coach:
    (app, client with ``client.csrf``, the seeded ids)."""
    settings = Settings(
        env="test", data_dir=tmp_path, cookie_secure=False, login_rate_limit="1000/minute"
    )
    application = make_app(settings)
    with application.state.db.write() as db:
        ours = seed(db, "Falcons", "coach@falcons.test")
    with TestClient(application, base_url="http://127.0.0.1") as client:
        client.csrf = login(client, ours["coach"])
        yield application, client, ours
