"""The pages over a real migrated SQLite database: what a coach sees, and what they may not."""

from __future__ import annotations

import json
import re

import pytest
from fastapi.testclient import TestClient

from app.core.config import Settings
from tests.app.web_fixtures import PASSWORD, login, login_form_token, make_app, seed


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    data_dir = tmp_path_factory.mktemp("web")
    settings = Settings(
        env="test", data_dir=data_dir, cookie_secure=False, login_rate_limit="1000/minute"
    )
    application = make_app(settings)
    with application.state.db.write() as db:
        ours = seed(db, "Falcons", "coach@falcons.test")
        theirs = seed(db, "Ravens", "coach@ravens.test", r_values=(0.3, 0.32))
    return application, ours, theirs


@pytest.fixture()
def client(world):
    application, ours, _ = world
    with TestClient(application, base_url="http://127.0.0.1") as c:
        c.csrf = login(c, ours["coach"])
        yield c


def test_pages_need_a_login_and_come_back_after_it(world):
    application, ours, _ = world
    with TestClient(application, base_url="http://127.0.0.1") as c:
        r = c.get(f"/athletes/{ours['athlete']}", follow_redirects=False)
        assert r.status_code == 303
        assert r.headers["location"] == f"/login?next=%2Fathletes%2F{ours['athlete']}"
        form = {"csrf_token": login_form_token(c)}
        bad = c.post("/login", data=form | {"email": ours["coach"], "password": "wrong password"})
        assert bad.status_code == 401 and "wrong e-mail or password" in bad.text
        assert f'value="{ours["coach"]}"' in bad.text  # the e-mail typed is kept
        ok = c.post(
            "/login",
            data=form | {"email": ours["coach"], "password": PASSWORD, "next": "//evil.test/x"},
            follow_redirects=False,
        )
        assert ok.headers["location"] == "/"  # never off-site


def test_team_home_lists_latest_estimates_and_judges_the_change(client):
    html = client.get("/").text
    assert "Falcons Ann" in html and "Ravens Ann" not in html
    assert "0.55" in html and "0.50–0.60" in html  # latest R with its interval
    assert "270" in html  # latest M*: 150 + 20 * 6
    assert "M* rose by 120.0 kg: larger than the measurement noise" in html
    assert "R moved by 0.10" in html or "R rose by 0.10" in html
    assert "2026-02-16" in html


def test_session_page_shows_reps_result_and_charts(world, client):
    _, ours, _ = world
    html = client.get(f"/sessions/{ours['sessions'][1]}").text
    assert "set-60kg.csv" in html and "phyphox" in html
    assert "Exclude rep 1" in html and "Include rep 2" in html
    assert "Good fit: the model follows every rep." in html
    figures = dict(
        re.findall(r'<script type="application/json" id="fig-([^"]+)">(.*?)</script>', html)
    )
    assert {"fit", "profile"} <= set(figures)
    assert '"60 kg model"' in figures["fit"] and "100 kg rep 1" in figures["fit"]
    assert '"e1RM 178 kg"' in figures["profile"]
    assert "<script>" not in html and "onclick" not in html  # no inline scripts (CSP)
    status = client.get(f"/sessions/{ours['sessions'][1]}/fit.json").json()
    assert status == {"status": "done", "error": None}


def test_progress_and_report_show_bands_phases_and_velocity_changes(world, client):
    _, ours, _ = world
    html = client.get(f"/athletes/{ours['athlete']}").text
    assert "Winter block" in html
    assert '"Hypertrophy"' in html and '"R 95 % interval"' in html
    assert "Mean velocity at 60 kg" in html and "typical error" in html
    report = client.get(f"/athletes/{ours['athlete']}/report").text
    assert "Athlete report: Falcons Ann" in report and "/static/css/print.css" in report


def _figure(html: str, name: str) -> dict:
    found = re.search(rf'<script type="application/json" id="fig-{name}">(.*?)</script>', html)
    assert found, name
    return json.loads(found.group(1))


def test_team_map_is_r_against_m_star_per_kg_with_both_intervals(world, client):
    _, ours, _ = world
    html = client.get("/team/map").text
    (ann,) = client.get("/api/v1/team/overview").json()["athletes"]
    (dot,) = _figure(html, "map")["data"]
    assert dot["meta"] == {"athlete_id": ours["athlete"]} and dot["name"] == "Falcons Ann"
    per_kg = ann["m_star_per_kg_interval"]
    assert dot["x"] == [pytest.approx(per_kg["value"])] and dot["y"] == [ann["r"]["value"]]
    assert per_kg["value"] == pytest.approx(270 / 70)  # M* 270 kg, body mass 70 kg
    assert dot["error_x"]["arrayminus"] == [pytest.approx(per_kg["value"] - per_kg["low"])]
    assert dot["error_y"]["array"] == [pytest.approx(ann["r"]["high"] - ann["r"]["value"])]
    assert "text" not in dot or not dot.get("text")  # no label drawn on the plot
    legend = re.search(r'<ol class="map-legend" id="map-legend">(.*?)</ol>', html, re.S).group(1)
    assert "Falcons Ann" in legend and f"{per_kg['value']:.2f}" in legend
    assert "M* per kg of body mass" in html and "3.86" in html  # the leaderboard


