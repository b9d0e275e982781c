"""A rep's travel against its set's (issue 11 item 5): the rep that stands apart is flagged.

The stroke is fixed by the seat and the lock-out, so the whole reps of a set agree within
a few per cent; a partial rep falls short and a rep merged with its lowering runs long.
"""

from __future__ import annotations

import numpy as np
import pytest

from engine.rep_quality import assess, typical_travel_m
from engine.signal import Rep

RATE_HZ = 100.0


def _set(travels: list[float]) -> tuple[list[Rep], np.ndarray, np.ndarray, list]:
    """Reps of 1 m/s peak at the given travels [m], 2 s apart, a rest before and after."""
    t = np.arange(0.0, 2.0 * len(travels) + 3.0, 1 / RATE_HZ)
    v = np.zeros_like(t)
    reps = []
    for k, travel in enumerate(travels):
        start = 1.5 + 2.0 * k
        duration = travel / 0.6  # a mean of 0.6 m/s
        inside = (t >= start) & (t <= start + duration)
        v[inside] = np.sin(np.pi * (t[inside] - start) / duration)
        reps.append(
            Rep(
                start_s=start,
                end_s=start + duration,
                peak_velocity_m_s=1.0,
                time_to_peak_s=duration / 2,
                mean_velocity_m_s=0.6,
                mean_propulsive_velocity_m_s=0.6,
                duration_s=duration,
                displacement_m=travel,
                t_s=t[inside],
                v_m_s=v[inside],
            )
        )
    rests = [(0, round(1.0 * RATE_HZ)), (t.size - round(1.0 * RATE_HZ), t.size)]
    return reps, t, v, rests


def _flags(travels: list[float]) -> list[tuple[str, ...]]:
    reps, t, v, rests = _set(travels)
    return [rep.flags for rep in assess(reps, t, v, v.copy(), rests)]


def test_a_rep_run_long_is_the_inconsistent_one_not_the_others():
    # a single-axis export (tilt drift, 500 Hz): the last rep merged with its lowering,
    # 0.55 m and 13 % fast against 0.35-0.40 m; the longest rep set the typical travel, so
    # the three right reps were flagged and the wrong one passed
    flags = _flags([0.403, 0.348, 0.382, 0.549])
    assert flags[:3] == [(), (), ()]
    assert "inconsistent" in flags[3]


def test_partial_reps_stay_partial_however_many_agree():
    # a set ending in failed reps: three stopped at half the stroke
    flags = _flags([0.40, 0.20, 0.21, 0.19])
    assert flags[0] == ()
    assert all("partial" in f for f in flags[1:])


@pytest.mark.parametrize(
    ("travels", "expected"),
    [
        ([0.40, 0.20], 0.40),  # a set of two with a partial rep
        ([0.40, 0.41, 0.39, 0.18, 0.20], 0.40),
        ([0.30, 0.34, 0.38, 0.42, 0.46], 0.42),  # a start angle drifting rep to rep
        ([0.403, 0.348, 0.382, 0.549], 0.382),
    ],
)
def test_typical_travel(travels: list[float], expected: float):
    assert typical_travel_m(np.array(travels)) == pytest.approx(expected, abs=1e-9)
