"""The phone's sample clock: regular ticks under jittered timestamps, and resampling.

Phones sample on a regular hardware clock but stamp each sample when it is
delivered; integrating against jittered stamps mis-weights the samples.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import isotonic_regression


def regular_times(t_s: np.ndarray) -> tuple[np.ndarray, float, np.ndarray | None]:
    """Timestamps of a regular sensor clock, fitted through jittered ones (gaps kept).

    Phones sample on a regular hardware clock but stamp the samples when they
    are delivered; integrating against jittered stamps mis-weights the
    samples. Each sample gets an index on the clock (dropped samples leave
    gaps) and the times a straight-line fit through them; the ticks are the
    strictly increasing ones nearest the stamps (:func:`_nearest_ticks`), so
    jitter of up to half a period, however heavy, never shifts a run of
    samples by a tick. When the stamps do not sit on one regular clock
    (residuals over 0.3 periods), they are kept.

    Returns
    -------
    t_s : numpy.ndarray
        The times [s], from 0.
    period_s : float
        The clock's period [s] (the median interval when the stamps are kept).
    clock_index : numpy.ndarray of int or None
        Each sample's tick on the clock from 0 (missing ticks are dropped
        samples); None when the stamps are kept.
    """
    median = float(np.median(np.diff(t_s)))
    if t_s.size < 3:
        return t_s, median, None
    period = _coherent_period(t_s[:CLOCK_SEARCH_SAMPLES], median)
    n = min(CLOCK_SEARCH_SAMPLES, t_s.size)
    # the clock's phase: the mean phasor's angle (the first stamp is jittered like the others)
    phasor = np.mean(np.exp(2j * np.pi * (t_s[:n] - t_s[0]) / period))
    start = float(t_s[0] + period * np.angle(phasor) / (2 * np.pi))
    while True:  # widen the fit step by step, so that the period's error never slips a tick
        k = _nearest_ticks(t_s[:n], start, period)
        period, start = np.polyfit(k, t_s[:n], 1)
        if n == t_s.size:
            break
        n = min(2 * n, t_s.size)
    for _ in range(CLOCK_REFITS):  # the last widening's ticks came from the shorter fit
        settled = _nearest_ticks(t_s, start, period)
        if np.array_equal(settled, k):
            break
        k = settled
        period, start = np.polyfit(k, t_s, 1)
    fitted = start + period * k
    residual = t_s - fitted
    if np.std(residual) > 0.3 * period or np.max(np.abs(residual)) > 0.6 * period:
        return t_s, median, None
    return fitted - fitted[0], float(period), (k - k[0]).astype(np.int64)


#: Samples used to find the clock's period by phase coherence.
CLOCK_SEARCH_SAMPLES = 400
#: Most refits of the whole recording's clock once the fit spans it (the ticks settle in one
#: or two: each refit moves only the few stamps that sat near half a period).
CLOCK_REFITS = 3


def _coherent_period(t_s: np.ndarray, guess: float) -> float:
    """The period within 5 % of ``guess`` on which the stamps' phases line up best.

    On the right period every stamp sits near a tick whatever the drops, so
    the mean phasor exp(2 pi i t / p) is longest (a periodogram of the stamps).
    """
    trial = guess * (1.0 + np.linspace(-0.05, 0.05, 1001))
    phase = np.exp(2j * np.pi * (t_s - t_s[0])[None, :] / trial[:, None])
    return float(trial[int(np.argmax(np.abs(phase.mean(axis=1))))])


def _nearest_ticks(t_s: np.ndarray, start_s: float, period_s: float) -> np.ndarray:
    """The strictly increasing ticks nearest the stamps [s] of a clock (least squares).

    Ticks rise by at least one per sample, so ``k - arange(n)`` (the samples dropped so far)
    never decreases. Rounding each stamp alone breaks that where two stamps jittered towards
    each other share a tick; making the later one's tick the next, as a running maximum does,
    shifts every following sample by a tick up to the next dropped sample whenever the earlier
    stamp was the one pushed past half a period (heavy jitter, a slightly wrong period). The
    isotonic regression of the dropped count pools such a stamp with its neighbours instead,
    and their rounded mean keeps all but that one on their ticks.
    """
    steps = np.arange(t_s.size)
    dropped = isotonic_regression((t_s - start_s) / period_s - steps).x
    return np.round(dropped) + steps


#: Lag-1 correlation of the sample intervals below which the stamps are jittered [-]. Jitter
#: in the stamps of a regular clock moves each interval's end and the next one's start alike,
#: so neighbouring intervals correlate at -0.5 (about -0.3 once jitter nears half a period);
#: stamps that are the sample times themselves, however irregular, correlate near 0.
JITTERED_CORRELATION = -0.2
#: Intervals longer than this many median intervals (dropped samples) are left out [-].
DROP_INTERVAL_FACTOR = 1.5


def interval_correlation(t_s: np.ndarray) -> float:
    """Lag-1 correlation [-] of the sample intervals (about the median, drops left out).

    Near -0.5 for a regular clock stamped with jitter, near 0 for irregular sampling
    stamped at the sample times (see :data:`JITTERED_CORRELATION`).
    """
    d = np.diff(t_s)
    if d.size < 3:
        return 0.0
    median = float(np.median(d))
    x = d - median
    pairs = (d[1:] < DROP_INTERVAL_FACTOR * median) & (d[:-1] < DROP_INTERVAL_FACTOR * median)
    spread = float(np.sum((x[:-1] ** 2)[pairs]))
    return float(np.sum((x[1:] * x[:-1])[pairs]) / spread) if spread > 0 else 0.0


def resample(
    t_s: np.ndarray, acc: np.ndarray, fs: float, n: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Linear interpolation onto a uniform grid at ``fs`` [Hz] (fills dropped samples).

    ``n`` fixes the number of grid points (the clock's ticks, see :func:`regular_times`).
    """
    if n is not None:
        grid = np.arange(n) / fs
    else:
        grid = np.arange(0.0, t_s[-1] + 0.5 / fs, 1.0 / fs)
        grid = grid[grid <= t_s[-1]]
    out = np.column_stack([np.interp(grid, t_s, acc[:, k]) for k in range(acc.shape[1])])
    return grid, out
