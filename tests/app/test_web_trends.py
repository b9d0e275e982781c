"""A change is called a change only beyond the noise and the smallest worthwhile change."""

from __future__ import annotations

import math

import pytest

from app.team import trends


def test_noise_of_difference_adds_standard_errors_in_quadrature():
    # two intervals of half-width 1.96 (se = 1) -> difference se = sqrt(2)
    noise = trends.noise_of_difference_from_intervals(
        (-trends.Z95, trends.Z95), (0, 2 * trends.Z95)
    )
    assert noise == pytest.approx(trends.Z95 * math.sqrt(2))


def test_typical_error_pools_within_day_spread_and_ignores_single_reps():
    te = trends.typical_error([[1.0, 3.0], [5.0, 5.0, 8.0], [42.0]])
    # ss = 2 + 6 = 8 over dof = 1 + 2
    assert te == pytest.approx(math.sqrt(8 / 3))
    assert trends.typical_error([[1.0], [2.0]]) is None


def test_smallest_worthwhile_change_is_a_fifth_of_the_between_athlete_sd():
    assert trends.smallest_worthwhile_change([100, 120, 140], floor=1) == pytest.approx(4.0)
    assert trends.smallest_worthwhile_change([100, 120], floor=2.5) == 2.5
    assert trends.smallest_worthwhile_change([100, 100.1, 100.2], floor=2.5) == 2.5


@pytest.mark.parametrize(
    ("after", "kind", "words"),
    [
        (102.0, "no change", "within the measurement noise"),
        (104.0, "no change", "below the smallest worthwhile change"),
        (110.0, "increase", "larger than the measurement noise"),
        (90.0, "decrease", "fell by 10.0 kg"),
    ],
)
def test_classify_says_which_threshold_decided(after, kind, words):
    change = trends.classify(
        "M*", 100.0, after, noise=3.0, smallest_worthwhile=5.0, digits=1, unit="kg"
    )
    assert change.kind == kind
    assert words in change.sentence
    assert change.is_change == (kind != "no change")