def test_the_athlete_page_draws_their_own_model_curves(world, client):
    _, ours, _ = world
    html = client.get(f"/athletes/{ours['athlete']}").text
    points = client.get(f"/api/v1/athletes/{ours['athlete']}/progress").json()["points"]
    latest = points[-1]
    traces = _figure(html, "model-map")["data"]
    assert [t["name"] for t in traces[:4]] == [
        "model R = 0",
        "model R = 0.5",
        "model R = 1",
        f"model at the fitted R = {latest['r']['value']:.2f}",
    ]
    days = traces[4]
    assert days["name"] == f"test of {latest['test_date']}"
    loads = latest["mean_velocity_by_load"]
    assert days["text"] == [f"{lv['load_kg']:g} kg" for lv in loads]  # a dot per load
    assert days["y"] == [pytest.approx(lv["mean_peak_velocity_m_s"]) for lv in loads]
    assert days["x"] == [pytest.approx(lv["mean_time_to_peak_s"]) for lv in loads]
    # the athlete's own curves: their body mass and latest M*, on their machine
    assert "body mass (70 kg)" in html and "M* (270 kg)" in html and "Sled 30" in html


def test_team_home_is_a_table_of_training_numbers_changes_and_seasons(world, client):
    _, ours, _ = world
    (ann,) = client.get("/api/v1/team/overview").json()["athletes"]
    assert ann["plan_name"] == "Winter block" and ann["phase"] == "Strength"
    assert ann["plan_start_test_date"] == "2026-01-05"
    assert ann["m_star_since_plan_start"]["delta"] == pytest.approx(120.0)
    assert [p["test_date"] for p in ann["season"]] == ["2026-01-05", "2026-02-16"]
    at_start = ann["one_rm_at_start_kg"]
    assert at_start["value"] == pytest.approx(1.3 * 270) and at_start["low"] is None
    html = client.get("/").text
    row = re.search(rf'<tr data-athlete="{ours["athlete"]}".*?</tr>', html, re.S).group(0)
    assert f"{at_start['value']:.0f}" in row and "95 % interval not determined" in row
    assert "Winter block" in row and "Strength" in row
    assert row.count('<svg class="spark"') == 2  # R and the training number over the season
    assert 'data-kind="increase"' in row and "+120.0 kg" in row
    assert "since 2026-01-05" in row
    assert 'href="/help/estimates#m-star"' in html


def test_team_home_filters_without_javascript(client):
    shown = client.get("/", params={"plan": "Winter block", "phase": "Strength"}).text
    assert "Falcons Ann" in shown and "1 of 1 athletes shown" in shown
    none = client.get("/", params={"plan": "-"}).text
    assert "Falcons Ann</a>" not in none and "0 of 1 athletes shown" in none
    assert "No athlete matches these filters." in none


def test_the_help_page_explains_r_and_the_three_1rms_with_sources(client):
    html = client.get("/help/estimates").text
    for anchor in ("r", "m-star", "training-1rm", "e1rm", "sources", "intervals"):
        assert f'id="{anchor}"' in html, anchor
    assert "the number to train from" in html and "not determined" in html
    assert "Treers" in html and "Pareja-Blanco" in html


def test_another_teams_ids_answer_404_on_every_page(world, client):
    _, _, theirs = world
    for url in (
        f"/sessions/{theirs['sessions'][0]}",
        f"/sessions/{theirs['sessions'][0]}/fit.json",
        f"/athletes/{theirs['athlete']}",
        f"/athletes/{theirs['athlete']}/report",
        f"/manage/athletes/{theirs['athlete']}",
        f"/export/athletes/{theirs['athlete']}/reps.csv",
        f"/manage/machines?edit={theirs['machine']}",
        f"/manage/plans?edit={theirs['plan']}",
    ):
        assert client.get(url).status_code == 404, url
    r = client.post(
        f"/sessions/{theirs['sessions'][0]}/reps/{theirs['rep']}",
        data={"csrf_token": client.csrf, "excluded": "1"},
    )
    assert r.status_code == 404


def test_writes_need_the_csrf_token(client):
    r = client.post("/manage/machines", data={"name": "No token"})
    assert r.status_code == 403
    assert "No token" not in client.get("/manage/machines").text


