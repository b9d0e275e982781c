"""Plan a test (issue 16, item 1): a machine's load increments, the plan's API and page."""

from __future__ import annotations

import numpy as np
from sqlalchemy import select

from app.models import FitJob, TestSession
from app.sessions.fitting import run_fit_job
from engine.params import Athlete, Lift, Machine
from engine.planning import AthleteState, LoadIncrements, plan_test, predict_widths
from engine.synthetic import PhoneArtifacts, synthesize_set, write_recording
from tests.app.conftest import seed_session, upload


def test_machines_carry_their_load_increments(app, team_a) -> None:
    api = team_a.api
    default = api.post("/api/v1/machines", json={"name": "Stack"}).json()
    increments = (default["load_unit"], default["stack_step"], default["plate_sizes"])
    assert increments == ("kg", 5.0, None)
    plated = api.post(
        "/api/v1/machines",
        json={"name": "Sled", "load_unit": "lb", "plate_sizes": [45, 25, 10, 5], "load_base": 0},
    )
    assert plated.status_code == 201, plated.text
    assert (plated.json()["stack_step"], plated.json()["plate_sizes"]) == (None, [45, 25, 10, 5])
    both = {"name": "Both", "stack_step": 5, "plate_sizes": [10]}
    assert api.post("/api/v1/machines", json=both).status_code == 422
    upside_down = {"name": "Odd", "load_base": 100, "load_max": 50}
    assert api.post("/api/v1/machines", json=upside_down).status_code == 422
    # an update to a stack replaces the plates; a null clears the lightest load
    changed = api.patch(
        f"/api/v1/machines/{plated.json()['id']}", json={"stack_step": 10, "load_base": None}
    )
    assert changed.status_code == 200, changed.text
    body = changed.json()
    assert (body["stack_step"], body["plate_sizes"], body["load_base"]) == (10.0, None, None)


def test_the_machine_form_saves_plates(app, team_a) -> None:
    form = {
        "name": "Plates",
        "ramp_angle_deg": "45",
        "chair_mass_kg": "20",
        "friction_n": "0",
        "load_unit": "kg",
        "stack_step": "",
        "plate_sizes": "20, 10 5;2.5",
        "load_base": "",
        "load_max": "300",
        "notes": "",
        "csrf_token": team_a.csrf,
    }
    browser = team_a.browser
    assert 'name="plate_sizes"' in browser.get("/manage/machines").text
    saved = browser.post(
        "/manage/machines", data=form, headers=team_a.cookie_headers(), follow_redirects=False
    )
    assert saved.status_code == 303, saved.text[:500]
    items = team_a.api.get("/api/v1/machines").json()["items"]
    machine = next(m for m in items if m["name"] == "Plates")
    assert (machine["plate_sizes"], machine["stack_step"], machine["load_max"]) == (
        [20, 10, 5, 2.5],
        None,
        300,
    )
    bad = form | {"name": "Neither", "plate_sizes": ""}
    refused = browser.post("/manage/machines", data=bad, headers=team_a.cookie_headers())
    assert refused.status_code == 422
    assert "stack step or plate sizes" in refused.text


# --- the plan's API ---------------------------------------------------------------------------


def _athlete(api, **fields) -> int:
    body = {"name": "Bea", "sex": "female", "birth_year": 1996} | fields
    body.setdefault("anthropometrics", {"measured_on": "2026-01-01", "body_mass_kg": 70})
    created = api.post("/api/v1/athletes", json=body)
    assert created.status_code == 201, created.text
    return created.json()["id"]


def _machine(api, **fields) -> dict:
    created = api.post("/api/v1/machines", json={"name": "M"} | fields)
    assert created.status_code == 201, created.text
    return created.json()


def _plan(api, athlete_id: int, **body):
    return api.post(f"/api/v1/athletes/{athlete_id}/test-plan", json=body)


def _multiple_of(value: float, step: float) -> bool:
    return abs(value / step - round(value / step)) < 1e-6


