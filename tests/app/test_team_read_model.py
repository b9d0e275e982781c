"""The team's read model (issue 13 items 2 and 4): the API and the pages give the same numbers
and verdicts, and a fit that is not good is flagged wherever its R or M* is shown and kept out
of the trends, the smallest worthwhile changes and the leaderboards (SQLite and PostgreSQL)."""

from __future__ import annotations

import csv
import datetime as dt
import html as html_lib
import io
import json
import re

import numpy as np
import pytest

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

START = dt.date(2026, 1, 5)
MESSAGES = {
    "good": "Good fit: the model follows every rep.",
    "poor_fit": "Poor fit: the model does not follow the reps; should not be trusted.",
}
LB_220_KG = 220 * 0.45359237  # 99.79 kg: the same plate as 100 kg


def _rep(index: int, load: float, mean_v: float) -> Rep:
    t = np.linspace(0.0, 0.8, 9)
    return Rep(
        index=index,
        start_s=2.0 * index,
        end_s=2.0 * index + 0.8,
        peak_velocity_m_s=1.4 - load / 200,
        time_to_peak_s=0.4,
        mean_velocity_m_s=mean_v,
        mean_propulsive_velocity_m_s=mean_v,
        duration_s=0.8,
        displacement_m=mean_v * 0.8,
        t_s=t,
        v_m_s=t,
    )


def _day(db, athlete, machine, week, *, fit=None, velocities=(), body_mass=None, load=100.0):
    """A test day ``week`` weeks after START; ``fit`` = (R, M*, quality) or None (not fitted)."""
    s = TestSession(
        team_id=athlete.team_id,
        athlete_id=athlete.id,
        machine_id=machine.id,
        test_date=START + dt.timedelta(weeks=week),
        rep_count=len(velocities),
        mean_peak_velocity_m_s=1.0 + 0.01 * athlete.id,
        mean_time_to_peak_s=0.4,
        body_mass_kg=body_mass,
    )
    if velocities:
        rec = Recording(
            original_filename=f"{athlete.name}-{week}.csv",
            sha256=f"{athlete.id}-{week}".ljust(64, "0"),
            content=b"t,a\n",
            size_bytes=4,
            format="phyphox",
            sample_rate_hz=100.0,
            load_kg=load,
            rep_count=len(velocities),
            mean_velocity_m_s=float(np.mean(velocities)),
        )
        rec.reps = [_rep(i, load, v) for i, v in enumerate(velocities)]
        s.recordings.append(rec)
    if fit is not None:
        r, m, _quality = fit
        s.fit_status = "done"
        s.fit_r, s.fit_r_low, s.fit_r_high = r, r - 0.03, r + 0.03
        s.fit_m_star_kg, s.fit_m_star_low_kg, s.fit_m_star_high_kg = m, m - 6, m + 6
        s.e1rm_kg = m - 10
        s.fitted_at = dt.datetime(2026, 3, 1, tzinfo=dt.UTC)
    db.add(s)
    db.flush()
    if fit is not None:
        job = FitJob(session_id=s.id, status="done")
        db.add(job)
        db.flush()
        db.add(
            FitResult(
                job_id=job.id,
                session_id=s.id,
                model_version="test",
                result={
                    "quality": fit[2],
                    "message": MESSAGES[fit[2]],
                    # the 1RM from the start angle, as engine.day stores it
                    "one_rm_at_start_angle_kg": {
                        "estimate": AT_START * fit[1],
                        "ci95": [AT_START * (fit[1] - 6), AT_START * (fit[1] + 6)],
                    },
                },
                inputs={},
                r=fit[0],
                m_star_kg=fit[1],
            )
        )
    return s


#: The seeded fits' 1RM from the start angle per kg of M* (a stand-in for the engine's ratio).
AT_START = 1.4


