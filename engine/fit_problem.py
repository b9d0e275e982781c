"""The fit's objective: the profiled SSE of candidate (R, M*) over one day's reps.

:func:`_setup` checks the inputs and fixes everything one fit needs
(:class:`_Setup`: conditions, reps, feasibility bound, simulation window);
:meth:`_Setup.sse` simulates many candidates in one call of
:func:`engine.simulate.simulate_batch` and profiles out the reps' start-time
offsets (:func:`engine.alignment.profile_offsets`). :func:`minimum_one_rm_kg`
is the feasibility bound on M*. :func:`_residuals` and :func:`_sensitivities`
give the per-rep residuals and profiled derivatives the intervals are built from.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from engine import domain
from engine.alignment import OFFSET_MARGIN_S, Misfit, RepData, model_grid, predict, profile_offsets
from engine.errors import FitError
from engine.fit_results import MeasuredLift
from engine.params import LIMB_MASS_FRACTION, Machine

#: The default machine (MODEL.md: ramp π/6, no chair mass).
DEFAULT_MACHINE = Machine()

#: Model time steps [s]: coarse for the global search, fine for the profile and the result.
_COARSE_DT_S = 4e-3
_FINE_DT_S = 2e-3
#: The search starts this factor above the smallest M* that can start every load.
_FEASIBILITY_MARGIN = 1.02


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

    def simulate(
        self,
        R: NDArray[np.float64],
        M: NDArray[np.float64],
        dt_s: float,
        knees_deg: NDArray[np.float64] | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Model curves (N, C, n_t + 1) for candidates (R, M*) and which candidates fail;
        ``knees_deg`` (N, C), when given, replaces each candidate's start angles [deg]."""
        from engine.simulate import simulate_batch

        N, C = R.size, self.n_conditions
        knees = np.tile(self.knees_deg, N) if knees_deg is None else np.ravel(knees_deg)
        batch = simulate_batch(
            fast_fraction=np.repeat(R, C),
            one_rm_kg=np.repeat(M, C),
            load_kg=np.tile(self.loads_kg, N),
            knee_angle_deg=knees,
            body_mass_kg=self.body_mass_kg,
            limb_length_m=self.limb_length_m,
            moment_arm_ratio=self.moment_arm_ratio,
            ramp_angle_rad=self.machine.ramp_angle_rad,
            chair_mass_kg=self.machine.chair_mass_kg,
            friction_n=self.machine.friction_n,
            dt_s=dt_s,
            max_duration_s=self.max_duration_s,
        )
        n_t = batch.t_s.size
        u = model_grid(batch.v_m_s.reshape(N, C, n_t), batch.duration_s.reshape(N, C), batch.dt_s)
        failed = batch.failed.reshape(N, C).any(axis=1)
        assert isinstance(failed, np.ndarray)  # `any` over an axis of a 2-D array is an array
        return u, failed

    def sse(
        self,
        R: NDArray[np.float64],
        M: NDArray[np.float64],
        dt_s: float,
        knees_deg: NDArray[np.float64] | None = None,
    ) -> tuple[NDArray[np.float64], Misfit, NDArray[np.float64]]:
        """Profiled SSE of each candidate (inf where a load cannot be started)."""
        R, M = np.broadcast_arrays(np.asarray(R, float).ravel(), np.asarray(M, float).ravel())
        u, failed = self.simulate(R, M, dt_s, knees_deg)
        misfit = profile_offsets(u, dt_s, self.reps)
        return np.where(failed, np.inf, misfit.sse), misfit, u


def minimum_one_rm_kg(
    load_kg: float | NDArray[np.float64],
    knee_angle_deg: float | NDArray[np.float64],
    *,
    body_mass_kg: float,
    machine: Machine = DEFAULT_MACHINE,
    limb_mass_fraction: float = LIMB_MASS_FRACTION,
) -> NDArray[np.float64]:
    """Smallest M* [kg] that can start ``load_kg`` from ``knee_angle_deg``: the inverse of
    MODEL.md's 1RM at the start angle, friction included
    (:meth:`engine.params.Machine.minimum_one_rm_kg`)."""
    m_min: NDArray[np.float64] = machine.minimum_one_rm_kg(
        load_kg, knee_angle_deg, body_mass_kg=body_mass_kg, limb_mass_fraction=limb_mass_fraction
    )
    return m_min


def _setup(
    lifts: Sequence[MeasuredLift],
    body_mass_kg: float,
    limb_length_m: float,
    moment_arm_ratio: float,
    machine: Machine,
) -> _Setup:
    if not lifts:
        raise FitError("no lifts to fit: give at least one rep's velocity curve")
    for lift in lifts:
        if not isinstance(lift, MeasuredLift):
            raise FitError("each lift must be a MeasuredLift(load_kg, knee_angle_deg, t_s, v_m_s)")
    if not (math.isfinite(body_mass_kg) and body_mass_kg in domain.BODY_MASS_KG):
        raise FitError(
            f"body mass must lie in {domain.BODY_MASS_KG.describe()}, got {body_mass_kg!r}"
        )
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


def _residuals(
    setup: _Setup, misfit: Misfit, u: NDArray[np.float64], dt_s: float
) -> list[NDArray[np.float64]]:
    """Residual series per rep of the first candidate."""
    reps = setup.reps
    v, _ = predict(u[:1, reps.condition, :], reps.t_s, misfit.offsets_s[:1], dt_s)
    return [(reps.v_m_s[i] - v[0, i])[reps.mask[i]] for i in range(reps.n_reps)]


def _sensitivities(
    setup: _Setup, misfit: Misfit, u: NDArray[np.float64], steps: tuple[float, float]
) -> list[NDArray[np.float64]]:
    """Per rep, (n_i, 2) forward differences of the prediction in (R, log M*), offsets
    re-optimised at each perturbed point (profiled sensitivities)."""
    reps = setup.reps
    v, _ = predict(u[:, reps.condition, :], reps.t_s, misfit.offsets_s, _FINE_DT_S)
    d_r = (v[1] - v[0]) / steps[0]
    d_x = (v[2] - v[0]) / steps[1]
    return [np.stack([d_r[i], d_x[i]], axis=1)[reps.mask[i]] for i in range(reps.n_reps)]


def _angle_sensitivities(
    setup: _Setup, misfit: Misfit, u: NDArray[np.float64], step_deg: float
) -> list[NDArray[np.float64]]:
    """Per rep, the derivative of the model's velocity at its fitted samples with respect to
    the rep's start angle [m/s per deg], offsets re-optimised (profiled).

    ``misfit`` and ``u`` hold the candidates of the fit's optimum: the first at the reps'
    angles, the fourth at every condition's angle moved by ``step_deg`` at once (a rep's
    prediction depends on its own condition only, so one simulation gives every rep's
    derivative). Take the step negative (a less bent knee), so that every load stays
    liftable.
    """
    reps = setup.reps
    pick = [0, 3]
    v, _ = predict(u[pick][:, reps.condition, :], reps.t_s, misfit.offsets_s[pick], _FINE_DT_S)
    d = (v[1] - v[0]) / step_deg
    return [d[i][reps.mask[i]] for i in range(reps.n_reps)]
