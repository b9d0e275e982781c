"""Each rep's start knee angle from its measured travel (issue 12, finding 3).

The start knee angle θ₀ scatters from rep to rep by a few degrees (where the
feet land on the plate, how far the seat lets the stack down), and the fit
told only the protocol's angle puts that scatter into R: with 3 reps at
50/70/85 % M*, the median R interval widens from 0.063 at no scatter to 0.35 at
±4°. The geometry ties the angle to what the phone measures. MODEL.md: the
stack rises z = 2L(cos φ − cos φ₀) and the lift ends at lock-out, full
extension φ = 0; so a rep from a more bent knee travels further. The phone
measures each rep's travel D (the integral of its velocity over the whole
concentric phase, :attr:`engine.signal.Rep.displacement_m`).

What the travel measures. A coasting rep (MODEL.md, lock-out: once the model
asks the stack for a deceleration above what gravity gives, g for the weight
stack, the stack leaves the feet and coasts) rises past the point of
decoupling by v_d²/(2g). Its travel is therefore the model's *ballistic
apex*, A(θ₀) = max_t [z(t) + v(t)²/(2g)]: d/dt (z + v²/2g) = v (1 + a/g) is
positive while the deceleration is below g and negative after, so the maximum
is at the decoupling, and a stall (never decelerating at g) gives A = z at its
end, the lock-out travel 2L(1 − cos φ₀). A rep the athlete eases off and stops
at lock-out travels exactly 2L(1 − cos φ₀). The two readings of one travel
differ by the coast, v_d²/2g (0.1-0.3 m at 50-85 % M*, 13-40° of angle), so the
reading whose angle lies nearer the protocol's is taken (with a prior centred
on the protocol's angle, the other reading is many standard deviations less
likely); where they agree (slow, heavy reps) the choice does not matter.

Estimate, not nuisance parameter. The angle is *estimated* from the travel
and the set's lock-out, at the current (R̂, M̂*), and the fit repeated with
each rep at its own angle (:func:`engine.fit.fit_lifts`, ``start_angles=
"from_travel"``), rather than carried as a free nuisance parameter per rep:

- the travel pins the angle to ±0.7-1° (:data:`TRAVEL_SD_M`, over dA/dθ₀ ≈
  −7.5 mm/deg), much better than the velocity curves alone, whose shape trades
  the angle against R and M* (that trade is what widened R's interval);
- a free angle per rep would add a simulation per rep and candidate to every
  stage of the search, the travel's estimate adds one fit;
- A(θ₀) depends on R and M* only weakly (≈ 0.5° per 0.05 in R, 1.3° per 5 %
  in M*), so two passes reach a fixed point (:data:`ANGLE_PASSES`).

When the reps' own angles agree within their uncertainty (the seat and feet did
not move), every rep is fitted at their weighted mean, whose error is the travels'
over √n (:func:`share_if_consistent`).

The angle's remaining error (the travel's) varies from rep to rep; the fit's
cluster-robust thresholds (:func:`engine.intervals.cluster_robust_thresholds`)
widen the intervals for it as for any other rep-to-rep variation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from engine.params import GRAVITY_M_S2, Machine

#: Standard deviation of a rep's measured travel [m]: the synthetic phone's travel read back
#: by the signal chain against the truth, 108 reps of 36 sets (50-100 Hz, issue 3's
#: artifacts): SD 5.4 mm, median |error| 2.1 mm, p95 11 mm.
TRAVEL_SD_M = 0.0055
#: The angles simulated around the protocol's angle to invert A(θ₀) [deg]: ± span, step.
ANGLE_GRID_SPAN_DEG = 20.0
ANGLE_GRID_STEP_DEG = 2.0
#: A travel implying an angle further than this from the protocol's [deg] is not believed
#: (a partial rep, a rep read wrong): that rep keeps the protocol's angle.
MAX_ANGLE_DEVIATION_DEG = 15.0
#: A trace whose first or last velocity exceeds this fraction of its peak does not hold the
#: whole concentric phase (a curve cut short, not a rep of the signal chain, whose reps start
#: and end at rest): its integral is not the rep's travel, and the protocol's angle is kept.
AT_REST_FRACTION = 0.05
#: A trace whose velocity falls from half its peak to its end faster than this [m/s²] ends
#: at the model's lock-out jolt (15-45 g, MODEL.md), sampled too coarsely for its integral
#: to be the travel (a model curve, not a rep: a real stack coasts at g); the protocol's
#: angle is kept.
END_DECELERATION_LIMIT_M_S2 = 3.0 * GRAVITY_M_S2
#: Estimate-and-refit passes (the angles move < 0.3° in a second pass on synthetic sets).
ANGLE_PASSES = 2
#: Angles this close [deg] to those of the last fit need no refit.
ANGLE_TOLERANCE_DEG = 0.05
#: The day's angle scatter [deg] from which, with the angles' share below, it limits R: at
#: 2° the median R width of a fit told only the protocol's angle was 3× that at 0° (issue 12).
SCATTER_LIMITS_R_DEG = 2.0
#: The estimated angles' error limits R when it makes at least this share of R's interval
#: threshold (the rest being the phone's noise). The error is one travel's per rep because
#: each rep has its own angle; at one angle for the set every rep's travel would measure it.
ANGLE_SHARE_LIMITS_R = 0.5
#: The reps' own angles are taken for one angle when their spread's χ² lies below this
#: quantile (:func:`share_if_consistent`).
SHARED_ANGLE_CONFIDENCE = 0.95
#: Step in the start angle for the fit's angle sensitivities [deg] (negative: a less bent
#: knee keeps every load liftable).
SENSITIVITY_STEP_DEG = -0.5

_MODEL_DT_S = 2e-3


@dataclass(frozen=True)
class StartAngle:
    """One rep's start knee angle.

    Attributes
    ----------
    protocol_deg : float
        The angle the lift was given (the protocol's) [deg].
    estimate_deg : float
        The angle the fit used [deg].
    sd_deg : float
        Its standard uncertainty from the travel's [deg]; nan where the travel was not used.
    travel_m : float
        The rep's measured travel [m].
    reading : {"coast", "lock_out", "protocol"}
        How the travel was read: the model's ballistic apex (the stack coasted past
        lock-out), the lock-out travel 2L(1 − cos φ₀) (stopped at lock-out), or not at
        all (the protocol's angle kept: the trace does not hold a whole concentric
        phase, :func:`_whole_phase`, or no reading lies within
        :data:`MAX_ANGLE_DEVIATION_DEG`).
    own_deg : float
        The angle this rep's travel alone gives [deg]; ``estimate_deg`` differs from it
        where the day's reps share one angle (:func:`share_if_consistent`).
    """

    protocol_deg: float
    estimate_deg: float
    sd_deg: float
    travel_m: float
    reading: str
    own_deg: float = math.nan

    def __post_init__(self) -> None:
        if math.isnan(self.own_deg):
            object.__setattr__(self, "own_deg", self.estimate_deg)

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


@dataclass(frozen=True)
class StartAngles:
    """The day's start angles, rep by rep, and what their scatter means for R.

    Attributes
    ----------
    reps : tuple of StartAngle
        One per fitted rep, in the fit's order.
    scatter_deg : float
        Standard deviation of the estimated angles over the reps [deg] (0 for one rep).
    limits_r : bool
        Whether the scatter is what limits R's interval (then the coach is told to fix
        the seat and foot position): a scatter of at least :data:`SCATTER_LIMITS_R_DEG`
        and the angles' error making at least :data:`ANGLE_SHARE_LIMITS_R` of R's
        interval threshold (:func:`widen_for_angles`).
    angle_share_r : float
        That share [-] (nan when the angles were not estimated).
    shared : bool
        Whether the reps' travels agreed within their uncertainty, so that every rep was
        fitted at one angle for the day (:func:`share_if_consistent`).
    """

    reps: tuple[StartAngle, ...]
    scatter_deg: float
    limits_r: bool = False
    angle_share_r: float = math.nan
    shared: bool = False

    @property
    def estimates_deg(self) -> tuple[float, ...]:
        return tuple(a.estimate_deg for a in self.reps)

    def sentence(self) -> str:
        """What the coach reads about the angles (empty when the scatter does not matter)."""
        if not self.limits_r:
            return ""
        return (
            f"The start knee angle varied from rep to rep (standard deviation "
            f"{self.scatter_deg:.1f}°), and "
            "that, not the phone, limits how well R is determined: fix the seat position and "
            "place the feet at the same marks on the plate for every rep."
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "scatter_deg": self.scatter_deg,
            "limits_r": self.limits_r,
            "angle_share_r": self.angle_share_r,
            "shared": self.shared,
            "message": self.sentence(),
            "reps": [a.to_dict() for a in self.reps],
        }


def rep_travel_m(t_s: NDArray[np.float64], v_m_s: NDArray[np.float64]) -> float:
    """A rep's travel [m]: its velocity [m/s] integrated over its samples [s] (trapezoids,
    as :func:`engine.signal.analyze` measures :attr:`~engine.signal.Rep.displacement_m`)."""
    return float(np.trapezoid(v_m_s, t_s))


def lock_out_travel_m(
    knee_angle_deg: NDArray[np.float64] | float, limb_length_m: float
) -> NDArray[np.float64] | float:
    """Travel [m] from the start angle θ₀ [deg] to full extension: 2L(1 − cos φ₀), φ₀ = (π − θ₀)/2
    (MODEL.md, outputs: z̄ = 2(cos φ − cos φ₀) at φ = 0; :meth:`Machine.lock_out_travel_m`)."""
    travel: NDArray[np.float64] | float = Machine.lock_out_travel_m(knee_angle_deg, limb_length_m)
    return travel


def ballistic_apex_m(
    v_m_s: NDArray[np.float64], z_m: NDArray[np.float64], limit_m_s2: float
) -> NDArray[np.float64]:
    """Highest point [m] the stack reaches if it leaves the feet where the model decelerates
    faster than ``limit_m_s2``: max over the model's nodes of z + v²/(2·limit) (last axis;
    NaN nodes after a lift's end ignored)."""
    height = np.where(np.isfinite(v_m_s), z_m + v_m_s**2 / (2.0 * limit_m_s2), -np.inf)
    apex = height.max(axis=-1)
    return np.where(np.isfinite(apex), apex, np.nan)


