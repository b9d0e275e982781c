"""Pooled R across an athlete's test days: one fast-twitch fraction R, one M* per day (issue 16).

R is a fibre-type property that changes slowly with training, while M* follows the
training (thesis section 3; issue 16). One test day alone leaves R wide; several
test days of one training block, fitted together, narrow it.

Model. Each day d keeps its own inputs (its lifts and their start angles, body
mass, limb length, moment arm, machine), its own M*_d and its own rep start
offsets; **R is shared by all days** (a random walk of step σ_step = 0 per day).
Shared R is the stated choice: within a training block R drifts by a few
hundredths at most (issue 16's benchmark: ≤ 0.03 over the block), less than a
single day's interval; the pooled interval then covers the block's mean R
(``benchmarks/pool_accuracy.py`` measures it on athletes whose R drifts by up to
0.03). That the days agree with one R is tested (below) and the result says when
they do not, so a real change of R within the window shows rather than being
averaged away.

Method (MODEL.md, "The inverse problem"; the single-day machinery of
:mod:`engine.fit` reused, nothing re-derived):

1. *Each day's fit* (:func:`engine.fit.fit_lifts`, or the caller's fit of the day:
   a :class:`~engine.fit.FitResult`, or the stored :class:`~engine.day.DayResult`,
   whose :class:`~engine.day.RProfile` keeps what this step reads): its profile
   p_d(R) = min over M*_d and offsets of SSE_d, and its 95 % threshold Δ_R,d
   (residual noise inflated for autocorrelation, widened for rep-to-rep
   variation and start-angle uncertainty; :mod:`engine.intervals`,
   :func:`engine.fit_angles.widen_for_angles`). The fit stores the noise-scaled
   profile q_d(R) = (p_d(R) − p̂_d)/Δ_R,d (:attr:`engine.fit.FitResult.profile_fast_fraction`),
   a day's 95 % interval being {q_d ≤ 1}.
2. *Pooled profile*: given R the days are independent (each M*_d and its offsets
   are optimised for that day alone), so the joint profile of R is the sum of the
   days' profiles, each on its own noise scale. Each Δ_R,d is the day's variance
   scale times the F-quantile k_d its fit used (model-based F⁻¹(0.95; 1, ν_d),
   ν_d = n/f − p, or cluster-robust F⁻¹(0.95; 1, G_d − 1); :class:`_DayScale`), so
   k_d·q_d(R) is the day's robust-adjusted deviance and D(R) = Σ_d k_d q_d(R) the
   pool's (the robust adjusted profile likelihood of Royall & Tsou 2003 adds over
   independent samples). The pooled 95 % interval is {D − D̂ ≤ k}, k = F⁻¹(0.95; 1, ν)
   with ν the Welch–Satterthwaite degrees of freedom of the days' variance scales,
   each day weighed by its information about R (:func:`_pooled_dof`). R̂ minimises
   a cubic spline of D. With one day this is that day's fit (same profile, same
   quantile; tested).
3. *M* per day*: M̂*_d = exp c_d(R̂), c_d(R) the day's ridge, found by stencils in
   log M* at 7 values of R across the pooled region
   (:func:`engine.fit_search._ridge_rows`, the fit's stage 3 at its fine time step,
   on the day's own reps at the angles its fit used). Its 95 % interval is the
   profile {x : min_R J_d(R, x) − min J_d ≤ 1} with
   J_d(R, x) = Σ_{e≠d} k_e q_e(R)/k_M,d + SSE_d(R, x)/Δ_M,d: the other days hold R,
   the day's own quadratic surface SSE_d ≈ a_d(R) + b_d(R)(x − c_d(R))² is read on
   its M* threshold Δ_M,d (quantile k_M,d), as the single-day fit reads its M*
   profile; the day's own quantile bounds it, as M*_d rests on that day's data.
4. *Agreement of the days*: under a shared R, D̂ is the likelihood-ratio statistic
   of one R against one R per day; D̂/(D − 1) ≈ F(D − 1, ν) (D days). Its p-value is
   reported; below :data:`CONSISTENCY_LEVEL` the message says that the days disagree
   and which day sits furthest from the pooled R.

Tolerances: a fit given for a day must be of the day's body mass and each of its
fitted reps one of the day's lifts, sample for sample within the stored curves'
rounding (:data:`SAMPLE_AGREEMENT`; else :class:`~engine.errors.FitError`); the
stencils' SSE, re-evaluated here, must reproduce each day's stored profile between
the rows within :data:`ROW_AGREEMENT` threshold units (else the day's fit and its
reps, machine or body disagree: :class:`~engine.errors.SolverError`); a row that
does not settle raises the same (:func:`engine.fit_search._ridge_rows`).

:class:`PooledResult` is the result, typed like :class:`engine.day.DayResult`:
frozen dataclasses of floats, strings and tuples; :meth:`PooledResult.to_json`
carries :data:`SCHEMA_VERSION` and :meth:`PooledResult.from_json` reads it back.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import stats
from scipy.interpolate import CubicSpline
from scipy.optimize import minimize_scalar

from engine import domain
from engine.day import DayResult, IntervalEstimate, _from_json, _to_json
from engine.errors import FitError, LegpressError, SolverError
from engine.fit import DEFAULT_MACHINE, Estimate, FitResult, MeasuredLift, Profile, fit_lifts
from engine.fit_problem import _FINE_DT_S, _Setup, _setup
from engine.fit_search import _ridge_rows
from engine.intervals import (
    CONFIDENCE,
    MIN_CLUSTERS,
    NoiseModel,
    RobustAdjustment,
    crossing_interval,
)
from engine.params import Machine

__all__ = [
    "CONSISTENCY_LEVEL",
    "METHOD",
    "ROW_AGREEMENT",
    "SAMPLE_AGREEMENT",
    "SCHEMA_VERSION",
    "PooledDay",
    "PooledDayResult",
    "PooledResult",
    "fit_pooled",
]

#: Version of :class:`PooledResult`'s stored form.
SCHEMA_VERSION = 1
#: The pooling model, as stored with the result (module docstring).
METHOD = "shared-R; random-walk step 0 per day; summed noise-scaled day profiles"
#: Below this p-value of the agreement statistic the days are said to disagree on R.
CONSISTENCY_LEVEL = 0.05
#: Largest disagreement [threshold units Δ_R,d] between a day's stored profile and the
#: SSE re-evaluated at the M* stencils' rows (module docstring, tolerances).
ROW_AGREEMENT = 0.5
#: Largest difference [s], [m/s] between a fitted rep's samples and the day's lift they
#: must be: the stored curves' rounding (:data:`engine.day._CURVE_DECIMALS`, 6 decimals).
SAMPLE_AGREEMENT = 1e-6
#: Fine grid of R [-] on which the pooled profile is read.
_R_FINE = np.linspace(0.0, 1.0, 1001)
#: Stencil rows in R per day, and the region they span: where the day's criterion J_d
#: (module docstring, step 3) lies within this many threshold units of its minimum,
#: at least ±:data:`_ROW_MIN_HALF_SPAN` around R̂.
_M_ROWS = 7
_ROW_SPAN = 4.0
_ROW_MIN_HALF_SPAN = 0.02
#: Stencil offsets in steps, and the step's share of M*'s conditional half-width and its
#: limits [log M*] (as the fit's stage 3, :data:`engine.fit._PROFILE_STEP_LIMITS`).
_STENCIL_POINTS = np.arange(-2, 3)
_STENCIL_STEP_SHARE = 0.5
_STENCIL_STEP_LIMITS = (0.002, 0.06)
#: Grid points of the R and log M* grids of each day's M* profile.
_M_PROFILE_R_POINTS = 201
_M_PROFILE_X_POINTS = 801
#: Step in R [-] of the second difference that weighs each day's information about R in
#: the pooled degrees of freedom (:func:`_pooled_dof`); broad, so that the spline's own
#: wiggles do not count.
_CURVATURE_STEP_R = 0.03
#: Relative tolerance when telling which threshold a day's fit used (:class:`_DayScale`).
_THRESHOLD_MATCH = 1e-6


# --- what a pooled fit takes -----------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class PooledDay:
    """One test day of the pool, with its own inputs.

    Attributes
    ----------
    label : str
        The day as the caller names it (a date, a session id); echoed in the result.
    lifts : tuple of MeasuredLift
        The reps offered to the day's fit (load [kg], protocol start angle [deg],
        velocity series [s], [m/s]).
    body_mass_kg : float
        Body mass that day [kg].
    machine : Machine
        The machine of that day: ramp angle [rad], chair mass [kg], friction [N].
    limb_length_m, moment_arm_ratio : float
        L [m] and r/L [-] (thesis table 1 by default).
    start_angles : {"from_travel", "as_given"}
        As :func:`engine.fit.fit_lifts`.
    """

    label: str
    lifts: tuple[MeasuredLift, ...]
    body_mass_kg: float
    machine: Machine = DEFAULT_MACHINE
    limb_length_m: float = domain.LIMB_LENGTH_M
    moment_arm_ratio: float = domain.MOMENT_ARM_RATIO
    start_angles: str = "from_travel"

    def fit(self) -> FitResult:
        """The day's own fit (:func:`engine.fit.fit_lifts` on its inputs)."""
        return fit_lifts(
            self.lifts,
            body_mass_kg=self.body_mass_kg,
            limb_length_m=self.limb_length_m,
            moment_arm_ratio=self.moment_arm_ratio,
            machine=self.machine,
            start_angles=self.start_angles,
        )


