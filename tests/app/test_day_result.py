"""One truth per test day: `legpress fit` and the app's worker give the same result for the same
files (engine.day.assess), and the API and the page read it typed (app/day_result_schema.py)."""

from __future__ import annotations

import dataclasses
import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from sqlalchemy import select

from app.models import FitJob, FitResult
from app.sessions.day_result_schema import DayResultOut
from app.sessions.fitting import run_fit_job
from engine.day import SCHEMA_VERSION, DayResult
from engine.params import Athlete, Lift, Machine
from engine.profile import load_velocity_profile
from engine.synthetic import PhoneArtifacts, synthesize_set, write_recording
from tests.app.conftest import seed_session, upload

LEGPRESS = pathlib.Path(sys.executable).parent / "legpress"
ATHLETE = Athlete(body_mass_kg=80.0, one_rm_kg=200.0, fast_fraction=0.6)
LOADS = (100.0, 140.0, 170.0)
KNOCKED_LOAD = 140.0


@pytest.fixture(scope="module")
def day_files(tmp_path_factory) -> dict[float, pathlib.Path]:
    """Three sets; at 140 kg one rep's motion is recorded 1.5 times too strong (a phone that
    slid): the signal stage flags it inconsistent, and once a coach includes it the fit leaves
    it out as a misfit, the exclusion `legpress fit` and the worker must treat alike."""
    folder = tmp_path_factory.mktemp("day")
    rng = np.random.default_rng(11)
    files = {}
    for load in LOADS:
        recording = synthesize_set(
            ATHLETE,
            Machine(),
            Lift(load),
            n_reps=4 if load == KNOCKED_LOAD else 3,
            artifacts=PhoneArtifacts(sample_rate_hz=100.0, noise_m_s2=0.05),
            rng=rng,
        )
        if load == KNOCKED_LOAD:
            rep = recording.reps[1]
            inside = (recording.t_s >= rep.start_s - 0.05) & (recording.t_s <= rep.end_s + 0.05)
            acc = recording.acc_m_s2.copy()
            gravity = recording.gravity_m_s2
            acc[inside] = gravity + 1.5 * (acc[inside] - gravity)
            recording = dataclasses.replace(recording, acc_m_s2=acc)
        files[load] = folder / f"set-{load:g}kg.csv"
        files[load].write_bytes(write_recording(recording, "phyphox-csv"))
    return files


