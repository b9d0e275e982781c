"""Long stretches between rests: quiet minutes around a short set (issue 11, item 7's hour).

The throughput benchmark's hour (``benchmarks/read_speed.py``) has sets of touch-and-go
reps every 3 minutes, and only some of the quiet minutes between them are confirmed as
rests; the stretch between two rests is then minutes long with the set in it.
"""

from __future__ import annotations

import io

import numpy as np
import pytest
from scipy import signal as sps

from engine.signal import _excursion_peaks, analyze_bytes

RATE_HZ = 100.0
CYCLE_S = 2.5
SET_EVERY_S, SET_S = 180.0, 20.0  # 8 touch-and-go reps every 3 minutes
AMPLITUDE_M_S2 = 2.0


def _stack_every_three_minutes(seed: int, minutes: float = 9.0) -> bytes:
    """A phone flat on a stack: 8 touch-and-go reps (x = A/w^2 (1 - cos wt), 0.63 m) every
    3 minutes, quiet between; generic CSV [s], [m/s^2]."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(minutes * 60 * RATE_HZ)) / RATE_HZ
    acc = rng.normal(0.0, 0.03, size=(t.size, 3))
    acc[:, 2] += 9.81
    phase = t % SET_EVERY_S
    in_set = phase < SET_S
    acc[in_set, 2] += AMPLITUDE_M_S2 * np.cos(2 * np.pi * phase[in_set] / CYCLE_S)
    out = io.StringIO()
    out.write("t (s),ax (m/s^2),ay (m/s^2),az (m/s^2)\n")
    np.savetxt(out, np.column_stack([t, acc]), fmt="%.6f", delimiter=",")
    return out.getvalue().encode()


@pytest.mark.parametrize("seed", [11, 3])
def test_drift_through_a_set_is_not_carried_over_the_quiet_minutes(seed: int) -> None:
    # the drift fitted through the set's turnarounds was a cubic's extrapolation over the
    # quiet minutes on either side: 12-23 m/s there, where the stack lies still
    true_peak = AMPLITUDE_M_S2 * CYCLE_S / (2 * np.pi)
    analysis = analyze_bytes(_stack_every_three_minutes(seed))
    assert analysis.reps
    assert float(np.max(np.abs(analysis.v_m_s))) < 1.2 * true_peak
    for rep in analysis.reps:  # the set's first rep, 12 % low, is flagged
        assert rep.flags or rep.peak_velocity_m_s == pytest.approx(true_peak, rel=0.1)


def _find_peaks_highest(v: np.ndarray, height: float) -> list[int]:
    """Each excursion's highest peak among scipy's (height and prominence ``height``)."""
    peaks, _ = sps.find_peaks(v, height=height, prominence=height)
    run = np.cumsum(np.diff((v > 0).astype(np.int8), prepend=0) == 1)
    highest: dict[int, int] = {}
    for p in peaks.tolist():
        if run[p] not in highest or v[p] > v[highest[run[p]]]:
            highest[run[p]] = p
    return sorted(highest.values())


@pytest.mark.parametrize("seed", range(6))
def test_excursion_peaks_are_find_peaks_highest(seed: int) -> None:
    rng = np.random.default_rng(seed)
    v = np.cumsum(rng.normal(0.0, 0.02, 20_000))  # wanders across zero, ends anywhere
    v -= np.median(v)
    v[rng.integers(0, v.size - 10, 20)[:, None] + np.arange(4)] = 0.3  # plateaus
    v[:50] = np.abs(v[:50]) + 0.01  # an excursion at the trace's start
    edges = np.diff((v > 0).astype(np.int8), prepend=0, append=0)
    first, last = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    for height in (0.05, 0.1):
        found = _excursion_peaks(v, first, last, height)
        assert [p for p, _, _ in found] == _find_peaks_highest(v, height)
        assert all(lo <= p <= hi for p, lo, hi in found)