# --- what it gives ---------------------------------------------------------------------------


@dataclass(frozen=True)
class PooledDayResult:
    """One day of a pooled fit.

    Attributes
    ----------
    label : str
        :attr:`PooledDay.label`.
    one_rm_kg : IntervalEstimate
        M*_d [kg] at the pooled R, its 95 % interval with R free under the other days.
    one_rm_at_start_angle_kg : IntervalEstimate
        The same as the 1RM from the day's start angle, on the day's machine [kg].
    own_fast_fraction, own_one_rm_kg : IntervalEstimate
        The day's own fit: R [-] and M* [kg], for comparison.
    own_rise_at_pooled : float
        The day's own profile at the pooled R, q_d(R̂) [threshold units]: above 1 the
        pooled R lies outside the day's own interval.
    start_knee_angle_deg : float
        The day's protocol start angle [deg].
    body_mass_kg : float
        [kg].
    ramp_angle_rad, chair_mass_kg, friction_n : float
        The day's machine [rad], [kg], [N].
    reps_used : int
        Reps the day's fit used.
    """

    label: str
    one_rm_kg: IntervalEstimate
    one_rm_at_start_angle_kg: IntervalEstimate
    own_fast_fraction: IntervalEstimate
    own_one_rm_kg: IntervalEstimate
    own_rise_at_pooled: float
    start_knee_angle_deg: float
    body_mass_kg: float
    ramp_angle_rad: float
    chair_mass_kg: float
    friction_n: float
    reps_used: int


