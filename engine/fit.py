"""The inverse problem: fast-twitch fraction R and model 1RM M* from one test day's lifts.

:func:`fit_lifts` takes the measured concentric velocity curve of each rep
(several reps per load allowed; one rep works too, with wider intervals) and
returns R and M* with 95 % intervals, a quality verdict a coach can read, and
the model curves at the estimate (MODEL.md, "The inverse problem"; the thesis'
idea of "back-calculating" the parameters from lift trajectories, section 2.2.2).

Unknowns: R ∈ [0, 1], M* above the smallest strength that can start every
load from its start angle, and one start-time offset per rep (nuisance). The
objective is the sum of squared velocity residuals, each rep fitted from its
start to just past its peak (:data:`engine.alignment.FIT_END_FRACTION`: the
model's lock-out drop of velocity is left out).

Method (no starting guess; every stage is one large call of
:func:`engine.simulate.simulate_batch`, offsets profiled out analytically by
:mod:`engine.alignment` without further simulation):

1. *Global grid*: 11 values of R × 14 log-spaced M* from the feasibility
   bound to 8× it (moved up if the best lies at the top).
2. *Ridge*: for 11 values of R, a 5-point stencil in log M* around the grid's
   best; a parabola per R locates the ridge M*(R) (R and M* trade off along it).
3. *Profile*: 15 values of R plus 6 near the best, each with a 5-point stencil
   as wide as the conditional uncertainty of M*, at the fine time step (2 ms).
   Per R a parabola gives the profiled minimum p(R), the ridge c(R) and the
   curvature b(R): SSE(R, log M*) ≈ p(R) + b(R)(log M* − c(R))².
4. *Optimum*: R̂ minimises a cubic spline of p(R) (local refinement by
   ``scipy.optimize.minimize_scalar``), M̂* = exp c(R̂).
5. *Intervals by profile likelihood*: R's is {R : p(R) − p̂ ≤ Δ_R}, M*'s is
   {M* : min_R SSE(R, M*) − p̂ ≤ Δ_M}. Δ comes from the residuals at the
   optimum (:func:`engine.intervals.noise_model`: residual variance inflated
   by its long-run variance factor for the autocorrelation of filtered
   signals, F-quantile with the effective number of observations), widened
   per parameter where the cluster-robust variance with reps as clusters is
   larger (:func:`engine.intervals.cluster_robust_thresholds`; the robust
   adjusted profile likelihood of Royall & Tsou 2003), which accounts for
   rep-to-rep variation (start angle, effort) the model does not carry.
   Calibration is measured end to end from synthetic phone files by
   ``benchmarks/fit_accuracy.py`` (≥ 200 cases) and
   ``tests/engine/test_calibration.py``.

Reps that hold several pushes are left out before the fit, and a rep whose
misfit is far above the others' is left out and the fit repeated; both are
named in the result and its message.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline
from scipy.optimize import minimize_scalar
from scipy.signal import find_peaks

from engine.alignment import (
    OFFSET_MARGIN_S,
    Misfit,
    RepData,
    model_grid,
    predict,
    profile_offsets,
)
from engine.errors import FitError
from engine.intervals import (
    NoiseModel,
    RobustAdjustment,
    cluster_robust_thresholds,
    crossing_interval,
    noise_model,
)
from engine.params import Machine, start_angle_rad

#: Version of the model and fitting method; stored with every fit result.
MODEL_VERSION = "legpress-thesis-2.2/descherevskii-1+fit-1"

#: The default machine (MODEL.md: ramp π/6, no chair mass).
DEFAULT_MACHINE = Machine()

Quality = Literal["good", "poor_fit", "r_undetermined"]

#: R's 95 % interval wider than this: "R not determined by these lifts".
R_UNDETERMINED_WIDTH = 0.5
#: Residual RMS above this fraction of the median peak velocity is a poor fit.
POOR_FIT_RELATIVE_RMS = 0.12
#: ... and above this absolute level [m/s] (below it, any shape fits well enough).
POOR_FIT_MIN_RMS_M_S = 0.05
#: A second velocity hump this prominent (fraction of the peak) makes a rep two pushes.
MULTI_PUSH_PROMINENCE = 0.3
#: A rep whose residual RMS exceeds this many times the median rep's is refitted without.
OUTLIER_RMS_FACTOR = 3.0
#: ... if it also exceeds this [m/s].
OUTLIER_MIN_RMS_M_S = 0.1
#: Fewest samples a rep must have.
MIN_SAMPLES_PER_REP = 8
#: Loads as fractions of M* that make a well-spread session (the accuracy benchmark's).
SUGGESTED_LOAD_FRACTIONS = (0.50, 0.70, 0.85)

_GRID_R = np.linspace(0.0, 1.0, 11)
_GRID_M_POINTS = 14
_GRID_M_SPAN = 8.0
_RIDGE_R = np.linspace(0.0, 1.0, 11)
_RIDGE_STEP = 0.04
_RIDGE_POINTS = np.arange(-2, 3)
_PROFILE_R = np.linspace(0.0, 1.0, 15)
_PROFILE_POINTS = np.arange(-2, 3)
_PROFILE_EXTRA_R = np.array([-0.03, -0.015, -0.005, 0.005, 0.015, 0.03])
_PROFILE_STEP_LIMITS = (0.002, 0.06)
_COARSE_DT_S = 4e-3
_FINE_DT_S = 2e-3
_FEASIBILITY_MARGIN = 1.02
_CURVE_STEP_S = 0.004
_SENSITIVITY_STEP_R = 0.01
# The profile stencils' width follows the conditional uncertainty of M*; a narrow
# provisional noise estimate keeps them where the surface is quadratic.
_STENCIL_BANDWIDTH_FRACTION = 0.25
_SENSITIVITY_STEP_X = 0.005


# ----------------------------------------------------------------------------- data classes


@dataclass(frozen=True, eq=False)
class MeasuredLift:
    """One rep's concentric phase as measured.

    Parameters
    ----------
    load_kg : float
        Weight-stack mass M_w [kg].
    knee_angle_deg : float
        Inner knee angle at the start θ₀ [deg].
    t_s : array_like
        Sample times on the rep's own clock [s], strictly increasing.
    v_m_s : array_like
        Stack velocity along its path [m/s].
    """

    load_kg: float
    knee_angle_deg: float
    t_s: NDArray[np.float64]
    v_m_s: NDArray[np.float64]

    def __post_init__(self) -> None:
        t = np.array(self.t_s, dtype=float).ravel()
        v = np.array(self.v_m_s, dtype=float).ravel()
        if not (math.isfinite(self.load_kg) and self.load_kg > 0):
            raise FitError(f"a lift's load must be a positive mass in kg, got {self.load_kg!r}")
        if not (math.isfinite(self.knee_angle_deg) and 0.0 <= self.knee_angle_deg < 180.0):
            raise FitError(
                f"a lift's start knee angle must lie in [0, 180) degrees, got "
                f"{self.knee_angle_deg!r}"
            )
        if t.size != v.size:
            raise FitError(f"a rep has {t.size} times but {v.size} velocities")
        if t.size < MIN_SAMPLES_PER_REP:
            raise FitError(
                f"a rep at {self.load_kg:g} kg has only {t.size} samples; at least "
                f"{MIN_SAMPLES_PER_REP} are needed (record at 50 Hz or more)"
            )
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            raise FitError(f"a rep at {self.load_kg:g} kg holds missing (non-finite) samples")
        if np.any(np.diff(t) <= 0):
            raise FitError(f"a rep at {self.load_kg:g} kg has times that do not increase")
        if v.max() <= 0.05:
            raise FitError(
                f"a rep at {self.load_kg:g} kg never moves faster than 0.05 m/s: it is not a lift"
            )
        t.setflags(write=False)
        v.setflags(write=False)
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "v_m_s", v)

    @classmethod
    def from_rep(cls, rep: Any, load_kg: float, knee_angle_deg: float = 70.0) -> MeasuredLift:
        """From an :class:`engine.signal.Rep` (its rep-relative ``t_s`` and ``v_m_s``)."""
        return cls(float(load_kg), float(knee_angle_deg), rep.t_s, rep.v_m_s)


@dataclass(frozen=True)
class Estimate:
    """A fitted value with its 95 % interval."""

    estimate: float
    ci95_low: float
    ci95_high: float

    @property
    def width(self) -> float:
        """ci95_high − ci95_low."""
        return self.ci95_high - self.ci95_low

    def contains(self, value: float) -> bool:
        """Whether ``value`` lies in the 95 % interval."""
        return self.ci95_low <= value <= self.ci95_high

    def to_dict(self) -> dict[str, Any]:
        return {"estimate": self.estimate, "ci95": [self.ci95_low, self.ci95_high]}


@dataclass(frozen=True, eq=False)
class RepFit:
    """One rep with the model's curve at the estimate.

    Attributes
    ----------
    load_kg, knee_angle_deg : float
        The rep's load [kg] and start knee angle [deg].
    time_offset_s : float
        Start of the model's lift on the rep's clock [s] (nuisance parameter).
    rms_residual_m_s : float
        RMS of measured minus model velocity over the fitted part of the rep [m/s].
    fitted_until_s : float
        End of the fitted part [s]: the rep is fitted from its start until its
        velocity falls to :data:`engine.alignment.FIT_END_FRACTION` of the peak.
    t_s, v_m_s : ndarray
        The measured samples [s], [m/s].
    model_v_m_s : ndarray
        The model's velocity at ``t_s`` [m/s].
    model_t_s, model_curve_v_m_s : ndarray
        The model's curve on a fine grid over the rep's window, on the rep's clock.
    """

    load_kg: float
    knee_angle_deg: float
    time_offset_s: float
    rms_residual_m_s: float
    fitted_until_s: float
    t_s: NDArray[np.float64]
    v_m_s: NDArray[np.float64]
    model_v_m_s: NDArray[np.float64]
    model_t_s: NDArray[np.float64]
    model_curve_v_m_s: NDArray[np.float64]

    def to_dict(self) -> dict[str, Any]:
        return {
            "load_kg": self.load_kg,
            "knee_angle_deg": self.knee_angle_deg,
            "time_offset_s": self.time_offset_s,
            "rms_residual_m_s": self.rms_residual_m_s,
            "fitted_until_s": self.fitted_until_s,
            "t_s": _list(self.t_s),
            "v_m_s": _list(self.v_m_s),
            "model_v_m_s": _list(self.model_v_m_s),
            "model_t_s": _list(self.model_t_s),
            "model_curve_v_m_s": _list(self.model_curve_v_m_s),
        }


@dataclass(frozen=True, eq=False)
class Profile:
    """A profile-likelihood curve: the rise of the profiled SSE over its minimum, in units of Δ.

    A value ≤ 1 lies inside the 95 % interval.
    """

    values: NDArray[np.float64]
    relative_rise: NDArray[np.float64]

    def to_dict(self) -> dict[str, Any]:
        return {"values": _list(self.values), "relative_rise": _list(self.relative_rise)}


@dataclass(frozen=True)
class FitInputs:
    """The inputs a fit used (SI units)."""

    body_mass_kg: float
    limb_length_m: float
    moment_arm_ratio: float
    ramp_angle_rad: float
    chair_mass_kg: float
    loads_kg: tuple[float, ...]
    knee_angles_deg: tuple[float, ...]
    samples_per_rep: tuple[int, ...]

    def to_dict(self) -> dict[str, Any]:
        out = dict(self.__dict__)
        for key in ("loads_kg", "knee_angles_deg", "samples_per_rep"):
            out[key] = list(out[key])
        return out


@dataclass(frozen=True, eq=False)
class FitResult:
    """R and M* fitted to one test day, with uncertainty, quality and the curves.

    Attributes
    ----------
    fast_fraction : Estimate
        Fast-twitch fraction R [-], 95 % profile-likelihood interval.
    one_rm_kg : Estimate
        Model 1RM M* [kg] (from the fully bent knee), 95 % profile-likelihood interval.
    one_rm_at_start_angle_kg : Estimate
        1RM from ``start_knee_angle_deg`` [kg] (a linear function of M*; MODEL.md "Strength").
    start_knee_angle_deg : float
        The most common start knee angle of the lifts [deg].
    correlation : float
        Correlation of the R and M* estimates from the local curvature of the SSE [-].
    reps : tuple of RepFit
        Per rep: offset, residual RMS and curves.
    rms_residual_m_s : float
        RMS residual over all samples [m/s].
    noise : NoiseModel
        σ̂, long-run variance factor and the interval threshold.
    quality : {"good", "poor_fit", "r_undetermined"}
    message : str
        One or two sentences for the coach, with what would help.
    profile_fast_fraction, profile_one_rm : Profile
        The profile-likelihood curves behind the intervals.
    robust : RobustAdjustment
        The rep-to-rep (cluster-robust) widening of the thresholds.
    excluded : tuple of ExcludedRep
        Reps left out (index into the lifts given) and why: several pushes in
        one rep, or a misfit far above the other reps' (then refitted without).
    inputs : FitInputs
    model_version : str
    method : str
    """

    fast_fraction: Estimate
    one_rm_kg: Estimate
    one_rm_at_start_angle_kg: Estimate
    start_knee_angle_deg: float
    correlation: float
    reps: tuple[RepFit, ...]
    rms_residual_m_s: float
    noise: NoiseModel
    quality: Quality
    message: str
    profile_fast_fraction: Profile
    profile_one_rm: Profile
    inputs: FitInputs
    robust: RobustAdjustment
    excluded: tuple[ExcludedRep, ...] = ()
    model_version: str = MODEL_VERSION
    method: str = field(
        default="profile likelihood, residual variance inflated for autocorrelation"
    )

    @property
    def reps_used(self) -> int:
        return len(self.reps)

    @property
    def time_offsets_s(self) -> tuple[float, ...]:
        return tuple(r.time_offset_s for r in self.reps)

    @property
    def rms_residual_per_rep_m_s(self) -> tuple[float, ...]:
        return tuple(r.rms_residual_m_s for r in self.reps)

    def to_dict(self, *, curves: bool = True) -> dict[str, Any]:
        """JSON-friendly form (floats, lists and strings only)."""
        out: dict[str, Any] = {
            "fast_fraction": self.fast_fraction.to_dict(),
            "one_rm_kg": self.one_rm_kg.to_dict(),
            "one_rm_at_start_angle_kg": self.one_rm_at_start_angle_kg.to_dict(),
            "start_knee_angle_deg": self.start_knee_angle_deg,
            "correlation": self.correlation,
            "rms_residual_m_s": self.rms_residual_m_s,
            "rms_residual_per_rep_m_s": list(self.rms_residual_per_rep_m_s),
            "time_offsets_s": list(self.time_offsets_s),
            "reps_used": self.reps_used,
            "reps_excluded": [e.to_dict() for e in self.excluded],
            "loads_used": len({(r.load_kg, r.knee_angle_deg) for r in self.reps}),
            "quality": self.quality,
            "message": self.message,
            "noise": {
                "sigma_m_s": self.noise.sigma_m_s,
                "long_run_factor": self.noise.long_run_factor,
                "effective_samples": self.noise.effective_samples,
                "n_samples": self.noise.n_samples,
                "n_parameters": self.noise.n_parameters,
                "threshold_m2_s2": self.noise.threshold,
                "rep_variance_ratio": list(self.robust.variance_ratios),
            },
            "inputs": self.inputs.to_dict(),
            "model_version": self.model_version,
            "method": self.method,
        }
        if curves:
            out["reps"] = [r.to_dict() for r in self.reps]
            out["profile_fast_fraction"] = self.profile_fast_fraction.to_dict()
            out["profile_one_rm_kg"] = self.profile_one_rm.to_dict()
        return out


def _list(a: NDArray[np.float64]) -> list[float]:
    return [float(x) for x in np.round(np.asarray(a, dtype=float), 6)]


# ----------------------------------------------------------------------------- the problem


@dataclass(frozen=True)
class _Setup:
    """Everything fixed during one fit."""

    body_mass_kg: float
    limb_length_m: float
    moment_arm_ratio: float
    machine: Machine
    loads_kg: NDArray[np.float64]  # per condition
    knees_deg: NDArray[np.float64]  # per condition
    reps: RepData
    max_duration_s: float
    log_m_low: float  # log of the smallest M* searched

    @property
    def n_conditions(self) -> int:
        return int(self.loads_kg.size)

    def simulate(self, R: NDArray[np.float64], M: NDArray[np.float64], dt_s: float):
        """Model curves (N, C, n_t + 1) for candidates (R, M*) and which candidates fail."""
        from engine.simulate import simulate_batch

        N, C = R.size, self.n_conditions
        batch = simulate_batch(
            fast_fraction=np.repeat(R, C),
            one_rm_kg=np.repeat(M, C),
            load_kg=np.tile(self.loads_kg, N),
            knee_angle_deg=np.tile(self.knees_deg, N),
            body_mass_kg=self.body_mass_kg,
            limb_length_m=self.limb_length_m,
            moment_arm_ratio=self.moment_arm_ratio,
            ramp_angle_rad=self.machine.ramp_angle_rad,
            chair_mass_kg=self.machine.chair_mass_kg,
            dt_s=dt_s,
            max_duration_s=self.max_duration_s,
        )
        n_t = batch.t_s.size
        u = model_grid(batch.v_m_s.reshape(N, C, n_t), batch.duration_s.reshape(N, C), batch.dt_s)
        failed = batch.failed.reshape(N, C).any(axis=1)
        return u, failed

    def sse(self, R: NDArray[np.float64], M: NDArray[np.float64], dt_s: float):
        """Profiled SSE of each candidate (inf where a load cannot be started)."""
        R, M = np.broadcast_arrays(np.asarray(R, float).ravel(), np.asarray(M, float).ravel())
        u, failed = self.simulate(R, M, dt_s)
        misfit = profile_offsets(u, dt_s, self.reps)
        return np.where(failed, np.inf, misfit.sse), misfit, u


def minimum_one_rm_kg(
    load_kg: float | NDArray[np.float64],
    knee_angle_deg: float | NDArray[np.float64],
    *,
    body_mass_kg: float,
    machine: Machine = DEFAULT_MACHINE,
    limb_mass_fraction: float = 0.20,
) -> NDArray[np.float64]:
    """Smallest M* [kg] that can start ``load_kg`` from ``knee_angle_deg``.

    The inverse of MODEL.md's 1RM at the start angle:
    μ* = μ_w sin φ₀ − (μ_T + ½) sin γ − (cos γ cos φ₀ − (1 + 2μ_T) sin γ sin φ₀)/2.
    """
    m_a = limb_mass_fraction * body_mass_kg
    mu_t = ((1.0 - limb_mass_fraction) * body_mass_kg + machine.chair_mass_kg) / m_a
    phi0 = start_angle_rad(0.0) - np.radians(np.asarray(knee_angle_deg, float)) / 2.0
    sg, cg = math.sin(machine.ramp_angle_rad), math.cos(machine.ramp_angle_rad)
    sp, cp = np.sin(phi0), np.cos(phi0)
    mu_w = np.asarray(load_kg, float) / m_a
    mu_star = mu_w * sp - (mu_t + 0.5) * sg - 0.5 * (cg * cp - (1.0 + 2.0 * mu_t) * sg * sp)
    return mu_star * m_a


def _setup(lifts, body_mass_kg, limb_length_m, moment_arm_ratio, machine) -> _Setup:
    if not lifts:
        raise FitError("no lifts to fit: give at least one rep's velocity curve")
    for lift in lifts:
        if not isinstance(lift, MeasuredLift):
            raise FitError("each lift must be a MeasuredLift(load_kg, knee_angle_deg, t_s, v_m_s)")
    if not (math.isfinite(body_mass_kg) and 20.0 <= body_mass_kg <= 300.0):
        raise FitError(f"body mass must lie in 20-300 kg, got {body_mass_kg!r}")
    if not (math.isfinite(limb_length_m) and 0.1 <= limb_length_m <= 1.0):
        raise FitError(f"limb length must lie in 0.1-1.0 m, got {limb_length_m!r}")
    if not (math.isfinite(moment_arm_ratio) and 0.0 < moment_arm_ratio < 0.5):
        raise FitError(f"the moment-arm ratio r/L must lie in (0, 0.5), got {moment_arm_ratio!r}")
    conditions = sorted({(lift.load_kg, lift.knee_angle_deg) for lift in lifts})
    index = {c: i for i, c in enumerate(conditions)}
    reps = RepData.from_series(
        [lift.t_s for lift in lifts],
        [lift.v_m_s for lift in lifts],
        [index[(lift.load_kg, lift.knee_angle_deg)] for lift in lifts],
    )
    loads = np.array([c[0] for c in conditions])
    knees = np.array([c[1] for c in conditions])
    m_min = float(
        np.max(minimum_one_rm_kg(loads, knees, body_mass_kg=body_mass_kg, machine=machine))
    )
    m_low = max(_FEASIBILITY_MARGIN * m_min, 1.0)
    window = max(float(lift.t_s[-1]) for lift in lifts)
    return _Setup(
        body_mass_kg=float(body_mass_kg),
        limb_length_m=float(limb_length_m),
        moment_arm_ratio=float(moment_arm_ratio),
        machine=machine,
        loads_kg=loads,
        knees_deg=knees,
        reps=reps,
        max_duration_s=window + OFFSET_MARGIN_S + 0.05,
        log_m_low=math.log(m_low),
    )


# ----------------------------------------------------------------------------- stages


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


# ----------------------------------------------------------------------------- screening


@dataclass(frozen=True)
class ExcludedRep:
    """A rep left out of the fit, and why."""

    index: int
    load_kg: float
    reason: str

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def _pushes(lift: MeasuredLift) -> int:
    """Number of separate velocity humps (pushes) in a rep."""
    peaks, _ = find_peaks(
        np.concatenate([[0.0], lift.v_m_s, [0.0]]),
        prominence=MULTI_PUSH_PROMINENCE * float(lift.v_m_s.max()),
    )
    return int(peaks.size)


def _screen(lifts: Sequence[MeasuredLift]) -> list[ExcludedRep]:
    """Reps that are not one push from rest (e.g. two reps merged by the segmentation)."""
    return [
        ExcludedRep(i, lift.load_kg, f"{n} pushes in one rep (reps merged or a restart)")
        for i, lift in enumerate(lifts)
        if (n := _pushes(lift)) > 1
    ]


def _exclusion_sentence(excluded: Sequence[ExcludedRep]) -> str:
    pushes = [e for e in excluded if "pushes" in e.reason]
    misfits = [e for e in excluded if "pushes" not in e.reason]
    parts = []
    if pushes:
        parts.append(f"{len(pushes)} with several pushes in one rep (merged reps or a restart)")
    if misfits:
        loads = ", ".join(f"{e.load_kg:g} kg" for e in misfits)
        parts.append(f"{len(misfits)} fitting far worse than the others ({loads})")
    n = len(excluded)
    return f"{n} rep{'s' if n > 1 else ''} left out: {'; '.join(parts)}."


def _misfit_outliers(result: FitResult) -> list[int]:
    """Indices (among the fitted reps) whose misfit stands far out from the others' (at least
    two reps are kept)."""
    rms = np.array(result.rms_residual_per_rep_m_s)
    if rms.size < 3:
        return []
    limit = max(OUTLIER_RMS_FACTOR * float(np.median(rms)), OUTLIER_MIN_RMS_M_S)
    outliers = [int(i) for i in np.flatnonzero(rms > limit)]
    return outliers if rms.size - len(outliers) >= 2 else []


# ----------------------------------------------------------------------------- main


def fit_lifts(
    lifts: Sequence[MeasuredLift],
    *,
    body_mass_kg: float,
    limb_length_m: float = 0.48,
    moment_arm_ratio: float = 0.075,
    machine: Machine = DEFAULT_MACHINE,
) -> FitResult:
    """Fit R and M* to one athlete's lifts of one day (MODEL.md, "The inverse problem").

    Parameters
    ----------
    lifts : sequence of MeasuredLift
        One entry per rep: load [kg], start knee angle [deg] and the concentric
        velocity series [s], [m/s]. Reps at several loads narrow the intervals.
    body_mass_kg : float
        Body mass BM [kg].
    limb_length_m : float, optional
        Limb segment length L [m]; 0.48 (thesis table 1).
    moment_arm_ratio : float, optional
        Knee moment-arm ratio r/L [-]; 0.075 (thesis table 1).
    machine : Machine, optional
        Ramp angle [rad] and chair mass [kg].

    Returns
    -------
    FitResult
        Estimates with 95 % profile-likelihood intervals (see the module
        docstring for the method), per-rep offsets and residuals, a quality
        verdict and message, the model curves and the inputs.

    Raises
    ------
    FitError
        No usable lifts, or inputs outside the model's domain.
    """
    lifts = list(lifts)
    if not lifts:
        raise FitError("no lifts to fit: give at least one rep's velocity curve")
    excluded = _screen(lifts)
    keep = [i for i in range(len(lifts)) if i not in {e.index for e in excluded}]
    if not keep:
        raise FitError(
            "every rep holds several pushes, none is one lift from rest; record one set per "
            "load with a still pause between reps"
        )
    args = (body_mass_kg, limb_length_m, moment_arm_ratio, machine)
    result = _fit([lifts[i] for i in keep], *args, excluded)
    outliers = _misfit_outliers(result)
    if outliers:
        excluded = excluded + [
            ExcludedRep(
                keep[i],
                lifts[keep[i]].load_kg,
                f"misfit {result.reps[i].rms_residual_m_s:.2f} m/s, far above the other reps'",
            )
            for i in outliers
        ]
        keep = [k for j, k in enumerate(keep) if j not in set(outliers)]
        result = _fit([lifts[i] for i in keep], *args, excluded)
    return result


def _fit(
    lifts: list[MeasuredLift],
    body_mass_kg: float,
    limb_length_m: float,
    moment_arm_ratio: float,
    machine: Machine,
    excluded: list[ExcludedRep],
) -> FitResult:
    """One fit of all the given lifts (see :func:`fit_lifts`)."""
    setup = _setup(lifts, body_mass_kg, limb_length_m, moment_arm_ratio, machine)
    n_parameters = 2 + setup.reps.n_reps

    # 1. global grid, 2. ridge
    R_grid, c_grid = _global_grid(setup)
    ridge_centre = np.interp(_RIDGE_R, R_grid, c_grid)
    X_b, sse_b, misfit_b, u_b = _stencil(
        setup, _RIDGE_R, ridge_centre, _RIDGE_STEP, _RIDGE_POINTS, _COARSE_DT_S
    )
    a_b, b_b, c_b = _parabola_vertex(X_b, sse_b)
    ridge = _Surface(_RIDGE_R, a_b, b_b, c_b)
    r_ridge = _best_r(ridge)
    # provisional noise level from the best ridge point, for the stencil width
    provisional = noise_model(
        _residuals(setup, misfit_b, u_b, _COARSE_DT_S),
        n_parameters,
        bandwidth_fraction=_STENCIL_BANDWIDTH_FRACTION,
    )

    # 3. profile rows at the fine step
    R_c = np.unique(np.clip(np.concatenate([_PROFILE_R, r_ridge + _PROFILE_EXTRA_R]), 0.0, 1.0))
    half_width = np.sqrt(provisional.threshold / np.interp(R_c, _RIDGE_R, b_b))
    step_c = np.clip(0.5 * half_width, *_PROFILE_STEP_LIMITS)
    X_c, sse_c, _, _ = _stencil(
        setup, R_c, np.interp(R_c, _RIDGE_R, c_b), step_c, _PROFILE_POINTS, _FINE_DT_S
    )
    a_c, b_c, c_c = _parabola_vertex(X_c, sse_c)
    surface = _Surface(R_c, a_c, b_c, c_c)

    # 4. optimum and noise
    r_hat = _best_r(surface)
    a_spline, logb_spline, c_spline = surface.splines()
    x_hat = float(c_spline(r_hat))
    step_r = _SENSITIVITY_STEP_R if r_hat + _SENSITIVITY_STEP_R <= 1.0 else -_SENSITIVITY_STEP_R
    _, misfit_all, u_all = setup.sse(
        np.array([r_hat, r_hat + step_r, r_hat]),
        np.exp([x_hat, x_hat, x_hat + _SENSITIVITY_STEP_X]),
        _FINE_DT_S,
    )
    misfit = Misfit(misfit_all.sse[:1], misfit_all.sse_per_rep[:1], misfit_all.offsets_s[:1])
    u = u_all[:1]
    residuals = _residuals(setup, misfit, u, _FINE_DT_S)
    noise = noise_model(residuals, n_parameters)
    sensitivities = _sensitivities(setup, misfit_all, u_all, (step_r, _SENSITIVITY_STEP_X))
    robust = cluster_robust_thresholds(sensitivities, residuals, noise)
    threshold_r, threshold_x = robust.thresholds

    # 5. intervals, measured from the minimum of the same (parabola-spline) surface
    r_fine = np.linspace(0.0, 1.0, 1001)
    p_r = a_spline(r_fine)
    p_hat = min(float(np.min(p_r)), float(a_spline(r_hat)))
    r_low, r_high = crossing_interval(r_fine, p_r, r_hat, p_hat + threshold_r)
    m_grid, q_m = _one_rm_profile(surface, threshold_x, p_hat)
    x_low, x_high = crossing_interval(m_grid, q_m, x_hat, p_hat + threshold_x)
    fast = Estimate(r_hat, max(r_low, 0.0), min(r_high, 1.0))
    strength = Estimate(math.exp(x_hat), math.exp(x_low), math.exp(x_high))
    correlation = _correlation(a_spline, logb_spline, c_spline, r_hat)

    reps = _rep_fits(lifts, setup, u, misfit)
    rms = math.sqrt(float(misfit.sse[0]) / int(setup.reps.mask.sum()))
    knee = Counter(lift.knee_angle_deg for lift in lifts).most_common(1)[0][0]
    at_start = _one_rm_at_start(strength, knee, setup)
    quality, message = assess(fast, strength, rms, lifts, setup, reps)
    if excluded:
        message += " " + _exclusion_sentence(excluded)
    return FitResult(
        fast_fraction=fast,
        one_rm_kg=strength,
        one_rm_at_start_angle_kg=at_start,
        start_knee_angle_deg=float(knee),
        correlation=correlation,
        reps=reps,
        rms_residual_m_s=rms,
        noise=noise,
        quality=quality,
        message=message,
        profile_fast_fraction=Profile(r_fine[::10], (p_r[::10] - p_hat) / threshold_r),
        profile_one_rm=Profile(np.exp(m_grid[::4]), (q_m[::4] - p_hat) / threshold_x),
        robust=robust,
        excluded=tuple(excluded),
        inputs=FitInputs(
            body_mass_kg=setup.body_mass_kg,
            limb_length_m=setup.limb_length_m,
            moment_arm_ratio=setup.moment_arm_ratio,
            ramp_angle_rad=machine.ramp_angle_rad,
            chair_mass_kg=machine.chair_mass_kg,
            loads_kg=tuple(lift.load_kg for lift in lifts),
            knee_angles_deg=tuple(lift.knee_angle_deg for lift in lifts),
            samples_per_rep=tuple(int(lift.t_s.size) for lift in lifts),
        ),
    )


def _residuals(setup: _Setup, misfit, u, dt_s: float) -> list[NDArray[np.float64]]:
    """Residual series per rep of the first candidate."""
    reps = setup.reps
    v, _ = predict(u[:1, reps.condition, :], reps.t_s, misfit.offsets_s[:1], dt_s)
    return [(reps.v_m_s[i] - v[0, i])[reps.mask[i]] for i in range(reps.n_reps)]


def _sensitivities(setup: _Setup, misfit: Misfit, u, steps) -> list[NDArray[np.float64]]:
    """Per rep, (n_i, 2) forward differences of the prediction in (R, log M*), offsets
    re-optimised at each perturbed point (profiled sensitivities)."""
    reps = setup.reps
    v, _ = predict(u[:, reps.condition, :], reps.t_s, misfit.offsets_s, _FINE_DT_S)
    d_r = (v[1] - v[0]) / steps[0]
    d_x = (v[2] - v[0]) / steps[1]
    return [np.stack([d_r[i], d_x[i]], axis=1)[reps.mask[i]] for i in range(reps.n_reps)]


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


def _one_rm_at_start(strength: Estimate, knee_deg: float, setup: _Setup) -> Estimate:
    from engine.simulate import start_angle_one_rm_ratio

    m_a = 0.20 * setup.body_mass_kg
    mu_t = (0.80 * setup.body_mass_kg + setup.machine.chair_mass_kg) / m_a
    phi0 = start_angle_rad(knee_deg)
    values = [
        float(start_angle_one_rm_ratio(m / m_a, mu_t, setup.machine.ramp_angle_rad, phi0) * m_a)
        for m in (strength.estimate, strength.ci95_low, strength.ci95_high)
    ]
    return Estimate(*values)


def _rep_fits(lifts, setup: _Setup, u, misfit) -> tuple[RepFit, ...]:
    reps = setup.reps
    out = []
    for i, lift in enumerate(lifts):
        offset = float(misfit.offsets_s[0, i])
        u_i = u[:1, reps.condition[i : i + 1], :]
        offsets = np.array([[offset]])
        model_v = predict(u_i, lift.t_s[None, :], offsets, _FINE_DT_S)[0][0, 0]
        t_curve = np.arange(lift.t_s[0], lift.t_s[-1] + 1e-9, _CURVE_STEP_S)
        curve = predict(u_i, t_curve[None, :], offsets, _FINE_DT_S)[0][0, 0]
        n_fit = int(reps.mask[i].sum())
        rms = float(np.sqrt(np.mean((lift.v_m_s[:n_fit] - model_v[:n_fit]) ** 2)))
        out.append(
            RepFit(
                load_kg=lift.load_kg,
                knee_angle_deg=lift.knee_angle_deg,
                time_offset_s=offset,
                rms_residual_m_s=rms,
                fitted_until_s=float(lift.t_s[n_fit - 1]),
                t_s=lift.t_s,
                v_m_s=lift.v_m_s,
                model_v_m_s=model_v,
                model_t_s=t_curve,
                model_curve_v_m_s=curve,
            )
        )
    return tuple(out)


# ----------------------------------------------------------------------------- verdict


def assess(
    fast: Estimate,
    strength: Estimate,
    rms_m_s: float,
    lifts: Sequence[MeasuredLift],
    setup: _Setup,
    reps: Sequence[RepFit],
) -> tuple[Quality, str]:
    """Quality code and the coach's sentence."""
    peak = float(np.median([lift.v_m_s.max() for lift in lifts]))
    n_loads = len({lift.load_kg for lift in lifts})
    summary = (
        f"fast-twitch fraction {fast.estimate:.2f} (95 % interval {fast.ci95_low:.2f}–"
        f"{fast.ci95_high:.2f}), model 1RM {strength.estimate:.0f} kg "
        f"({strength.ci95_low:.0f}–{strength.ci95_high:.0f} kg), from {len(lifts)} "
        f"rep{'s' if len(lifts) != 1 else ''} at {n_loads} load{'s' if n_loads != 1 else ''}"
    )
    if rms_m_s > max(POOR_FIT_MIN_RMS_M_S, POOR_FIT_RELATIVE_RMS * peak):
        worst = max(reps, key=lambda r: r.rms_residual_m_s)
        return "poor_fit", (
            f"Poor fit: the model misses the measured curves by {rms_m_s:.2f} m/s on average "
            f"({100 * rms_m_s / peak:.0f} % of the peak velocity; worst rep at "
            f"{worst.load_kg:g} kg), so {summary} should not be trusted. Check the load and body "
            "mass entered, that the phone lay flat on the weight stack, and that every rep was "
            "one maximal push from a still start; then record again."
        )
    if fast.width > R_UNDETERMINED_WIDTH:
        return "r_undetermined", (
            f"R not determined by these lifts: {summary}. The curves fit, but a lower "
            "fast-twitch fraction with a higher 1RM fits them almost as well. "
            + _what_would_help(lifts, strength.estimate)
        )
    return "good", f"Good fit: {summary}."


def _what_would_help(lifts: Sequence[MeasuredLift], one_rm_kg: float) -> str:
    fractions = sorted({lift.load_kg / one_rm_kg for lift in lifts})
    wanted = [
        f for f in SUGGESTED_LOAD_FRACTIONS if all(abs(f - have) > 0.08 for have in fractions)
    ]
    if not wanted:
        heavy = round(0.92 * one_rm_kg / 2.5) * 2.5
        if max(fractions) < 0.9:
            return (
                f"A heavier set (2–3 maximal reps at about {heavy:g} kg, 92 % of the model 1RM) "
                "would separate them best; more reps at each load also help."
            )
        return "More reps at each load (3 or more) would narrow it."
    kg = ", ".join(f"{round(f * one_rm_kg / 2.5) * 2.5:g} kg" for f in wanted)
    which = "another load" if len(wanted) == 1 else "other loads"
    return (
        f"Add {which}: a set of 2–3 maximal reps at about {kg} "
        f"({', '.join(f'{100 * f:.0f} %' for f in wanted)} of the model 1RM)."
    )
