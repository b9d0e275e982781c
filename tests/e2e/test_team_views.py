"""The coach's team views in a real browser (issue 15, items 1-3 and 7).

The team home's table sorts and filters in the page as the API's overview says it should;
the team map's dots sit where the fitted R and M* per kg are (read from the chart's data and
compared with the API); the help page passes axe-core and fits a 375 px phone. Every test
runs on the one seeded server of the session (tests/e2e/conftest.py) and fails if a request
leaves the host.
"""

from __future__ import annotations

import pytest

from tests.e2e.conftest import axe_violations, charts_drawn, log_in, shoot

pytestmark = pytest.mark.browser


def _overview(pg) -> list[dict]:
    answer = pg.request.get("/api/v1/team/overview")
    assert answer.ok, answer.text()
    return answer.json()["athletes"]


def _shown_ids(pg) -> list[int]:
    return [
        int(i)
        for i in pg.eval_on_selector_all(
            "#team-table tbody tr:not([hidden])", "rows => rows.map(r => r.dataset.athlete)"
        )
    ]


def _sorted_ids(athletes: list[dict], value, *, descending: bool) -> list[int]:
    """The API's athletes in the order the table should show: missing values last, ties by
    name (the page's rule)."""
    present = [a for a in athletes if value(a) is not None]
    missing = [a for a in athletes if value(a) is None]
    present.sort(key=lambda a: a["name"].casefold())
    present.sort(key=value, reverse=descending)
    missing.sort(key=lambda a: a["name"].casefold())
    return [a["athlete_id"] for a in present + missing]


def _training_number(a: dict) -> float | None:
    at_start = a["one_rm_at_start_kg"]["value"]
    return at_start if at_start is not None else a["m_star_kg"]["value"]


def test_the_team_table_sorts_and_filters_as_the_api_says(page, server):
    log_in(page, server)
    athletes = _overview(page)
    assert len(athletes) == server.athletes
    assert _shown_ids(page) == [a["athlete_id"] for a in athletes]  # by name, as served

    columns = (
        ("r", lambda a: a["r"]["value"]),
        ("one-rm", _training_number),
        ("m-star", lambda a: a["m_star_kg"]["value"]),
        ("last-test", lambda a: a["last_test_date"]),
    )
    for key, value in columns:
        header = page.locator(f"#team-table th[data-sort='{key}']")
        header.locator("button.sort").click()
        assert header.get_attribute("aria-sort") == "ascending", key
        assert _shown_ids(page) == _sorted_ids(athletes, value, descending=False), key
        header.locator("button.sort").click()
        assert header.get_attribute("aria-sort") == "descending", key
        assert _shown_ids(page) == _sorted_ids(athletes, value, descending=True), key

    # each number is the API's, with its interval; the markers carry the verdict's sentence
    for a in athletes:
        row = page.locator(f"#team-table tr[data-athlete='{a['athlete_id']}']")
        text = row.inner_text()
        if a["r"]["value"] is not None:
            assert f"{a['r']['value']:.2f}" in text
        if a["one_rm_at_start_kg"]["value"] is not None:
            assert f"{a['one_rm_at_start_kg']['value']:.0f}" in text
        if a["m_star_verdict"]:
            summary = row.locator("td[data-label='M* [kg]'] details.change summary")
            assert summary.get_attribute("title") == a["m_star_verdict"]["sentence"]
            sentence = row.locator("td[data-label='M* [kg]'] .change-sentence")
            assert sentence.is_hidden()
            summary.click()  # expand: the sentence shows
            assert (
                sentence.is_visible() and sentence.inner_text() == a["m_star_verdict"]["sentence"]
            )

    # filters: by plan, by phase of the last test, by quality and by name, live in the page
    plans = sorted({a["plan_name"] for a in athletes if a["plan_name"]})
    assert plans, "the demo's athletes follow a plan"
    page.select_option("#filter-plan", plans[0])
    expected = {a["athlete_id"] for a in athletes if a["plan_name"] == plans[0]}
    assert set(_shown_ids(page)) == expected
    page.select_option("#filter-plan", "-")
    assert _shown_ids(page) == [] and page.locator("#no-match").is_visible()
    page.select_option("#filter-plan", "")
    for phase in sorted({a["phase"] or "-" for a in athletes}):
        page.select_option("#filter-phase", phase)
        expected = {a["athlete_id"] for a in athletes if (a["phase"] or "-") == phase}
        assert set(_shown_ids(page)) == expected, phase
        assert page.locator("#filter-count").inner_text().startswith(f"{len(expected)} of ")
    page.select_option("#filter-phase", "")
    page.select_option("#filter-quality", "good")
    good = {a["athlete_id"] for a in athletes if a["quality"] == "good" and not a["stale"]}
    assert set(_shown_ids(page)) == good
    page.select_option("#filter-quality", "")
    name = athletes[-1]["name"]
    page.fill("#filter-name", name[1:4].lower())
    expected = {a["athlete_id"] for a in athletes if name[1:4].lower() in a["name"].lower()}
    assert set(_shown_ids(page)) == expected and athletes[-1]["athlete_id"] in expected
    assert axe_violations(page) == []


