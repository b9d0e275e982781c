"""The coarse field test the thesis compares against: repetitions at 80 % of 1RM.

The athlete lifts 80 % of their 1RM as many times as they can. More than 12
repetitions indicates mostly slow-twitch fibres (R < 0.5), fewer than 7 mostly
fast-twitch (R > 0.5), 7–12 an even split (thesis section 1.2; MODEL.md, "The
coarse field test"). This module classifies a count and says whether a model
fit (:func:`engine.fit.fit_lifts`) agrees with it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

FieldTestCategory = Literal["mostly_slow", "even", "mostly_fast"]

#: Fraction of the 1RM the test is done at [-] (thesis section 1.2).
FIELD_TEST_LOAD_FRACTION = 0.80
#: More repetitions than this: mostly slow-twitch (thesis section 1.2).
MOSTLY_SLOW_ABOVE_REPS = 12
#: Fewer repetitions than this: mostly fast-twitch (thesis section 1.2).
MOSTLY_FAST_BELOW_REPS = 7
#: The boundary between mostly slow and mostly fast fibre fractions [-].
EVEN_FAST_FRACTION = 0.5

_DESCRIPTION: dict[FieldTestCategory, str] = {
    "mostly_slow": "mostly slow-twitch (fast-twitch fraction below 0.5)",
    "even": "about evenly split between slow- and fast-twitch",
    "mostly_fast": "mostly fast-twitch (fast-twitch fraction above 0.5)",
}


@dataclass(frozen=True)
class FieldTestResult:
    """Outcome of the 80 %-1RM repetitions test.

    Attributes
    ----------
    repetitions : int
        Repetitions completed at 80 % of 1RM.
    category : {"mostly_slow", "even", "mostly_fast"}
        The thesis' classification.
    fast_fraction_low, fast_fraction_high : float
        The range of the fast-twitch fraction R the category stands for [-].
    message : str
        One sentence for the coach.
    """

    repetitions: int
    category: FieldTestCategory
    fast_fraction_low: float
    fast_fraction_high: float
    message: str

    def to_dict(self) -> dict[str, int | float | str]:
        """JSON-friendly form."""
        return dict(self.__dict__)


def field_test_load_kg(one_rm_kg: float) -> float:
    """The load of the field test, 80 % of the 1RM [kg]."""
    if not one_rm_kg > 0:
        raise ValueError("the 1RM must be positive (kg)")
    return FIELD_TEST_LOAD_FRACTION * one_rm_kg


def classify_repetitions_at_80_percent(repetitions: int) -> FieldTestResult:
    """Classify the fibre type from repetitions to failure at 80 % of 1RM.

    Parameters
    ----------
    repetitions : int
        Repetitions completed (a non-negative whole number).

    Returns
    -------
    FieldTestResult
        > 12 repetitions: ``"mostly_slow"`` (R in [0, 0.5)); < 7: ``"mostly_fast"``
        (R in (0.5, 1]); 7–12 inclusive: ``"even"`` (R about 0.5; the thesis gives
        no width, so both bounds are 0.5).

    Raises
    ------
    ValueError
        A negative or non-integer count.
    """
    if isinstance(repetitions, bool) or int(repetitions) != repetitions or repetitions < 0:
        raise ValueError(f"repetitions must be a whole number >= 0, got {repetitions!r}")
    repetitions = int(repetitions)
    if repetitions > MOSTLY_SLOW_ABOVE_REPS:
        category: FieldTestCategory = "mostly_slow"
        low, high = 0.0, EVEN_FAST_FRACTION
    elif repetitions < MOSTLY_FAST_BELOW_REPS:
        category = "mostly_fast"
        low, high = EVEN_FAST_FRACTION, 1.0
    else:
        category = "even"
        low = high = EVEN_FAST_FRACTION
    message = (
        f"{repetitions} repetitions at 80 % of 1RM: {_DESCRIPTION[category]} "
        "by the repetitions test (a coarse guide)."
    )
    return FieldTestResult(repetitions, category, low, high, message)


def category_of_fast_fraction(fast_fraction: float) -> FieldTestCategory:
    """The field-test category a fast-twitch fraction R falls in.

    R < 0.5 is ``"mostly_slow"``, R > 0.5 ``"mostly_fast"``, R = 0.5 ``"even"``.
    """
    if not 0.0 <= fast_fraction <= 1.0:
        raise ValueError(f"a fast-twitch fraction lies in [0, 1], got {fast_fraction!r}")
    if fast_fraction < EVEN_FAST_FRACTION:
        return "mostly_slow"
    if fast_fraction > EVEN_FAST_FRACTION:
        return "mostly_fast"
    return "even"


def compare_with_fit(repetitions: int, fast_fraction_ci95: tuple[float, float]) -> str:
    """Say whether a model fit's R interval agrees with the repetitions test.

    Parameters
    ----------
    repetitions : int
        Repetitions completed at 80 % of 1RM.
    fast_fraction_ci95 : (float, float)
        The fit's 95 % interval of R [-].

    Returns
    -------
    str
        One sentence: the interval lies inside the test's category (agrees), lies
        wholly on the other side of 0.5 (disagrees), or straddles 0.5 (cannot tell;
        for the "even" category, an interval containing 0.5 agrees).
    """
    low, high = fast_fraction_ci95
    if not 0.0 <= low <= high <= 1.0:
        raise ValueError(f"an R interval is 0 <= low <= high <= 1, got {fast_fraction_ci95!r}")
    test = classify_repetitions_at_80_percent(repetitions)
    interval = f"the model's fast-twitch fraction interval {low:.2f}–{high:.2f}"
    if test.category == "even":
        if low <= EVEN_FAST_FRACTION <= high:
            return f"The repetitions test ({_DESCRIPTION['even']}) agrees with {interval}."
        side = "fast" if low > EVEN_FAST_FRACTION else "slow"
        return (
            f"The repetitions test says {_DESCRIPTION['even']}, but {interval} is mostly "
            f"{side}-twitch."
        )
    if test.fast_fraction_low <= low and high <= test.fast_fraction_high:
        return f"The repetitions test ({_DESCRIPTION[test.category]}) agrees with {interval}."
    if high < test.fast_fraction_low or low > test.fast_fraction_high:
        return f"The repetitions test says {_DESCRIPTION[test.category]}, but {interval} disagrees."
    return (
        f"The repetitions test says {_DESCRIPTION[test.category]}; {interval} spans 0.5, "
        "so the model cannot confirm it."
    )
