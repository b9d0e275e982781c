"""Noise level, effective sample size and profile-likelihood thresholds for the fitter.

The residuals of a velocity curve reconstructed from a phone are not
independent: the signal chain low-pass filters the acceleration and
integrates it, so neighbouring residuals share most of their error. Treating
n samples as n independent observations would make every interval far too
narrow. The fitter therefore inflates the residual variance by the
*long-run variance factor* f = 1 + 2 Σ_k w_k ρ_k of the residuals (ρ_k the
pooled lag-k autocorrelation within reps, w_k Bartlett weights; Newey & West
1987), which is the factor by which autocorrelated noise inflates the variance
of a least-squares estimate whose sensitivities vary slowly compared with the
noise. The effective number of observations is n/f.

The 95 % profile-likelihood interval of a parameter is the set of values
whose profiled sum of squares exceeds the minimum by less than

    Δ = σ̂² f F⁻¹(0.95; 1, n/f − p),

the F-quantile accounting for σ̂² being estimated from the same residuals
(Bates & Watts 1988, section 6.1; Venzon & Moolgavkar 1988).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import stats

#: Confidence level of every interval the fitter reports.
CONFIDENCE = 0.95
#: Bartlett bandwidth as a fraction of the shortest rep's sample count.
BANDWIDTH_FRACTION = 0.5


@dataclass(frozen=True)
class NoiseModel:
    """Residual noise of a fit.

    Attributes
    ----------
    sigma_m_s : float
        Residual standard deviation σ̂ = √(SSE/(n − p)) [m/s].
    long_run_factor : float
        f ≥ 1, variance inflation from autocorrelated residuals [-].
    n_samples : int
        Number of residuals n.
    n_parameters : int
        Number of fitted parameters p (R, M* and one offset per rep).
    threshold : float
        Δ, the rise of the profiled SSE that bounds the 95 % interval [m²/s²].
    """

    sigma_m_s: float
    long_run_factor: float
    n_samples: int
    n_parameters: int
    threshold: float

    @property
    def effective_samples(self) -> float:
        """n/f, the number of independent observations the residuals are worth."""
        return self.n_samples / self.long_run_factor


def long_run_variance_factor(
    residuals: Sequence[NDArray[np.float64]], bandwidth_fraction: float = BANDWIDTH_FRACTION
) -> float:
    """Long-run variance factor f = 1 + 2 Σ_{k=1}^{K} (1 − k/(K+1)) ρ_k of residual series.

    Parameters
    ----------
    residuals : sequence of ndarray
        One residual series per rep [m/s]; autocovariances are pooled over reps
        and never taken across two reps.
    bandwidth_fraction : float
        K = ⌊fraction · shortest series length⌋ (at least 1).

    Returns
    -------
    float
        f, clipped below at 1 (negative correlation is not credited).
    """
    series = [np.asarray(r, dtype=float) for r in residuals if np.size(r) > 1]
    if not series:
        return 1.0
    n_total = sum(r.size for r in series)
    gamma0 = sum(float(np.dot(r, r)) for r in series) / n_total
    if gamma0 <= 0.0:
        return 1.0
    n_min = min(r.size for r in series)
    K = max(1, int(bandwidth_fraction * n_min))
    factor = 1.0
    for k in range(1, K + 1):
        gamma_k = sum(float(np.dot(r[:-k], r[k:])) for r in series) / n_total
        factor += 2.0 * (1.0 - k / (K + 1)) * gamma_k / gamma0
    return max(1.0, factor)


def noise_model(
    residuals: Sequence[NDArray[np.float64]], n_parameters: int, confidence: float = CONFIDENCE
) -> NoiseModel:
    """σ̂, f and the profile-likelihood threshold Δ from the residuals at the optimum."""
    n = int(sum(np.size(r) for r in residuals))
    sse = float(sum(np.dot(r, r) for r in residuals))
    dof = max(n - n_parameters, 1)
    sigma2 = sse / dof
    f = long_run_variance_factor(residuals)
    nu = max(n / f - n_parameters, 1.0)
    quantile = float(stats.f.ppf(confidence, 1, nu))
    return NoiseModel(
        sigma_m_s=float(np.sqrt(sigma2)),
        long_run_factor=f,
        n_samples=n,
        n_parameters=n_parameters,
        threshold=sigma2 * f * quantile,
    )


def crossing_interval(
    grid: NDArray[np.float64], profile: NDArray[np.float64], best: float, level: float
) -> tuple[float, float]:
    """Where a sampled profile first rises above ``level`` on each side of ``best``.

    ``profile`` is sampled on the increasing ``grid``; crossings are linearly
    interpolated. A side that never crosses returns the grid's end there (the
    parameter's bound, or the edge of the region searched).
    """
    i_best = int(np.clip(np.searchsorted(grid, best), 0, grid.size - 1))
    above = profile > level
    low = grid[0]
    left = np.flatnonzero(above[: i_best + 1])
    if left.size:
        j = int(left[-1])
        low = _interpolate_crossing(grid, profile, j, level) if j + 1 < grid.size else grid[j]
    high = grid[-1]
    right = np.flatnonzero(above[i_best:]) + i_best
    if right.size:
        j = int(right[0])
        high = _interpolate_crossing(grid, profile, j - 1, level) if j > 0 else grid[0]
    return float(min(low, best)), float(max(high, best))


def _interpolate_crossing(grid, profile, j: int, level: float) -> float:
    """Crossing of ``level`` between grid[j] and grid[j + 1]."""
    p0, p1 = profile[j], profile[j + 1]
    if p1 == p0:
        return float(grid[j])
    frac = np.clip((level - p0) / (p1 - p0), 0.0, 1.0)
    return float(grid[j] + frac * (grid[j + 1] - grid[j]))
