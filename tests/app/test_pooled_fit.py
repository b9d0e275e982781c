"""Pooled R across an athlete's test days (issue 16, item 2, app side): stored per athlete and
window, run by the real worker functions, invalidated through the one invalidation function,
exposed by the API and drawn on the progress page, the same numbers in both.

Two test days of one athlete inside their plan, each with three loads of three reps (fresh
synthetic phone recordings per day), fitted by :func:`run_fit_job`; the pool by
:func:`run_pooled_fit`.
"""

from __future__ import annotations

import html
import json
import pathlib
import re

import numpy as np
import pytest
from sqlalchemy import func, select

from app.models import FitJob, FitResult, PooledFit
from app.sessions import ingest, pooling
from app.sessions.fitting import run_fit_job
from app.sessions.pooling import run_pooled_fit
from tests.app.conftest import seed_session, upload

SECOND_DAY = "2026-02-09"
OUTSIDE_PLAN = "2026-05-04"


@pytest.fixture(scope="module")
def second_day_recordings() -> dict[float, bytes]:
    """The same athlete a month later: M* up 4 %, the same R, other noise."""
    from engine.params import Athlete, Lift, Machine
    from engine.synthetic import synthesize_set, write_recording

    athlete = Athlete(body_mass_kg=80, one_rm_kg=260, fast_fraction=0.5)
    out = {}
    for i, load in enumerate((110.0, 150.0, 190.0)):
        synthetic = synthesize_set(
            athlete, Machine(), Lift(load), n_reps=3, rng=np.random.default_rng(100 + i)
        )
        out[load] = write_recording(synthetic, "phyphox-csv")
    return out


def _run_fits(app) -> list[str]:
    with app.state.db.read() as db:
        ids = list(db.scalars(select(FitJob.id).where(FitJob.status == "queued")))
    return [run_fit_job(app.state.db, app.state.settings, job) for job in ids]


def _queued_pools(app) -> list[int]:
    with app.state.db.read() as db:
        return list(db.scalars(select(PooledFit.id).where(PooledFit.status == "queued")))


def _run_pools(app) -> list[str]:
    return [run_pooled_fit(app.state.db, app.state.settings, p) for p in _queued_pools(app)]


def _day(api, ids, date: str, recordings) -> dict:
    """A test day of the seeded athlete on ``date`` with every recording uploaded."""
    session = api.post(
        "/api/v1/sessions",
        json={"athlete_id": ids["athlete_id"], "machine_id": ids["machine_id"], "test_date": date},
    )
    assert session.status_code == 201, session.text
    return _upload_all(api, session.json()["id"], recordings)


def _upload_all(api, session_id: int, recordings) -> dict:
    uploaded = {}
    for load, data in sorted(recordings.items()):
        response = upload(api, session_id, data, load)
        assert response.status_code == 201, response.text
        uploaded[load] = response.json()["recording"]
    return {"session_id": session_id, "recordings": uploaded}


def _pooled_athlete(app, team, recordings, second_day_recordings) -> dict:
    """Two fitted test days in the plan and their pooled fit landed."""
    ids = seed_session(team.api)
    first = _upload_all(team.api, ids["session_id"], recordings)
    second = _day(team.api, ids, SECOND_DAY, second_day_recordings)
    assert _run_fits(app) == ["done", "done"]
    # the fits landing asked for one pooled fit of the plan's window (a burst shares it)
    assert len(_queued_pools(app)) == 1
    assert _run_pools(app) == ["done"]
    return ids | {"days": [first, second]}


def _pooled(team, ids) -> dict:
    response = team.api.get(f"/api/v1/athletes/{ids['athlete_id']}/pooled-fit")
    assert response.status_code == 200, response.text
    return response.json()


def _width(interval: dict) -> float:
    return interval["high"] - interval["low"]


