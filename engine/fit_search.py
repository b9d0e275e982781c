"""Search stages over the SSE surface, and the profiles read off it (module docstring of
:mod:`engine.fit`, stages 1-5).

:func:`_global_grid` (stage 1) finds the ridge M*(R) on a coarse grid;
:func:`_stencil` evaluates 5-point stencils in log M* per R and
:func:`_parabola_vertex` fits a parabola to each, giving the quadratic
:class:`_Surface` SSE(R, log M*) ≈ a(R) + b(R)(log M* − c(R))² (stages 2-3).
:func:`_ridge_rows` moves each stencil until its parabola's vertex lies inside it,
and :func:`_profile_rows` (stage 3) keeps dense rows of R around the profile's
minimum. :func:`_best_r` minimises the profile a(R) (stage 4); :func:`_one_rm_profile`
and :func:`_correlation` read M*'s profile and corr(R, log M*) off it (stage 5)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline
from scipy.optimize import minimize_scalar

from engine.alignment import Misfit
from engine.errors import SolverError
from engine.fit_problem import _COARSE_DT_S, _Setup

#: Stage 1's grid: values of R, and log-spaced M* from the feasibility bound to _GRID_M_SPAN× it.
_GRID_R = np.linspace(0.0, 1.0, 11)
_GRID_M_POINTS = 14
_GRID_M_SPAN = 8.0
#: Most re-evaluations of the stencil rows whose parabola vertex lies outside them (with
#: the doubling moves, enough to cross 60 steps; rough SSE rows far from the optimum
#: would otherwise be chased at the cost of a full simulation call each).
RECENTRE_MAX_ITERATIONS = 6
#: A stencil moves at most this many of its steps towards an extrapolated vertex at once
#: (doubled for each further move the same way).
RECENTRE_MAX_MOVE_STEPS = 4.0
#: A vertex this many steps beyond a stencil's edge is still taken (a short, reliable
#: extrapolation; sparing a re-evaluation for the many rows whose vertex lies just outside).
RECENTRE_REACH_STEPS = 0.5
#: A parabola whose RMS misfit to a stencil's samples exceeds this fraction of their
#: spread does not describe them (a rough row: the SSE jumps there) and is not followed.
ROUGH_FRACTION = 0.05
#: Stage 3's dense rows must lie within this distance in R of R̂, or are placed again [-]
#: (the middle of their offsets, so that rows 0.005-0.015 away flank R̂).
BAND_TOLERANCE_R = 0.015
#: Most placements of the dense rows after the first.
BAND_MAX_MOVES = 3
#: Dense rows closer in R than this [-] to a grid row are left out (the splines need
#: spaced knots; half the dense rows' own spacing).
_MIN_ROW_SPACING_R = 0.005


def _row_parabola(
    x: NDArray[np.float64], y: NDArray[np.float64], reach: float = 0.0
) -> tuple[float, float, float, float, bool, int, bool]:
    """Least-squares parabola y ≈ p₀ + p₁(x − x_k) + p₂(x − x_k)² through one row's finite
    samples (x_k the best one) → (a, b, c, vertex, convex, k, smooth).

    ``vertex`` is the parabola's vertex wherever it lies (NaN unless convex); ``smooth``
    says whether the parabola describes the samples (RMS misfit at most
    :data:`ROUGH_FRACTION` of their spread). (a, b, c) are the parabola's minimum,
    curvature and vertex when the row is smooth and the vertex lies inside the
    sampled range or less than ``reach`` beyond it, else the best sample (a, c) with
    b from the spread: the minimum of a parabola through samples with a jump lies
    below all of them and would make a spurious optimum.
    """
    finite = np.isfinite(y)
    xi, yi = x[finite], y[finite]
    k = int(np.argmin(yi))
    p2 = p1 = p0 = 0.0
    smooth = False
    if xi.size >= 3:
        p2, p1, p0 = np.polyfit(xi - xi[k], yi, 2)
        misfit = yi - np.polyval((p2, p1, p0), xi - xi[k])
        smooth = bool(np.sqrt(np.mean(misfit**2)) <= ROUGH_FRACTION * np.ptp(yi))
    convex = bool(p2 > 0)
    vertex = float(xi[k] - p1 / (2 * p2)) if convex else math.nan
    if smooth and convex and xi.min() - reach <= vertex <= xi.max() + reach:
        return float(p0 - p1 * p1 / (4 * p2)), float(p2), vertex, vertex, True, k, smooth
    spread = max(float(np.ptp(xi)), 1e-3)
    b = max(float(np.ptp(yi)), 1e-12) / spread**2
    return float(yi[k]), b, float(xi[k]), vertex, convex, k, smooth


def _parabola_vertex(
    x: NDArray[np.float64], y: NDArray[np.float64], reach: float | NDArray[np.float64] = 0.0
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Least-squares parabola y ≈ a + b (x − c)² per row; returns (a, b, c).

    Rows whose fit is not convex (b ≤ 0) or whose vertex lies outside the
    sampled range (widened by ``reach`` [x units, scalar or per row] on each side)
    fall back to the best sample (a, c) with b from the spread (:func:`_ridge_rows`
    moves such stencils until the vertex lies inside).
    """
    reach = np.broadcast_to(np.asarray(reach, float), x.shape[:1])
    rows = [_row_parabola(x[i], y[i], float(reach[i]))[:3] for i in range(x.shape[0])]
    a, b, c = (np.array(v, dtype=float) for v in zip(*rows, strict=True))
    return a, b, c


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
    setup: _Setup,
    R: NDArray[np.float64],
    centre: NDArray[np.float64],
    step: float | NDArray[np.float64],
    points: NDArray[np.intp],
    dt_s: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], Misfit, NDArray[np.float64]]:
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