def _athlete(db, team_id, name, mass=80.0, measured_on=START):
    a = Athlete(team_id=team_id, name=name)
    a.anthropometrics = [
        Anthropometrics(
            measured_on=measured_on, body_mass_kg=mass, limb_length_m=0.48, moment_arm_ratio=0.075
        )
    ]
    db.add(a)
    db.flush()
    return a


def _seed(app, team_id: int, *, gestures_m_star: float = 292.0) -> dict[str, int]:
    """Ann (three good days and an unfitted one before any measure), Bob and Dan (good days),
    and Cat, whose latest fit is the hand-gesture recording: R 0.00, M* 292 kg, a poor fit."""
    with app.state.db.write() as db:
        machine = Machine(team_id=team_id, name="Sled 30", ramp_angle_deg=30.0)
        db.add(machine)
        db.flush()
        ann = _athlete(db, team_id, "Ann", mass=70.0, measured_on=START + dt.timedelta(days=3))
        _day(db, ann, machine, 0, velocities=(0.70, 0.72))  # before her first measure
        _day(db, ann, machine, 1, fit=(0.40, 150.0, "good"), body_mass=70.0,
             velocities=(0.80, 0.82, 0.81), load=LB_220_KG)  # fmt: skip
        _day(db, ann, machine, 4, fit=(0.45, 160.0, "poor_fit"), body_mass=70.0,
             velocities=(0.20, 0.95))  # fmt: skip
        _day(db, ann, machine, 8, fit=(0.60, 210.0, "good"), body_mass=70.0,
             velocities=(0.95, 0.97, 0.96))  # fmt: skip
        bob = _athlete(db, team_id, "Bob", mass=90.0)
        _day(db, bob, machine, 1, fit=(0.50, 200.0, "good"), body_mass=90.0, velocities=(0.7,))
        _day(db, bob, machine, 8, fit=(0.52, 205.0, "good"), body_mass=90.0, velocities=(0.7,))
        cat = _athlete(db, team_id, "Cat", mass=60.0)
        _day(db, cat, machine, 1, fit=(0.55, 140.0, "good"), body_mass=60.0, velocities=(0.9,))
        _day(db, cat, machine, 8, fit=(0.0, gestures_m_star, "poor_fit"), body_mass=60.0,
             velocities=(0.3,))  # fmt: skip
        dan = _athlete(db, team_id, "Dan", mass=85.0)
        _day(db, dan, machine, 8, fit=(0.35, 280.0, "good"), body_mass=85.0, velocities=(0.6,))
        db.flush()
        refresh_athletes(db, team_id=team_id)
        return {"ann": ann.id, "bob": bob.id, "cat": cat.id, "dan": dan.id}


def _text(page: str) -> str:
    """The page's text: tags dropped, entities decoded, white space collapsed."""
    return " ".join(html_lib.unescape(re.sub(r"<[^>]+>", " ", page)).split())


def _block(page: str, tag: str, attr: str, value: object) -> str:
    """The text of the first ``<tag attr="value">`` element of ``page``."""
    match = re.search(rf'(?s)<{tag}[^>]*{attr}="{value}"[^>]*>(.*?)</{tag}>', page)
    assert match, f'no <{tag} {attr}="{value}">'
    return _text(match.group(1))


def _figure(page: str, name: str) -> dict:
    match = re.search(rf'(?s)<script type="application/json" id="fig-{name}">(.*?)</script>', page)
    assert match, f"no figure {name}"
    return json.loads(html_lib.unescape(match.group(1)))


def _fmt(value: float | None, digits: int) -> str:
    return "–" if value is None else f"{value:.{digits}f}"