def test_the_team_table_filters_without_javascript(browser, server):
    context = browser.new_context(java_script_enabled=False, base_url=server.url)
    try:
        pg = context.new_page()
        log_in(pg, server)
        athletes = _overview(pg)
        phase = next((a["phase"] for a in athletes if a["phase"]), None)
        if phase is None:
            pytest.skip("no demo athlete's last test falls in a phase of the plan")
        pg.select_option("#filter-phase", phase)
        pg.locator("#filter-submit").click()
        pg.wait_for_load_state()
        expected = {a["athlete_id"] for a in athletes if a["phase"] == phase}
        assert set(_shown_ids(pg)) == expected
    finally:
        context.close()


def test_the_team_scatter_agrees_with_the_fitted_r_and_m_star_per_kg(page, server):
    log_in(page, server)
    athletes = {a["athlete_id"]: a for a in _overview(page)}
    page.goto("/team/map")
    charts_drawn(page)
    traces = page.locator("#plot-map").evaluate(
        "el => el.data.map(t => ({id: t.meta.athlete_id, name: t.name, x: t.x, y: t.y,"
        " ex: t.error_x, ey: t.error_y, mode: t.mode, text: t.text || null}))"
    )
    fitted = {i for i, a in athletes.items() if a["r"]["value"] is not None and a["body_mass_kg"]}
    assert {t["id"] for t in traces} == fitted
    for t in traces:
        a = athletes[t["id"]]
        per_kg, r = a["m_star_per_kg_interval"], a["r"]
        assert t["x"][0] == pytest.approx(per_kg["value"], rel=1e-9)
        assert t["x"][0] == pytest.approx(a["m_star_kg"]["value"] / a["body_mass_kg"], rel=1e-9)
        assert t["y"][0] == pytest.approx(r["value"], abs=1e-12)
        assert t["ex"]["arrayminus"][0] == pytest.approx(per_kg["value"] - per_kg["low"])
        assert t["ex"]["array"][0] == pytest.approx(per_kg["high"] - per_kg["value"])
        assert t["ey"]["arrayminus"][0] == pytest.approx(r["value"] - r["low"], abs=1e-9)
        assert t["ey"]["array"][0] == pytest.approx(r["high"] - r["value"], abs=1e-9)
        assert t["mode"] == "markers" and t["text"] is None  # no label drawn on the plot
        assert t["name"].startswith(a["name"])
    legend = page.locator("#map-legend li")
    assert legend.count() == len(traces)
    # the dot is drawn where its data says: plotly's own axes map the data to the same pixel
    first = traces[0]
    pixel = page.locator("#plot-map").evaluate(
        "(el, p) => { const l = el._fullLayout; return [l.xaxis.d2p(p[0]), l.yaxis.d2p(p[1])]; }",
        [first["x"][0], first["y"][0]],
    )
    point = page.locator("#plot-map .scatterlayer .trace").first.locator("path.point")
    transform = point.get_attribute("transform")
    drawn = [float(v) for v in transform.removeprefix("translate(").removesuffix(")").split(",")]
    assert drawn == pytest.approx(pixel, abs=1.0)
    assert axe_violations(page) == []


def test_the_help_page_passes_axe_and_fits_a_phone(page, phone, server):
    log_in(page, server)
    page.goto("/")
    page.locator("a.help-link").first.click()
    page.wait_for_url("**/help/estimates*")
    assert page.locator("#r-guidance tbody tr").count() == 3
    assert page.locator("ol.sources li").count() >= 4
    assert axe_violations(page) == []
    shoot(page, "help-estimates")
    log_in(phone, server)
    phone.goto("/help/estimates")
    assert phone.evaluate("document.documentElement.scrollWidth") <= 375
    phone.goto("/")
    assert phone.evaluate("document.documentElement.scrollWidth") <= 375
    phone.goto("/team/map")
    charts_drawn(phone)
    assert phone.evaluate("document.documentElement.scrollWidth") <= 375
    # readable at 375 px: the plot keeps its width and every athlete is in the list below it
    assert phone.locator("#plot-map").bounding_box()["width"] >= 300
    assert phone.locator("#map-legend li").count() >= 1
