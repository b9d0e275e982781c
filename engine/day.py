"""One test day, assessed: the one entry point from a day's reps to the result every reader shows.

:func:`assess` runs the model fit (:func:`engine.fit.fit_lifts`: R and M*, the
reps it left out, its verdict, the sensitivity band and the start angles), the
coaches' load–velocity profile on the reps the fit used
(:func:`engine.profile.load_velocity_profile`), and the verdict a coach reads,
which is never "good" when the fit used a rep the signal stage flagged
(:mod:`engine.rep_quality`). ``legpress fit``, the worker and the demo all call
it, so they cannot disagree.

:class:`DayResult` is that result, typed: frozen dataclasses, SI units (angles
in degrees, as the coach enters them). Its stored form (:meth:`DayResult.to_json`,
the ``fit_results.result`` column and the API's ``result``) carries
:data:`SCHEMA_VERSION`; :meth:`DayResult.from_json` reads it back and upgrades
older versions (what an older version did not store reads None), so no reader needs a
fallback of its own. Since version 3 it keeps what the fit read R's interval from
(:class:`RProfile`), so that a pooled fit of several days (:mod:`engine.pooled`) starts
from the stored days instead of fitting each again.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

from engine import domain
from engine.errors import FitError
from engine.fit import FitResult, MeasuredLift, fit_lifts
from engine.params import Machine
from engine.profile import LoadVelocityProfile, load_velocity_profile

#: Version of :class:`DayResult`'s stored form. 1: the engine's ``FitResult.to_dict()``
#: with the app's verdict, unversioned; 2: this module's form; 3: with ``r_profile``.
SCHEMA_VERSION = 3

#: Quality code of an otherwise good fit that used a flagged rep.
FLAGGED_QUALITY = "flagged_reps"

_T = TypeVar("_T")

#: Decimals the stored curves keep (a micro-second, a micro-metre per second).
_CURVE_DECIMALS = 6


# --- what a day takes ------------------------------------------------------------------------


@dataclass(frozen=True)
class Body:
    """The athlete's measures on the test day.

    Attributes
    ----------
    body_mass_kg : float
        Body mass BM [kg].
    limb_length_m : float
        Thigh (= shank) length L [m]; 0.48 (thesis table 1).
    moment_arm_ratio : float
        Knee moment arm over limb length r/L [-]; 0.075 (thesis table 1).
    """

    body_mass_kg: float
    limb_length_m: float = domain.LIMB_LENGTH_M
    moment_arm_ratio: float = domain.MOMENT_ARM_RATIO


@dataclass(frozen=True, eq=False)
class DayLift:
    """One rep offered to the fit, with what the signal stage said of it.

    Attributes
    ----------
    lift : MeasuredLift
        Its load [kg], protocol start angle [deg] and concentric velocity [s], [m/s].
    mean_velocity_m_s : float
        Its mean concentric velocity [m/s] (the load–velocity profile's point).
    flags : tuple of str
        Its quality flags (:data:`engine.signal.REP_FLAGS`); a coach may include a flagged rep.
    rep_id : int or None
        The caller's name for the rep (the app's rep id), carried into the result.
    """

    lift: MeasuredLift
    mean_velocity_m_s: float
    flags: tuple[str, ...] = ()
    rep_id: int | None = None


# --- what a day gives ------------------------------------------------------------------------


@dataclass(frozen=True)
class IntervalEstimate:
    """A fitted value and its 95 % interval (nan where a bound is not determined)."""

    estimate: float
    ci95: tuple[float, float]


@dataclass(frozen=True)
class Verdict:
    """A quality code ("good", "poor_fit", "r_undetermined", "flagged_reps") and its sentence."""

    quality: str
    message: str


@dataclass(frozen=True)
class Exclusion:
    """A rep the fit left out, and why (several pushes in it, or a misfit far above the others').

    Attributes
    ----------
    index : int
        Its position in the lifts given to :func:`assess`.
    rep_id : int or None
        Its :attr:`DayLift.rep_id`.
    load_kg : float
        Its load [kg].
    reason : str
        Why, in words.
    """

    index: int
    rep_id: int | None
    load_kg: float
    reason: str


@dataclass(frozen=True)
class RepAngle:
    """One fitted rep's start knee angle read off its travel: estimate and uncertainty [deg]
    (``sd_deg`` nan where the protocol's angle was kept)."""

    rep_id: int | None
    estimate_deg: float
    sd_deg: float


@dataclass(frozen=True)
class StartAngleSpread:
    """The day's start angles and whether their scatter [deg] is what limits R."""

    scatter_deg: float
    limits_r: bool
    message: str
    reps: tuple[RepAngle, ...]


@dataclass(frozen=True)
class ConstantShift:
    """R [-] and M* [kg] with one constant at either end of its plausible range ``values``."""

    name: str
    label: str
    unit: str
    values: tuple[float, float]
    fast_fraction: tuple[float, float]
    one_rm_kg: tuple[float, float]


@dataclass(frozen=True)
class SystematicBand:
    """The sensitivity band (:mod:`engine.sensitivity`): R [-] and M* [kg] over the constants'
    plausible ranges, their shifts added in quadrature, and each constant's own shift."""

    fast_fraction: tuple[float, float]
    one_rm_kg: tuple[float, float]
    constants: tuple[ConstantShift, ...]


@dataclass(frozen=True)
class Goodness:
    """The verdict's goodness-of-fit figures (:class:`engine.fit_verdict.GoodnessOfFit`): shared
    misfit and its limit [-], coherence [-], residual RMS over the peak velocity [-]."""

    shared_misfit: float
    shared_misfit_limit: float
    coherence: float
    relative_rms: float
    n_reps: int
    misfit: bool


@dataclass(frozen=True)
class DayInputs:
    """What the fit used: body [kg], [m], [-], machine [rad], [kg], [N], and per fitted rep
    its load [kg], protocol start angle [deg] and number of samples."""

    body_mass_kg: float
    limb_length_m: float
    moment_arm_ratio: float
    ramp_angle_rad: float
    chair_mass_kg: float
    friction_n: float
    loads_kg: tuple[float, ...]
    knee_angles_deg: tuple[float, ...]
    samples_per_rep: tuple[int, ...]


@dataclass(frozen=True)
class LoadVelocityLine:
    """The load–velocity profile (:class:`engine.profile.LoadVelocityProfile`): slope [m/s/kg],
    intercept [m/s], R² [-], points and loads, threshold [m/s], e1RM and L0 [kg]."""

    slope_m_s_per_kg: float
    intercept_m_s: float
    r_squared: float
    n_points: int
    n_loads: int
    minimal_velocity_threshold_m_s: float
    one_rm_kg: float
    load_at_zero_velocity_kg: float


@dataclass(frozen=True)
class RepCurve:
    """One fitted rep: measured velocity and the model's at the estimate.

    Attributes
    ----------
    rep_id : int or None
        Its :attr:`DayLift.rep_id`.
    load_kg, knee_angle_deg : float
        Its load [kg] and the start angle the fit used [deg].
    rms_residual_m_s : float
        RMS of measured minus model velocity over its fitted part [m/s].
    t_s, v_m_s, model_v_m_s : tuple of float
        The measured samples from the rep's start [s], [m/s] and the model at them [m/s].
    model_t_s, model_curve_v_m_s : tuple of float
        The model's curve on a fine grid [s], [m/s].
    """

    rep_id: int | None
    load_kg: float
    knee_angle_deg: float
    rms_residual_m_s: float
    t_s: tuple[float, ...]
    v_m_s: tuple[float, ...]
    model_v_m_s: tuple[float, ...]
    model_t_s: tuple[float, ...]
    model_curve_v_m_s: tuple[float, ...]


@dataclass(frozen=True)
class RProfile:
    """What the fit read R's interval from: the profile of R and the noise scale of its
    thresholds (:class:`engine.fit.FitResult`'s ``profile_fast_fraction``, ``noise``,
    ``robust`` and ``correlation``). A pooled fit (:mod:`engine.pooled`) sums the days'
    profiles, each on its own noise scale; the reps, their start angles and the estimates
    it also reads are the day result's own (``reps``, ``fast_fraction``, ``one_rm_kg``).

    Attributes
    ----------
    fast_fraction : tuple of float
        R [-] at which ``rise`` is given (steps of 0.01).
    rise : tuple of float
        The profiled SSE's rise over its minimum in units of R's threshold
        ``thresholds_m2_s2[0]`` [-]: ≤ 1 inside R's 95 % interval.
    correlation : float
        corr(R, log M*) of the estimates, from the local curvature of the SSE [-].
    sigma_m_s : float
        Residual standard deviation σ̂ [m/s].
    long_run_factor : float
        f ≥ 1, the variance inflation for autocorrelated residuals [-].
    n_samples : int
        Residuals n (the fit's parameters: R, M* and one start offset per fitted rep).
    threshold_m2_s2 : float
        The model-based threshold Δ [m²/s²] (:class:`engine.intervals.NoiseModel`).
    thresholds_m2_s2 : (float, float)
        The thresholds of R and log M* the intervals used [m²/s²]: Δ widened for
        rep-to-rep variation and the start angles (:class:`engine.intervals.RobustAdjustment`).
    variance_ratios : (float, float)
        Cluster-robust over model-based variance of R and log M* [-] (the fitted reps as
        clusters).
    """

    fast_fraction: tuple[float, ...]
    rise: tuple[float, ...]
    correlation: float
    sigma_m_s: float
    long_run_factor: float
    n_samples: int
    threshold_m2_s2: float
    thresholds_m2_s2: tuple[float, float]
    variance_ratios: tuple[float, float]


@dataclass(frozen=True, eq=False)
class DayResult:
    """One test day's result, as stored and shown.

    Attributes
    ----------
    schema_version : int
        :data:`SCHEMA_VERSION` of the stored form.
    model_version : str
        The model and fitting method (:data:`engine.fit.MODEL_VERSION`).
    fast_fraction : IntervalEstimate
        Fast-twitch fraction R [-].
    one_rm_kg : IntervalEstimate
        Model 1RM M* [kg], from the fully bent knee.
    one_rm_at_start_angle_kg : IntervalEstimate
        1RM from ``start_knee_angle_deg`` [kg].
    start_knee_angle_deg : float
        The protocol's start knee angle [deg].
    rms_residual_m_s : float
        RMS residual over all fitted samples [m/s].
    reps_used : int
        Reps fitted.
    reps_excluded : tuple of Exclusion
        Reps the fit left out, and why.
    quality, message : str
        The verdict a coach reads: the engine's, but never "good" with a flagged rep.
    engine_verdict : Verdict
        The engine's own verdict on the curves.
    inputs : DayInputs
        What the fit used.
    load_velocity_profile : LoadVelocityLine or None
        The coaches' profile on the reps the fit used; None with fewer than two loads
        or when no 1RM can be extrapolated (``load_velocity_error`` says why).
    load_velocity_error : str or None
        Why there is no profile although the fit used two loads or more.
    start_angles : StartAngleSpread or None
        Each fitted rep's start angle (None when the fit took the angles as given).
    sensitivity : SystematicBand or None
        The systematic band (None for results stored before it existed).
    goodness_of_fit : Goodness or None
        The verdict's figures (None for results stored before they existed).
    reps : tuple of RepCurve
        The fitted reps' curves (empty when the stored form was written without them).
    r_profile : RProfile or None
        What R's interval was read from (None for results stored before version 3).
    """

    schema_version: int
    model_version: str
    fast_fraction: IntervalEstimate
    one_rm_kg: IntervalEstimate
    one_rm_at_start_angle_kg: IntervalEstimate
    start_knee_angle_deg: float
    rms_residual_m_s: float
    reps_used: int
    reps_excluded: tuple[Exclusion, ...]
    quality: str
    message: str
    engine_verdict: Verdict
    inputs: DayInputs
    load_velocity_profile: LoadVelocityLine | None
    load_velocity_error: str | None
    start_angles: StartAngleSpread | None
    sensitivity: SystematicBand | None
    goodness_of_fit: Goodness | None
    reps: tuple[RepCurve, ...]
    r_profile: RProfile | None

    @property
    def e1rm_kg(self) -> float | None:
        """The load–velocity e1RM [kg], when there is a profile."""
        profile = self.load_velocity_profile
        return profile.one_rm_kg if profile is not None else None

    @property
    def used_rep_ids(self) -> tuple[int | None, ...]:
        """The :attr:`DayLift.rep_id` of each fitted rep, in the fit's order."""
        return tuple(rep.rep_id for rep in self.reps)

    def to_json(self, *, curves: bool = True) -> dict[str, Any]:
        """The stored form: JSON types only, nan as None; ``curves=False`` leaves out ``reps``."""
        out: dict[str, Any] = _to_json(self)
        if not curves:
            del out["reps"]
        return out

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> DayResult:
        """Read a stored form back, upgrading older versions.

        Raises
        ------
        ValueError
            ``data`` is not a day result of a known version.
        """
        version = data.get("schema_version", 1)
        if version == 1:
            data = _upgrade_v1(data)
            version = 2
        if version == 2:
            data = _upgrade_v2(data)
        elif version != SCHEMA_VERSION:
            raise ValueError(f"unknown day result schema version {version!r}")
        try:
            return _from_json(cls, data)
        except (KeyError, TypeError) as exc:
            raise ValueError(f"not a day result: {exc!r}") from exc


# --- the entry point -------------------------------------------------------------------------


def assess(
    lifts: Sequence[DayLift],
    body: Body,
    machine: Machine,
    *,
    start_angles: str = "from_travel",
) -> DayResult:
    """Fit the model to one test day and judge it (the module docstring).

    Parameters
    ----------
    lifts : sequence of DayLift
        The reps offered to the fit (the caller has left out the reps a coach excluded
        and those never fitted: touch-and-go, partial).
    body : Body
        The athlete's measures that day.
    machine : Machine
        Ramp angle [rad], chair mass [kg], friction [N].
    start_angles : {"from_travel", "as_given"}, optional
        As :func:`engine.fit.fit_lifts`.

    Returns
    -------
    DayResult

    Raises
    ------
    FitError
        No lift to fit, or inputs outside the model's domain.
    """
    lifts = list(lifts)
    fit = fit_lifts(
        [day_lift.lift for day_lift in lifts],
        body_mass_kg=body.body_mass_kg,
        limb_length_m=body.limb_length_m,
        moment_arm_ratio=body.moment_arm_ratio,
        machine=machine,
        start_angles=start_angles,
    )
    left_out = {e.index for e in fit.excluded}
    used = [day_lift for i, day_lift in enumerate(lifts) if i not in left_out]
    profile, profile_error = _load_velocity(used)
    quality, message = flagged_verdict(
        str(fit.quality), fit.message, [day_lift.flags for day_lift in used]
    )
    ids = [day_lift.rep_id for day_lift in used]
    return DayResult(
        schema_version=SCHEMA_VERSION,
        model_version=fit.model_version,
        fast_fraction=_interval(fit.fast_fraction),
        one_rm_kg=_interval(fit.one_rm_kg),
        one_rm_at_start_angle_kg=_interval(fit.one_rm_at_start_angle_kg),
        start_knee_angle_deg=float(fit.start_knee_angle_deg),
        rms_residual_m_s=float(fit.rms_residual_m_s),
        reps_used=fit.reps_used,
        reps_excluded=tuple(
            Exclusion(e.index, lifts[e.index].rep_id, float(e.load_kg), e.reason)
            for e in fit.excluded
        ),
        quality=quality,
        message=message,
        engine_verdict=Verdict(str(fit.quality), fit.message),
        inputs=_from_json(DayInputs, fit.inputs.to_dict()),
        load_velocity_profile=profile,
        load_velocity_error=profile_error,
        start_angles=_start_angles(fit, ids),
        sensitivity=_band(fit),
        goodness_of_fit=(
            _from_json(Goodness, fit.goodness.to_dict()) if fit.goodness is not None else None
        ),
        reps=tuple(_rep_curve(rep, rep_id) for rep, rep_id in zip(fit.reps, ids, strict=True)),
        r_profile=_r_profile(fit),
    )


def flagged_verdict(
    quality: str, message: str, flags_used: Sequence[Sequence[str]]
) -> tuple[str, str]:
    """The engine's (quality, message), changed when any rep the fit used carries a flag.

    The engine judges the curves it was given; it does not know that a coach included a
    rep the signal stage flagged (drift, clipping, ...). A fit that used such a rep may
    look good and still be off, so it is not called good.
    """
    flagged = [flags for flags in flags_used if flags]
    if not flagged:
        return quality, message
    n = len(flagged)
    kinds = ", ".join(sorted({flag for flags in flagged for flag in flags}))
    used = f"used {n} flagged rep{'s' if n != 1 else ''} ({kinds})"
    if quality == "good":
        summary = message.removeprefix("Good fit: ").strip()
        summary = summary[:1].upper() + summary[1:]
        it = "it" if n == 1 else "them"
        return FLAGGED_QUALITY, (
            f"Not called a good fit: it {used}. {summary} "
            f"Exclude the flagged rep{'s' if n != 1 else ''} and fit again unless you trust {it}."
        )
    return quality, f"{message} The fit {used}."


# --- building the parts ----------------------------------------------------------------------


def _load_velocity(used: Sequence[DayLift]) -> tuple[LoadVelocityLine | None, str | None]:
    """The profile of the reps the fit used; (None, why) when no 1RM can be extrapolated."""
    if len({day_lift.lift.load_kg for day_lift in used}) < 2:
        return None, None
    try:
        profile: LoadVelocityProfile = load_velocity_profile(
            [day_lift.lift.load_kg for day_lift in used],
            [day_lift.mean_velocity_m_s for day_lift in used],
        )
    except FitError as exc:
        return None, str(exc)
    return _from_json(LoadVelocityLine, dataclasses.asdict(profile)), None


def _interval(estimate: Any) -> IntervalEstimate:
    return IntervalEstimate(
        float(estimate.estimate), (float(estimate.ci95_low), float(estimate.ci95_high))
    )


def _start_angles(fit: FitResult, ids: Sequence[int | None]) -> StartAngleSpread | None:
    """The engine lists the angles in the order of the lifts it fitted, as ``ids`` are."""
    angles = fit.start_angles
    if angles is None:
        return None
    return StartAngleSpread(
        scatter_deg=float(angles.scatter_deg),
        limits_r=bool(angles.limits_r),
        message=angles.sentence(),
        reps=tuple(
            RepAngle(rep_id, float(a.estimate_deg), float(a.sd_deg))
            for a, rep_id in zip(angles.reps, ids, strict=True)
        ),
    )


def _band(fit: FitResult) -> SystematicBand | None:
    band = fit.sensitivity
    if band is None:
        return None
    return SystematicBand(
        fast_fraction=_pair(band.fast_fraction),
        one_rm_kg=_pair(band.one_rm_kg),
        constants=tuple(
            ConstantShift(
                c.name, c.label, c.unit, _pair(c.values), _pair(c.fast_fraction), _pair(c.one_rm_kg)
            )
            for c in band.constants
        ),
    )


def _r_profile(fit: FitResult) -> RProfile:
    noise, robust, profile = fit.noise, fit.robust, fit.profile_fast_fraction
    return RProfile(
        fast_fraction=tuple(float(r) for r in profile.values),
        rise=tuple(float(q) for q in profile.relative_rise),
        correlation=float(fit.correlation),
        sigma_m_s=float(noise.sigma_m_s),
        long_run_factor=float(noise.long_run_factor),
        n_samples=int(noise.n_samples),
        threshold_m2_s2=float(noise.threshold),
        thresholds_m2_s2=_pair(robust.thresholds),
        variance_ratios=_pair(robust.variance_ratios),
    )


def _pair(values: Sequence[float]) -> tuple[float, float]:
    low, high = values
    return float(low), float(high)


def _rep_curve(rep: Any, rep_id: int | None) -> RepCurve:
    return RepCurve(
        rep_id=rep_id,
        load_kg=float(rep.load_kg),
        knee_angle_deg=float(rep.knee_angle_deg),
        rms_residual_m_s=float(rep.rms_residual_m_s),
        t_s=_curve(rep.t_s),
        v_m_s=_curve(rep.v_m_s),
        model_v_m_s=_curve(rep.model_v_m_s),
        model_t_s=_curve(rep.model_t_s),
        model_curve_v_m_s=_curve(rep.model_curve_v_m_s),
    )


def _curve(values: Any) -> tuple[float, ...]:
    return tuple(float(x) for x in np.round(np.asarray(values, dtype=float), _CURVE_DECIMALS))


# --- the stored form -------------------------------------------------------------------------


def _upgrade_v2(data: Mapping[str, Any]) -> dict[str, Any]:
    """Version 2 → 3: no ``r_profile`` (a pooled fit fits such a day again)."""
    return {**data, "schema_version": SCHEMA_VERSION, "r_profile": None}


def _upgrade_v1(data: Mapping[str, Any]) -> dict[str, Any]:
    """Version 1 (the engine's ``FitResult.to_dict()`` and the app's verdict) → version 2.

    The keys were kept; what differs: no version, no rep ids, an ``engine_verdict`` only
    since the flagged verdict, a failed profile stored as ``{"one_rm_kg": None, "error": …}``,
    and no friction, band, goodness or angles in the results made before they existed.
    """
    out = dict(data)
    out["schema_version"] = 2
    out.setdefault(
        "engine_verdict", {"quality": data.get("quality"), "message": data.get("message")}
    )
    profile = data.get("load_velocity_profile")
    out["load_velocity_error"] = None
    if profile is not None and profile.get("one_rm_kg") is None:
        out["load_velocity_profile"] = None
        out["load_velocity_error"] = profile.get("error")
    out["inputs"] = {"friction_n": 0.0, **data["inputs"]} if "inputs" in data else None
    for key in ("start_angles", "sensitivity", "goodness_of_fit"):
        out.setdefault(key, None)
    out.setdefault("reps", [])
    out["reps_excluded"] = [{"rep_id": None, **e} for e in data.get("reps_excluded", [])]
    out["reps"] = [{"rep_id": None, **rep} for rep in out["reps"]]
    if out["start_angles"] is not None:
        angles = out["start_angles"]
        out["start_angles"] = angles | {
            "reps": [{"rep_id": None, **a} for a in angles.get("reps", [])]
        }
    return out


def _to_json(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _to_json(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, tuple | list):
        return [_to_json(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _from_json(cls: type[_T], data: Mapping[str, Any]) -> _T:
    """An instance of dataclass ``cls`` from its stored form (unknown keys are ignored)."""
    return cls(**{name: _read(kind, data[name]) for name, kind in _field_types(cls)})


def _field_types(cls: type) -> tuple[tuple[str, Any], ...]:
    """(name, type) of each field of dataclass ``cls``, resolved once per class."""
    if cls not in _FIELD_TYPES:
        hints = typing.get_type_hints(cls)
        _FIELD_TYPES[cls] = tuple((f.name, hints[f.name]) for f in dataclasses.fields(cls))
    return _FIELD_TYPES[cls]


_FIELD_TYPES: dict[type, tuple[tuple[str, Any], ...]] = {}


def _read(kind: Any, value: Any) -> Any:
    origin, args = typing.get_origin(kind), typing.get_args(kind)
    if origin is types.UnionType:  # X | None
        (inner,) = (a for a in args if a is not type(None))
        return None if value is None else _read(inner, value)
    if origin is tuple:
        if args == (float, Ellipsis):  # the curves: thousands of numbers
            return tuple(math.nan if v is None else float(v) for v in value)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_read(args[0], v) for v in value)
        return tuple(_read(a, v) for a, v in zip(args, value, strict=True))
    if kind is float:
        return math.nan if value is None else float(value)
    if isinstance(kind, type) and dataclasses.is_dataclass(kind):
        return _from_json(kind, value)
    if kind in (int, str, bool) and not isinstance(value, kind):
        raise TypeError(f"{value!r} is not a {kind.__name__}")
    return value