def estimate_start_angles(
    lifts: Sequence[Any],
    *,
    fast_fraction: float,
    one_rm_kg: float,
    body_mass_kg: float,
    limb_length_m: float,
    moment_arm_ratio: float,
    machine: Machine,
    deceleration_limit_m_s2: float = GRAVITY_M_S2,
) -> tuple[StartAngle, ...]:
    """Each lift's start knee angle from its travel, at the given R and M*.

    Parameters
    ----------
    lifts : sequence of MeasuredLift
        The reps; each one's ``knee_angle_deg`` is the protocol's angle [deg] and its
        travel the integral of its velocity (:func:`rep_travel_m`).
    fast_fraction, one_rm_kg : float
        R [-] and M* [kg] at which the model's travel A(θ₀) is computed.
    body_mass_kg, limb_length_m, moment_arm_ratio : float
        BM [kg], L [m], r/L [-].
    machine : Machine
        Ramp angle [rad] and chair mass [kg].
    deceleration_limit_m_s2 : float
        Deceleration beyond which the stack leaves the feet and coasts [m/s²]; g for the
        weight stack (MODEL.md, lock-out).

    Returns
    -------
    tuple of StartAngle
        One per lift (see the module docstring for the two readings of a travel).
    """
    from engine.simulate import simulate_batch

    conditions = sorted({(lift.load_kg, lift.knee_angle_deg) for lift in lifts})
    offsets = np.arange(-ANGLE_GRID_SPAN_DEG, ANGLE_GRID_SPAN_DEG + 1e-9, ANGLE_GRID_STEP_DEG)
    grid = np.array([[k + offsets] for _, k in conditions]).reshape(len(conditions), -1)
    grid = np.clip(grid, 1.0, 178.0)
    loads = np.repeat([c[0] for c in conditions], offsets.size)
    batch = simulate_batch(
        fast_fraction=fast_fraction,
        one_rm_kg=one_rm_kg,
        load_kg=loads,
        knee_angle_deg=grid.ravel(),
        body_mass_kg=body_mass_kg,
        limb_length_m=limb_length_m,
        moment_arm_ratio=moment_arm_ratio,
        ramp_angle_rad=machine.ramp_angle_rad,
        chair_mass_kg=machine.chair_mass_kg,
        friction_n=machine.friction_n,
        dt_s=_MODEL_DT_S,
    )
    apex = ballistic_apex_m(batch.v_m_s, batch.z_m, deceleration_limit_m_s2)
    apex = np.where(batch.failed | ~batch.finished, np.nan, apex).reshape(grid.shape)
    index = {c: i for i, c in enumerate(conditions)}
    return tuple(
        _read_travel(
            lift,
            grid[index[(lift.load_kg, lift.knee_angle_deg)]],
            apex[index[(lift.load_kg, lift.knee_angle_deg)]],
            limb_length_m,
        )
        for lift in lifts
    )


