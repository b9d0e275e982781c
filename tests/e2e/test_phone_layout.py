"""Pages where they broke at 375 px and on a single test (issue 15, item 5), measured in Chromium.

The navigation collapses to one row on a phone; the test-day title keeps its date on one
line; a table wider than the phone says that it scrolls; the progress chart's phase labels
stay apart; the upload form's file rows are one line each; a single-test athlete's progress
chart ticks dates, not milliseconds, and shows the day's interval. The demo's test days lie
before today, inside its plan.
"""

from __future__ import annotations

import datetime as dt
import re
import time

import pytest

from tests.e2e.conftest import charts_drawn, log_in

pytestmark = pytest.mark.browser

FIT_TIMEOUT_S = 240
#: One row: the brand and the menu button (44 px targets) with the bar's padding.
COLLAPSED_HEADER_MAX_PX = 70


def _first_athlete(pg) -> str:
    pg.goto("/")
    return pg.locator("table tbody th a").first.get_attribute("href")


def test_the_navigation_collapses_to_one_row_on_a_phone(phone, server):
    log_in(phone, server)
    header = phone.locator(".site-header").bounding_box()
    assert header["height"] <= COLLAPSED_HEADER_MAX_PX, header
    upload = phone.get_by_role("link", name="Upload", exact=True)
    assert not upload.is_visible()
    phone.get_by_text("Menu", exact=True).click()
    assert upload.is_visible()
    assert phone.get_by_role("button", name="Log out").is_visible()
    upload.click()
    phone.wait_for_url(re.compile(r"/upload$"))
    assert phone.locator(".site-header").bounding_box()["height"] <= COLLAPSED_HEADER_MAX_PX


def test_the_navigation_is_open_on_a_desktop(page, server):
    log_in(page, server)
    assert page.get_by_role("link", name="Team map", exact=True).is_visible()
    assert page.get_by_role("button", name="Log out").is_visible()
    assert not page.get_by_text("Menu", exact=True).is_visible()
    assert page.locator(".site-header").bounding_box()["height"] <= 80


def test_the_test_day_title_keeps_its_date_on_one_line(phone, server):
    log_in(phone, server)
    phone.goto(_first_athlete(phone))
    phone.locator("#test-days tbody th a").first.click()
    phone.wait_for_url(re.compile(r"/sessions/\d+$"))
    lines = phone.evaluate(
        """() => {
          const h1 = document.querySelector('h1');
          const walker = document.createTreeWalker(h1, NodeFilter.SHOW_TEXT);
          for (let node = walker.nextNode(); node; node = walker.nextNode()) {
            const m = node.data.match(/\\d{4}-\\d{2}-\\d{2}/);
            if (!m) continue;
            const range = document.createRange();
            range.setStart(node, m.index);
            range.setEnd(node, m.index + m[0].length);
            const tops = new Set([...range.getClientRects()].map(r => Math.round(r.top)));
            return tops.size;
          }
          return -1;
        }"""
    )
    assert lines == 1, f"the title's date runs over {lines} lines"


def test_a_table_wider_than_the_phone_says_that_it_scrolls(phone, server):
    log_in(phone, server)
    checked = 0
    for path in (_first_athlete(phone), "/team/map"):
        phone.goto(path)
        phone.wait_for_load_state("load")
        wraps = phone.evaluate(
            """() => [...document.querySelectorAll('.table-wrap')].map(w => {
                 const cue = w.previousElementSibling;
                 const shown = cue && cue.classList.contains('scroll-cue')
                   && cue.getBoundingClientRect().height > 0 ? cue.textContent : null;
                 return {overflows: w.scrollWidth > w.clientWidth + 1, cue: shown,
                         focusable: w.tabIndex === 0};
               })"""
        )
        for wrap in wraps:
            if wrap["overflows"]:
                assert wrap["cue"] and "scroll" in wrap["cue"].lower(), (path, wrap)
                assert wrap["focusable"], "a keyboard reaches the hidden columns too"
                checked += 1
            else:
                assert wrap["cue"] is None, (path, wrap)
    assert checked, "the test days table is wider than a phone: it must carry the cue"


def test_the_leaderboards_show_their_values_whole_on_a_phone(phone, server):
    log_in(phone, server)
    phone.goto("/team/map")
    boards = phone.locator("section[aria-labelledby^='board-'] .table-wrap")
    assert boards.count() >= 1
    for i in range(boards.count()):
        fits = boards.nth(i).evaluate("w => w.scrollWidth <= w.clientWidth + 1")
        assert fits, f"leaderboard {i} is clipped inside its scroll box"


