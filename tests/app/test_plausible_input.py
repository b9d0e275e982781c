"""Plausible input (issue 13, item 5): a load is checked against the athlete's body mass and
best earlier result, refused above a hard bound and confirmed above a soft one; a test day
more than a day ahead is refused (API and upload form).

Before, 1000 kg for an 89 kg athlete was stored and fitted to an M* of 1650 kg.
"""

from __future__ import annotations

import datetime as dt
import re

from sqlalchemy import func, select

from app.models import Recording
from engine import domain
from tests.app.conftest import seed_session, upload


def _athlete_of(team, ids, body_mass_kg: float) -> None:
    """The seeded athlete's measures of the test day's date set to ``body_mass_kg``."""
    response = team.api.post(
        f"/api/v1/athletes/{ids['athlete_id']}/anthropometrics",
        json={"measured_on": "2026-01-01", "body_mass_kg": body_mass_kg},
    )
    assert response.status_code == 201, response.text


def _recordings(app) -> int:
    with app.state.db.read() as db:
        return db.scalar(select(func.count()).select_from(Recording))


def test_an_unlikely_load_is_stored_only_once_confirmed(app, team_a, recordings) -> None:
    ids = seed_session(team_a.api)
    _athlete_of(team_a, ids, 89)
    data = recordings[sorted(recordings)[0]]
    asked = upload(team_a.api, ids["session_id"], data, 1000)
    assert asked.status_code == 422, asked.text
    error = asked.json()["error"]
    assert error["code"] == "needs_confirmation" and error["field"] == "load_kg"
    assert error["message"].startswith("is 1000 kg right? It is 11.2 times Ann's body mass")
    assert _recordings(app) == 0
    confirmed = team_a.api.post(
        f"/api/v1/sessions/{ids['session_id']}/recordings",
        files={"file": ("set.csv", data, "text/csv")},
        data={"load_kg": "1000", "confirm": "true"},
    )
    assert confirmed.status_code == 201, confirmed.text
    assert confirmed.json()["recording"]["load_kg"] == 1000


def test_an_impossible_load_is_refused_even_confirmed(app, team_a, recordings) -> None:
    ids = seed_session(team_a.api)
    _athlete_of(team_a, ids, 89)
    too_much = domain.HARD_LOAD_PER_BODY_MASS * 89 + 1
    refused = team_a.api.post(
        f"/api/v1/sessions/{ids['session_id']}/recordings",
        files={"file": ("set.csv", recordings[sorted(recordings)[0]], "text/csv")},
        data={"load_kg": str(too_much), "confirm": "true"},
    )
    assert refused.status_code == 422
    error = refused.json()["error"]
    assert error["code"] == "invalid" and "more than anyone lifts" in error["message"]
    assert _recordings(app) == 0


def test_earlier_results_widen_the_soft_bound(app, team_a, recordings) -> None:
    """An athlete who has lifted a heavy load is not asked about the next one near it."""
    ids = seed_session(team_a.api)
    _athlete_of(team_a, ids, 60)
    loads = sorted(recordings)  # 110, 150, 190 kg
    heavy = 5.5 * 60  # above 5 body masses (300 kg): asked the first time
    first = upload(team_a.api, ids["session_id"], recordings[loads[0]], heavy)
    assert first.json()["error"]["code"] == "needs_confirmation"
    confirmed = team_a.api.post(
        f"/api/v1/sessions/{ids['session_id']}/recordings",
        files={"file": ("set.csv", recordings[loads[0]], "text/csv")},
        data={"load_kg": str(heavy), "confirm": "true"},
    )
    assert confirmed.status_code == 201
    again = upload(team_a.api, ids["session_id"], recordings[loads[1]], heavy + 10)
    assert again.status_code == 201, again.text  # within 1.5 times the 330 kg lifted


def test_plausible_loads_need_no_confirmation(team_a, recordings) -> None:
    ids = seed_session(team_a.api)  # 80 kg
    for load in sorted(recordings):
        assert upload(team_a.api, ids["session_id"], recordings[load], load).status_code == 201


def test_the_upload_form_asks_to_confirm_and_stores_on_the_second_submit(
    app, team_a, recordings
) -> None:
    ids = seed_session(team_a.api)
    _athlete_of(team_a, ids, 89)
    data = recordings[sorted(recordings)[0]]
    form = {
        "csrf_token": team_a.csrf,
        "session_id": str(ids["session_id"]),
        "unit": "kg",
        "load": "1000",
    }
    files = [("file", ("set.csv", data, "text/csv"))]
    asked = team_a.browser.post("/upload", data=form, files=files, follow_redirects=False)
    assert asked.status_code == 422
    assert "is 1000 kg right?" in asked.text and 'name="confirm_loads"' in asked.text
    assert _recordings(app) == 0
    confirmed = team_a.browser.post(
        "/upload", data=form | {"confirm_loads": "1"}, files=files, follow_redirects=False
    )
    assert confirmed.status_code == 303, confirmed.text
    assert _recordings(app) == 1


def test_a_test_day_two_days_ahead_is_refused_on_the_upload_form(team_a, recordings) -> None:
    ids = seed_session(team_a.api)
    ahead = (dt.date.today() + dt.timedelta(days=domain.TEST_DATE_AHEAD_DAYS + 1)).isoformat()
    form = {
        "csrf_token": team_a.csrf,
        "athlete_id": str(ids["athlete_id"]),
        "machine_id": str(ids["machine_id"]),
        "test_date": ahead,
        "unit": "kg",
        "load": "110",
    }
    files = [("file", ("set.csv", recordings[sorted(recordings)[0]], "text/csv"))]
    refused = team_a.browser.post("/upload", data=form, files=files, follow_redirects=False)
    assert refused.status_code == 422
    assert re.search(r"test date: \d{4}-\d\d-\d\d is in the future", refused.text)
