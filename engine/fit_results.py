"""What a fit takes and gives: measured lifts, estimates, per-rep curves and the result.

Value objects of :func:`engine.fit.fit_lifts` (import them from :mod:`engine.fit`):
:class:`MeasuredLift` (one rep as measured, validated on construction),
:class:`Estimate`, :class:`RepFit`, :class:`Profile`, :class:`FitInputs`,
:class:`ExcludedRep` and :class:`FitResult` with its JSON-friendly ``to_dict``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from engine.domain import KNEE_ANGLE_DEG
from engine.errors import FitError
from engine.intervals import NoiseModel, RobustAdjustment

#: Version of the model and fitting method; stored with every fit result.
MODEL_VERSION = "legpress-thesis-2.2/descherevskii-1+fit-1"

Quality = Literal["good", "poor_fit", "r_undetermined"]

#: Fewest samples a rep must have.
MIN_SAMPLES_PER_REP = 8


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
    def from_rep(
        cls, rep: Any, load_kg: float, knee_angle_deg: float = KNEE_ANGLE_DEG
    ) -> MeasuredLift:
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
    friction_n: float = 0.0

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
    goodness : engine.fit_verdict.GoodnessOfFit or None
        The verdict's goodness-of-fit statistics (shared misfit, coherence).
    sensitivity : SensitivityBand or None
        How far R̂ and M̂* move over the plausible ranges of the model's and the
        machine's constants (systematic error; None when not computed).
    start_angles : engine.fit_angles.StartAngles or None
        Each fitted rep's start knee angle estimated from its travel, and their
        scatter (None when the fit took the angles as given).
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
    start_angles: Any = None
    sensitivity: SensitivityBand | None = None
    goodness: Any = None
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
            "loads_used": len({r.load_kg for r in self.reps}),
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
            "start_angles": self.start_angles.to_dict() if self.start_angles else None,
            "sensitivity": self.sensitivity.to_dict() if self.sensitivity else None,
            "goodness_of_fit": self.goodness.to_dict() if self.goodness else None,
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


@dataclass(frozen=True)
class ConstantSensitivity:
    """Where R̂ and M̂* go when one constant sits at either end of its plausible range.

    Attributes
    ----------
    name, label, unit : str
        The constant (:data:`engine.params.SENSITIVITY_RANGES`), as a coach reads it, its unit.
    values : (float, float)
        The range's two ends [unit]; for the start knee angle, the shift of every
        rep's angle [deg].
    fast_fraction : (float, float)
        R̂ [-] at each end (NaN where the loads cannot be started there).
    one_rm_kg : (float, float)
        M̂* [kg] at each end.
    """

    name: str
    label: str
    unit: str
    values: tuple[float, float]
    fast_fraction: tuple[float, float]
    one_rm_kg: tuple[float, float]

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "label": self.label,
            "unit": self.unit,
            "values": list(self.values),
            "fast_fraction": [_finite_or_none(x) for x in self.fast_fraction],
            "one_rm_kg": [_finite_or_none(x) for x in self.one_rm_kg],
        }


@dataclass(frozen=True)
class SensitivityBand:
    """Systematic error beside the statistical one (:func:`engine.sensitivity.sensitivity_band`).

    Attributes
    ----------
    constants : tuple of ConstantSensitivity
        One entry per constant varied.
    fast_fraction, one_rm_kg : (float, float)
        The combined band of R [-] and M* [kg]: the estimate minus and plus the
        constants' downward and upward shifts added in quadrature.
    """

    constants: tuple[ConstantSensitivity, ...]
    fast_fraction: tuple[float, float]
    one_rm_kg: tuple[float, float]

    def to_dict(self) -> dict[str, Any]:
        return {
            "fast_fraction": list(self.fast_fraction),
            "one_rm_kg": list(self.one_rm_kg),
            "constants": [c.to_dict() for c in self.constants],
            "method": "Gauss-Newton steps from the estimate with each constant at the ends "
            "of its plausible range; shifts combined in quadrature",
        }


def _finite_or_none(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


@dataclass(frozen=True)
class ExcludedRep:
    """A rep left out of the fit, and why."""

    index: int
    load_kg: float
    reason: str

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)
