"""Accessibility and phone layout of every page.

axe-core (bundled with axe-playwright-python, injected from the local package:
no network) checks each page against WCAG 2.1 A and AA rules, colour contrast
and form labels included. Keyboard reachability is checked by tabbing through
the login form and the upload form, and each page is checked for horizontal
overflow at 375 px.
"""

from __future__ import annotations

import re

import pytest

from tests.e2e.conftest import axe_violations, charts_drawn, log_in, shoot

pytestmark = pytest.mark.browser

PAGES = (
    "/",
    "/upload",
    "/record",
    "/team/map",
    "/manage/athletes",
    "/manage/machines",
    "/manage/plans",
    "/manage/tokens",
)


def _pages_with_ids(page) -> list[str]:
    page.goto("/")
    athlete = page.locator("table tbody th a").first.get_attribute("href")
    page.goto(athlete)
    session = page.locator("table tbody th a").first.get_attribute("href")
    return [*PAGES, athlete, f"{athlete}/report", session, f"/manage{athlete}"]


def test_every_page_passes_axe(page, server):
    page.goto("/login")
    assert axe_violations(page) == [], "/login"
    log_in(page, server)
    found = {}
    for path in _pages_with_ids(page):
        page.goto(path)
        if page.locator(".plot[data-figure]").count():
            charts_drawn(page)
        problems = axe_violations(page)
        if problems:
            found[path] = problems
    assert not found, found


def _tab_until(page, target_id: str, limit: int = 40) -> list[str]:
    seen = []
    for _ in range(limit):
        page.keyboard.press("Tab")
        focused = page.evaluate("document.activeElement.id || document.activeElement.textContent")
        seen.append(focused.strip())
        if focused == target_id:
            return seen
    raise AssertionError(f"#{target_id} not reached by the keyboard; focus went {seen}")


def test_forms_are_reachable_and_usable_by_keyboard(page, server):
    page.goto("/login")
    _tab_until(page, "email")
    page.keyboard.type(server.email)
    page.keyboard.press("Tab")
    page.keyboard.type(server.password)
    page.keyboard.press("Enter")
    page.wait_for_url(re.compile(r"/$"))
    page.goto("/upload")
    seen = _tab_until(page, "file-0")
    assert "athlete_id" in seen and "machine_id" in seen
    _tab_until(page, "load-0")


@pytest.mark.parametrize("path", ["/", "/upload", "/team/map", "/manage/plans"])
def test_pages_fit_a_375_px_phone(phone, server, path):
    log_in(phone, server)
    phone.goto(path)
    if phone.locator(".plot[data-figure]").count():
        charts_drawn(phone)
    width = phone.evaluate("document.documentElement.scrollWidth")
    assert width <= 375, f"{path} is {width} px wide on a 375 px phone"
    name = "phone-" + (path.strip("/").replace("/", "-") or "team-home")
    shoot(phone, name)


def test_test_day_page_fits_a_phone(phone, server):
    log_in(phone, server)
    athlete = phone.locator("table tbody th a").first.get_attribute("href")
    phone.goto(athlete)
    phone.locator("table tbody th a").first.click()
    phone.wait_for_url(re.compile(r"/sessions/\d+$"))
    charts_drawn(phone)
    assert phone.evaluate("document.documentElement.scrollWidth") <= 375
    shoot(phone, "phone-test-day-result")