def test_the_plan_rounds_to_a_stack_step_in_kg_and_lb(app, team_a) -> None:
    api = team_a.api
    athlete = _athlete(api)
    kg = _machine(api, name="Stack kg", stack_step=7.5, load_max=300)
    answer = _plan(api, athlete, machine_id=kg["id"])
    assert answer.status_code == 200, answer.text
    plan = answer.json()
    loads = [s["load"] for s in plan["sets"]]
    assert plan["unit"] == "kg" and len(loads) >= 2 and loads == sorted(loads)
    assert all(_multiple_of(x, 7.5) for x in loads), loads
    assert all(x <= plan["heaviest_start"] for x in loads)
    assert plan["athlete_state"]["source"] == "prior" and plan["replaced"] is None
    widths = plan["predicted_widths"]
    assert 0 < widths["fast_fraction"] <= 1 and widths["one_rm_kg"] > 0

    lb = _machine(api, name="Stack lb", load_unit="lb", stack_step=15)
    in_lb = _plan(api, athlete, machine_id=lb["id"]).json()
    assert in_lb["unit"] == "lb"
    assert all(_multiple_of(s["load"], 15) for s in in_lb["sets"]), in_lb["sets"]
    # the same loads asked in kg: the machine's lb steps, shown in kg
    as_kg = _plan(api, athlete, machine_id=lb["id"], unit="kg").json()
    assert [s["load"] for s in as_kg["sets"]] == [
        round(s["load"] * 0.45359237, 2) for s in in_lb["sets"]
    ]


def test_the_plan_rounds_to_plate_pairs_and_a_coach_edit(app, team_a) -> None:
    api = team_a.api
    athlete = _athlete(
        api, sex="male", anthropometrics={"measured_on": "2026-01-01", "body_mass_kg": 90}
    )
    plates = _machine(api, name="Plates", load_unit="lb", plate_sizes=[45, 25], load_base=0)
    recommended = _plan(api, athlete, machine_id=plates["id"]).json()
    top = recommended["heaviest_start"]
    # pairs of 45 and 25 lb: every load is a sum of 90s and 50s
    loadable = sorted({a * 90 + b * 50 for a in range(12) for b in range(12)})
    assert all(s["load"] in loadable for s in recommended["sets"]), recommended["sets"]
    asked = [0.4 * top + 13, 5 * top]  # one between two loads, one the athlete cannot start

    def nearest(x: float) -> int:
        return min((y for y in loadable if y <= top), key=lambda y: abs(y - x))

    edit = [{"load": asked[0], "reps": 3}, {"load": asked[1], "reps": 2}]
    answer = _plan(api, athlete, machine_id=plates["id"], protocol=edit)
    assert answer.status_code == 200, answer.text
    plan = answer.json()
    assert plan["edited"] is True and plan["replaced"]["sets"] == recommended["sets"]
    assert [(s["load"], s["reps"]) for s in plan["sets"]] == [
        (nearest(asked[0]), 3),
        (nearest(asked[1]), 2),
    ]
    assert plan["total_reps"] == 5
    too_heavy = _machine(api, name="Heavy", load_unit="lb", stack_step=20, load_base=1000)
    refused = _plan(api, athlete, machine_id=too_heavy["id"])
    assert refused.status_code == 422, refused.text  # its lightest load is above the 90 %
    assert refused.json()["error"]["field"] == "machine_id"
    assert "lightest load" in refused.json()["error"]["message"]