def _read_travel(
    lift: Any, angles_deg: NDArray[np.float64], apex_m: NDArray[np.float64], limb_length_m: float
) -> StartAngle:
    """The lift's angle from its travel: the coast reading on the model's A(θ₀), or the
    lock-out reading, whichever lies nearer the protocol's angle."""
    protocol = float(lift.knee_angle_deg)
    travel = rep_travel_m(lift.t_s, lift.v_m_s)
    if not _whole_phase(np.asarray(lift.t_s), np.asarray(lift.v_m_s)):
        return StartAngle(protocol, protocol, math.nan, travel, "protocol")
    readings: list[tuple[float, float, str]] = []
    coast = _invert_decreasing(angles_deg, apex_m, travel)
    if coast is not None:
        readings.append((coast[0], coast[1], "coast"))
    lock = _lock_out_angle(travel, limb_length_m)
    if lock is not None:
        readings.append((*lock, "lock_out"))
    readings = [r for r in readings if abs(r[0] - protocol) <= MAX_ANGLE_DEVIATION_DEG]
    if not readings:
        return StartAngle(protocol, protocol, math.nan, travel, "protocol")
    angle, slope, reading = min(readings, key=lambda r: abs(r[0] - protocol))
    sd = TRAVEL_SD_M / abs(slope) if slope else math.nan
    return StartAngle(protocol, float(angle), float(sd), travel, reading)


