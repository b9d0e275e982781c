"""The figure builders put the data where plotly.js will draw it."""

from __future__ import annotations

import datetime as dt
import json

import pytest

from app import charts
from app.charts import Curve, Estimate, MapPoint, ModelCurve, Phase, RepSpan, TestDay


def _traces(fig, name_part):
    return [t for t in fig["data"] if name_part in t.get("name", "")]


def test_velocity_trace_shades_each_rep_and_marks_excluded():
    reps = [RepSpan(1, 0.5, 1.2, 0.9), RepSpan(2, 2.0, 2.8, 0.85, excluded=True)]
    fig = charts.velocity_trace([0.0, 1.0, 2.0, 3.0], [0.0, 0.8, 0.1, 0.0], reps)
    assert fig["data"][0]["y"] == [0.0, 0.8, 0.1, 0.0]
    shapes = fig["layout"]["shapes"]
    assert [(s["x0"], s["x1"]) for s in shapes] == [(0.5, 1.2), (2.0, 2.8)]
    assert shapes[1]["fillcolor"] == charts.EXCLUDED_COLOUR
    labels = [a["text"] for a in fig["layout"]["annotations"]]
    assert labels == ["rep 1", "rep 2 (excluded)"]


def test_fit_overlay_draws_every_rep_and_its_model_naming_each_load_once():
    curves = [
        Curve("60 kg rep 1", 60, [0, 0.1], [0, 0.5], [0, 0.1], [0, 0.49]),
        Curve("60 kg rep 2", 60, [0, 0.1], [0, 0.52], [0, 0.1], [0, 0.48]),
        Curve("100 kg rep 1", 100, [0, 0.2], [0, 0.3], [0, 0.2], [0, 0.31]),
    ]
    fig = charts.fit_overlay(curves)
    measured = _traces(fig, "measured")
    models = _traces(fig, "model")
    assert [m["y"] for m in measured] == [[0, 0.5], [0, 0.52], [0, 0.3]]
    assert [m["y"] for m in models] == [[0, 0.49], [0, 0.48], [0, 0.31]]
    assert [m["showlegend"] for m in models] == [True, False, True]
    # a load keeps its colour between its measured markers and its model lines
    assert models[2]["line"]["color"] == measured[2]["marker"]["color"]
    assert models[0]["line"]["color"] != models[2]["line"]["color"]


def test_load_velocity_profile_line_ends_at_e1rm_on_the_threshold():
    fig = charts.load_velocity_profile(
        [60, 80, 100],
        [0.9, 0.7, 0.5],
        slope=-0.01,
        intercept=1.5,
        min_velocity_m_s=0.3,
        e1rm_kg=120.0,
        model_one_rm=Estimate(125.0, 118.0, 131.0),
    )
    line = _traces(fig, "load-velocity profile")[0]
    assert line["x"] == [60, 120.0]
    assert line["y"][1] == pytest.approx(0.3)
    e1rm = _traces(fig, "e1RM")[0]
    assert e1rm["x"] == [120.0] and e1rm["y"] == [0.3]
    texts = " ".join(a["text"] for a in fig["layout"]["annotations"])
    assert "model M* 125 kg" in texts and "0.30 m/s" in texts
    band = next(s for s in fig["layout"]["shapes"] if s["type"] == "rect")
    assert (band["x0"], band["x1"]) == (118.0, 131.0)
    assert fig["layout"]["xaxis"]["range"][1] > 131.0


def test_load_velocity_profile_without_a_profile_still_shows_points():
    fig = charts.load_velocity_profile(
        [80], [0.7], slope=None, intercept=None, min_velocity_m_s=0.3, e1rm_kg=None
    )
    assert fig["data"][0]["x"] == [80]
    assert not _traces(fig, "profile")


def test_progress_bands_hold_the_interval_and_phases_are_shaded():
    days = [
        TestDay(dt.date(2026, 1, 5), Estimate(0.5, 0.4, 0.6), Estimate(150, 140, 160), 145),
        TestDay(dt.date(2026, 2, 2), Estimate(0.55, 0.45, 0.62), Estimate(160, 152, 168)),
    ]
    phases = [
        Phase("hypertrophy", dt.date(2026, 1, 1), dt.date(2026, 1, 28)),
        Phase("strength", dt.date(2026, 1, 29), dt.date(2026, 2, 25)),
    ]
    fig = charts.progress(days, phases)
    r_line = next(t for t in fig["data"] if t.get("name") == "R")
    assert r_line["y"] == [0.5, 0.55]
    assert r_line["x"] == ["2026-01-05", "2026-02-02"]
    r_band = next(t for t in fig["data"] if t.get("name") == "R 95 % interval")
    assert r_band["y"] == [0.6, 0.62, 0.45, 0.4]  # upper edge out, lower edge back
    m_line = next(t for t in fig["data"] if t.get("name") == "M*")
    assert m_line["yaxis"] == "y2"
    assert _traces(fig, "e1RM")[0]["y"] == [145]
    rects = fig["layout"]["shapes"]
    assert len(rects) == 4  # two phases on two panels
    assert rects[0]["x0"] == "2026-01-01" and rects[0]["x1"] == "2026-01-29"
    names = [a["text"] for a in fig["layout"]["annotations"]]
    assert "hypertrophy" in names and "strength" in names


