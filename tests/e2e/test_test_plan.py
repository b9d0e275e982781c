"""Plan a test in a real browser (issue 16, item 1): the athlete's page links the plan, the
plan page passes axe-core and fits a 375 px phone, and an edited load is re-predicted
through the API as the coach types (static/js/test_plan.js)."""

from __future__ import annotations

import re

import pytest

from tests.e2e.conftest import axe_violations, log_in, shoot

pytestmark = pytest.mark.browser


def _open_plan(pg, server) -> None:
    log_in(pg, server)
    athlete = pg.locator("table tbody th a").first.get_attribute("href")
    pg.goto(athlete)
    pg.get_by_role("link", name="Plan a test").click()
    pg.wait_for_url(re.compile(r"/athletes/\d+/test-plan"))
    pg.locator("#plan-sets").wait_for()


def test_an_edited_load_is_predicted_as_the_coach_types(page, server):
    _open_plan(page, server)
    assert axe_violations(page) == []
    first = page.locator("#plan-sets input[name=load]").first
    before = page.locator("[data-plan=r-width]").inner_text()
    asked = float(first.input_value()) + 7.3  # between two of the machine's loads
    with page.expect_response(re.compile(r"/api/v1/athletes/\d+/test-plan$")) as answer:
        first.fill(f"{asked:g}")
    plan = answer.value.json()
    assert answer.value.ok and plan["edited"] is True, plan
    loaded = plan["sets"][0]["load"]
    assert loaded != asked  # rounded to what the machine takes
    cell = page.locator("#plan-sets [data-cell=load]").first
    page.wait_for_function(
        "([el, text]) => el.textContent === text",
        arg=[cell.element_handle(), f"{loaded:.2f}".rstrip("0").rstrip(".")],
    )
    width = f"± {plan['predicted_widths']['fast_fraction'] / 2:.3f}".rstrip("0").rstrip(".")
    assert page.locator("[data-plan=r-width]").inner_text() == width
    assert page.locator("#plan-replaced").is_visible()
    assert before  # the page showed a prediction before the edit


def test_the_plan_page_fits_a_phone(phone, server):
    _open_plan(phone, server)
    width = phone.evaluate("document.documentElement.scrollWidth")
    assert width <= 375, f"the plan page is {width} px wide on a 375 px phone"
    shoot(phone, "phone-test-plan")