def _settle(
    X: NDArray[np.float64],
    sse: NDArray[np.float64],
    step: NDArray[np.float64],
    points: NDArray[np.intp],
    log_m_low: float,
) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """Which stencil rows still need moving, and how far [log M*] they ask to move.

    A row is settled when its parabola's vertex lies inside the sampled range, or
    less than :data:`RECENTRE_REACH_STEPS` steps beyond it; or when the parabola does
    not describe the samples (a rough SSE, where the misfit jumps between the
    start-time alignments' branches: its vertex points nowhere; the best sample
    stands, as before re-centring existed); or when
    the stencil rests on the feasibility bound and the SSE still falls towards it (the
    row's minimum is the bound); or when its best sample is interior but the fit is not
    convex (the minimum is bracketed; the best sample stands for it). Any other row
    asks to move its centre to its vertex (convex) or its best, edge, sample.
    """
    pending = np.zeros(X.shape[0], dtype=bool)
    move = np.zeros(X.shape[0])
    centre = X[:, 0] - step * points.min()
    for i in range(X.shape[0]):
        finite = np.isfinite(sse[i])
        x = X[i, finite]
        _, _, _, vertex, convex, k, smooth = _row_parabola(X[i], sse[i])
        at_bound = x.min() <= log_m_low + 1e-12
        reach = RECENTRE_REACH_STEPS * step[i]
        if not smooth or (convex and x.min() - reach <= vertex <= x.max() + reach):
            continue
        if at_bound and (vertex < x.min() if convex else k == 0):
            continue
        if convex:
            target = vertex
        elif k in (0, x.size - 1):
            target = float(x[k])
        else:
            continue
        move[i] = target - centre[i]
        pending[i] = True
    return pending, move


@dataclass(frozen=True)
class _Rows:
    """Per-R parabolas SSE ≈ a + b (log M* − c)² of settled stencils (:func:`_ridge_rows`).

    Attributes
    ----------
    R, a, b, c : ndarray
        Values of R [-], the profiled minima [m²/s²], curvatures [m²/s²] and
        ridge log M* [-] per row.
    misfit : Misfit
        Misfit of the best candidate evaluated, alone.
    u : ndarray
        That candidate's model curves, shape (1, n_conditions, n_t + 1).
    stencil_calls : int
        Stencil evaluations made (1 when no row needed moving).
    """

    R: NDArray[np.float64]
    a: NDArray[np.float64]
    b: NDArray[np.float64]
    c: NDArray[np.float64]
    misfit: Misfit
    u: NDArray[np.float64]
    stencil_calls: int

    @property
    def surface(self) -> _Surface:
        return _Surface(self.R, self.a, self.b, self.c)

    def subset(self, keep: NDArray[np.bool_]) -> _Rows:
        """The rows where ``keep`` is true (the best candidate kept)."""
        return replace(self, R=self.R[keep], a=self.a[keep], b=self.b[keep], c=self.c[keep])

    def merged(self, other: _Rows) -> _Rows:
        """Both sets of rows, sorted by R (the better best candidate kept)."""
        order = np.argsort(np.concatenate([self.R, other.R]), kind="stable")
        R, a, b, c = (np.concatenate([getattr(self, f), getattr(other, f)])[order] for f in "Rabc")
        best = self if self.misfit.sse[0] <= other.misfit.sse[0] else other
        calls = self.stencil_calls + other.stencil_calls
        return _Rows(R, a, b, c, best.misfit, best.u, calls)