def test_the_api_and_the_pages_give_the_same_numbers_and_verdicts(app, team_a) -> None:
    ids = _seed(app, team_a.team_id)
    overview = team_a.api.get("/api/v1/team/overview").json()
    progress = team_a.api.get(f"/api/v1/athletes/{ids['ann']}/progress").json()
    home = team_a.browser.get("/").text
    page = team_a.browser.get(f"/athletes/{ids['ann']}").text
    board = team_a.browser.get("/team/map").text

    # the team home: every athlete's numbers, quality and verdicts as the API gives them
    t = overview["thresholds"]
    assert progress["thresholds"] == t  # one team, one set of thresholds
    assert f"R {t['r']:.2f}, M* {t['m_star_kg']:.1f} kg" in _text(home)
    for a in overview["athletes"]:
        row = _block(home, "tr", "data-athlete", a["athlete_id"])
        assert _fmt(a["r"]["value"], 2) in row and _fmt(a["m_star_kg"]["value"], 0) in row
        assert f"95 %: {_fmt(a['r']['low'], 2)}–{_fmt(a['r']['high'], 2)}" in row
        for verdict in (a["r_verdict"], a["m_star_verdict"]):
            assert verdict is None or verdict["sentence"] in row
        assert a["trend_note"] is None or a["trend_note"] in row
        assert ("not a good fit" in row) == (a["quality"] != "good")
    judged = [a for a in overview["athletes"] if a["m_star_verdict"]]
    assert {a["name"] for a in judged} == {"Ann", "Bob"}
    # Ann's previous fit is poor: her latest good fit is judged against her first good one,
    # the same verdict as the progress's last change
    ann = next(a for a in overview["athletes"] if a["athlete_id"] == ids["ann"])
    assert ann["m_star_verdict"] == progress["points"][-1]["m_star_change"]
    assert ann["r_verdict"] == progress["points"][-1]["r_change"]

    # the progress page: each day's numbers and quality, each change and velocity verdict
    for point in progress["points"]:
        row = _block(page, "tr", "data-session", point["session_id"])
        assert _fmt(point["r"]["value"], 2) in row
        assert _fmt(point["m_star_kg"]["value"], 0) in row
        assert _fmt(point["e1rm_kg"], 0) in row
        fitted = point["r"]["value"] is not None
        assert ("not a good fit" in row) == (fitted and point["quality"] != "good")
        if point["m_star_change"]:
            li = _block(page, "li", "data-session", point["session_id"])
            assert point["m_star_change"]["sentence"] in li
            assert point["r_change"]["sentence"] in li
    assert [p["m_star_change"] is not None for p in progress["points"]] == [
        False,
        False,
        False,
        True,
    ]
    assert progress["velocity_changes"]
    for change in progress["velocity_changes"]:
        assert change["sentence"] in _block(page, "li", "data-load", change["load_kg"])
    velocity = _figure(page, "velocity")
    api_loads = {lv["load_kg"] for p in progress["points"] for lv in p["mean_velocity_by_load"]}
    assert {trace["name"] for trace in velocity["data"]} == {f"{x:g} kg" for x in api_loads}
    for trace in velocity["data"]:
        load = float(trace["name"].removesuffix(" kg"))
        api_means = [
            lv["mean_velocity_m_s"]
            for p in progress["points"]
            for lv in p["mean_velocity_by_load"]
            if lv["load_kg"] == load
        ]
        assert trace["y"] == pytest.approx(api_means)

    # the leaderboards: the API's good latest fits, ranked; the others named as left out
    good = sorted(
        (a for a in overview["athletes"] if a["quality"] == "good"),
        key=lambda a: a["m_star_kg"]["value"],
        reverse=True,
    )
    section = _block(board, "section", "aria-labelledby", "board-m_star")
    ranked = re.findall(r"(\d+) (Ann|Bob|Cat|Dan) (\d+)", section)
    assert [(name, int(m)) for _, name, m in ranked] == [
        (a["name"], round(a["m_star_kg"]["value"])) for a in good
    ]
    per_kg = _block(board, "section", "aria-labelledby", "board-m_star_per_kg")
    for a in good:
        assert f"{a['m_star_per_kg']:.2f}" in per_kg