@dataclass(frozen=True)
class PooledResult:
    """A pooled fit of an athlete's test days (module docstring).

    Attributes
    ----------
    schema_version : int
        :data:`SCHEMA_VERSION` of the stored form.
    model_version : str
        The days' model and fitting method (:data:`engine.fit.MODEL_VERSION`).
    method : str
        :data:`METHOD`.
    fast_fraction : IntervalEstimate
        The pooled R [-] and its 95 % interval.
    days : tuple of PooledDayResult
        Per day, in the order given.
    agreement_statistic : float
        D̂, the pooled deviance at R̂ [-]; D̂/(D − 1) ≈ F(D − 1, ν) when the days share R.
    agreement_p : float
        Its p-value (1 with one day).
    consistent : bool
        Whether ``agreement_p`` ≥ :data:`CONSISTENCY_LEVEL`.
    message : str
        What a coach reads.
    profile_fast_fraction : tuple of float
        R [-] at which ``profile_rise`` is given (steps of 0.01).
    profile_rise : tuple of float
        (D(R) − D̂)/k [pooled threshold units]: ≤ 1 inside the 95 % interval.
    """

    schema_version: int
    model_version: str
    method: str
    fast_fraction: IntervalEstimate
    days: tuple[PooledDayResult, ...]
    agreement_statistic: float
    agreement_p: float
    consistent: bool
    message: str
    profile_fast_fraction: tuple[float, ...]
    profile_rise: tuple[float, ...]

    @property
    def n_days(self) -> int:
        return len(self.days)

    def to_json(self) -> dict[str, Any]:
        """The stored form: JSON types only, nan as None."""
        out: dict[str, Any] = _to_json(self)
        return out

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> PooledResult:
        """Read a stored form back.

        Raises
        ------
        ValueError
            ``data`` is not a pooled result of a known version.
        """
        version = data.get("schema_version")
        if version != SCHEMA_VERSION:
            raise ValueError(f"unknown pooled result schema version {version!r}")
        try:
            return _from_json(cls, data)
        except (KeyError, TypeError) as exc:
            raise ValueError(f"not a pooled result: {exc!r}") from exc


