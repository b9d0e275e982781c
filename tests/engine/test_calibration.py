"""Calibration of fit_lifts' 95 % intervals, end to end from synthetic phone files.

A smaller version of ``benchmarks/fit_accuracy.py`` (which runs >= 200 cases):
a fixed seed, so the outcome is reproducible. The bounds are chosen so that
the test cannot pass by accident: intervals that are too narrow fail the
coverage bounds; intervals that are needlessly wide (which would cover
anything) fail the width bounds and the half-width check, which requires that
the same intervals shrunk to half their width around the estimate cover
clearly less.
"""

from __future__ import annotations

import pytest

from engine.calibration import run_cases, summarize

N_CASES = 24
SEED = 20261213


@pytest.fixture(scope="module")
def summary():
    return summarize(run_cases(N_CASES, SEED))


@pytest.mark.slow
def test_every_case_is_fitted(summary) -> None:
    assert summary.n_fitted == N_CASES


@pytest.mark.slow
def test_intervals_cover_the_truth_about_95_percent_of_the_time(summary) -> None:
    assert summary.coverage_r >= 0.83
    assert summary.coverage_one_rm >= 0.83


@pytest.mark.slow
def test_intervals_are_not_wider_than_they_need_to_be(summary) -> None:
    assert summary.median_r_width <= 0.5
    assert summary.median_one_rm_width_pct <= 15.0
    assert summary.coverage_r_half_width <= summary.coverage_r - 0.05
    # M*'s errors are heavy-tailed since each rep's start angle is read from its travel
    # (issue 12, finding 3): most days lie well inside, a few near the edge. Over 72 cases
    # (engine.calibration.run_cases(72, SEED)) full intervals cover 97.2 %, half ones 83.3 %;
    # over these 24 a margin of 0.1 hangs on one day (91.7 % against 83.3 %). Intervals
    # twice as wide as needed would cover nearly as much at half width, and still fail.
    assert summary.coverage_one_rm_half_width <= summary.coverage_one_rm - 0.05


@pytest.mark.slow
def test_model_1rm_is_accurate(summary) -> None:
    assert summary.median_abs_one_rm_error_pct <= 4.0
    assert summary.median_abs_r_error <= 0.15
