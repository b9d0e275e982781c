"""Systematic error beside statistical error: how far R̂ and M̂* move with the model's constants.

The 95 % intervals of :func:`engine.fit.fit_lifts` say how well the lifts
determine R and M* *given* the model's constants. Some constants are not known
well, and some of them shift the estimates while leaving the residuals as good
as before, so no fit can see them (issue 12, finding 4): τ₁/τ₂ and the
moment-arm ratio r/L go mostly into R, the machine's chair mass, friction and
the start knee angle mostly into M*.

:func:`sensitivity_band` answers, for each constant, "what would the fit have
given had this constant been at either end of its plausible range"
(:data:`engine.params.SENSITIVITY_RANGES`). It does not repeat the fit's
global search: from the estimate it takes :data:`GAUSS_NEWTON_STEPS`
Gauss–Newton steps in (R, log M*) on the same profiled sum of squares (each
rep's start-time offset re-optimised, :func:`engine.alignment.profile_offsets`)
with the constant changed, all alternatives in one call of the batched simulator
per step (:func:`engine.simulate.simulate_batch`). Near the estimate the
profiled SSE is nearly quadratic, so a few steps reach the shifted minimum; a
full refit at r/L ± 10 % agrees to about 0.01 in R (``tests/engine/test_sensitivity.py``).

The combined band adds the constants' one-sided shifts in quadrature (they are
independent sources of error; Taylor 1997, §3.11, error propagation for
independent errors), beside, not into, the statistical interval.

References
----------
.. [1] J. R. Taylor, *An Introduction to Error Analysis*, 2nd ed., University
   Science Books, 1997, chapter 3 (propagation of independent errors).
.. [2] D. M. Bates and D. G. Watts, *Nonlinear Regression Analysis and Its
   Applications*, Wiley, 1988, section 2.2.1 (Gauss–Newton).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from engine.alignment import model_grid, predict, profile_offsets
from engine.fit_problem import _FINE_DT_S, _Setup, _setup, minimum_one_rm_kg
from engine.fit_results import ConstantSensitivity, FitResult, MeasuredLift, SensitivityBand
from engine.params import SENSITIVITY_RANGES, Machine, PlausibleRange

#: Gauss–Newton steps from the estimate towards each alternative's minimum.
GAUSS_NEWTON_STEPS = 2
#: Forward-difference steps in R [-] and log M* [-] for the Jacobian (the fit's own).
_STEP_R = 0.01
_STEP_X = 0.005
#: Largest Gauss–Newton move per step in R [-] and in log M* [-] (a damped step
#: keeps a flat direction from throwing the estimate off the surface).
_MAX_MOVE_R = 0.3
_MAX_MOVE_X = 0.15
#: An end that cannot start every load at M̂* starts this factor above its own bound.
_FEASIBILITY_MARGIN = 1.01


@dataclass(frozen=True)
class _Alternative:
    """One end of one constant's range, as the batched simulator's inputs."""

    name: str
    value: float
    moment_arm_ratio: float
    chair_mass_kg: float
    friction_n: float
    tau_ratio: float
    knee_shift_deg: float


def sensitivity_band(
    result: FitResult,
    *,
    machine: Machine | None = None,
    tau_ratio: float = 4.0,
    ranges: Sequence[PlausibleRange] = SENSITIVITY_RANGES,
) -> SensitivityBand:
    """R̂ and M̂* at either end of each constant's plausible range, and the combined band.

    Parameters
    ----------
    result : FitResult
        A fit of :func:`engine.fit.fit_lifts`: its reps (loads, start angles, samples)
        and inputs (body mass [kg], limb length [m], r/L [-], ramp [rad], chair mass [kg]).
    machine : Machine, optional
        The machine the fit assumed; by default the one its inputs name.
    tau_ratio : float
        τ₁/τ₂ the fit assumed [-] (Wilkie's 4, MODEL.md).
    ranges : sequence of PlausibleRange
        The constants varied and their ranges.

    Returns
    -------
    SensitivityBand
        Per constant the two ends and the estimates there; the combined band.
    """
    inputs = result.inputs
    machine = machine or Machine(inputs.ramp_angle_rad, inputs.chair_mass_kg, inputs.friction_n)
    lifts = [MeasuredLift(r.load_kg, r.knee_angle_deg, r.t_s, r.v_m_s) for r in result.reps]
    setup = _setup(
        lifts, inputs.body_mass_kg, inputs.limb_length_m, inputs.moment_arm_ratio, machine
    )
    fast_fraction, one_rm_kg = result.fast_fraction.estimate, result.one_rm_kg.estimate
    alternatives = [
        _alternative(spec, value, setup, tau_ratio)
        for spec in ranges
        for value in spec.ends(_nominal(spec.name, setup, tau_ratio))
    ]
    target = _fitted_curves(setup, result)
    start = np.array([fast_fraction, math.log(one_rm_kg)])
    theta = np.tile(start, (len(alternatives), 1))
    # an end that needs more strength to start every load starts just above that bound
    theta[:, 1] = np.maximum(theta[:, 1], [_log_feasible(setup, a) for a in alternatives])
    for _ in range(GAUSS_NEWTON_STEPS):
        theta = _gauss_newton_step(target, alternatives, theta, start)
    per = []
    for j, spec in enumerate(ranges):
        a, b = theta[2 * j], theta[2 * j + 1]
        per.append(
            ConstantSensitivity(
                name=spec.name,
                label=spec.label,
                unit=spec.unit,
                values=(alternatives[2 * j].value, alternatives[2 * j + 1].value),
                fast_fraction=(float(a[0]), float(b[0])),
                one_rm_kg=(float(math.exp(a[1])), float(math.exp(b[1]))),
            )
        )
    return SensitivityBand(
        constants=tuple(per),
        fast_fraction=_combined(fast_fraction, [c.fast_fraction for c in per], (0.0, 1.0)),
        one_rm_kg=_combined(one_rm_kg, [c.one_rm_kg for c in per], (0.0, math.inf)),
    )


def with_sensitivity(result: FitResult, machine: Machine) -> FitResult:
    """``result`` with its :class:`SensitivityBand`, the verdict's goodness-of-fit statistics
    (:func:`engine.fit_verdict.goodness_of_fit`) and the machine's friction in its inputs."""
    from engine.fit_verdict import goodness_of_fit

    inputs = replace(result.inputs, friction_n=machine.friction_n)
    band = sensitivity_band(result, machine=machine)
    goodness = goodness_of_fit(result.reps, result.rms_residual_m_s)
    return replace(result, inputs=inputs, sensitivity=band, goodness=goodness)


def _nominal(name: str, setup: _Setup, tau_ratio: float) -> float:
    return {
        "tau_ratio": tau_ratio,
        "moment_arm_ratio": setup.moment_arm_ratio,
        "chair_mass_kg": setup.machine.chair_mass_kg,
        "friction_n": setup.machine.friction_n,
        "knee_angle_shift_deg": 0.0,
    }[name]


def _alternative(
    spec: PlausibleRange, value: float, setup: _Setup, tau: float, *, nominal: bool = False
) -> _Alternative:
    fields = {
        "moment_arm_ratio": setup.moment_arm_ratio,
        "chair_mass_kg": setup.machine.chair_mass_kg,
        "friction_n": setup.machine.friction_n,
        "tau_ratio": tau,
        "knee_shift_deg": 0.0,
    }
    if not nominal:
        fields["knee_shift_deg" if spec.name == "knee_angle_shift_deg" else spec.name] = value
    return _Alternative(name=spec.name, value=value, **fields)


def _log_feasible(setup: _Setup, alternative: _Alternative) -> float:
    """log of just above the smallest M* [kg] that starts every load under ``alternative``."""
    machine = Machine(
        setup.machine.ramp_angle_rad, alternative.chair_mass_kg, alternative.friction_n
    )
    knees = np.clip(setup.knees_deg + alternative.knee_shift_deg, 0.0, 179.0)
    bound = minimum_one_rm_kg(
        setup.loads_kg, knees, body_mass_kg=setup.body_mass_kg, machine=machine
    )
    return math.log(max(_FEASIBILITY_MARGIN * float(np.max(bound)), 1.0))


def _curves(
    setup: _Setup,
    alternatives: Sequence[_Alternative],
    R: NDArray[np.float64],
    M: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Model grids (A·K, C, n_t + 1) of K candidates per alternative, and which failed.

    ``R`` and ``M`` have shape (A, K): K candidates (R, M*) for each alternative.
    """
    from engine.simulate import simulate_batch

    A, K = R.shape
    C = setup.n_conditions

    def per_lift(values: Sequence[float]) -> NDArray[np.float64]:
        return np.repeat(np.asarray(values, float), K * C)

    batch = simulate_batch(
        fast_fraction=np.repeat(R.ravel(), C),
        one_rm_kg=np.repeat(M.ravel(), C),
        load_kg=np.tile(setup.loads_kg, A * K),
        knee_angle_deg=np.clip(
            np.tile(setup.knees_deg, A * K) + per_lift([a.knee_shift_deg for a in alternatives]),
            0.0,
            179.0,
        ),
        body_mass_kg=setup.body_mass_kg,
        limb_length_m=setup.limb_length_m,
        moment_arm_ratio=per_lift([a.moment_arm_ratio for a in alternatives]),
        ramp_angle_rad=setup.machine.ramp_angle_rad,
        chair_mass_kg=per_lift([a.chair_mass_kg for a in alternatives]),
        friction_n=per_lift([a.friction_n for a in alternatives]),
        tau_ratio=per_lift([a.tau_ratio for a in alternatives]),
        dt_s=_FINE_DT_S,
        max_duration_s=setup.max_duration_s,
    )
    n_t = batch.t_s.size
    N = A * K
    u = model_grid(batch.v_m_s.reshape(N, C, n_t), batch.duration_s.reshape(N, C), batch.dt_s)
    failed = batch.failed.reshape(N, C).any(axis=1)
    assert isinstance(failed, np.ndarray)  # `any` over an axis of a 2-D array is an array
    return u, failed


def _fitted_curves(setup: _Setup, result: FitResult) -> _Setup:
    """The setup with each rep's samples replaced by the fitted model's curve at them
    (offsets profiled on the measured samples, :attr:`RepFit.model_v_m_s`): the target
    every alternative is fitted to."""
    reps = setup.reps
    v = np.zeros_like(reps.v_m_s)
    for i, rep in enumerate(result.reps):
        n = int(reps.mask[i].sum())
        v[i, :n] = rep.model_v_m_s[:n]
    return replace(setup, reps=replace(reps, v_m_s=v))


def _gauss_newton_step(
    setup: _Setup,
    alternatives: Sequence[_Alternative],
    theta: NDArray[np.float64],
    start: NDArray[np.float64],
) -> NDArray[np.float64]:
    """One damped Gauss–Newton step of every alternative's profiled SSE in (R, log M*).

    Rows of ``theta`` that are NaN (lost at an earlier step) are simulated at ``start``
    (the estimate) and stay NaN."""
    A = len(alternatives)
    lost = ~np.isfinite(theta).all(axis=1)  # an end whose loads cannot be started stays lost
    assert isinstance(lost, np.ndarray)  # `all` over an axis of a 2-D array is an array
    theta = np.where(lost[:, None], start, theta)
    step_r = np.where(theta[:, 0] + _STEP_R <= 1.0, _STEP_R, -_STEP_R)
    R = np.stack([theta[:, 0], theta[:, 0] + step_r, theta[:, 0]], axis=1)
    X = np.stack([theta[:, 1], theta[:, 1], theta[:, 1] + _STEP_X], axis=1)
    u, failed = _curves(setup, alternatives, R, np.exp(X))
    reps = setup.reps
    misfit = profile_offsets(u, _FINE_DT_S, reps)
    v, _ = predict(u[:, reps.condition, :], reps.t_s, misfit.offsets_s, _FINE_DT_S)
    v = v.reshape(A, 3, *reps.t_s.shape)
    w = reps.mask[None]
    r = np.where(w, reps.v_m_s[None] - v[:, 0], 0.0).reshape(A, -1)
    J = np.stack(
        [
            np.where(w, v[:, 1] - v[:, 0], 0.0).reshape(A, -1) / step_r[:, None],
            np.where(w, v[:, 2] - v[:, 0], 0.0).reshape(A, -1) / _STEP_X,
        ],
        axis=2,
    )
    H = np.einsum("ank,anl->akl", J, J)
    g = np.einsum("ank,an->ak", J, r)
    out = theta.copy()
    ok = ~failed.reshape(A, 3).any(axis=1) & ~lost
    for i in np.flatnonzero(ok):
        try:
            delta = np.linalg.solve(H[i], g[i])
        except np.linalg.LinAlgError:
            continue
        scale = min(
            1.0,
            _MAX_MOVE_R / max(abs(delta[0]), 1e-12),
            _MAX_MOVE_X / max(abs(delta[1]), 1e-12),
        )
        out[i] = theta[i] + scale * delta
    out[:, 0] = np.clip(out[:, 0], 0.0, 1.0)
    out[~ok] = np.nan
    return out


def _combined(
    estimate: float, ends: Sequence[tuple[float, float]], bounds: tuple[float, float]
) -> tuple[float, float]:
    """The estimate minus and plus the quadrature sums of the constants' downward and
    upward shifts (an end that could not be simulated is left out)."""
    down = up = 0.0
    for pair in ends:
        shifts = np.array(pair, float) - estimate
        shifts = shifts[np.isfinite(shifts)]
        if shifts.size:  # one constant counts once on each side
            down += max(0.0, -float(shifts.min())) ** 2
            up += max(0.0, float(shifts.max())) ** 2
    down, up = math.sqrt(down), math.sqrt(up)
    return max(estimate - down, bounds[0]), min(estimate + up, bounds[1])