def test_a_prediction_agrees_with_the_engine(app, team_a, recordings) -> None:
    """A fitted athlete (fixed-seed synthetic phone sets): the plan starts from the fit and
    its prediction is engine.planning's for the same state, machine and protocol."""
    api = team_a.api
    ids = seed_session(api)
    for load in sorted(recordings):
        assert upload(api, ids["session_id"], recordings[load], load).status_code == 201
    database, settings = app.state.db, app.state.settings
    with database.read() as db:
        jobs = list(db.scalars(select(FitJob.id).where(FitJob.status == "queued")))
    assert [run_fit_job(database, settings, job) for job in jobs] == ["done"]
    plan = _plan(api, ids["athlete_id"], machine_id=ids["machine_id"], knee_angle_deg=80).json()
    state = plan["athlete_state"]
    assert (state["source"], state["session_id"]) == ("fit", ids["session_id"])
    with database.read() as db:
        fitted = db.get(TestSession, ids["session_id"])
        athlete = AthleteState(
            fitted.fit_r,
            fitted.fit_m_star_kg,
            fitted.body_mass_kg,
            (fitted.fit_r_low, fitted.fit_r_high),
            (fitted.fit_m_star_low_kg, fitted.fit_m_star_high_kg),
        )
    assert state["fast_fraction"] == round(athlete.fast_fraction, 4)
    expected = plan_test(athlete, LoadIncrements.stack(5.0), machine=Machine(), knee_angle_deg=80)
    assert [s["load_kg"] for s in plan["sets"]] == [round(p.load_kg, 3) for p in expected.loads]
    assert abs(plan["predicted_widths"]["fast_fraction"] - expected.widths.fast_fraction) < 1e-4
    edit = [{"load": 100, "reps": 4}, {"load": 160, "reps": 4}]
    edited = _plan(
        api, ids["athlete_id"], machine_id=ids["machine_id"], knee_angle_deg=80, protocol=edit
    ).json()
    widths = predict_widths([100, 160], [4, 4], athlete, knee_angle_deg=80)
    assert abs(edited["predicted_widths"]["fast_fraction"] - widths.fast_fraction) < 1e-4
    assert abs(edited["predicted_widths"]["one_rm_kg"] - widths.one_rm_kg) < 0.01
    assert edited["replaced"]["sets"] == plan["sets"]
    # the test day's page links the plan where the engine found R undetermined by the loads
    verdict = api.get(f"/api/v1/sessions/{ids['session_id']}/fit").json()["result"]["result"]
    test_day = team_a.browser.get(f"/sessions/{ids['session_id']}").text
    limited = verdict["engine_verdict"]["quality"] == "r_undetermined"
    assert ('id="plan-next-test"' in test_day) == limited


def test_a_test_day_whose_protocol_left_r_undetermined_points_to_the_plan(app, team_a) -> None:
    """One noisy rep at one load (a fixed-seed phone set at 50 Hz) leaves R undetermined by the
    protocol: below the fit's sentence the test day's page points to the plan, for that day's
    machine and start angle."""
    athlete = Athlete(body_mass_kg=80, one_rm_kg=250, fast_fraction=0.5)
    phone = PhoneArtifacts(sample_rate_hz=50.0, noise_m_s2=0.3)
    one_rep = synthesize_set(
        athlete, Machine(), Lift(150.0), n_reps=1, artifacts=phone, rng=np.random.default_rng(1)
    )
    api = team_a.api
    ids = seed_session(api)
    data = write_recording(one_rep, "phyphox-csv")
    assert upload(api, ids["session_id"], data, 150.0).status_code == 201
    database, settings = app.state.db, app.state.settings
    with database.read() as db:
        jobs = list(db.scalars(select(FitJob.id).where(FitJob.status == "queued")))
    assert [run_fit_job(database, settings, job) for job in jobs] == ["done"]
    verdict = api.get(f"/api/v1/sessions/{ids['session_id']}/fit").json()["result"]["result"]
    assert verdict["engine_verdict"]["quality"] == "r_undetermined", verdict["message"]
    page = team_a.browser.get(f"/sessions/{ids['session_id']}").text
    sentence = page.index('id="quality"')
    pointer = page.index('id="plan-next-test"')
    assert sentence < pointer  # the pointer follows the fit's sentence
    knee = round(verdict["start_knee_angle_deg"])
    href = (
        f'href="/athletes/{ids["athlete_id"]}/test-plan?machine_id={ids["machine_id"]}'
        f'&amp;knee_angle_deg={knee}"'
    )
    assert href in page[pointer : pointer + 400]
    plan = team_a.browser.get(
        f"/athletes/{ids['athlete_id']}/test-plan",
        params={"machine_id": ids["machine_id"], "knee_angle_deg": knee},
    )
    assert plan.status_code == 200 and 'id="plan-sets"' in plan.text


