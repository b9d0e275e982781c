"""The phone's sample clock: regular ticks under jittered timestamps, and resampling.

Phones sample on a regular hardware clock but stamp each sample when it is
delivered; integrating against jittered stamps mis-weights the samples.
"""

from __future__ import annotations

import numpy as np


def regular_times(t_s: np.ndarray) -> tuple[np.ndarray, float, np.ndarray | None]:
    """Timestamps of a regular sensor clock, fitted through jittered ones (gaps kept).

    Phones sample on a regular hardware clock but stamp the samples when they
    are delivered; integrating against jittered stamps mis-weights the
    samples. Each sample gets an index on the clock (dropped samples leave
    gaps) and the times a straight-line fit through them. When the stamps do
    not sit on one regular clock (residuals over 0.3 periods), they are kept.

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
        k = _increasing(np.round((t_s[:n] - start) / period))
        period, start = np.polyfit(k, t_s[:n], 1)
        if n == t_s.size:
            break
        n = min(2 * n, t_s.size)
    fitted = start + period * k
    residual = t_s - fitted
    if np.std(residual) > 0.3 * period or np.max(np.abs(residual)) > 0.6 * period:
        return t_s, median, None
    return fitted - fitted[0], float(period), (k - k[0]).astype(np.int64)


#: Samples used to find the clock's period by phase coherence.
CLOCK_SEARCH_SAMPLES = 400


def _coherent_period(t_s: np.ndarray, guess: float) -> float:
    """The period within 5 % of ``guess`` on which the stamps' phases line up best.

    On the right period every stamp sits near a tick whatever the drops, so
    the mean phasor exp(2 pi i t / p) is longest (a periodogram of the stamps).
    """
    trial = guess * (1.0 + np.linspace(-0.05, 0.05, 1001))
    phase = np.exp(2j * np.pi * (t_s - t_s[0])[None, :] / trial[:, None])
    return float(trial[int(np.argmax(np.abs(phase.mean(axis=1))))])


def _increasing(k: np.ndarray) -> np.ndarray:
    """Ticks made strictly increasing (two stamps jittered towards each other share a tick)."""
    steps = np.arange(k.size)
    return np.maximum.accumulate(k - steps) + steps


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
