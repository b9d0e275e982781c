"""Search stages over the SSE surface, and the profiles read off it (module docstring of
:mod:`engine.fit`, stages 1-5).

:func:`_global_grid` (stage 1) finds the ridge M*(R) on a coarse grid;
:func:`_stencil` evaluates 5-point stencils in log M* per R and
:func:`_parabola_vertex` fits a parabola to each, giving the quadratic
:class:`_Surface` SSE(R, log M*) ≈ a(R) + b(R)(log M* − c(R))² (stages 2-3).
:func:`_best_r` minimises its profile a(R) (stage 4); :func:`_one_rm_profile`
and :func:`_correlation` read M*'s profile and corr(R, log M*) off it (stage 5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline
from scipy.optimize import minimize_scalar

from engine.alignment import Misfit
from engine.fit_problem import _COARSE_DT_S, _Setup

#: Stage 1's grid: values of R, and log-spaced M* from the feasibility bound to _GRID_M_SPAN× it.
_GRID_R = np.linspace(0.0, 1.0, 11)
_GRID_M_POINTS = 14
_GRID_M_SPAN = 8.0


def _parabola_vertex(x: NDArray[np.float64], y: NDArray[np.float64]):
    """Least-squares parabola y ≈ a + b (x − c)² per row; returns (a, b, c).

    Rows whose fit is not convex (b ≤ 0) or whose vertex lies outside the
    sampled range fall back to the best sample (a, c) with b from the spread.
    """
    finite = np.isfinite(y)
    a_out = np.empty(x.shape[0])
    b_out = np.empty(x.shape[0])
    c_out = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        xi, yi = x[i, finite[i]], y[i, finite[i]]
        k = int(np.argmin(yi))
        if xi.size >= 3:
            p2, p1, p0 = np.polyfit(xi - xi[k], yi, 2)
        else:
            p2 = 0.0
        if p2 > 0 and xi.min() <= xi[k] - p1 / (2 * p2) <= xi.max():
            c = xi[k] - p1 / (2 * p2)
            a_out[i] = p0 - p1 * p1 / (4 * p2)
            b_out[i] = p2
            c_out[i] = c
        else:
            a_out[i] = yi[k]
            c_out[i] = xi[k]
            spread = max(float(np.ptp(xi)), 1e-3)
            b_out[i] = max(float(np.ptp(yi)), 1e-12) / spread**2
    return a_out, b_out, c_out


def _global_grid(setup: _Setup) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Stage 1: best log M* for each R of a coarse grid (widening upwards if needed)."""
    low = setup.log_m_low
    for _ in range(3):
        x = low + np.linspace(0.0, math.log(_GRID_M_SPAN), _GRID_M_POINTS)
        R = np.repeat(_GRID_R, x.size)
        X = np.tile(x, _GRID_R.size)
        sse, _, _ = setup.sse(R, np.exp(X), _COARSE_DT_S)
        sse = sse.reshape(_GRID_R.size, x.size)
        best_column = np.argmin(sse, axis=1)
        if np.min(sse[:, -1]) > np.min(sse) or best_column.max() < x.size - 1:
            break
        low = x[-3]  # the best lies at the top of the range: search stronger
    # parabola through the best column and its neighbours in each row
    cols = np.clip(best_column, 1, x.size - 2)
    idx = np.stack([cols - 1, cols, cols + 1], axis=1)
    _, _, c = _parabola_vertex(x[idx], np.take_along_axis(sse, idx, axis=1))
    return _GRID_R, c


def _stencil(
    setup: _Setup, R: NDArray[np.float64], centre: NDArray[np.float64], step, points, dt_s
):
    """SSE on per-row stencils log M* = centre + step·points, kept above the feasibility bound."""
    step = np.broadcast_to(np.asarray(step, float), R.shape)
    lowest = centre + step * points.min()
    centre = centre + np.maximum(setup.log_m_low - lowest, 0.0)
    X = centre[:, None] + step[:, None] * points[None, :]
    sse, misfit, u = setup.sse(np.repeat(R, points.size), np.exp(X.ravel()), dt_s)
    best = int(np.argmin(sse))  # the best candidate first, for its residuals
    order = np.r_[best, np.delete(np.arange(sse.size), best)]
    misfit = Misfit(misfit.sse[order], misfit.sse_per_rep[order], misfit.offsets_s[order])
    return X, sse.reshape(X.shape), misfit, u[order[:1]]


@dataclass(frozen=True)
class _Surface:
    """SSE(R, log M*) ≈ a(R) + b(R)(log M* − c(R))², from per-R parabolas."""

    R: NDArray[np.float64]
    a: NDArray[np.float64]
    b: NDArray[np.float64]
    c: NDArray[np.float64]

    def splines(self):
        return (
            CubicSpline(self.R, self.a),
            CubicSpline(self.R, np.log(self.b)),
            CubicSpline(self.R, self.c),
        )


def _best_r(surface: _Surface) -> float:
    a_spline, _, _ = surface.splines()
    k = int(np.argmin(surface.a))
    lo = surface.R[max(k - 1, 0)]
    hi = surface.R[min(k + 1, surface.R.size - 1)]
    if hi <= lo:
        return float(surface.R[k])
    res = minimize_scalar(a_spline, bounds=(lo, hi), method="bounded", options={"xatol": 1e-4})
    return float(res.x) if res.fun <= surface.a[k] else float(surface.R[k])


def _one_rm_profile(surface: _Surface, threshold: float, p_hat: float):
    """min over R of the quadratic surface, on a grid of log M* [-] → (grid, profile)."""
    a_spline, logb_spline, c_spline = surface.splines()
    r_fine = np.linspace(0.0, 1.0, 401)
    a = a_spline(r_fine)
    b = np.exp(logb_spline(r_fine))
    c = c_spline(r_fine)
    ceiling = max(p_hat, float(a.min())) + 4.0 * threshold
    relevant = a <= ceiling
    reach = np.sqrt(np.maximum(ceiling - a, 0.0) / b)
    lo = float(np.min((c - reach)[relevant]))
    hi = float(np.max((c + reach)[relevant]))
    grid = np.linspace(lo, hi, 801)
    q = np.min(a[:, None] + b[:, None] * (grid[None, :] - c[:, None]) ** 2, axis=0)
    return grid, q


def _correlation(a_spline, logb_spline, c_spline, r_hat: float) -> float:
    """corr(R, log M*) from the Hessian of a(R) + b(R)(x − c(R))² at the optimum."""
    b = float(np.exp(logb_spline(r_hat)))
    dc = float(c_spline(r_hat, 1))
    d2a = max(float(a_spline(r_hat, 2)), 0.0)
    h11 = d2a + 2.0 * b * dc * dc
    h22 = 2.0 * b
    h12 = -2.0 * b * dc
    denom = math.sqrt(h11 * h22)
    return float(np.clip(-h12 / denom, -1.0, 1.0)) if denom > 0 else 0.0