def test_a_pooled_fit_of_two_days_is_stored_and_narrower_than_each_day(
    app, team_a, recordings, second_day_recordings
) -> None:
    ids = _pooled_athlete(app, team_a, recordings, second_day_recordings)
    pooled = _pooled(team_a, ids)
    assert pooled["status"] == "done" and pooled["stale"] is False
    assert (pooled["window_start"], pooled["window_end"]) == ("2026-01-05", "2026-03-29")
    points = team_a.api.get(f"/api/v1/athletes/{ids['athlete_id']}/progress").json()["points"]
    assert [d["session_id"] for d in pooled["days"]] == [p["session_id"] for p in points]
    for day, point in zip(pooled["days"], points, strict=True):
        # each day's own R is that day's stored fit; the pooled interval is narrower than it
        assert day["own_r"]["value"] == pytest.approx(point["r"]["value"], abs=1e-6)
        assert _width(pooled["r"]) < _width(point["r"])
        assert pooled["r"]["low"] <= pooled["r"]["value"] <= pooled["r"]["high"]
    assert pooled["days"][1]["m_star_kg"]["value"] > pooled["days"][0]["m_star_kg"]["value"]

    with app.state.db.read() as db:
        (run,) = db.scalars(select(PooledFit).where(PooledFit.status == "done"))
        results = {p["session_id"]: p for p in points}
        assert [d["session_id"] for d in run.inputs["days"]] == list(results)
        assert all(isinstance(d["fit_result_id"], int) for d in run.inputs["days"])
        assert run.model_version and run.result["schema_version"] == 1
        assert run.r == pytest.approx(pooled["r"]["value"])
        run_id = run.id
    # a second delivery of the same run changes nothing (idempotent)
    assert run_pooled_fit(app.state.db, app.state.settings, run_id) == "skipped"


def _exclude_a_rep(app, team, ids) -> None:
    rep = ids["days"][1]["recordings"][150.0]["reps"][0]
    assert team.api.patch(f"/api/v1/reps/{rep['id']}", json={"excluded": True}).status_code == 200


def _delete_a_recording(app, team, ids) -> None:
    recording = ids["days"][0]["recordings"][190.0]
    assert team.api.delete(f"/api/v1/recordings/{recording['id']}").status_code == 204


def _change_body_mass(app, team, ids) -> None:
    response = team.api.post(
        f"/api/v1/athletes/{ids['athlete_id']}/anthropometrics",
        json={"measured_on": SECOND_DAY, "body_mass_kg": 88},
    )
    assert response.status_code == 201, response.text


@pytest.mark.parametrize(
    "change", [_exclude_a_rep, _delete_a_recording, _change_body_mass], ids=lambda f: f.__name__
)
def test_a_changed_day_makes_the_pool_stale_requeues_it_and_changes_it(
    app, team_a, recordings, second_day_recordings, change
) -> None:
    ids = _pooled_athlete(app, team_a, recordings, second_day_recordings)
    before = _pooled(team_a, ids)
    with app.state.db.read() as db:
        runs_before = db.scalar(select(func.count()).select_from(PooledFit))

    change(app, team_a, ids)
    during = _pooled(team_a, ids)
    # the old estimate stays, marked stale, while the re-pool waits for the day's re-fit
    assert during["stale"] is True and during["status"] == "queued"
    assert during["r"] == before["r"]
    progress = team_a.api.get(f"/api/v1/athletes/{ids['athlete_id']}/progress").json()
    assert progress["pooled"]["stale"] is True
    (queued,) = _queued_pools(app)
    assert run_pooled_fit(app.state.db, app.state.settings, queued) == "waiting"

    assert _run_fits(app) == ["done"]
    assert _queued_pools(app) == [queued]  # the fit's landing asked for the same run again
    assert _run_pools(app) == ["done"]
    after = _pooled(team_a, ids)
    assert after["stale"] is False and after["status"] == "done"
    assert after["r"] != before["r"]
    changed = [
        (a["m_star_kg"], a["own_r"]) != (b["m_star_kg"], b["own_r"])
        for a, b in zip(after["days"], before["days"], strict=True)
    ]
    assert any(changed)
    with app.state.db.read() as db:
        assert db.scalar(select(func.count()).select_from(PooledFit)) == runs_before + 1