# --- the entry point -------------------------------------------------------------------------


def fit_pooled(
    days: Sequence[PooledDay], fits: Sequence[FitResult | DayResult | None] | None = None
) -> PooledResult:
    """Fit one R to an athlete's test days, M* free per day (module docstring).

    Parameters
    ----------
    days : sequence of PooledDay
        The test days of the window, each with its own inputs, in the order to report.
    fits : sequence of FitResult, DayResult or None, optional
        Each day's own fit, when the caller keeps them (a day's fit changes only when
        that day does): :meth:`PooledDay.fit`'s result, or the day's stored result
        (:func:`engine.day.assess`, read back with :meth:`engine.day.DayResult.from_json`).
        A day given None, or a stored result without what pooling reads (stored before
        :class:`engine.day.RProfile` existed, or without its curves), is fitted here, as
        is every day when ``fits`` is not given.

    Returns
    -------
    PooledResult

    Raises
    ------
    FitError
        No day, a day that cannot be fitted, or ``fits`` that are not the days' fits
        (another body mass, or a fitted rep that is not one of the day's lifts).
    SolverError
        A day's M* stencils do not settle, or do not reproduce its fit's profile
        within :data:`ROW_AGREEMENT`.
    """
    days = list(days)
    if not days:
        raise FitError("no test day to pool: give at least one day's lifts")
    given = [None] * len(days) if fits is None else list(fits)
    if len(given) != len(days):
        raise FitError(f"{len(days)} days but {len(given)} fits: give one fit per day")
    day_fits = [_fit_of_day(day, fit) for day, fit in zip(days, given, strict=True)]

    own = np.array([_own_profile(fit) for fit in day_fits])  # q_d(R), (D, R_fine)
    scales = [_DayScale.of(fit) for fit in day_fits]
    deviance = np.array([scale.r_quantile * q for scale, q in zip(scales, own, strict=True)])
    total = deviance.sum(axis=0)
    r_hat = _minimum(total)
    spline = CubicSpline(_R_FINE, total)
    d_hat = float(spline(r_hat))
    dof = _pooled_dof(deviance, [s.r_dof for s in scales], r_hat)
    quantile = float(stats.f.ppf(CONFIDENCE, 1, dof))
    rise = (total - d_hat) / quantile
    low, high = crossing_interval(_R_FINE, rise, r_hat, 1.0)
    fast = IntervalEstimate(r_hat, (max(low, 0.0), min(high, 1.0)))

    results = [
        _day_result(day, fit, scale, own[d], total - deviance[d], r_hat)
        for d, (day, fit, scale) in enumerate(zip(days, day_fits, scales, strict=True))
    ]
    n = len(days)
    statistic = max(d_hat, 0.0)
    p = float(stats.f.sf(statistic / (n - 1), n - 1, dof)) if n > 1 else 1.0
    consistent = p >= CONSISTENCY_LEVEL
    return PooledResult(
        schema_version=SCHEMA_VERSION,
        model_version=day_fits[0].model_version,
        method=METHOD,
        fast_fraction=fast,
        days=tuple(results),
        agreement_statistic=statistic,
        agreement_p=p,
        consistent=consistent,
        message=_message(fast, results, p, consistent),
        profile_fast_fraction=tuple(float(r) for r in _R_FINE[::10]),
        profile_rise=tuple(float(v) for v in rise[::10]),
    )