def _whole_phase(t: NDArray[np.float64], v: NDArray[np.float64]) -> bool:
    """Whether a trace holds a whole concentric phase: from rest to rest
    (:data:`AT_REST_FRACTION`), ending no faster than :data:`END_DECELERATION_LIMIT_M_S2`."""
    peak = float(v.max())
    if max(abs(v[0]), abs(v[-1])) > AT_REST_FRACTION * peak:
        return False
    k = int(np.flatnonzero(v >= 0.5 * peak)[-1])
    ends_slowly: bool = (v[k] - v[-1]) <= END_DECELERATION_LIMIT_M_S2 * (t[-1] - t[k])
    return ends_slowly


def _invert_decreasing(
    angles_deg: NDArray[np.float64], travel_m: NDArray[np.float64], target_m: float
) -> tuple[float, float] | None:
    """(θ, dA/dθ [m/deg]) where the sampled, decreasing A(θ) equals ``target_m``; None outside."""
    ok = np.isfinite(travel_m)
    x, y = angles_deg[ok], travel_m[ok]
    if x.size < 2 or not (y.min() <= target_m <= y.max()):
        return None
    order = np.argsort(y)
    x, y = x[order], y[order]
    angle = float(np.interp(target_m, y, x))
    k = int(np.clip(np.searchsorted(y, target_m), 1, y.size - 1))
    slope = (y[k] - y[k - 1]) / (x[k] - x[k - 1]) if x[k] != x[k - 1] else 0.0
    return angle, float(slope)


def _lock_out_angle(travel_m: float, limb_length_m: float) -> tuple[float, float] | None:
    """(θ₀, dD/dθ₀ [m/deg]) of a rep stopped at lock-out
    (:meth:`Machine.lock_out_knee_angle_deg`), None where no angle gives its travel."""
    angle = Machine.lock_out_knee_angle_deg(travel_m, limb_length_m)
    if math.isnan(angle):
        return None
    return angle, Machine.lock_out_travel_slope_m_per_deg(angle, limb_length_m)


def angle_scatter_deg(angles: Sequence[StartAngle]) -> float:
    """Standard deviation [deg] of the reps' own angles (0 for fewer than two reps)."""
    values = np.array([a.own_deg for a in angles])
    return float(np.std(values, ddof=1)) if values.size > 1 else 0.0


def share_if_consistent(angles: Sequence[StartAngle]) -> tuple[tuple[StartAngle, ...], bool]:
    """One angle for the day when the reps' own angles agree within their uncertainty.

    With the seat and the feet where they were for every rep, the angles are equal and
    each rep's travel is one more measurement of the same angle: their weighted mean has
    the SD σ/√n, not σ (a fit of 3 loads × 3 reps at 0° scatter otherwise widened R's
    interval by half). The angles agree when Σ (θ_i − θ̄)²/σ_i² lies below the χ²
    quantile :data:`SHARED_ANGLE_CONFIDENCE` with n − 1 degrees of freedom; reps at the
    protocol's angle (no reading) take no part.

    Returns
    -------
    (tuple of StartAngle, bool)
        The angles (each rep's ``own_deg`` kept), and whether they are shared.
    """
    from dataclasses import replace

    from scipy import stats

    read = [a for a in angles if math.isfinite(a.sd_deg)]
    if len(read) < 2:
        return tuple(angles), False
    x = np.array([a.own_deg for a in read])
    w = 1.0 / np.array([a.sd_deg for a in read]) ** 2
    mean = float(np.sum(w * x) / np.sum(w))
    if np.sum(w * (x - mean) ** 2) > stats.chi2.ppf(SHARED_ANGLE_CONFIDENCE, x.size - 1):
        return tuple(angles), False
    sd = float(1.0 / math.sqrt(np.sum(w)))
    shared = tuple(
        replace(a, estimate_deg=mean, sd_deg=sd) if math.isfinite(a.sd_deg) else a for a in angles
    )
    return shared, True