def test_a_day_outside_the_window_leaves_the_pool_alone(
    app, team_a, recordings, second_day_recordings
) -> None:
    ids = _pooled_athlete(app, team_a, recordings, second_day_recordings)
    before = _pooled(team_a, ids)
    _day(team_a.api, ids, OUTSIDE_PLAN, second_day_recordings)
    assert _run_fits(app) == ["done"]
    assert _queued_pools(app) == []
    assert _pooled(team_a, ids) == before


def test_a_coach_chosen_range_is_pooled_on_its_own(
    app, team_a, recordings, second_day_recordings
) -> None:
    ids = _pooled_athlete(app, team_a, recordings, second_day_recordings)
    url = f"/api/v1/athletes/{ids['athlete_id']}/pooled-fit"
    asked = team_a.api.post(url, params={"start": "2026-01-01", "end": "2026-01-31"})
    assert asked.status_code == 202, asked.text
    assert asked.json()["status"] == "queued" and asked.json()["r"] is None
    # one test day in that range: no pool, and it says why
    assert _run_pools(app) == ["failed"]
    ranged = team_a.api.get(url, params={"start": "2026-01-01", "end": "2026-01-31"}).json()
    assert ranged["status"] == "failed" and "needs 2" in ranged["error"]
    assert _pooled(team_a, ids)["status"] == "done"  # the plan's pool is its own
    backwards = team_a.api.post(url, params={"start": "2026-02-01", "end": "2026-01-01"})
    assert backwards.status_code == 422, backwards.text


def test_another_teams_athlete_is_not_found(
    app, team_a, team_b, recordings, second_day_recordings
) -> None:
    ids = _pooled_athlete(app, team_a, recordings, second_day_recordings)
    url = f"/api/v1/athletes/{ids['athlete_id']}/pooled-fit"
    assert team_b.api.get(url).status_code == 404
    assert team_b.api.post(url).status_code == 404
    assert team_b.browser.get(f"/athletes/{ids['athlete_id']}").status_code == 404
    with app.state.db.read() as db:
        assert db.scalar(select(func.count()).select_from(PooledFit)) == 1


def _figure(page: str, name: str) -> dict:
    match = re.search(rf'(?s)<script type="application/json" id="fig-{name}">(.*?)</script>', page)
    assert match is not None, f"no figure {name}"
    return json.loads(html.unescape(match.group(1)))


def test_the_api_and_the_pages_show_the_same_pooled_r(
    app, team_a, recordings, second_day_recordings
) -> None:
    ids = _pooled_athlete(app, team_a, recordings, second_day_recordings)
    progress = team_a.api.get(f"/api/v1/athletes/{ids['athlete_id']}/progress").json()
    pooled = progress["pooled"]
    assert pooled == _pooled(team_a, ids)
    r = pooled["r"]

    page = team_a.browser.get(f"/athletes/{ids['athlete_id']}").text
    section = re.search(r'<section id="pooled-r".*?</section>', page, re.S)
    assert section is not None
    text = " ".join(re.sub(r"<[^>]+>", " ", section.group(0)).split())
    assert f"Pooled R {r['value']:.2f} {r['low']:.2f}–{r['high']:.2f}" in text
    for day in pooled["days"]:
        row = re.search(rf'<tr data-session="{day["session_id"]}">.*?</tr>', section.group(0), re.S)
        assert row is not None and f"{day['own_r']['value']:.2f}" in row.group(0)

    # the R chart's band across the plan window at the pooled R, beside each day's own R
    traces = _figure(page, "progress")["data"]
    (line,) = [t for t in traces if t["name"] == "pooled R"]
    assert line["y"] == pytest.approx([r["value"], r["value"]])
    assert line["x"][0] == pooled["window_start"]
    (band,) = [t for t in traces if t["name"] == "pooled R 95 % interval"]
    assert min(band["y"]) == pytest.approx(r["low"]) and max(band["y"]) == pytest.approx(r["high"])
    (days,) = [t for t in traces if t["name"] == "R"]
    assert len(days["y"]) == 2

    # the overview's R is the pooled R where it covers the latest test, and says so
    overview = team_a.api.get("/api/v1/team/overview").json()
    (ann,) = [a for a in overview["athletes"] if a["athlete_id"] == ids["athlete_id"]]
    assert ann["r_source"] == "pooled" and ann["r"] == r
    assert ann["day_r"] == progress["points"][-1]["r"]
    home = team_a.browser.get("/").text
    assert f"{r['value']:.2f}" in home