# --- the steps -------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _DayFit:
    """What pooling reads of a day's fit (module docstring, step 1), from a
    :class:`~engine.fit.FitResult` or a stored :class:`~engine.day.DayResult`.

    ``reps`` are the fitted reps at the start angles the fit used [kg], [deg], [s], [m/s].
    """

    model_version: str
    body_mass_kg: float
    fast_fraction: Estimate
    one_rm_kg: Estimate
    correlation: float
    start_knee_angle_deg: float
    profile: Profile
    noise: NoiseModel
    robust: RobustAdjustment
    reps: tuple[MeasuredLift, ...]

    @classmethod
    def of_fit(cls, fit: FitResult) -> _DayFit:
        return cls(
            model_version=fit.model_version,
            body_mass_kg=fit.inputs.body_mass_kg,
            fast_fraction=fit.fast_fraction,
            one_rm_kg=fit.one_rm_kg,
            correlation=fit.correlation,
            start_knee_angle_deg=fit.start_knee_angle_deg,
            profile=fit.profile_fast_fraction,
            noise=fit.noise,
            robust=fit.robust,
            reps=tuple(MeasuredLift(r.load_kg, r.knee_angle_deg, r.t_s, r.v_m_s) for r in fit.reps),
        )

    @classmethod
    def of_result(cls, result: DayResult) -> _DayFit | None:
        """None when the stored result lacks what pooling reads (no R profile: stored before
        version 3 of :class:`~engine.day.DayResult`; no curves)."""
        stored = result.r_profile
        if stored is None or len(result.reps) != result.reps_used or not result.reps:
            return None
        n_reps = len(result.reps)
        return cls(
            model_version=result.model_version,
            body_mass_kg=result.inputs.body_mass_kg,
            fast_fraction=_estimate(result.fast_fraction),
            one_rm_kg=_estimate(result.one_rm_kg),
            correlation=stored.correlation,
            start_knee_angle_deg=result.start_knee_angle_deg,
            profile=Profile(np.asarray(stored.fast_fraction), np.asarray(stored.rise)),
            noise=NoiseModel(
                sigma_m_s=stored.sigma_m_s,
                long_run_factor=stored.long_run_factor,
                n_samples=stored.n_samples,
                n_parameters=2 + n_reps,  # R, M* and one offset per rep (engine.fit)
                threshold=stored.threshold_m2_s2,
            ),
            robust=RobustAdjustment(stored.thresholds_m2_s2, stored.variance_ratios, n_reps),
            reps=tuple(
                MeasuredLift(r.load_kg, r.knee_angle_deg, np.asarray(r.t_s), np.asarray(r.v_m_s))
                for r in result.reps
            ),
        )


def _estimate(value: IntervalEstimate) -> Estimate:
    return Estimate(value.estimate, *value.ci95)


def _fit_of_day(day: PooledDay, given: FitResult | DayResult | None) -> _DayFit:
    """The day's fit as given (checked to be of the day), or fitted here."""
    if isinstance(given, FitResult):
        fit: _DayFit | None = _DayFit.of_fit(given)
    else:
        fit = _DayFit.of_result(given) if given is not None else None
    if fit is None:
        return _DayFit.of_fit(_fit_day(day))
    _check_fit_of_day(day, fit)
    return fit


def _fit_day(day: PooledDay) -> FitResult:
    """The day's own fit; its error names the day."""
    try:
        return day.fit()
    except LegpressError as exc:
        raise type(exc)(f"day {day.label!r}: {exc}") from exc


def _check_fit_of_day(day: PooledDay, fit: _DayFit) -> None:
    """A fit given must be of the day's body, and each rep it fitted one of the day's lifts."""
    if fit.body_mass_kg != day.body_mass_kg or not all(
        any(_same_samples(rep, lift) for lift in day.lifts) for rep in fit.reps
    ):
        raise FitError(
            f"the fit given for day {day.label!r} is not a fit of its lifts and body mass; "
            "fit the day again (PooledDay.fit)"
        )


