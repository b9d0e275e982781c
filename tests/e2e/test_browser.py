"""A coach's session in a real browser against the real app, with screenshots of every page."""

from __future__ import annotations

import re

import pytest

from tests.e2e.conftest import charts_drawn, log_in, shoot

pytestmark = pytest.mark.browser

FIT_TIMEOUT_MS = 120_000


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    """Phyphox CSVs of three reps at 100 and 150 kg, from the engine's phone-recording simulator."""
    from engine.params import Athlete, Lift, Machine
    from engine.synthetic import synthesize_set
    from engine.synthetic_writers import write_recording

    athlete = Athlete(body_mass_kg=80.0, one_rm_kg=220.0, fast_fraction=0.55)
    folder = tmp_path_factory.mktemp("upload")
    paths = []
    for load in (100, 150):
        synthetic = synthesize_set(athlete, Machine(), Lift(float(load)), n_reps=3)
        path = folder / f"set-{load}kg.csv"
        path.write_bytes(write_recording(synthetic, "phyphox-csv"))
        paths.append(path)
    return paths


def _wait_fit_done(page) -> None:
    page.wait_for_selector("#fit-result[data-status='done']", timeout=FIT_TIMEOUT_MS)


def test_upload_see_reps_wait_for_the_fit_and_see_the_result(page, server, recordings):
    page.goto("/login")
    shoot(page, "login")
    log_in(page, server)
    assert page.locator("table tbody tr").count() == server.athletes  # each demo athlete
    shoot(page, "team-home")

    page.goto("/upload")
    page.select_option("#athlete_id", index=1)
    # several files picked at once go to their own rows (upload.js), each with its load
    page.set_input_files("#many-files", [str(p) for p in recordings])
    names = page.evaluate("[0, 1].map(i => document.getElementById('file-' + i).files[0].name)")
    assert names == [p.name for p in recordings]
    assert (page.input_value("#load-0"), page.input_value("#load-1")) == ("100", "150")
    shoot(page, "upload")
    page.get_by_role("button", name="Upload and find the reps").click()
    page.wait_for_url(re.compile(r"/sessions/\d+$"))

    # The detected format and the reps are there at once, over the velocity trace.
    formats = page.locator("[data-format]").all_inner_texts()
    assert formats == ["phyphox-csv", "phyphox-csv"]
    assert page.locator("tr[id^='rep-']").count() >= 6
    drawn = charts_drawn(page)
    assert drawn and drawn[-1] >= 1
    shoot(page, "upload-reps-found")

    # The fit finishes while we watch: the page updates itself (session.js polls).
    _wait_fit_done(page)
    traces = charts_drawn(page)
    fit_plot = page.locator("#plot-fit")
    assert fit_plot.count() == 1
    n_traces = fit_plot.evaluate("el => el.data.length")
    n_points = fit_plot.evaluate("el => el.data.reduce((n, t) => n + (t.x || []).length, 0)")
    assert n_traces >= 2 and n_points > 50, (n_traces, n_points)
    assert page.locator("#plot-fit .main-svg").count() >= 1  # plotly.js drew it
    assert page.locator("#plot-profile .main-svg").count() >= 1
    cards = page.locator("#fit-result .cards").inner_text()
    assert "95 %" in cards and "Load–velocity e1RM" in cards
    assert page.locator("#quality").inner_text().strip()
    assert all(n >= 1 for n in traces)
    shoot(page, "test-day-result")

    # Exclude a rep: the fit runs again and the page follows it to the end.
    page.locator("tr[id^='rep-'] button").first.click()
    page.wait_for_load_state()
    assert "(excluded)" in page.locator("tr[id^='rep-']").first.inner_text()
    _wait_fit_done(page)