def test_the_prior_names_what_is_missing(app, team_a) -> None:
    api = team_a.api
    machine = _machine(api)["id"]
    bare = _athlete(api, name="Cy", sex="other", birth_year=None)
    refused = _plan(api, bare, machine_id=machine)
    assert refused.status_code == 422
    error = refused.json()["error"]
    assert "sex" in error["message"] and "birth year" in error["message"], error
    assert error["field"] == "sex"
    no_age = _plan(api, _athlete(api, name="Flo", birth_year=None), machine_id=machine)
    assert no_age.status_code == 422
    assert no_age.json()["error"]["field"] == "birth_year"
    assert "sex" not in no_age.json()["error"]["message"]
    # the prior follows the norms: a heavier athlete of the same age and sex is planned heavier
    light = _plan(api, _athlete(api, name="Di"), machine_id=machine).json()
    heavy_body = {"measured_on": "2026-01-01", "body_mass_kg": 100}
    heavy = _plan(api, _athlete(api, name="Ed", anthropometrics=heavy_body), machine_id=machine)
    assert heavy.json()["athlete_state"]["one_rm_kg"] > light["athlete_state"]["one_rm_kg"]
    assert heavy.json()["athlete_state"]["source"] == "prior"


def test_another_teams_athlete_or_machine_is_not_found(app, team_a, team_b) -> None:
    mine, theirs = _machine(team_a.api)["id"], _machine(team_b.api)["id"]
    athlete, other = _athlete(team_a.api), _athlete(team_b.api)
    assert _plan(team_a.api, athlete, machine_id=mine).status_code == 200
    for athlete_id, machine_id in ((other, mine), (athlete, theirs), (athlete, 999_999)):
        answer = _plan(team_a.api, athlete_id, machine_id=machine_id)
        assert answer.status_code == 404, answer.text
        assert answer.json()["error"]["code"] == "not_found"


# --- the pages --------------------------------------------------------------------------------


def test_the_plan_page_shows_the_plan_and_predicts_an_edit_without_js(app, team_a, team_b) -> None:
    api, browser = team_a.api, team_a.browser
    athlete = _athlete(api)
    machine = _machine(api, name="Stack", stack_step=2.5)
    plan = _plan(api, athlete, machine_id=machine["id"]).json()
    shown = browser.get(f"/athletes/{athlete}/test-plan?machine_id={machine['id']}")
    assert shown.status_code == 200, shown.text[:500]
    html = shown.text
    assert 'id="plan-sets"' in html and "/static/js/test_plan.js" in html
    for s in plan["sets"]:
        assert f'value="{s["load"]:g}"' in html  # each planned load is an editable row
    assert f"± {plan['predicted_widths']['fast_fraction'] / 2:.3f}" in html
    edited = browser.post(
        f"/athletes/{athlete}/test-plan",
        data={
            "csrf_token": team_a.csrf,
            "machine_id": str(machine["id"]),
            "knee_angle_deg": "70",
            "unit": "kg",
            "action": "predict",
            "load": ["21", "41", ""],
            "reps": ["4", "4", ""],
        },
        headers=team_a.cookie_headers(),
    )
    assert edited.status_code == 200, edited.text[:500]
    expected = _plan(
        api,
        athlete,
        machine_id=machine["id"],
        protocol=[{"load": 21, "reps": 4}, {"load": 41, "reps": 4}],
    ).json()
    assert [s["load"] for s in expected["sets"]] == [20.0, 40.0]  # 2.5 kg steps
    assert f"± {expected['predicted_widths']['fast_fraction'] / 2:.3f}" in edited.text
    assert 'id="plan-replaced"' in edited.text and 'id="plan-replaced" hidden' not in edited.text
    theirs = team_b.browser.get(f"/athletes/{athlete}/test-plan")
    assert theirs.status_code == 404


def test_the_athlete_and_upload_pages_link_the_plan(app, team_a) -> None:
    athlete = _athlete(team_a.api)
    progress = team_a.browser.get(f"/athletes/{athlete}")
    assert f'href="/athletes/{athlete}/test-plan"' in progress.text
    upload_page = team_a.browser.get(f"/upload?athlete_id={athlete}")
    assert 'list="plan-loads"' in upload_page.text and 'id="plan-loads"' in upload_page.text
    assert f'href="/athletes/{athlete}/test-plan"' in upload_page.text
