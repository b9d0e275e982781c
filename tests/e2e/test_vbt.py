"""Velocity-based training in a real browser (issue 15, items 4 and 7).

The velocity loss the test-day page shows for each set is the API's for that recording;
the athlete page's zones, load form (also without JavaScript) and rep history pass
axe-core and fit a 375 px phone.
"""

from __future__ import annotations

import re

import pytest

from tests.e2e.conftest import axe_violations, charts_drawn, log_in, shoot

pytestmark = pytest.mark.browser

LOSSES = ("mean-first-to-last", "mean-best-to-last", "peak-first-to-last", "peak-best-to-last")


def _first_athlete_and_session(pg) -> tuple[str, str]:
    athlete = pg.locator("table tbody th a").first.get_attribute("href")
    pg.goto(athlete)
    session = pg.locator("#test-days tbody th a").first.get_attribute("href")
    return athlete, session


def test_the_velocity_loss_shown_is_the_apis(page, server):
    log_in(page, server)
    _athlete, session = _first_athlete_and_session(page)
    page.goto(session)
    charts_drawn(page)
    session_id = int(session.rsplit("/", 1)[1])
    api = page.request.get(f"/api/v1/sessions/{session_id}/recordings")
    assert api.ok, api.text()
    by_id = {rec["id"]: rec for rec in api.json()}
    shown = page.locator(".velocity-loss")
    assert shown.count() == len(by_id), "one velocity loss per recording"
    compared = 0
    for i in range(shown.count()):
        line = shown.nth(i)
        loss = by_id[int(line.get_attribute("data-recording"))]["velocity_loss"]
        if loss is None:
            assert line.get_attribute("data-mean-first-to-last") is None
            assert "–" in line.inner_text()
            continue
        api_values = {
            "mean-first-to-last": loss["mean"]["first_to_last_percent"],
            "mean-best-to-last": loss["mean"]["best_to_last_percent"],
            "peak-first-to-last": loss["peak"]["first_to_last_percent"],
            "peak-best-to-last": loss["peak"]["best_to_last_percent"],
        }
        text = line.inner_text()
        for name in LOSSES:
            expected = f"{api_values[name]:.1f}"
            assert line.get_attribute(f"data-{name}") == expected, name
            assert f"{expected} %" in text, f"{name} {expected} % not shown in {text!r}"
        compared += 1
    assert compared, "no set of the demo's test day shows a velocity loss"
    assert axe_violations(page) == []


def test_zones_load_form_and_history_pass_axe_and_work_without_javascript(page, browser, server):
    log_in(page, server)
    athlete, _session = _first_athlete_and_session(page)
    athlete_id = int(athlete.rsplit("/", 1)[1])
    zones = page.request.get(f"/api/v1/athletes/{athlete_id}/velocity-zones").json()
    assert zones["zones"], "a demo athlete has a load-velocity profile"
    rows = page.locator("#velocity-zones tbody tr")
    assert rows.count() == len(zones["zones"])
    for i, zone in enumerate(zones["zones"]):
        cell = rows.nth(i).locator("[data-low]")
        assert cell.get_attribute("data-low") == f"{zone['low_mean_velocity_m_s']:.2f}"
        assert cell.get_attribute("data-high") == f"{zone['high_mean_velocity_m_s']:.2f}"
    assert page.locator(".day-reps").count() >= 1
    charts_drawn(page)
    assert axe_violations(page) == []

    # the load form without JavaScript: a plain GET form, answered by the page itself
    context = browser.new_context(java_script_enabled=False, base_url=server.url)
    try:
        plain = context.new_page()
        log_in(plain, server)
        plain.goto(athlete)
        plain.get_by_label("Target").select_option("percent_1rm")
        plain.get_by_label("Value").fill("80")
        plain.get_by_role("button", name="Suggest a load").click()
        plain.wait_for_url(re.compile(rf"/athletes/{athlete_id}\?.*value=80"))
        api = plain.request.get(
            f"/api/v1/athletes/{athlete_id}/load-suggestion", params={"percent_1rm": 80}
        ).json()
        shown = plain.locator("#load-suggestion")
        assert float(shown.get_attribute("data-load")) == pytest.approx(api["load"])
        assert f"{api['load']:.1f} kg" in shown.inner_text()
    finally:
        context.close()
    page.goto(f"{athlete}?target=percent_1rm&value=80")  # axe on the answered form too
    assert page.locator("#load-suggestion").is_visible()
    charts_drawn(page)
    assert axe_violations(page) == []


@pytest.mark.parametrize("which", ["athlete", "session"])
def test_vbt_parts_fit_a_375_px_phone(phone, server, which):
    log_in(phone, server)
    athlete, session = _first_athlete_and_session(phone)
    phone.goto(f"{athlete}?target=mean_velocity&value=0.5" if which == "athlete" else session)
    if phone.locator(".plot[data-figure]").count():
        charts_drawn(phone)
    part = "#velocity-zones" if which == "athlete" else ".velocity-loss"
    assert phone.locator(part).first.is_visible()
    width = phone.evaluate("document.documentElement.scrollWidth")
    assert width <= 375, f"the {which} page is {width} px wide on a 375 px phone"
    shoot(phone, f"phone-vbt-{which}")