def test_the_progress_charts_phase_labels_stay_apart_on_a_phone(phone, server):
    log_in(phone, server)
    phone.goto(_first_athlete(phone))
    charts_drawn(phone)
    boxes = phone.locator("#plot-progress").evaluate(
        """el => (el.layout.annotations || []).map((a, i) => [a, i])
             .filter(([a]) => a.name === 'phase')
             .map(([a, i]) => {
               const r = el.querySelector(`.annotation[data-index="${i}"]`)
                 .getBoundingClientRect();
               return {text: a.text, left: r.left, right: r.right, top: r.top, bottom: r.bottom};
             })"""
    )
    assert len(boxes) >= 2, boxes
    for i, a in enumerate(boxes):
        for b in boxes[i + 1 :]:
            apart = (
                a["right"] <= b["left"]
                or b["right"] <= a["left"]
                or a["bottom"] <= b["top"]
                or b["bottom"] <= a["top"]
            )
            assert apart, f"{a['text']!r} runs into {b['text']!r}: {a} {b}"


def test_the_upload_forms_file_rows_take_one_line_on_a_phone(phone, server):
    log_in(phone, server)
    phone.goto("/upload")
    file_box = phone.locator("#file-0").bounding_box()
    load_box = phone.locator("#load-0").bounding_box()
    assert abs(file_box["y"] + file_box["height"] - load_box["y"] - load_box["height"]) <= 4
    assert phone.locator(".file-row").first.bounding_box()["height"] <= 100
    assert phone.get_by_label("Load of file 1").count() == 1  # still named for a screen reader
    for option in phone.locator("#machine_id option").all_inner_texts()[1:]:
        assert len(re.findall(r"\d+\s*°", option)) == 1, f"the ramp angle twice: {option!r}"


def test_the_demos_test_days_lie_before_today_inside_the_plan(page, server):
    log_in(page, server)
    sessions = page.request.get("/api/v1/sessions?limit=200").json()["items"]
    plans = page.request.get("/api/v1/plans").json()
    plans = plans["items"] if isinstance(plans, dict) else plans
    last = max(dt.date.fromisoformat(s["test_date"]) for s in sessions)
    assert last <= dt.date.today()
    for plan in plans:
        assert dt.date.fromisoformat(plan["end_date"]) >= last, plan


def _fitted(progress: dict) -> bool:
    day = progress["points"][0]
    return day["fit_status"] == "done" and not day["stale"] and day["r"]["value"] is not None


@pytest.fixture()
def single_test_athlete(page, server):
    """A new athlete with one fitted test day (two loads), deleted afterwards."""
    from engine.params import Athlete, Lift, Machine
    from engine.synthetic import synthesize_set
    from engine.synthetic_writers import write_recording

    log_in(page, server)
    api = page.request
    login = api.post(
        "/api/v1/auth/login", data={"email": server.email, "password": server.password}
    )
    headers = {"X-CSRF-Token": login.json()["csrf_token"]}
    machine_id = api.get("/api/v1/machines").json()["items"][0]["id"]
    athlete = api.post(
        "/api/v1/athletes",
        data={
            "name": "Single Test",
            "sex": "male",
            "anthropometrics": {"measured_on": "2026-01-01", "body_mass_kg": 80},
        },
        headers=headers,
    )
    assert athlete.ok, athlete.text()
    athlete_id = athlete.json()["id"]
    session = api.post(
        "/api/v1/sessions",
        data={"athlete_id": athlete_id, "machine_id": machine_id, "test_date": "2026-11-02"},
        headers=headers,
    )
    assert session.ok, session.text()
    session_id = session.json()["id"]
    model = Athlete(body_mass_kg=80.0, one_rm_kg=220.0, fast_fraction=0.55)
    for load in (100, 150):
        data = write_recording(
            synthesize_set(model, Machine(), Lift(float(load)), n_reps=3), "phyphox-csv"
        )
        sent = api.post(
            f"/api/v1/sessions/{session_id}/recordings",
            multipart={
                "file": {"name": f"{load}kg.csv", "mimeType": "text/csv", "buffer": data},
                "load_kg": str(load),
            },
            headers=headers,
        )
        assert sent.ok, sent.text()
    # the day's fit of both files has landed (not one of the first file alone, then stale)
    deadline = time.monotonic() + FIT_TIMEOUT_S
    while not _fitted(api.get(f"/api/v1/athletes/{athlete_id}/progress").json()):
        assert time.monotonic() < deadline, f"no fit in {FIT_TIMEOUT_S} s"
        time.sleep(1)
    yield athlete_id
    deleted = api.delete(f"/api/v1/athletes/{athlete_id}", headers=headers)
    assert deleted.ok, deleted.text()


def test_a_single_test_athletes_progress_chart_ticks_dates_and_shows_the_interval(
    page, single_test_athlete
):
    page.goto(f"/athletes/{single_test_athlete}")
    charts_drawn(page)
    for chart in ("#plot-progress", "#plot-velocity"):
        ticks = page.locator(f"{chart} .xaxislayer-above text").all_text_contents()
        assert ticks, f"{chart}'s date axis has ticks"
        for tick in ticks:
            assert ":" not in tick and re.search(r"\d", tick), f"{chart}: not a date: {tick!r}"
    # the day's interval is drawn: an error bar on R and on M*
    assert page.locator("#plot-progress g.errorbar path").count() >= 2