def test_management_forms_keep_values_and_name_the_field(client):
    r = client.post(
        "/manage/athletes",
        data={"csrf_token": client.csrf, "name": "Bo", "body_mass_kg": "5", "measured_on": ""},
    )
    assert r.status_code == 422
    assert 'value="Bo"' in r.text and 'aria-invalid="true"' in r.text
    r = client.post(
        "/manage/athletes",
        data={
            "csrf_token": client.csrf,
            "name": "Bo",
            "body_mass_kg": "82.5",
            "limb_length_m": "0.5",
            "moment_arm_ratio": "0.075",
        },
    )
    assert r.status_code == 200 and "Edit Bo" in r.text
    r = client.post(
        "/manage/plans",
        data={
            "csrf_token": client.csrf,
            "name": "Spring",
            "start_date": "2026-04-01",
            "end_date": "2026-03-01",
        },
    )
    assert r.status_code == 422 and "end_date is before start_date" in r.text


def test_api_token_is_shown_once_and_can_be_revoked(client):
    r = client.post("/manage/tokens", data={"csrf_token": client.csrf, "name": "Team sheet"})
    token = re.search(r'id="new-token">(lp_[^<]+)<', r.text).group(1)
    assert r.headers["cache-control"] == "no-store"
    again = client.get("/manage/tokens").text
    assert "Team sheet" in again and token not in again
    token_id = re.search(r"/manage/tokens/(\d+)/revoke", again).group(1)
    client.post(f"/manage/tokens/{token_id}/revoke", data={"csrf_token": client.csrf})
    assert "revoked" in client.get("/manage/tokens").text


def test_exports_are_csv_of_our_team(world, client):
    _, ours, _ = world
    r = client.get("/export/team/fits.csv")
    assert r.headers["content-type"].startswith("text/csv")
    assert "Falcons Ann" in r.text and "Ravens" not in r.text
    reps = client.get(f"/export/athletes/{ours['athlete']}/reps.csv").text
    assert reps.count("\n") >= 8


def test_plotly_is_served_locally_from_the_package(client):
    import plotly

    r = client.get("/vendor/plotly.min.js")
    assert r.status_code == 200 and len(r.content) > 1_000_000
    assert r.headers["content-type"].startswith("text/javascript")
    assert (
        client.get(
            "/vendor/plotly.min.js", headers={"If-None-Match": r.headers["etag"]}
        ).status_code
        == 304
    )
    page = client.get("/team/map").text
    assert f"/vendor/plotly.min.js?v={plotly.__version__}" in page
    assert "cdn" not in page.lower()
    assert client.get("/static/js/charts.js").status_code == 200


def test_logout_ends_the_session(world):
    application, ours, _ = world
    with TestClient(application, base_url="http://127.0.0.1") as c:
        csrf = login(c, ours["coach"])
        c.post("/logout", data={"csrf_token": csrf})
        assert c.get("/", follow_redirects=False).status_code == 303


def test_no_template_has_an_inline_script_or_handler():
    """The CSP allows scripts from 'self' only: every script is a file or a JSON data block."""
    import pathlib

    root = pathlib.Path(__file__).resolve().parents[2] / "templates"
    for path in root.rglob("*.html"):
        text = path.read_text()
        for tag in re.findall(r"<script\b[^>]*>", text):
            assert "src=" in tag or 'type="application/json"' in tag, (path.name, tag)
        assert not re.search(r"\son[a-z]+\s*=", text), path.name
        assert "javascript:" not in text, path.name


def test_pages_name_the_thigh_length_one_way_and_a_machines_ramp_once(world, client):
    _, ours, _ = world
    for path in (f"/athletes/{ours['athlete']}/report", f"/manage/athletes/{ours['athlete']}"):
        html = client.get(path).text
        assert "Thigh length [m]" in html, path
        assert "Limb length" not in html and "Thigh [m]" not in html, path
    assert "Sled 30 (30° ramp)</option>" in client.get("/upload").text
    session = client.get(f"/sessions/{ours['sessions'][0]}").text
    assert "Sled 30 (30° ramp), start knee angle" in session


def test_a_machine_label_gives_the_ramp_angle_unless_the_name_does():
    from types import SimpleNamespace as Machine

    from app.web.templating import machine_label

    assert machine_label(Machine(name="Leg press (30° ramp)", ramp_angle_deg=30.0)) == (
        "Leg press (30° ramp)"
    )
    assert machine_label(Machine(name="Sled", ramp_angle_deg=45.0)) == "Sled (45° ramp)"
    assert machine_label(Machine(name="Sled 130°", ramp_angle_deg=30.0)) == "Sled 130° (30° ramp)"