def _cli_fit(files: dict[float, pathlib.Path]) -> dict:
    done = subprocess.run(
        [str(LEGPRESS), "fit", "--body-mass-kg", "80", "--include-flagged", "--json"]
        + [f"{path}:{load:g}" for load, path in files.items()],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def _app_fit(app, api, files: dict[float, pathlib.Path]) -> dict:
    """The same files through the API, every rep the signal stage flagged included by the coach
    (as --include-flagged does), fitted by the worker."""
    sid = seed_session(api)["session_id"]
    for load, path in files.items():
        stored = upload(api, sid, path.read_bytes(), load, name=path.name)
        assert stored.status_code == 201, stored.text
        for rep in stored.json()["recording"]["reps"]:
            if rep["excluded"] and rep["fittable"]:
                changed = api.patch(f"/api/v1/reps/{rep['id']}", json={"excluded": False})
                assert changed.status_code == 200, changed.text
    database, settings = app.state.db, app.state.settings
    with database.read() as db:
        jobs = list(db.scalars(select(FitJob.id).where(FitJob.status == "queued")))
    assert [run_fit_job(database, settings, job) for job in jobs] == ["done"] * len(jobs)
    return api.get(f"/api/v1/sessions/{sid}/fit").json()["result"]


def test_legpress_fit_and_the_app_give_the_same_day(app, team_a, day_files) -> None:
    cli = _cli_fit(day_files)
    fit = _app_fit(app, team_a.api, day_files)
    app_day = fit["result"]
    # the fit left the knocked rep out: the e1RM must not take it (the bug: the app's did)
    (left_out,) = cli["reps_excluded"]
    assert left_out["load_kg"] == KNOCKED_LOAD and "misfit" in left_out["reason"]
    assert [e["reason"] for e in app_day["reps_excluded"]] == [left_out["reason"]]
    assert app_day["reps_excluded"][0]["rep_id"] is not None
    assert fit["e1rm_kg"] == cli["load_velocity_profile"]["one_rm_kg"]
    assert app_day["load_velocity_profile"] == cli["load_velocity_profile"]
    assert app_day["load_velocity_profile"]["n_points"] == cli["reps_used"]
    every_load = [f["load_kg"] for f in cli["files"] for _v in f["mean_velocity_m_s"]]
    every_velocity = [v for f in cli["files"] for v in f["mean_velocity_m_s"]]
    with_it = load_velocity_profile(every_load, every_velocity).one_rm_kg
    assert abs(with_it - fit["e1rm_kg"]) > 5  # the excluded rep moves the e1RM: the test bites
    assert fit["r"]["value"] == cli["fast_fraction"]["estimate"]
    assert fit["m_star_kg"]["value"] == cli["one_rm_kg"]["estimate"]
    assert [fit["m_star_kg"]["low"], fit["m_star_kg"]["high"]] == cli["one_rm_kg"]["ci95"]
    assert fit["quality"] == cli["quality"] and fit["message"] == cli["message"]


def test_the_api_result_mirrors_the_day_and_is_in_openapi(app, team_a, recordings) -> None:
    api = team_a.api
    sid = seed_session(api)["session_id"]
    for load in sorted(recordings):
        assert upload(api, sid, recordings[load], load).status_code == 201
    database, settings = app.state.db, app.state.settings
    with database.read() as db:
        (job,) = db.scalars(select(FitJob.id).where(FitJob.status == "queued"))
    assert run_fit_job(database, settings, job) == "done"
    with database.read() as db:
        stored = db.scalar(select(FitResult.result).where(FitResult.job_id == job))
    day = DayResult.from_json(stored)
    answered = api.get(f"/api/v1/sessions/{sid}/fit").json()["result"]["result"]
    assert answered == DayResultOut.from_day(day).model_dump(mode="json") == day.to_json()

    schemas = api.get("/openapi.json").json()["components"]["schemas"]
    result = schemas["FitResultOut"]["properties"]["result"]
    assert {"$ref": "#/components/schemas/DayResultOut"} in result["anyOf"]
    day_schema = schemas["DayResultOut"]
    assert set(day_schema["properties"]) == {f.name for f in dataclasses.fields(DayResult)}
    assert day_schema["properties"]["schema_version"]["const"] == day.schema_version


def test_a_result_stored_before_the_version_is_read_by_the_api_and_the_page(
    app, team_a, recordings
) -> None:
    """Old stored results are upgraded on read (engine.day.DayResult.from_json), no migration."""
    api = team_a.api
    sid = seed_session(api)["session_id"]
    for load in sorted(recordings):
        assert upload(api, sid, recordings[load], load).status_code == 201
    database, settings = app.state.db, app.state.settings
    with database.read() as db:
        (job,) = db.scalars(select(FitJob.id).where(FitJob.status == "queued"))
    assert run_fit_job(database, settings, job) == "done"
    with database.write() as db:  # as the worker wrote it before engine.day (version 1)
        row = db.scalar(select(FitResult).where(FitResult.job_id == job))
        old = {k: v for k, v in row.result.items() if k not in ("schema_version",)}
        old.pop("load_velocity_error")
        old["load_velocity_profile"] = {"one_rm_kg": None, "error": "no 1RM"}
        old["noise"] = {"sigma_m_s": 0.01}  # a key the version dropped
        row.result = old
    fit = api.get(f"/api/v1/sessions/{sid}/fit").json()["result"]
    assert fit["result"]["schema_version"] == SCHEMA_VERSION
    assert fit["result"]["load_velocity_profile"] is None
    assert fit["result"]["load_velocity_error"] == "no 1RM"
    assert fit["quality"] == old["quality"]
    page = team_a.browser.get(f"/sessions/{sid}")
    assert page.status_code == 200 and 'id="quality"' in page.text
