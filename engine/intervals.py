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
#: Bartlett bandwidth as a fraction of the shortest rep's sample count. Wide, because the
#: velocity errors of an integrated, filtered phone signal stay correlated over much of a
#: rep; with 0.25 the R and M* intervals of 40 synthetic test days (engine.calibration)
#: covered 95 % and 80 %, with 0.5 (this value) 100 % and 90 %.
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
    residuals: Sequence[NDArray[np.float64]],
    n_parameters: int,
    confidence: float = CONFIDENCE,
    bandwidth_fraction: float = BANDWIDTH_FRACTION,
) -> NoiseModel:
    """σ̂, f and the profile-likelihood threshold Δ from the residuals at the optimum."""
    n = int(sum(np.size(r) for r in residuals))
    sse = float(sum(np.dot(r, r) for r in residuals))
    dof = max(n - n_parameters, 1)
    sigma2 = sse / dof
    f = long_run_variance_factor(residuals, bandwidth_fraction)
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


def _interpolate_crossing(
    grid: NDArray[np.float64], profile: NDArray[np.float64], j: int, level: float
) -> float:
    """Crossing of ``level`` between grid[j] and grid[j + 1]."""
    p0, p1 = profile[j], profile[j + 1]
    if p1 == p0:
        return float(grid[j])
    frac = np.clip((level - p0) / (p1 - p0), 0.0, 1.0)
    return float(grid[j] + frac * (grid[j + 1] - grid[j]))


@dataclass(frozen=True)
class RobustAdjustment:
    """Interval thresholds widened for rep-to-rep variation (reps as clusters).

    Attributes
    ----------
    thresholds : tuple of float
        Δ_j per parameter (R, log M*) [m²/s²]: the larger of the model-based Δ
        and the cluster-robust one.
    variance_ratios : tuple of float
        Cluster-robust over model-based variance per parameter [-].
    n_clusters : int
        Number of reps G.
    """

    thresholds: tuple[float, float]
    variance_ratios: tuple[float, float]
    n_clusters: int


#: Fewest reps for the cluster-robust variance (with fewer, it is too noisy to use).
MIN_CLUSTERS = 3


def cluster_robust_thresholds(
    sensitivities: Sequence[NDArray[np.float64]],
    residuals: Sequence[NDArray[np.float64]],
    noise: NoiseModel,
    confidence: float = CONFIDENCE,
) -> RobustAdjustment:
    """Per-parameter profile thresholds that also hold when reps differ from each other.

    Each rep of a real session deviates from the model in its own way (the start
    knee angle, effort and foot position vary from rep to rep), an error shared
    by all samples of that rep that no within-rep noise estimate can see. With
    S_i the profiled sensitivities ∂v/∂θ of rep i (start-time offsets
    re-optimised) and r_i its residuals, the cluster-robust ("sandwich")
    variance is V = H⁻¹ B H⁻¹, H = Σ S_iᵀS_i, B = G/(G−1) Σ (S_iᵀr_i)(S_iᵀr_i)ᵀ
    (Liang & Zeger 1986). For a sum of squares locally quadratic in θ the
    profile of θ_j rises by d²/(H⁻¹)_jj at a distance d, so the interval
    θ̂_j ± √(q V_jj) is the profile interval with threshold
    Δ_j = q V_jj/(H⁻¹)_jj, q = F⁻¹(confidence; 1, G − 1). This is the robust
    adjusted profile likelihood of Royall & Tsou (2003). Each Δ_j is the larger
    of this and the model-based Δ of :func:`noise_model`.

    Parameters
    ----------
    sensitivities : sequence of ndarray, shape (n_i, 2)
        Profiled sensitivities of each rep's fitted samples to (R, log M*).
    residuals : sequence of ndarray, shape (n_i,)
        Residuals of each rep at the optimum [m/s].
    noise : NoiseModel
        The model-based noise and threshold.
    """
    base = noise.threshold
    G = len(residuals)
    H = sum(S.T @ S for S, _ in zip(sensitivities, residuals, strict=True))
    if G < MIN_CLUSTERS or not np.all(np.isfinite(H)) or np.linalg.cond(H) > 1e12:
        return RobustAdjustment((base, base), (1.0, 1.0), G)
    scores = np.array([S.T @ r for S, r in zip(sensitivities, residuals, strict=True)])
    B = G / (G - 1) * scores.T @ scores
    H_inv = np.linalg.inv(H)
    V = H_inv @ B @ H_inv
    q = float(stats.f.ppf(confidence, 1, G - 1))
    model_variance = noise.sigma_m_s**2 * noise.long_run_factor * np.diag(H_inv)
    thresholds = tuple(max(base, q * V[j, j] / H_inv[j, j]) for j in range(2))
    ratios = tuple(float(V[j, j] / model_variance[j]) for j in range(2))
    # both tuples have one entry per parameter (R, log M*), which mypy cannot count
    return RobustAdjustment(thresholds, ratios, G)  # type: ignore[arg-type]