def _same_samples(rep: MeasuredLift, lift: MeasuredLift) -> bool:
    """The same load and samples (the start angle is the fit's own estimate)."""
    return (
        rep.load_kg == lift.load_kg
        and rep.t_s.size == lift.t_s.size
        and bool(np.allclose(rep.t_s, lift.t_s, rtol=0.0, atol=SAMPLE_AGREEMENT))
        and bool(np.allclose(rep.v_m_s, lift.v_m_s, rtol=0.0, atol=SAMPLE_AGREEMENT))
    )


@dataclass(frozen=True)
class _DayScale:
    """A day's 95 % thresholds Δ_R, Δ_M split into quantile and degrees of freedom.

    Each threshold of a day's fit is a variance scale times an F-quantile
    (:mod:`engine.intervals`): the model-based F⁻¹(0.95; 1, n/f − p) (also when widened
    for the start angles, :func:`engine.fit_angles.widen_for_angles`), or, where the
    cluster-robust threshold is the larger, F⁻¹(0.95; 1, G − 1) with G reps. A day's
    profile in deviance units is its quantile times its noise-scaled profile.
    """

    r_quantile: float
    r_dof: float
    x_quantile: float

    @classmethod
    def of(cls, fit: _DayFit) -> _DayScale:
        noise, robust = fit.noise, fit.robust
        scale = noise.sigma_m_s**2 * noise.long_run_factor
        model = (noise.threshold / scale, max(noise.effective_samples - noise.n_parameters, 1.0))
        picked = []
        for threshold, ratio in zip(robust.thresholds, robust.variance_ratios, strict=True):
            quantile, dof = model
            if robust.n_clusters >= MIN_CLUSTERS:
                g_dof = float(robust.n_clusters - 1)
                g_quantile = float(stats.f.ppf(CONFIDENCE, 1, g_dof))
                robust_threshold = g_quantile * ratio * scale
                if robust_threshold > noise.threshold and math.isclose(
                    threshold, robust_threshold, rel_tol=_THRESHOLD_MATCH
                ):
                    quantile, dof = g_quantile, g_dof
            picked.append((quantile, dof))
        return cls(picked[0][0], picked[0][1], picked[1][0])


def _pooled_dof(deviance: NDArray[np.float64], dofs: Sequence[float], r_hat: float) -> float:
    """Degrees of freedom of the pooled variance scale (Welch–Satterthwaite): the days'
    own, each weighed by its information about R near R̂, (Σ w_d)²/Σ (w_d²/ν_d) with w_d
    the second difference of day d's deviance over :data:`_CURVATURE_STEP_R`. With one day
    (or days of equal information and dof ν each) it is Σ ν_d: with one day, that day's."""
    h = _CURVATURE_STEP_R
    r0 = float(np.clip(r_hat - h, 0.0, 1.0 - 2.0 * h))
    points = np.array([r0, r0 + h, r0 + 2.0 * h])
    w = np.array([max(float(np.diff(np.interp(points, _R_FINE, d), 2)[0]), 0.0) for d in deviance])
    nu = np.asarray(dofs, dtype=float)
    if not np.sum(w) > 0.0:
        return float(np.sum(nu))
    return max(float(np.sum(w) ** 2 / np.sum(w**2 / nu)), 1.0)


def _own_profile(fit: _DayFit) -> NDArray[np.float64]:
    """The day's noise-scaled profile q_d(R) [threshold units] on :data:`_R_FINE`."""
    profile = fit.profile
    values = np.asarray(profile.relative_rise, dtype=float)
    if not np.all(np.isfinite(values)):
        raise FitError("a day's fit holds no finite profile of R; fit the day again")
    q: NDArray[np.float64] = CubicSpline(np.asarray(profile.values, dtype=float), values)(_R_FINE)
    return q


