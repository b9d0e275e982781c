"""The thesis' 80 %-1RM repetitions test (section 1.2; MODEL.md)."""

from __future__ import annotations

import pytest

from engine.field_tests import (
    category_of_fast_fraction,
    classify_repetitions_at_80_percent,
    compare_with_fit,
    field_test_load_kg,
)


@pytest.mark.parametrize(
    ("reps", "category"),
    [
        (0, "mostly_fast"),
        (6, "mostly_fast"),
        (7, "even"),
        (12, "even"),
        (13, "mostly_slow"),
        (30, "mostly_slow"),
    ],
)
def test_thresholds_of_the_thesis(reps: int, category: str) -> None:
    result = classify_repetitions_at_80_percent(reps)
    assert result.category == category
    assert str(reps) in result.message


def test_categories_map_to_fast_fraction_ranges() -> None:
    slow = classify_repetitions_at_80_percent(15)
    fast = classify_repetitions_at_80_percent(4)
    assert (slow.fast_fraction_low, slow.fast_fraction_high) == (0.0, 0.5)
    assert (fast.fast_fraction_low, fast.fast_fraction_high) == (0.5, 1.0)
    assert category_of_fast_fraction(0.3) == "mostly_slow"
    assert category_of_fast_fraction(0.5) == "even"
    assert category_of_fast_fraction(0.8) == "mostly_fast"


@pytest.mark.parametrize("bad", [-1, 2.5, True])
def test_bad_counts_are_refused(bad) -> None:
    with pytest.raises(ValueError, match="whole number"):
        classify_repetitions_at_80_percent(bad)


def test_load_is_eighty_percent() -> None:
    assert field_test_load_kg(250.0) == pytest.approx(200.0)


def test_comparison_with_a_fit_interval() -> None:
    assert "agrees" in compare_with_fit(4, (0.6, 0.9))
    assert "disagrees" in compare_with_fit(4, (0.1, 0.4))
    assert "cannot confirm" in compare_with_fit(15, (0.3, 0.7))
    assert "agrees" in compare_with_fit(9, (0.4, 0.6))
    assert "mostly fast-twitch" in compare_with_fit(9, (0.6, 0.8))
    with pytest.raises(ValueError):
        compare_with_fit(9, (0.8, 0.6))
