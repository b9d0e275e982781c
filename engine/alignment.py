"""Misfit of batched model curves to measured reps, with each rep's start time profiled out.

The fitter (:mod:`engine.fit`) compares many candidate (R, M*) at once. For
each candidate and each rep the model's lift may start at any time δ on the
rep's own clock (the segmentation's rep start is not the muscle's). This
module evaluates the sum of squared velocity residuals with δ minimised for
every (candidate, rep) pair at once: δ starts from aligning the first
half-peak crossing of the rise, the peaks, or halfway between (whichever fits
best) and is refined by a few Gauss–Newton steps (with backtracking) on the
piecewise-linear model curve. No simulation is repeated for δ.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from engine import domain

#: Gauss–Newton iterations on each rep's start-time offset.
OFFSET_ITERATIONS = 6
#: Largest change of an offset in one Gauss–Newton iteration [s].
OFFSET_STEP_LIMIT_S = 0.04
#: How much earlier than the rep's own start the model's lift may begin [s].
OFFSET_MARGIN_S = 0.4
#: Each rep is fitted from its start until the last sample before its velocity, past the
#: peak, falls below this fraction of the peak. The model's lock-out ends the lift with a
#: near-vertical drop of velocity (≈ 20 ms from the peak to zero) that no filtered
#: measurement shows and that real athletes soften; fitting it would make the misfit a
#: kinked (V-shaped) function of the start time and of M*.
FIT_END_FRACTION = 0.9
#: The fitted window also ends where the measured stack, past its peak, first decelerates
#: faster than this fraction of g: the stack is leaving the feet and coasting (MODEL.md,
#: "What a real stack does near lock-out"), and the model describes it only up to there.
#: Before the decoupling the model's deceleration stays below g; 0.7 g keeps clear of the
#: noise of one finite difference at 100 Hz (0.1 m/s² noise gives ~1.4 m/s² per step).
DECOUPLING_FRACTION = 0.7
#: Gravity [m/s²] (MODEL.md), the model's.
G_M_S2 = domain.GRAVITY_M_S2


@dataclass(frozen=True)
class RepData:
    """The measured reps, padded into rectangular arrays.

    Attributes
    ----------
    t_s, v_m_s : ndarray, shape (n_reps, n_max)
        Rep-relative times [s] and velocities [m/s]; padding is 0.
    mask : ndarray of bool, shape (n_reps, n_max)
        True on real samples.
    condition : ndarray of int, shape (n_reps,)
        Index of each rep's (load, knee angle) condition.
    half_rise_s : ndarray, shape (n_reps,)
        First time the rep's velocity reaches half its peak [s].
    peak_time_s : ndarray, shape (n_reps,)
        Time of the rep's peak velocity [s].
    """

    t_s: NDArray[np.float64]
    v_m_s: NDArray[np.float64]
    mask: NDArray[np.bool_]
    condition: NDArray[np.intp]
    half_rise_s: NDArray[np.float64]
    peak_time_s: NDArray[np.float64]

    @property
    def n_reps(self) -> int:
        return int(self.condition.size)

    @property
    def n_samples(self) -> NDArray[np.intp]:
        n: NDArray[np.intp] = self.mask.sum(axis=1)
        return n

    @classmethod
    def from_series(
        cls,
        times: Sequence[NDArray[np.float64]],
        velocities: Sequence[NDArray[np.float64]],
        condition: Sequence[int],
    ) -> RepData:
        """Pad the series, each cut to its fitted window (:func:`fitted_window`)."""
        ends = [fitted_window(v, t) for t, v in zip(times, velocities, strict=True)]
        times = [t[:end] for t, end in zip(times, ends, strict=True)]
        velocities = [v[:end] for v, end in zip(velocities, ends, strict=True)]
        n_max = max(t.size for t in times)
        n = len(times)
        t_pad = np.zeros((n, n_max))
        v_pad = np.zeros((n, n_max))
        mask = np.zeros((n, n_max), dtype=bool)
        for i, (t, v) in enumerate(zip(times, velocities, strict=True)):
            t_pad[i, : t.size] = t
            t_pad[i, t.size :] = t[-1]
            v_pad[i, : v.size] = v
            mask[i, : t.size] = True
        half = np.array([_half_rise_time(t, v) for t, v in zip(times, velocities, strict=True)])
        peak = np.array([t[int(np.argmax(v))] for t, v in zip(times, velocities, strict=True)])
        return cls(t_pad, v_pad, mask, np.asarray(condition, dtype=np.intp), half, peak)


@dataclass(frozen=True)
class Misfit:
    """Profiled misfit of candidate parameter sets.

    Attributes
    ----------
    sse : ndarray, shape (N,)
        Sum of squared residuals over all reps at the best offsets [m²/s²].
    sse_per_rep : ndarray, shape (N, n_reps)
    offsets_s : ndarray, shape (N, n_reps)
        Best start time of the model's lift on each rep's clock [s].
    """

    sse: NDArray[np.float64]
    sse_per_rep: NDArray[np.float64]
    offsets_s: NDArray[np.float64]


def fitted_window(
    v: NDArray[np.float64],
    t: NDArray[np.float64] | None = None,
    end_fraction: float = FIT_END_FRACTION,
) -> int:
    """Number of leading samples fitted: those before the first one past the peak below
    ``end_fraction`` of the peak, and (given the times ``t`` [s]) before the stack first
    decelerates faster than :data:`DECOUPLING_FRACTION` of g past its peak."""
    k_peak = int(np.argmax(v))
    below = np.flatnonzero(v[k_peak:] < end_fraction * v[k_peak])
    end = int(k_peak + below[0]) if below.size else int(v.size)
    if t is not None and end - k_peak > 1:
        slope = np.diff(v[k_peak:end]) / np.diff(t[k_peak:end])
        coasting = np.flatnonzero(slope < -DECOUPLING_FRACTION * G_M_S2)
        if coasting.size:
            end = k_peak + int(coasting[0]) + 1  # the sample where the coast begins is kept
    return max(end, k_peak + 1)


def _half_rise_time(t: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    """First time v reaches half its maximum, interpolated between samples [s]."""
    k_peak = int(np.argmax(v))
    half = 0.5 * v[k_peak]
    above = np.flatnonzero(v[: k_peak + 1] >= half)
    k = int(above[0])
    if k == 0:
        return float(t[0])
    v0, v1 = v[k - 1], v[k]
    return float(t[k - 1] + (half - v0) / (v1 - v0) * (t[k] - t[k - 1]))


def model_grid(
    v_m_s: NDArray[np.float64], duration_s: NDArray[np.float64], dt_s: float
) -> NDArray[np.float64]:
    """Model velocities on their grid, ready for linear interpolation.

    NaN after a lift's end becomes 0, except the first node after the end, which
    is extrapolated from the last live node through the exact end time
    (``duration_s``) so that interpolation crosses zero at the end; predictions
    are clipped at 0. A zero column is appended so times past the grid read 0.
    """
    u = np.nan_to_num(v_m_s, nan=0.0)
    n_t = u.shape[-1]
    live = np.isfinite(v_m_s)
    n_live = live.sum(axis=-1)
    has_end = np.isfinite(duration_s) & (n_live >= 1) & (n_live < n_t)
    rows = np.flatnonzero(has_end.ravel())
    flat = u.reshape(-1, n_t)
    if rows.size:
        k = n_live.ravel()[rows] - 1
        t_k = k * dt_s
        t_end = np.maximum(duration_s.ravel()[rows], t_k + 1e-9)
        v_k = flat[rows, k]
        flat[rows, k + 1] = v_k * (t_end - (t_k + dt_s)) / (t_end - t_k)
    return np.concatenate([u, np.zeros((*u.shape[:-1], 1))], axis=-1)


def half_rise_times(u: NDArray[np.float64], dt_s: float) -> NDArray[np.float64]:
    """First time each model curve (last axis) reaches half its maximum [s]."""
    peak = u.max(axis=-1, keepdims=True)
    above = u >= 0.5 * peak
    k = np.argmax(above, axis=-1)
    k_prev = np.maximum(k - 1, 0)
    v1 = np.take_along_axis(u, k[..., None], axis=-1)[..., 0]
    v0 = np.take_along_axis(u, k_prev[..., None], axis=-1)[..., 0]
    half = 0.5 * peak[..., 0]
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(v1 > v0, (half - v0) / (v1 - v0), 0.0)
    t_half: NDArray[np.float64] = (k_prev + np.clip(frac, 0.0, 1.0) * (k > 0)) * dt_s
    return t_half


def predict(
    u_rep: NDArray[np.float64],
    t_s: NDArray[np.float64],
    offsets_s: NDArray[np.float64],
    dt_s: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Model velocity and its time derivative at measured times.

    Parameters
    ----------
    u_rep : ndarray, shape (N, n_reps, n_t + 1)
        Each candidate's model curve for each rep's condition (from :func:`model_grid`).
    t_s : ndarray, shape (n_reps, n_max)
        Measured rep-relative times [s].
    offsets_s : ndarray, shape (N, n_reps)
        Start of the model's lift on each rep's clock [s].

    Returns
    -------
    v, dv_dt : ndarray, shape (N, n_reps, n_max)
        Velocity [m/s] and slope [m/s²] of the piecewise-linear model curve.
    """
    N, n_reps, n_nodes = u_rep.shape
    rows = np.arange(N * n_reps).reshape(N, n_reps)
    return _interpolate(np.ascontiguousarray(u_rep).ravel(), rows, n_nodes, t_s, offsets_s, dt_s)


