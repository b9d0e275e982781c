"""Is a change between two test days real? Noise and the smallest worthwhile change.

A change is called a change only when it is larger than both

- the **measurement noise** of the difference: for R and M*, the 95 % half-width
  of the difference of two estimates, ``1.96 * sqrt(se1**2 + se2**2)`` with
  each standard error read from its 95 % interval (``(high - low) / 3.92``);
  for the mean concentric velocity at one load, the typical error (the pooled
  within-day standard deviation of repeated reps) carried to the difference
  of two day means, ``1.96 * TE * sqrt(1/n1 + 1/n2)``; and
- the **smallest worthwhile change** (SWC): 0.2 x the between-athlete standard
  deviation of the team (Hopkins' "small" effect), or a floor when the team is
  too small to estimate it.

The sentence returned says which of the two decided.
Reference: W. G. Hopkins, "Measures of reliability in sports medicine and
science", Sports Med 30 (2000) 1-15.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from dataclasses import dataclass

Z95 = 1.959964
SWC_FRACTION_OF_BETWEEN_SD = 0.2
MIN_ATHLETES_FOR_SWC = 3


@dataclass(frozen=True)
class Change:
    """The verdict on one change: ``kind`` is "increase", "decrease" or "no change"."""

    delta: float
    noise: float
    smallest_worthwhile: float
    kind: str
    sentence: str

    @property
    def is_change(self) -> bool:
        return self.kind != "no change"


def se_from_interval(low: float, high: float) -> float:
    """Standard error from a symmetric-normal 95 % interval."""
    return (high - low) / (2 * Z95)


def noise_of_difference_from_intervals(a: tuple[float, float], b: tuple[float, float]) -> float:
    """95 % half-width of the difference of two estimates given their 95 % intervals."""
    return Z95 * math.hypot(se_from_interval(*a), se_from_interval(*b))


def typical_error(groups: Sequence[Sequence[float]]) -> float | None:
    """Pooled within-group SD of repeated measurements (groups of reps of one day and load)."""
    ss = 0.0
    dof = 0
    for values in groups:
        if len(values) >= 2:
            mean = statistics.fmean(values)
            ss += sum((v - mean) ** 2 for v in values)
            dof += len(values) - 1
    return math.sqrt(ss / dof) if dof else None


def noise_of_difference_of_means(te: float, n1: int, n2: int) -> float:
    """95 % half-width of the difference of two day means of ``n1`` and ``n2`` reps."""
    return Z95 * te * math.sqrt(1 / n1 + 1 / n2)


def smallest_worthwhile_change(values: Sequence[float], floor: float) -> float:
    """0.2 x the between-athlete SD of ``values``, never below ``floor``."""
    if len(values) < MIN_ATHLETES_FOR_SWC:
        return floor
    return max(SWC_FRACTION_OF_BETWEEN_SD * _sample_sd(values), floor)


def _sample_sd(values: Sequence[float]) -> float:
    """The sample standard deviation in floats (statistics.stdev's exact fractions cost ~1 ms
    for a team of 200, on every overview read)."""
    mean = statistics.fmean(values)
    return math.sqrt(sum((v - mean) ** 2 for v in values) / (len(values) - 1))


def classify(
    what: str,
    before: float,
    after: float,
    *,
    noise: float,
    smallest_worthwhile: float,
    digits: int = 2,
    unit: str = "",
    noise_source: str = "",
) -> Change:
    """Call ``after - before`` a change only when it exceeds the noise and the SWC."""
    delta = after - before
    u = f" {unit}" if unit else ""
    size = f"{abs(delta):.{digits}f}{u}"
    noise_text = f"the measurement noise (±{noise:.{digits}f}{u}"
    noise_text += f", {noise_source})" if noise_source else ")"
    swc_text = f"the smallest worthwhile change ({smallest_worthwhile:.{digits}f}{u})"
    direction = "rose" if delta > 0 else "fell"
    if abs(delta) <= noise:
        kind = "no change"
        sentence = f"{what} moved by {size}: within {noise_text}, so not a change."
    elif abs(delta) <= smallest_worthwhile:
        kind = "no change"
        sentence = (
            f"{what} {direction} by {size}: beyond {noise_text} but below {swc_text}, "
            "so not a worthwhile change."
        )
    else:
        kind = "increase" if delta > 0 else "decrease"
        sentence = f"{what} {direction} by {size}: larger than {noise_text} and {swc_text}."
    return Change(delta, noise, smallest_worthwhile, kind, sentence)