def test_velocity_per_load_one_line_per_load_sorted_by_date():
    series = {
        100.0: [(dt.date(2026, 2, 1), 0.5), (dt.date(2026, 1, 1), 0.45)],
        60.0: [(dt.date(2026, 1, 1), 0.9)],
    }
    fig = charts.velocity_per_load(series)
    assert [t["name"] for t in fig["data"]] == ["60 kg", "100 kg"]
    assert fig["data"][1]["y"] == [0.45, 0.5]


def test_team_map_puts_athletes_over_model_curves():
    curves = [
        ModelCurve(1.0, [0.2, 0.3], [1.2, 0.8], [40, 80]),
        ModelCurve(0.0, [0.4, 0.6], [0.8, 0.5]),
        ModelCurve(0.5, [0.3, 0.45], [1.0, 0.6]),
    ]
    points = [MapPoint("Ann", 0.31, 0.95, 0.6), MapPoint("Bo", 0.5, 0.6, None)]
    fig = charts.team_map(points, curves)
    models = _traces(fig, "model R")
    assert [m["name"] for m in models] == ["model R = 0", "model R = 0.5", "model R = 1"]
    athletes = _traces(fig, "athletes")[0]
    assert athletes["text"] == ["Ann", "Bo"]
    assert athletes["x"] == [0.31, 0.5]
    assert athletes["marker"]["color"] == [0.6, 0.5]
    assert athletes["textposition"] == ["top center", "bottom center"]
    low, high = fig["layout"]["xaxis"]["range"]
    assert low < 0.31 and high > 0.5  # zoomed on the athletes


def test_leaderboard_orders_best_first_with_asymmetric_errors():
    rows = [("Ann", Estimate(150, 140, 165)), ("Bo", Estimate(180, 170, 185))]
    fig = charts.leaderboard(rows, "M*", "kg")
    bar = fig["data"][0]
    assert bar["y"] == ["Bo", "Ann"]
    assert bar["error_x"]["array"] == [5, 15]
    assert bar["error_x"]["arrayminus"] == [10, 10]
    assert fig["layout"]["xaxis"]["title"]["text"] == "M* [kg]"


def test_to_json_cannot_close_a_script_block():
    fig = charts.team_map([MapPoint("</script><b>&", 0.3, 0.9)], [])
    text = charts.to_json(fig)
    assert "</script>" not in text and "<b>" not in text and "&" not in text
    assert json.loads(text)["data"][0]["text"] == ["</script><b>&"]


def test_to_json_turns_non_finite_numbers_into_gaps():
    text = charts.to_json({"data": [{"y": [1.0, float("nan"), float("inf")], "x": (0.5,)}]})
    assert json.loads(text) == {"data": [{"y": [1.0, None, None], "x": [0.5]}]}


def test_a_single_test_day_spans_weeks_of_dates_and_carries_its_interval_as_error_bars():
    day = TestDay(dt.date(2026, 11, 2), Estimate(0.5, 0.4, 0.62), Estimate(150, 140, 165))
    fig = charts.progress([day])
    for axis in ("xaxis", "xaxis2"):
        low, high = (dt.date.fromisoformat(v[:10]) for v in fig["layout"][axis]["range"])
        assert low < day.date < high and high - low >= charts.MIN_DATE_SPAN - dt.timedelta(1)
    r_line = next(t for t in fig["data"] if t.get("name") == "R")
    assert r_line["error_y"]["array"] == [pytest.approx(0.12)]
    assert r_line["error_y"]["arrayminus"] == [pytest.approx(0.1)]
    m_line = next(t for t in fig["data"] if t.get("name") == "M*")
    assert m_line["error_y"]["array"] == [pytest.approx(15)]
    velocity = charts.velocity_per_load({100.0: [(day.date, 0.8)], 150.0: [(day.date, 0.5)]})
    low, high = (dt.date.fromisoformat(v[:10]) for v in velocity["layout"]["xaxis"]["range"])
    assert low < day.date < high


def test_test_days_weeks_apart_keep_plotlys_range_and_their_bands():
    days = [
        TestDay(dt.date(2026, 1, 5), Estimate(0.5, 0.4, 0.6), Estimate(150, 140, 160)),
        TestDay(dt.date(2026, 3, 2), Estimate(0.55, 0.45, 0.62), Estimate(160, 152, 168)),
    ]
    fig = charts.progress(days)
    assert "range" not in fig["layout"]["xaxis"]
    assert "error_y" not in next(t for t in fig["data"] if t.get("name") == "R")
    # a single day inside a plan's phases is drawn over the plan, not a month around the day
    phases = [Phase("base", dt.date(2026, 1, 1), dt.date(2026, 3, 29))]
    assert "range" not in charts.progress(days[:1], phases)["layout"]["xaxis"]
    labels = [
        a for a in charts.progress(days, phases)["layout"]["annotations"] if a["text"] == "base"
    ]
    assert [a.get("name") for a in labels] == [charts.PHASE_LABEL]