def _ridge_rows(
    setup: _Setup,
    R: NDArray[np.float64],
    centre: NDArray[np.float64],
    step: float | NDArray[np.float64],
    points: NDArray[np.intp],
    dt_s: float,
    *,
    max_iterations: int = RECENTRE_MAX_ITERATIONS,
) -> _Rows:
    """Stencils in log M* per R, moved until each row's parabola has its vertex inside.

    A parabola fitted to a stencil that misses the valley extrapolates its vertex
    (or is not even convex); taking the stencil's edge for the minimum then
    overstates the profiled SSE of that R and biases R̂ (issue 12: stage 2's wide
    parabolas put the ridge ≈ 1 % low in M* at heavy loads, further than a
    narrow stage-3 stencil reaches). Rows that are not settled (:func:`_settle`)
    are evaluated again around their new centre, only they, until all are.

    Parameters
    ----------
    setup : _Setup
        The fit's objective.
    R : ndarray
        Values of R of the rows [-].
    centre : ndarray
        First centres of the stencils in log M* [-].
    step : float or ndarray
        Stencil step in log M* per row [-].
    points : ndarray
        Stencil offsets in steps (symmetric, e.g. −2…2).
    dt_s : float
        Model time step [s].
    max_iterations : int
        Most re-evaluations of unsettled rows.

    Raises
    ------
    SolverError
        The row holding the lowest SSE is still unsettled after ``max_iterations``
        moves (other unsettled rows keep their best sample, as the search did before).
    """
    R = np.asarray(R, float)
    step = np.broadcast_to(np.asarray(step, float), R.shape).copy()
    X, sse, misfit, u = _stencil(setup, R, np.asarray(centre, float), step, points, dt_s)
    pending, move = _settle(X, sse, step, points, setup.log_m_low)
    last = np.zeros(R.size)  # each row's previous move [log M*]
    streak = np.zeros(R.size)  # and how many moves in a row went that way
    calls = 1
    while pending.any():
        if calls > max_iterations:
            # A row still moving after the cap keeps its best sample, as a bound on its
            # minimum: harmless away from the optimum (a rough SSE far up the valley's
            # side), but an optimum resting on such a row is not a result.
            best_row = int(np.argmin(np.nanmin(np.where(np.isfinite(sse), sse, np.nan), axis=1)))
            if pending[best_row]:
                raise SolverError(
                    f"the fit's search did not find the SSE valley in M* at its best R "
                    f"({R[best_row]:.2f}) within {max_iterations} moves; the lifts may not be "
                    "lifts of this model (check the loads and the start angle)"
                )
            break
        rows = np.flatnonzero(pending)
        # An extrapolated vertex is only a direction: move at most a few steps, doubling
        # the allowance while the row keeps moving the same way (a far valley, or a
        # near-linear SSE whose parabola understates the distance).
        streak = np.where(np.sign(move) == np.sign(last), streak + 1, 0.0)
        limit = RECENTRE_MAX_MOVE_STEPS * step * 2.0**streak
        last = np.clip(move, -limit, limit)
        centre_now = X[:, 0] - step * points.min()
        X_i, sse_i, misfit_i, u_i = _stencil(
            setup, R[rows], (centre_now + last)[rows], step[rows], points, dt_s
        )
        calls += 1
        X[rows], sse[rows] = X_i, sse_i
        if misfit_i.sse[0] < misfit.sse[0]:
            misfit, u = misfit_i, u_i
        pending_i, move_i = _settle(X_i, sse_i, step[rows], points, setup.log_m_low)
        pending[:], move[:] = False, 0.0
        pending[rows], move[rows] = pending_i, move_i
    a, b, c = _parabola_vertex(X, sse, RECENTRE_REACH_STEPS * step)
    first = Misfit(misfit.sse[:1], misfit.sse_per_rep[:1], misfit.offsets_s[:1])
    return _Rows(R, a, b, c, first, u, calls)