def _minimum(total: NDArray[np.float64]) -> float:
    """R [-] minimising the cubic spline of a profile sampled on :data:`_R_FINE`."""
    k = int(np.argmin(total))
    lo, hi = _R_FINE[max(k - 1, 0)], _R_FINE[min(k + 1, _R_FINE.size - 1)]
    spline = CubicSpline(_R_FINE, total)
    # scipy-stubs: the spline's value at a float is a 0-d array, which minimize_scalar takes
    res = minimize_scalar(  # type: ignore[call-overload]
        spline, bounds=(lo, hi), method="bounded", options={"xatol": 1e-5}
    )
    return float(res.x) if res.success and res.fun <= total[k] else float(_R_FINE[k])


def _day_setup(day: PooledDay, fit: _DayFit) -> _Setup:
    """The objective of the day's fit: its fitted reps at the start angles it used."""
    return _setup(fit.reps, day.body_mass_kg, day.limb_length_m, day.moment_arm_ratio, day.machine)


def _day_result(
    day: PooledDay,
    fit: _DayFit,
    scale: _DayScale,
    own: NDArray[np.float64],
    others: NDArray[np.float64],
    r_hat: float,
) -> PooledDayResult:
    """Step 3 of the module docstring for one day; ``own`` is its q_d(R) [its threshold
    units], ``others`` the other days' summed deviance [-], both on :data:`_R_FINE`."""
    threshold_r, threshold_x = (float(t) for t in fit.robust.thresholds)
    # J_d in the day's M* threshold units, minimised over M* (a profile in R)
    others_x = others / scale.x_quantile
    base = others_x + own * threshold_r / threshold_x
    inside = base - base.min() <= _ROW_SPAN
    lo = min(float(_R_FINE[inside].min()), max(r_hat - _ROW_MIN_HALF_SPAN, 0.0))
    hi = max(float(_R_FINE[inside].max()), min(r_hat + _ROW_MIN_HALF_SPAN, 1.0))
    R = np.linspace(lo, hi, _M_ROWS)
    setup = _day_setup(day, fit)
    rows = _ridge_rows(
        setup, R, _ridge_guess(fit, R), _stencil_step(fit), _STENCIL_POINTS, _FINE_DT_S
    )
    _check_rows(day, R, rows.a, own, threshold_r)

    a = CubicSpline(R, rows.a)
    logb = CubicSpline(R, np.log(rows.b))
    c = CubicSpline(R, rows.c)
    x_hat = float(c(r_hat))
    x_low, x_high = _one_rm_interval(R, a, logb, c, others_x, x_hat, threshold_x)
    values = np.exp([x_hat, x_low, x_high])
    at_start = day.machine.one_rm_at_start_kg(
        values, fit.start_knee_angle_deg, body_mass_kg=day.body_mass_kg
    )
    return PooledDayResult(
        label=day.label,
        one_rm_kg=IntervalEstimate(float(values[0]), (float(values[1]), float(values[2]))),
        one_rm_at_start_angle_kg=IntervalEstimate(
            float(at_start[0]), (float(at_start[1]), float(at_start[2]))
        ),
        own_fast_fraction=_interval(fit.fast_fraction),
        own_one_rm_kg=_interval(fit.one_rm_kg),
        own_rise_at_pooled=float(np.interp(r_hat, _R_FINE, own)),
        start_knee_angle_deg=float(fit.start_knee_angle_deg),
        body_mass_kg=float(day.body_mass_kg),
        ramp_angle_rad=float(day.machine.ramp_angle_rad),
        chair_mass_kg=float(day.machine.chair_mass_kg),
        friction_n=float(day.machine.friction_n),
        reps_used=len(fit.reps),
    )


def _ridge_guess(fit: _DayFit, R: NDArray[np.float64]) -> NDArray[np.float64]:
    """First stencil centres [log M*] at ``R``: the day's estimate moved along the ridge's
    slope, as the fit's correlation and interval half-widths give it (Gaussian approximation;
    the stencils then move to the valley, :func:`engine.fit_search._ridge_rows`)."""
    half_r = max(0.5 * fit.fast_fraction.width, 1e-3)
    half_x = 0.5 * math.log(fit.one_rm_kg.ci95_high / fit.one_rm_kg.ci95_low)
    slope = fit.correlation * half_x / half_r
    guess: NDArray[np.float64] = math.log(fit.one_rm_kg.estimate) + slope * (
        R - fit.fast_fraction.estimate
    )
    return guess