def test_a_poor_fit_is_flagged_everywhere_and_ranks_nowhere(app, team_a) -> None:
    ids = _seed(app, team_a.team_id)
    overview = team_a.api.get("/api/v1/team/overview").json()
    cat = next(a for a in overview["athletes"] if a["name"] == "Cat")
    assert cat["quality"] == "poor_fit" and cat["quality_message"].startswith("Poor fit")
    assert cat["previous_quality"] == "good"
    assert cat["r_change"] is None and cat["m_star_change_kg"] is None
    assert cat["trend_note"] == "not judged: the latest fit is not good (poor fit)"
    assert overview["thresholds"]["fits_left_out"] == 1
    assert overview["thresholds"]["fits_used"] == 3

    home = _block(team_a.browser.get("/").text, "tr", "data-athlete", ids["cat"])
    assert "⚠ not a good fit: poor fit" in home and "M* rose" not in home

    board = team_a.browser.get("/team/map").text
    for key in ("m_star", "m_star_per_kg", "r"):
        assert "Cat" not in _block(board, "section", "aria-labelledby", f"board-{key}")
        assert "Cat" not in json.dumps(_figure(board, f"board-{key}"))
    assert "1 athlete left out: their latest fit is not good." in _text(board)
    assert "Cat : ⚠ not a good fit: poor fit" in _block(board, "ul", "id", "left-out")
    # on the team map, an open marker named so
    (cat_dot,) = [t for t in _figure(board, "map")["data"] if t["meta"]["athlete_id"] == ids["cat"]]
    assert cat_dot["name"] == "Cat (not a good fit)"
    assert cat_dot["marker"]["symbol"].endswith("-open")

    for path in (f"/athletes/{ids['cat']}", f"/athletes/{ids['cat']}/report"):
        page = team_a.browser.get(path).text
        assert "⚠ not a good fit: poor fit" in page
        assert "1 fit that is not good left out of the changes" in _text(page)
        progress_traces = _figure(page, "progress")["data"]
        crosses = [t for t in progress_traces if t["name"].startswith("not a good fit")]
        assert [t["y"] for t in crosses] == [[0.0], [292.0]]
        bands = [t for t in progress_traces if t["name"] in ("R", "M*")]
        assert all(len(t["y"]) == 1 for t in bands)  # the good day only


def test_the_team_thresholds_ignore_a_fit_that_is_not_good(app, team_a) -> None:
    """The issue's 1000 kg case: a poor fit's M* 1650 kg moved every athlete's SWC."""
    _seed(app, team_a.team_id, gestures_m_star=1650.0)
    wild = team_a.api.get("/api/v1/team/overview").json()["thresholds"]
    with app.state.db.write() as db:
        cat = db.query(TestSession).filter(TestSession.fit_m_star_kg == 1650.0).one()
        cat.fit_m_star_kg = 292.0
    tame = team_a.api.get("/api/v1/team/overview").json()["thresholds"]
    assert wild == tame
    # 0.2 x SD of the good latest M* (Ann 210, Bob 205, Dan 280)
    assert wild["m_star_kg"] == pytest.approx(0.2 * float(np.std([210, 205, 280], ddof=1)))


def test_progress_days_carry_quality_and_changes_skip_a_poor_day(app, team_a) -> None:
    ids = _seed(app, team_a.team_id)
    progress = team_a.api.get(f"/api/v1/athletes/{ids['ann']}/progress").json()
    points = progress["points"]
    assert [p["quality"] for p in points] == [None, "good", "poor_fit", "good"]
    assert progress["fits_left_out"] == 1
    # the last good day is compared with the first good day, not with the poor one between
    change = points[3]["m_star_change"]
    assert change["delta"] == pytest.approx(60.0)
    assert change["kind"] == "increase" and change["sentence"].startswith("M* rose by 60.0 kg")
    assert points[2]["m_star_change"] is None