@dataclass(frozen=True)
class _Surface:
    """SSE(R, log M*) ≈ a(R) + b(R)(log M* − c(R))², from per-R parabolas."""

    R: NDArray[np.float64]
    a: NDArray[np.float64]
    b: NDArray[np.float64]
    c: NDArray[np.float64]

    def splines(
        self,
    ) -> tuple[CubicSpline[np.float64], CubicSpline[np.float64], CubicSpline[np.float64]]:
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
    # scipy-stubs: minimize_scalar's objective must return a float, a spline's value at a float
    # is a 0-d array (which minimize_scalar takes)
    res = minimize_scalar(  # type: ignore[call-overload]
        a_spline, bounds=(lo, hi), method="bounded", options={"xatol": 1e-4}
    )
    return float(res.x) if res.fun <= surface.a[k] else float(surface.R[k])


def _dense_rows(
    r_centre: float, offsets: NDArray[np.float64], base: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Values of R [-] at ``r_centre + offsets`` in [0, 1], none within
    :data:`_MIN_ROW_SPACING_R` of a row of ``base``."""
    dense = np.unique(np.clip(r_centre + offsets, 0.0, 1.0))
    gap = np.min(np.abs(dense[:, None] - base[None, :]), axis=1)
    spaced: NDArray[np.float64] = dense[gap >= _MIN_ROW_SPACING_R]
    return spaced


def _profile_rows(
    setup: _Setup,
    R_base: NDArray[np.float64],
    r_centre: float,
    offsets: NDArray[np.float64],
    centre_of: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    step_of: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    points: NDArray[np.intp],
    dt_s: float,
) -> tuple[_Rows, float]:
    """Stage 3: settled rows at ``R_base`` and densely at ``r_centre + offsets`` → (rows, R̂).

    The dense rows are what resolve p(R) near its minimum. They are placed around
    stage 2's best R; when the profile's own minimum R̂ lies further than
    :data:`BAND_TOLERANCE_R` from where they were placed (stage 2 misled), they are
    placed again around R̂, centred on the settled ridge, until it does not.

    Parameters
    ----------
    centre_of, step_of : callable
        First stencil centre and step in log M* [-] for given values of R [-].

    Raises
    ------
    SolverError
        The best row does not settle (:func:`_ridge_rows`). (When R̂ still moves after
        :data:`BAND_MAX_MOVES` placements the last one stands.)
    """
    base = np.clip(np.asarray(R_base, float), 0.0, 1.0)
    R = np.unique(np.concatenate([base, _dense_rows(r_centre, offsets, base)]))
    rows = _ridge_rows(setup, R, centre_of(R), step_of(R), points, dt_s)
    r_hat = _best_r(rows.surface)
    for _ in range(BAND_MAX_MOVES):
        if abs(r_hat - r_centre) <= BAND_TOLERANCE_R:
            return rows, r_hat
        # the dense rows move to R̂ (replaced, not added: rows a few thousandths apart
        # from two placements would make the splines oscillate wherever the SSE is rough)
        r_centre = r_hat
        new = _dense_rows(r_centre, offsets, base)
        ridge = CubicSpline(rows.R, rows.c)  # the settled ridge, closer than stage 2's
        kept = rows.subset(np.isin(rows.R, base))
        rows = kept.merged(_ridge_rows(setup, new, ridge(new), step_of(new), points, dt_s))
        r_hat = _best_r(rows.surface)
    # R̂ still hopping: a rough profile (its rows disagree by more than their spacing
    # explains); the last placement stands, its intervals show the roughness.
    return rows, r_hat


def _one_rm_profile(
    surface: _Surface, threshold: float, p_hat: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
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
    q: NDArray[np.float64] = np.min(
        a[:, None] + b[:, None] * (grid[None, :] - c[:, None]) ** 2, axis=0
    )
    return grid, q


def _correlation(
    a_spline: CubicSpline[np.float64],
    logb_spline: CubicSpline[np.float64],
    c_spline: CubicSpline[np.float64],
    r_hat: float,
) -> float:
    """corr(R, log M*) from the Hessian of a(R) + b(R)(x − c(R))² at the optimum."""
    b = float(np.exp(logb_spline(r_hat)))
    dc = float(c_spline(r_hat, 1))
    d2a = max(float(a_spline(r_hat, 2)), 0.0)
    h11 = d2a + 2.0 * b * dc * dc
    h22 = 2.0 * b
    h12 = -2.0 * b * dc
    denom = math.sqrt(h11 * h22)
    return float(np.clip(-h12 / denom, -1.0, 1.0)) if denom > 0 else 0.0