def _stencil_step(fit: _DayFit) -> float:
    """Stencil step [log M*]: a share of M*'s conditional half-width at the day's optimum."""
    half_x = 0.5 * math.log(fit.one_rm_kg.ci95_high / fit.one_rm_kg.ci95_low)
    conditional = half_x * math.sqrt(max(1.0 - fit.correlation**2, 0.0))
    return float(np.clip(_STENCIL_STEP_SHARE * conditional, *_STENCIL_STEP_LIMITS))


def _check_rows(
    day: PooledDay,
    R: NDArray[np.float64],
    a: NDArray[np.float64],
    own: NDArray[np.float64],
    threshold_r: float,
) -> None:
    """The re-evaluated profile must have the stored one's shape (module docstring)."""
    fresh = (a - a.min()) / threshold_r
    stored = np.interp(R, _R_FINE, own)
    stored = stored - stored.min()
    worst = float(np.max(np.abs(fresh - stored)))
    if not worst <= ROW_AGREEMENT:
        raise SolverError(
            f"day {day.label!r}: its re-evaluated SSE differs from its fit's profile by "
            f"{worst:.2f} threshold units (tolerance {ROW_AGREEMENT}); fit the day again"
        )


def _one_rm_interval(
    R: NDArray[np.float64],
    a: CubicSpline[np.float64],
    logb: CubicSpline[np.float64],
    c: CubicSpline[np.float64],
    others: NDArray[np.float64],
    x_hat: float,
    threshold_x: float,
) -> tuple[float, float]:
    """log M*_d's 95 % interval [-]: {x : min_R J_d(R, x) − min J_d ≤ 1} (module docstring);
    ``others`` is the other days' deviance on :data:`_R_FINE` in the day's M* quantiles."""
    r = np.linspace(R[0], R[-1], _M_PROFILE_R_POINTS)
    b = np.exp(logb(r)) / threshold_x
    ridge = c(r)
    base = np.interp(r, _R_FINE, others) + a(r) / threshold_x
    ceiling = float(base.min()) + _ROW_SPAN
    relevant = base <= ceiling
    reach = np.sqrt(np.maximum(ceiling - base, 0.0) / b)
    grid = np.linspace(
        min(float(np.min((ridge - reach)[relevant])), x_hat),
        max(float(np.max((ridge + reach)[relevant])), x_hat),
        _M_PROFILE_X_POINTS,
    )
    j = np.min(base[:, None] + b[:, None] * (grid[None, :] - ridge[:, None]) ** 2, axis=0)
    return crossing_interval(grid, j, x_hat, float(j.min()) + 1.0)


def _interval(estimate: Any) -> IntervalEstimate:
    return IntervalEstimate(
        float(estimate.estimate), (float(estimate.ci95_low), float(estimate.ci95_high))
    )


def _message(
    fast: IntervalEstimate, days: Sequence[PooledDayResult], p: float, consistent: bool
) -> str:
    """What a coach reads: the pooled R beside one day's, and whether the days agree."""
    low, high = fast.ci95
    widths = [d.own_fast_fraction.ci95[1] - d.own_fast_fraction.ci95[0] for d in days]
    n = len(days)
    text = (
        f"R pooled over {n} test day{'s' if n != 1 else ''}: {fast.estimate:.2f} "
        f"({low:.2f}-{high:.2f}, {high - low:.2f} wide; one day alone: "
        f"{float(np.median(widths)):.2f} wide in the median)."
    )
    if not consistent:
        furthest = max(days, key=lambda d: d.own_rise_at_pooled)
        text += (
            f" The days disagree on R more than their intervals allow (p = {p:.3f}): R may "
            f"have changed within the window, or a day's fit is off ({furthest.label} lies "
            "furthest from the pooled R). Pool a shorter window or check that day."
        )
    return text