def test_the_three_rules_the_api_and_pages_once_disagreed_on(app, team_a) -> None:
    ids = _seed(app, team_a.team_id)
    points = team_a.api.get(f"/api/v1/athletes/{ids['ann']}/progress").json()["points"]
    # velocity per load: 220 lb (99.79 kg) and 100 kg are one load, rounded to 0.5 kg
    assert [lv["load_kg"] for p in points for lv in p["mean_velocity_by_load"]] == [100.0] * 4
    (first_good,) = points[1]["mean_velocity_by_load"]
    assert first_good["reps"] == 3 and first_good["mean_velocity_m_s"] == pytest.approx(0.81)
    # measures valid on a day before the first measure: the earliest (the fit's rule)
    assert points[0]["body_mass_kg"] == 70.0
    # the velocity verdict compares the good days only (the poor day's 0.20 and 0.95 out)
    (velocity,) = team_a.api.get(f"/api/v1/athletes/{ids['ann']}/progress").json()[
        "velocity_changes"
    ]
    assert velocity["load_kg"] == 100.0
    assert velocity["delta"] == pytest.approx(0.96 - 0.81)


def test_the_csvs_carry_athlete_id_and_the_fits_their_quality(app, team_a) -> None:
    ids = _seed(app, team_a.team_id)
    fits = list(csv.DictReader(io.StringIO(team_a.api.get("/api/v1/export/fits.csv").text)))
    by_name = {}
    for row in fits:
        by_name.setdefault(row["athlete"], []).append(row)
    assert [r["quality"] for r in by_name["Cat"]] == ["good", "poor_fit"]
    assert by_name["Cat"][1]["quality_message"].startswith("Poor fit")
    assert {r["athlete_id"] for r in by_name["Ann"]} == {str(ids["ann"])}
    page_csv = team_a.browser.get(f"/export/athletes/{ids['cat']}/fits.csv").text
    assert [r["quality"] for r in csv.DictReader(io.StringIO(page_csv))] == ["good", "poor_fit"]
    reps = list(csv.DictReader(io.StringIO(team_a.api.get("/api/v1/export/reps.csv").text)))
    assert {(r["athlete"], r["athlete_id"]) for r in reps} == {
        (name.capitalize(), str(i)) for name, i in ids.items()
    }


def test_a_new_fit_of_a_day_brings_its_own_verdict(app, team_a) -> None:
    """Verdicts are read once per fit (app.team.read_model.fit_verdicts): a re-fit that lands
    replaces the one shown, however often the old one was read."""
    ids = _seed(app, team_a.team_id)
    for _ in range(2):
        (cat,) = [a for a in team_a.api.get("/api/v1/team/overview").json()["athletes"]
                  if a["athlete_id"] == ids["cat"]]  # fmt: skip
        assert cat["quality"] == "poor_fit"
    with app.state.db.write() as db:
        s = db.query(TestSession).filter(TestSession.fit_m_star_kg == 292.0).one()
        job = FitJob(session_id=s.id, status="done")
        db.add(job)
        db.flush()
        db.add(
            FitResult(
                job_id=job.id,
                session_id=s.id,
                model_version="test",
                result={"quality": "good", "message": MESSAGES["good"]},
                inputs={},
                r=0.58,
                m_star_kg=150.0,
            )
        )
        s.fit_r, s.fit_m_star_kg = 0.58, 150.0
        s.fitted_at = dt.datetime(2026, 3, 2, tzinfo=dt.UTC)
    overview = team_a.api.get("/api/v1/team/overview").json()
    (cat,) = [a for a in overview["athletes"] if a["athlete_id"] == ids["cat"]]
    assert cat["quality"] == "good" and cat["m_star_verdict"] is not None
    assert overview["thresholds"]["fits_left_out"] == 0
    assert "Cat" in _block(team_a.browser.get("/team/map").text, "section", "aria-labelledby",
                           "board-m_star")  # fmt: skip