def _repool(app, athlete_id: int, window, change=None) -> None:
    """Ask for the window's pool again, after ``change(db)`` in the same transaction."""
    with app.state.db.write() as db:
        if change is not None:
            change(db)
        pooling.request(db, athlete_id, window)


def test_the_worker_pools_from_the_stored_fits_and_refits_a_day_that_has_none(
    app, team_a, recordings, second_day_recordings
) -> None:
    ids = _pooled_athlete(app, team_a, recordings, second_day_recordings)
    before = _pooled(team_a, ids)
    with app.state.db.read() as db:
        (run,) = db.scalars(select(PooledFit).where(PooledFit.status == "done"))
        window = (run.window_start, run.window_end)
        first_fit = run.inputs["days"][0]["fit_result_id"]
        stored = db.get(FitResult, first_fit).result
    assert stored["schema_version"] == 3 and stored["r_profile"]["rise"]

    def store(result):
        return lambda db: setattr(db.get(FitResult, first_fit), "result", result)

    # the worker reads the stored R profile: one moved by 0.05 in R is not what the day's
    # reps give (engine.pooled's row check), and the run says so instead of pooling it
    rise = stored["r_profile"]["rise"]
    moved = stored | {"r_profile": stored["r_profile"] | {"rise": rise[5:] + rise[-1:] * 5}}
    _repool(app, ids["athlete_id"], window, store(moved))
    assert _run_pools(app) == ["failed"]
    assert "differs from its fit's profile" in _pooled(team_a, ids)["error"]

    # a day stored before the R profile was kept (version 2) is fitted again: the same pool
    old = {k: v for k, v in stored.items() if k != "r_profile"} | {"schema_version": 2}
    _repool(app, ids["athlete_id"], window, store(old))
    assert _run_pools(app) == ["done"]
    again = _pooled(team_a, ids)
    for key in ("value", "low", "high"):
        assert again["r"][key] == pytest.approx(before["r"][key], abs=1e-4)
    for a, b in zip(again["days"], before["days"], strict=True):
        assert a["m_star_kg"]["value"] == pytest.approx(b["m_star_kg"]["value"], rel=1e-4)

    # a rep excluded with the day's re-fit left for later: its stored fit is of other reps,
    # so the pool fits the day on the reps it offers now
    rep = ids["days"][1]["recordings"][150.0]["reps"][0]

    def exclude(db):
        ingest.set_rep_excluded(db, team_a.team_id, rep["id"], excluded=True, refit=False)

    _repool(app, ids["athlete_id"], window, exclude)
    assert _run_pools(app) == ["done"]
    refitted = _pooled(team_a, ids)
    assert refitted["days"][0]["own_r"] == before["days"][0]["own_r"]
    assert refitted["days"][1]["own_r"] != before["days"][1]["own_r"]


def test_only_a_fit_landing_and_the_invalidation_function_repool() -> None:
    """Pools are re-requested where a day's fit lands (fitting.py) and where its inputs
    change (invalidation.py), nowhere else: no second invalidation path."""
    app_dir = pathlib.Path(__file__).resolve().parents[2] / "app"
    users = {
        path.relative_to(app_dir).as_posix()
        for path in app_dir.rglob("*.py")
        if re.search(r"\bdays_changed\b", path.read_text())
    }
    assert users == {"sessions/fitting.py", "sessions/invalidation.py", "sessions/pooling.py"}