def _interpolate(
    flat: NDArray[np.float64],
    rows: NDArray[np.intp],
    n_nodes: int,
    t_s: NDArray[np.float64],
    offsets_s: NDArray[np.float64],
    dt_s: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`predict` on curves stored flat, rep j of candidate n in row ``rows[n, j]`` of
    ``n_nodes`` nodes (one gather per end of the segment; no copy of the curves per rep)."""
    x = t_s[None, :, :] - offsets_s[:, :, None]
    x /= dt_s
    before = x < 0.0
    np.clip(x, 0.0, n_nodes - 1.000001, out=x)
    k = x.astype(np.intp)
    x -= k  # the fraction of the segment
    k += (rows * n_nodes)[:, :, None]
    u0 = flat.take(k)
    k += 1
    du = flat.take(k)
    du -= u0
    v = x
    v *= du
    v += u0
    slope = du
    slope /= dt_s
    dead = before
    dead |= v <= 0.0
    v[dead] = 0.0
    slope[dead] = 0.0
    return v, slope


def profile_offsets(
    u: NDArray[np.float64],
    dt_s: float,
    reps: RepData,
    *,
    iterations: int = OFFSET_ITERATIONS,
) -> Misfit:
    """Misfit of each candidate with every rep's start-time offset minimised.

    Parameters
    ----------
    u : ndarray, shape (N, n_conditions, n_t + 1)
        Model curves from :func:`model_grid`.
    dt_s : float
        Grid step [s].
    reps : RepData
        The measured reps.
    iterations : int
        Gauss–Newton steps on the offsets.
    """
    N, C, n_nodes = u.shape
    flat = np.ascontiguousarray(u).ravel()
    rows = np.arange(N)[:, None] * C + reps.condition[None, :]  # candidate n, rep j → curve
    low = -OFFSET_MARGIN_S
    high = reps.peak_time_s[None, :]
    w = reps.mask[None, :, :]

    def evaluate(
        trial: NDArray[np.float64],
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        v, slope = _interpolate(flat, rows, n_nodes, reps.t_s, trial, dt_s)
        r = np.where(w, reps.v_m_s[None] - v, 0.0)
        s = np.where(w, slope, 0.0)
        return np.einsum("nrj,nrj->nr", r, r), r, s

    def gauss_newton_step(r: NDArray[np.float64], s: NDArray[np.float64]) -> NDArray[np.float64]:
        num = np.einsum("nrj,nrj->nr", r, s)
        den = np.einsum("nrj,nrj->nr", s, s)
        with np.errstate(invalid="ignore", divide="ignore"):
            step = np.where(den > 0, -num / den, 0.0)
        return np.clip(step, -OFFSET_STEP_LIMIT_S, OFFSET_STEP_LIMIT_S)

    # Start from the best of three alignments: half-peak crossings of the rise, peaks,
    # and halfway between. The misfit jumps where the model's lock-out (≈ 20 ms after
    # its peak) enters the fitted window, so no single start suits every candidate.
    half = reps.half_rise_s[None, :] - half_rise_times(u, dt_s)[:, reps.condition]
    peak = reps.peak_time_s[None, :] - np.argmax(u, axis=-1)[:, reps.condition] * dt_s
    offsets: NDArray[np.float64] | None = None
    best_sse: NDArray[np.float64] | None = None
    r: NDArray[np.float64] | None = None
    s: NDArray[np.float64] | None = None
    for start in (half, peak, 0.5 * (half + peak)):
        trial = np.clip(start, low, high)
        sse, r_t, s_t = evaluate(trial)
        if offsets is None:
            offsets, best_sse, r, s = trial, sse, r_t, s_t
            continue
        assert best_sse is not None and r is not None and s is not None  # set with offsets
        better = sse < best_sse
        offsets = np.where(better, trial, offsets)
        best_sse = np.where(better, sse, best_sse)
        r = np.where(better[..., None], r_t, r)
        s = np.where(better[..., None], s_t, s)
    # all four are set by the first start
    assert offsets is not None and best_sse is not None and r is not None and s is not None
    # Gauss-Newton with backtracking: a step is kept only if it lowers the misfit, else halved.
    step = gauss_newton_step(r, s)
    for _ in range(iterations):
        trial = np.clip(offsets + step, low, high)
        sse, r, s = evaluate(trial)
        better = sse < best_sse
        offsets = np.where(better, trial, offsets)
        best_sse = np.where(better, sse, best_sse)
        step = np.where(better, gauss_newton_step(r, s), 0.5 * step)
    return Misfit(best_sse.sum(axis=1), best_sse, offsets)