def widen_for_angles(
    robust: Any,
    sensitivities: Sequence[NDArray[np.float64]],
    angle_sensitivities: Sequence[NDArray[np.float64]],
    sd_deg: Sequence[float],
    noise: Any,
    shared: bool = False,
) -> Any:
    """The interval thresholds with the estimated angles' own uncertainty added.

    An error e_i in rep i's angle moves the estimate θ = (R, log M*) by
    H⁻¹ S_iᵀ g_i e_i (S_i the rep's profiled sensitivities to θ, g_i its velocity's
    derivative to its angle, H = Σ S_iᵀ S_i): with independent errors of SD σ_i,
    V_angle = H⁻¹ [Σ σ_i² (S_iᵀ g_i)(S_iᵀ g_i)ᵀ] H⁻¹ (the propagation of error in a
    covariate; Carroll et al. 2006, *Measurement Error in Nonlinear Models*, ch. 3).
    The profile of θ_j rises by d²/(H⁻¹)_jj at a distance d, so this variance adds
    q V_angle,jj/(H⁻¹)_jj to the model-based threshold Δ (q its quantile); each
    threshold is the larger of that and the cluster-robust one, which sees the same
    angle errors only through the few reps' scatter.

    Parameters
    ----------
    robust : RobustAdjustment
        The thresholds without the angles' uncertainty (:mod:`engine.intervals`).
    sensitivities : sequence of ndarray, shape (n_i, 2)
        Profiled sensitivities of each rep's fitted samples to (R, log M*).
    angle_sensitivities : sequence of ndarray, shape (n_i,)
        Each rep's velocity derivative to its own start angle [m/s per deg].
    sd_deg : sequence of float
        Each rep's angle SD [deg]; NaN for a rep at the protocol's angle (not widened).
    shared : bool
        The reps share one angle (:func:`share_if_consistent`): one error for them all,
        W = σ² (Σ_i S_iᵀ g_i)(Σ_i S_iᵀ g_i)ᵀ.
    noise : NoiseModel
        The model-based noise (its threshold Δ and quantile).

    Returns
    -------
    (RobustAdjustment, float)
        The widened thresholds, and the angles' share of R's threshold [-].
    """
    from dataclasses import replace

    H = sum(S.T @ S for S in sensitivities)
    if not np.all(np.isfinite(H)) or np.linalg.cond(H) > 1e12:
        return robust, math.nan
    W = np.zeros((2, 2))
    total, sd_shared = np.zeros(2), math.nan
    for S, g, sd in zip(sensitivities, angle_sensitivities, sd_deg, strict=True):
        if math.isfinite(sd):
            w = S.T @ g
            W += sd**2 * np.outer(w, w)
            total, sd_shared = total + w, sd
    if shared and math.isfinite(sd_shared):
        W = sd_shared**2 * np.outer(total, total)
    H_inv = np.linalg.inv(H)
    V = H_inv @ W @ H_inv
    q = noise.threshold / (noise.sigma_m_s**2 * noise.long_run_factor)
    added = [q * V[j, j] / H_inv[j, j] for j in range(2)]
    widened = tuple(
        max(t, noise.threshold + a) for t, a in zip(robust.thresholds, added, strict=True)
    )
    return replace(robust, thresholds=widened), float(added[0] / widened[0])


def start_angles_of_day(
    angles: Sequence[StartAngle], angle_share_r: float, shared: bool = False
) -> StartAngles:
    """The day's :class:`StartAngles`: their scatter, and whether it limits R."""
    scatter = angle_scatter_deg(angles)
    limits = scatter >= SCATTER_LIMITS_R_DEG and angle_share_r >= ANGLE_SHARE_LIMITS_R
    return StartAngles(tuple(angles), scatter, bool(limits and not shared), angle_share_r, shared)