def test_a_bad_file_is_named_next_to_it_and_the_form_is_kept(page, server, tmp_path):
    bad = tmp_path / "notes.csv"
    bad.write_text("these are my notes, not a recording\n")
    log_in(page, server)
    page.goto("/upload")
    page.select_option("#athlete_id", index=2)
    chosen = page.input_value("#athlete_id")
    page.fill("#knee_angle_deg", "75")
    page.set_input_files("#file-0", str(bad))
    page.fill("#load-0", "100")
    page.get_by_role("button", name="Upload and find the reps").click()
    error = page.locator("#file-error-0")
    error.wait_for()
    assert len(error.inner_text()) > 20
    assert page.input_value("#athlete_id") == chosen
    assert page.input_value("#knee_angle_deg") == "75"
    assert page.input_value("#load-0") == "100"
    shoot(page, "upload-file-error")


def test_a_file_over_the_size_limit_is_named_before_it_is_sent(page, server, tmp_path):
    log_in(page, server)
    page.goto("/upload")
    limit = int(page.get_attribute("#upload-form", "data-max-bytes"))
    big = tmp_path / "whole-session.csv"
    big.write_bytes(b"0" * (limit + 1))
    page.select_option("#athlete_id", index=1)
    page.set_input_files("#file-0", str(big))
    page.fill("#load-0", "100")
    page.get_by_role("button", name="Upload and find the reps").click()
    message = page.locator("#file-size-error-0")
    message.wait_for()
    assert "the limit is" in message.inner_text()
    assert page.url.endswith("/upload")  # nothing was sent


def test_progress_report_and_team_map_are_drawn(page, server):
    log_in(page, server)
    page.locator("table tbody th a").first.click()
    page.wait_for_url(re.compile(r"/athletes/\d+$"))
    assert charts_drawn(page) and all(n >= 2 for n in charts_drawn(page))
    assert "Changes between test days" in page.content()
    assert page.locator("#plot-progress .main-svg").count() >= 1
    # the thesis' figures 14/15 with the athlete's own curves: R = 0, 1/2, 1, their fitted R
    # (unless it is one of those) and the loads of their latest test
    names = page.locator("#plot-model-map").evaluate("el => el.data.map(t => t.name)")
    fitted = [n for n in names if n.startswith("model at the fitted R = ")]
    assert len(fitted) == 1 and names[-1].startswith("test of ")
    grey = {"model R = 0", "model R = 0.5", "model R = 1"} - {
        fitted[0].replace("at the fitted ", "")
    }
    assert set(names[:-2]) <= grey and len(names) - 2 >= 2
    shoot(page, "athlete-progress")

    page.get_by_role("link", name="Printable report").click()
    charts_drawn(page)
    page.emulate_media(media="print")
    assert page.locator(".site-header").is_hidden()
    shoot(page, "athlete-report-print")
    page.emulate_media(media="screen")

    page.goto("/team/map")
    counts = charts_drawn(page)
    assert counts[0] == server.athletes  # one dot each, on their latest fitted test
    shoot(page, "team-map")


def test_management_pages(page, server):
    log_in(page, server)
    for path, name in (
        ("/manage/athletes", "manage-athletes"),
        ("/manage/machines", "manage-machines"),
        ("/manage/plans", "manage-plans"),
    ):
        page.goto(path)
        assert page.locator("h1").inner_text()
        shoot(page, name)
    page.goto("/manage/athletes")
    page.locator("table tbody td a").first.click()
    page.wait_for_url(re.compile(r"/manage/athletes/\d+$"))
    shoot(page, "manage-athlete-edit")

    page.goto("/manage/tokens")
    page.fill("#name", "Team spreadsheet")
    page.get_by_role("button", name="Create token").click()
    token = page.locator("#new-token").inner_text()
    assert token.startswith("lp_")
    shoot(page, "manage-tokens")
    page.goto("/manage/tokens")
    assert token not in page.content()  # shown once
    page.get_by_role("button", name="Revoke Team spreadsheet").first.click()
    page.wait_for_load_state()
    assert "revoked" in page.content()
