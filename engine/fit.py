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
   In stages 2 and 3 a stencil whose parabola has its vertex outside it is
   moved towards the vertex and evaluated again, until every vertex lies inside
   (:func:`engine.fit_search._ridge_rows`); and when p(R)'s minimum lies away from
   the 6 dense rows, they are moved to it (:func:`engine.fit_search._profile_rows`).
   Without this, heavy loads (90-110 % M*) missed the valley: stage 2's wide
   parabolas put the ridge ≈ 1 % low in M*, the narrow stencils never reached
   it, and R̂ was off by up to 0.05 with intervals excluding the truth (issue 12).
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

6. *Start angles from the travel* (``start_angles="from_travel"``, the default):
   the start knee angle scatters from rep to rep, and a fit told only the
   protocol's angle puts that scatter into R (issue 12: at ±4° the median R
   interval was 0.35 wide). Each rep's angle is estimated from its measured
   travel and the lock-out (:func:`engine.fit_angles.estimate_start_angles`, at
   the current R̂, M̂*) and the search is run again with every rep at its own
   angle, :data:`engine.fit_angles.ANGLE_PASSES` times, each pass starting where
   the last one ended (the angles move the valley by a few % in M*): the first
   angles at stage 2's optimum at the protocol's angles, the first pass from
   stage 2 (its stencils centred on the protocol's ridge, no global grid), the
   second from stage 3 (its rows centred on the first pass's); stage 5 only for
   the result (:func:`_fit_with_angles`). Against full searches in every pass
   this moves R̂ by at most 0.0016 and M̂* by 0.02 % on ``benchmarks/fit_speed.py``'s
   days, at half the CPU time. Reps whose travels agree
   within their uncertainty share one angle, their weighted mean
   (:func:`engine.fit_angles.share_if_consistent`). The result carries the
   angles and their scatter (:class:`engine.fit_angles.StartAngles`), and its
   message tells the coach to fix the seat and foot position when the scatter
   is what limits R. ``start_angles="as_given"`` is the fit before this stage.

Reps that hold several pushes are left out before the fit, and a rep whose
misfit is far above the others' is left out and the fit repeated; both are
named in the result and its message.

The pieces live in their own modules and are re-exported here, so import them
from :mod:`engine.fit`: the value objects in :mod:`engine.fit_results`, the
objective in :mod:`engine.fit_problem`, the search stages in
:mod:`engine.fit_search`, the rep screening in :mod:`engine.fit_screening` and
the verdict in :mod:`engine.fit_verdict`; this module runs them.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline

from engine.alignment import Misfit, predict
from engine.domain import LIMB_LENGTH_M, MOMENT_ARM_RATIO
from engine.errors import FitError
from engine.fit_angles import (
    ANGLE_PASSES,
    ANGLE_TOLERANCE_DEG,
    SENSITIVITY_STEP_DEG,
    StartAngle,
    StartAngles,
    angle_scatter_deg,
    estimate_start_angles,
    share_if_consistent,
    start_angles_of_day,
    widen_for_angles,
)
from engine.fit_problem import (
    _COARSE_DT_S,
    _FINE_DT_S,
    DEFAULT_MACHINE,
    _angle_sensitivities,
    _residuals,
    _sensitivities,
    _Setup,
    _setup,
    minimum_one_rm_kg,
)
from engine.fit_results import (
    MIN_SAMPLES_PER_REP,
    MODEL_VERSION,
    Estimate,
    ExcludedRep,
    FitInputs,
    FitResult,
    MeasuredLift,
    Profile,
    Quality,
    RepFit,
)
from engine.fit_screening import (
    MULTI_PUSH_PROMINENCE,
    OUTLIER_MIN_RMS_M_S,
    OUTLIER_RMS_FACTOR,
    _exclusion_sentence,
    _misfit_outliers,
    _screen,
)
from engine.fit_search import (
    _best_r,
    _correlation,
    _global_grid,
    _one_rm_profile,
    _profile_rows,
    _ridge_rows,
    _Rows,
    _Surface,
)
from engine.fit_verdict import (
    POOR_FIT_MIN_RMS_M_S,
    POOR_FIT_RELATIVE_RMS,
    R_UNDETERMINED_WIDTH,
    SUGGESTED_LOAD_FRACTIONS,
    assess,
)
from engine.intervals import cluster_robust_thresholds, crossing_interval, noise_model
from engine.params import Machine
from engine.sensitivity import with_sensitivity

__all__ = [
    "DEFAULT_MACHINE",
    "MIN_SAMPLES_PER_REP",
    "MODEL_VERSION",
    "MULTI_PUSH_PROMINENCE",
    "OUTLIER_MIN_RMS_M_S",
    "OUTLIER_RMS_FACTOR",
    "POOR_FIT_MIN_RMS_M_S",
    "POOR_FIT_RELATIVE_RMS",
    "R_UNDETERMINED_WIDTH",
    "START_ANGLE_MODES",
    "SUGGESTED_LOAD_FRACTIONS",
    "Estimate",
    "ExcludedRep",
    "FitInputs",
    "FitResult",
    "MeasuredLift",
    "Profile",
    "Quality",
    "RepFit",
    "assess",
    "fit_lifts",
    "minimum_one_rm_kg",
]

#: How a fit takes each rep's start knee angle: estimated from the rep's travel (stage 6,
#: the default), or as the lifts give it (the fit before issue 12's finding 3).
START_ANGLE_MODES = ("from_travel", "as_given")

# Stage 2 (ridge) and stage 3 (profile) stencils: values of R, steps in log M* [-].
_RIDGE_R = np.linspace(0.0, 1.0, 11)
_RIDGE_STEP = 0.04
_RIDGE_POINTS = np.arange(-2, 3)
_PROFILE_R = np.linspace(0.0, 1.0, 15)
_PROFILE_POINTS = np.arange(-2, 3)
_PROFILE_EXTRA_R = np.array([-0.03, -0.015, -0.005, 0.005, 0.015, 0.03])
_PROFILE_STEP_LIMITS = (0.002, 0.06)
# Time step of the model curves returned per rep [s].
_CURVE_STEP_S = 0.004
# Forward-difference steps in R [-] and log M* [-] for the cluster-robust variance.
_SENSITIVITY_STEP_R = 0.01
_SENSITIVITY_STEP_X = 0.005
# The profile stencils' width follows the conditional uncertainty of M*; a narrow
# provisional noise estimate keeps them where the surface is quadratic.
_STENCIL_BANDWIDTH_FRACTION = 0.25


def fit_lifts(
    lifts: Sequence[MeasuredLift],
    *,
    body_mass_kg: float,
    limb_length_m: float = LIMB_LENGTH_M,
    moment_arm_ratio: float = MOMENT_ARM_RATIO,
    machine: Machine = DEFAULT_MACHINE,
    start_angles: str = "from_travel",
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
    start_angles : {"from_travel", "as_given"}, optional
        "from_travel" (default): each lift's ``knee_angle_deg`` is the protocol's
        angle, and each rep's own angle is estimated from its travel (stage 6 of
        the module docstring); "as_given": every rep starts at its lift's angle.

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
    if start_angles not in START_ANGLE_MODES:
        raise FitError(
            f"start_angles must be one of {', '.join(START_ANGLE_MODES)}, got {start_angles!r}"
        )
    fit = _fit_with_angles if start_angles == "from_travel" else _fit
    excluded = _screen(lifts)
    keep = [i for i in range(len(lifts)) if i not in {e.index for e in excluded}]
    if not keep:
        raise FitError(
            "every rep holds several pushes, none is one lift from rest; record one set per "
            "load with a still pause between reps"
        )
    args = (body_mass_kg, limb_length_m, moment_arm_ratio, machine)
    result = fit([lifts[i] for i in keep], *args, excluded)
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
        result = fit([lifts[i] for i in keep], *args, excluded)
    return with_sensitivity(result, machine)  # systematic error beside the intervals


def _fit_with_angles(
    lifts: list[MeasuredLift],
    body_mass_kg: float,
    limb_length_m: float,
    moment_arm_ratio: float,
    machine: Machine,
    excluded: list[ExcludedRep],
) -> FitResult:
    """Stages 1-2 at the protocol's angles, then stage 6: each rep at the angle its travel
    gives at the current estimate, searched again :data:`~engine.fit_angles.ANGLE_PASSES`
    times; stage 5 (intervals, curves, verdict) once, for the last search only.

    Each pass starts where the last one ended, as the angles move the SSE valley only a
    little (a few % in M*): the first pass's ridge (stage 2) from the protocol's ridge,
    without the global grid; the second pass's profile rows (stage 3) from the first
    pass's, without grid and ridge. The angles are first estimated at the protocol's
    ridge (stage 2's optimum): the travel's model depends on R and M* only weakly
    (:mod:`engine.fit_angles`), and the second pass estimates them at the first pass's
    optimum.
    """
    args = (body_mass_kg, limb_length_m, moment_arm_ratio, machine)
    setup = _setup(lifts, *args)
    ridge = _ridge(setup)
    point = (ridge.r_best, ridge.x_best)
    search: _Search | None = None
    angles: tuple[StartAngle, ...] = ()
    used = [lift.knee_angle_deg for lift in lifts]
    own: list[MeasuredLift] | None = None
    shared = False
    for _ in range(ANGLE_PASSES):
        estimates = estimate_start_angles(
            lifts,
            fast_fraction=point[0],
            one_rm_kg=math.exp(point[1]),
            body_mass_kg=body_mass_kg,
            limb_length_m=limb_length_m,
            moment_arm_ratio=moment_arm_ratio,
            machine=machine,
        )
        estimates, shares = share_if_consistent(estimates)
        if own is None:  # the angles the protocol's search would report
            angles = estimates
        if np.allclose(
            [a.estimate_deg for a in estimates], used, rtol=0.0, atol=ANGLE_TOLERANCE_DEG
        ):
            break  # the last search already used these angles
        angles, shared = estimates, shares
        used = [a.estimate_deg for a in angles]
        own = [replace(lift, knee_angle_deg=u) for lift, u in zip(lifts, used, strict=True)]
        setup = _setup(own, *args)
        if search is None:
            ridge = _ridge(setup, centre=ridge.rows.c)
            search = _profile(setup, ridge)
        else:
            search = _profile(setup, search.ridge, start=search)
        point = (search.r_hat, search.x_hat)
    if own is None or search is None:  # no rep's travel moved its angle: the protocol's fit
        result = _finish(lifts, setup, _profile(setup, ridge), machine, excluded)
        return replace(result, start_angles=StartAngles(angles, angle_scatter_deg(angles)))
    return _finish(own, setup, search, machine, excluded, lifts, angles, shared)


def _fit(
    lifts: list[MeasuredLift],
    body_mass_kg: float,
    limb_length_m: float,
    moment_arm_ratio: float,
    machine: Machine,
    excluded: list[ExcludedRep],
) -> FitResult:
    """One fit of all the given lifts at their angles (see :func:`fit_lifts`)."""
    setup = _setup(lifts, body_mass_kg, limb_length_m, moment_arm_ratio, machine)
    return _finish(lifts, setup, _profile(setup, _ridge(setup)), machine, excluded)


@dataclass(frozen=True)
class _Ridge:
    """Stage 2 of one fit: the ridge rows, their best R and the provisional noise threshold
    [m²/s²] that sets stage 3's stencil widths."""

    rows: _Rows
    r_best: float
    threshold: float

    @property
    def x_best(self) -> float:
        """log M* [-] on the ridge at its best R."""
        return float(self.rows.surface.splines()[2](self.r_best))

    def centre_of(self, R: NDArray[np.float64]) -> NDArray[np.float64]:
        centre: NDArray[np.float64] = np.interp(R, _RIDGE_R, self.rows.c)
        return centre

    def step_of(self, R: NDArray[np.float64]) -> NDArray[np.float64]:
        """Stage 3's stencil step [log M*] per R: half M*'s conditional uncertainty."""
        half_width = np.sqrt(self.threshold / np.interp(R, _RIDGE_R, self.rows.b))
        step: NDArray[np.float64] = np.clip(0.5 * half_width, *_PROFILE_STEP_LIMITS)
        return step


def _ridge(setup: _Setup, centre: NDArray[np.float64] | None = None) -> _Ridge:
    """Stages 1-2 (module docstring); given the stencils' ``centre`` [log M*] per row of
    :data:`_RIDGE_R` (a previous ridge), stage 2 alone."""
    if centre is None:
        R_grid, c_grid = _global_grid(setup)
        centre = np.interp(_RIDGE_R, R_grid, c_grid)
    rows = _ridge_rows(setup, _RIDGE_R, centre, _RIDGE_STEP, _RIDGE_POINTS, _COARSE_DT_S)
    # provisional noise level from the best ridge point, for the stencil width
    provisional = noise_model(
        _residuals(setup, rows.misfit, rows.u, _COARSE_DT_S),
        2 + setup.reps.n_reps,
        bandwidth_fraction=_STENCIL_BANDWIDTH_FRACTION,
    )
    return _Ridge(rows, _best_r(rows.surface), provisional.threshold)


@dataclass(frozen=True)
class _Search:
    """Stages 1-4 of one fit: the ridge, the profile rows and the optimum (R̂, log M̂*)."""

    ridge: _Ridge
    rows: _Rows
    r_hat: float
    x_hat: float

    @property
    def surface(self) -> _Surface:
        return self.rows.surface


def _profile(setup: _Setup, ridge: _Ridge, start: _Search | None = None) -> _Search:
    """Stages 3-4 (module docstring): profile rows at the fine step around the ridge, or,
    given the ``start`` of a previous search (reps at nearby angles), around its rows."""
    centre_of: Callable[[NDArray[np.float64]], NDArray[np.float64]] = ridge.centre_of
    r_centre = ridge.r_best
    if start is not None:
        r_centre, centre_of = start.r_hat, CubicSpline(start.rows.R, start.rows.c)
    rows, r_hat = _profile_rows(
        setup,
        _PROFILE_R,
        r_centre,
        _PROFILE_EXTRA_R,
        centre_of,
        ridge.step_of,
        _PROFILE_POINTS,
        _FINE_DT_S,
    )
    _, _, c_spline = rows.surface.splines()
    return _Search(ridge, rows, r_hat, float(c_spline(r_hat)))


def _finish(
    lifts: list[MeasuredLift],
    setup: _Setup,
    search: _Search,
    machine: Machine,
    excluded: list[ExcludedRep],
    protocol: list[MeasuredLift] | None = None,
    angles: tuple[StartAngle, ...] | None = None,
    shared: bool = False,
) -> FitResult:
    """Stage 5 and the result: noise, intervals, per-rep fits and verdict at the optimum.

    When the angles fitted are each rep's own estimate, ``protocol`` holds the same lifts
    at the protocol's angle (reported as the day's start angle and inputs) and ``angles``
    the estimates: their uncertainty widens the intervals
    (:func:`engine.fit_angles.widen_for_angles`) and the result carries them.
    """
    protocol = protocol or lifts
    surface, r_hat, x_hat = search.surface, search.r_hat, search.x_hat
    a_spline, logb_spline, c_spline = surface.splines()
    step_r = _SENSITIVITY_STEP_R if r_hat + _SENSITIVITY_STEP_R <= 1.0 else -_SENSITIVITY_STEP_R
    # the optimum, its forward differences in R and log M* and (for estimated angles) in
    # every start angle at once: one simulation call (_angle_sensitivities)
    R = np.array([r_hat, r_hat + step_r, r_hat, r_hat])
    X = np.array([x_hat, x_hat, x_hat + _SENSITIVITY_STEP_X, x_hat])
    knees = np.tile(setup.knees_deg, (4, 1))
    knees[3] += SENSITIVITY_STEP_DEG
    n_candidates = 4 if angles is not None else 3
    _, misfit_all, u_all = setup.sse(
        R[:n_candidates], np.exp(X[:n_candidates]), _FINE_DT_S, knees[:n_candidates]
    )
    misfit = Misfit(misfit_all.sse[:1], misfit_all.sse_per_rep[:1], misfit_all.offsets_s[:1])
    u = u_all[:1]
    residuals = _residuals(setup, misfit, u, _FINE_DT_S)
    n_parameters = 2 + setup.reps.n_reps
    noise = noise_model(residuals, n_parameters)
    first3 = Misfit(misfit_all.sse[:3], misfit_all.sse_per_rep[:3], misfit_all.offsets_s[:3])
    sensitivities = _sensitivities(setup, first3, u_all[:3], (step_r, _SENSITIVITY_STEP_X))
    robust = cluster_robust_thresholds(sensitivities, residuals, noise)
    day = None
    if angles is not None:  # each rep at its estimated angle: add that estimate's error
        g = _angle_sensitivities(setup, misfit_all, u_all, SENSITIVITY_STEP_DEG)
        sd = [a.sd_deg for a in angles]
        robust, angle_share = widen_for_angles(robust, sensitivities, g, sd, noise, shared)
        day = start_angles_of_day(angles, angle_share, shared)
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
    knee = Counter(lift.knee_angle_deg for lift in protocol).most_common(1)[0][0]
    at_start = _one_rm_at_start(strength, knee, setup)
    quality, message = assess(fast, strength, rms, lifts, setup, reps)
    if day is not None and day.limits_r:
        message += " " + day.sentence()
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
        start_angles=day,
        inputs=FitInputs(
            body_mass_kg=setup.body_mass_kg,
            limb_length_m=setup.limb_length_m,
            moment_arm_ratio=setup.moment_arm_ratio,
            ramp_angle_rad=machine.ramp_angle_rad,
            chair_mass_kg=machine.chair_mass_kg,
            loads_kg=tuple(lift.load_kg for lift in lifts),
            knee_angles_deg=tuple(lift.knee_angle_deg for lift in protocol),
            samples_per_rep=tuple(int(lift.t_s.size) for lift in lifts),
        ),
    )


def _one_rm_at_start(strength: Estimate, knee_deg: float, setup: _Setup) -> Estimate:
    """M* and its interval as the 1RM at the start angle [kg], on the fit's machine (its
    friction included: :meth:`engine.params.Machine.one_rm_at_start_kg`)."""
    values = setup.machine.one_rm_at_start_kg(
        np.array([strength.estimate, strength.ci95_low, strength.ci95_high]),
        knee_deg,
        body_mass_kg=setup.body_mass_kg,
    )
    return Estimate(*(float(v) for v in values))


def _rep_fits(
    lifts: Sequence[MeasuredLift], setup: _Setup, u: NDArray[np.float64], misfit: Misfit
) -> tuple[RepFit, ...]:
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