def test_a_fit_awaiting_its_refit_reads_stale_in_the_api_and_the_pages(app, team_a) -> None:
    ids = _seed(app, team_a.team_id)
    with app.state.db.write() as db:
        s = db.query(TestSession).filter(TestSession.fit_m_star_kg == 205.0).one()
        s.fit_status = "queued"  # its inputs changed: the old estimate stays until the new one
        bob_day = s.id
    (bob,) = [a for a in team_a.api.get("/api/v1/team/overview").json()["athletes"]
              if a["athlete_id"] == ids["bob"]]  # fmt: skip
    assert bob["stale"] is True and bob["m_star_kg"]["value"] == 205.0
    points = team_a.api.get(f"/api/v1/athletes/{ids['bob']}/progress").json()["points"]
    assert [p["stale"] for p in points] == [False, True]
    assert "stale — re-fitting" in _block(team_a.browser.get("/").text, "tr", "data-athlete",
                                          ids["bob"])  # fmt: skip
    page = team_a.browser.get(f"/athletes/{ids['bob']}").text
    assert "stale — re-fitting" in _block(page, "tr", "data-session", bob_day)
    others = [a for a in team_a.api.get("/api/v1/team/overview").json()["athletes"]
              if a["athlete_id"] != ids["bob"]]  # fmt: skip
    assert not any(a["stale"] for a in others)


def test_the_training_1rm_plan_phase_season_and_change_since_the_plans_start(app, team_a) -> None:
    """The overview reads each latest fit's stored 1RM from the start angle, the plan and the
    phase of the last test, the season of the plan's window, and judges the latest good fit
    against the plan's first good one; the progress carries each day's 1RM too."""
    ids = _seed(app, team_a.team_id)
    with app.state.db.write() as db:
        plan = TrainingPlan(
            team_id=team_a.team_id,
            name="Block A",
            start_date=START + dt.timedelta(weeks=1),
            end_date=START + dt.timedelta(weeks=10),
        )
        middle = START + dt.timedelta(weeks=5)
        plan.phases = [
            PlanPhase(name="Base", start_date=plan.start_date, end_date=middle),
            PlanPhase(name="Peak", start_date=middle + dt.timedelta(1), end_date=plan.end_date),
        ]
        db.add(plan)
        db.flush()
        db.get(Athlete, ids["ann"]).plan_id = plan.id
    athletes = {a["name"]: a for a in team_a.api.get("/api/v1/team/overview").json()["athletes"]}
    ann, bob = athletes["Ann"], athletes["Bob"]
    assert ann["one_rm_at_start_kg"] == {
        "value": pytest.approx(AT_START * 210.0),
        "low": pytest.approx(AT_START * 204.0),
        "high": pytest.approx(AT_START * 216.0),
    }
    assert (ann["plan_name"], ann["phase"]) == ("Block A", "Peak")
    # the plan's window holds weeks 1, 4 and 8 (week 0 is before it and not fitted)
    assert [(p["m_star_kg"], p["good"]) for p in ann["season"]] == [
        (150.0, True), (160.0, False), (210.0, True)
    ]  # fmt: skip
    assert ann["season"][-1]["one_rm_at_start_kg"] == pytest.approx(AT_START * 210.0)
    assert ann["plan_start_test_date"] == (START + dt.timedelta(weeks=1)).isoformat()
    since = ann["m_star_since_plan_start"]
    assert since["delta"] == pytest.approx(60.0) and since["kind"] == "increase"
    assert ann["r_since_plan_start"]["delta"] == pytest.approx(0.20)
    # without a plan: no change since its start, the season is the twelve weeks to the last test
    assert bob["plan_name"] is None and bob["m_star_since_plan_start"] is None
    assert [p["m_star_kg"] for p in bob["season"]] == [200.0, 205.0]
    points = team_a.api.get(f"/api/v1/athletes/{ids['ann']}/progress").json()["points"]
    assert [p["one_rm_at_start_kg"]["value"] for p in points] == [
        None, pytest.approx(AT_START * 150.0), pytest.approx(AT_START * 160.0),
        pytest.approx(AT_START * 210.0),
    ]  # fmt: skip
    home = _block(team_a.browser.get("/").text, "tr", "data-athlete", ids["ann"])
    assert f"{AT_START * 210.0:.0f}" in home and "Block A" in home and "+60.0 kg" in home
