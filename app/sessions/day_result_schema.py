"""The API's form of a test day's result: a pydantic mirror of :class:`engine.day.DayResult`.

The fields and their names are the stored form's (:meth:`engine.day.DayResult.to_json`);
a number that is not determined (nan in the engine) reads ``null``. Every model forbids
keys it does not know, so a field added to the engine's result and not here fails the
API instead of being dropped (``tests/app/test_day_result.py``).
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from engine.day import DayResult

Number = float | None
Pair = tuple[Number, Number]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class IntervalEstimateOut(_Strict):
    estimate: float
    ci95: Pair = Field(description="the 95 % interval [low, high]")


class VerdictOut(_Strict):
    quality: str = Field(description='"good", "poor_fit" or "r_undetermined"')
    message: str


class ExclusionOut(_Strict):
    index: int = Field(description="position of the rep among the lifts offered to the fit")
    rep_id: int | None
    load_kg: float
    reason: str


class RepAngleOut(_Strict):
    rep_id: int | None
    estimate_deg: float = Field(description="start knee angle read off the rep's travel [deg]")
    sd_deg: Number = Field(description="its standard uncertainty [deg]; null at the protocol's")


class StartAnglesOut(_Strict):
    scatter_deg: float = Field(description="standard deviation of the reps' angles [deg]")
    limits_r: bool = Field(description="whether that scatter is what limits R's interval")
    message: str
    reps: list[RepAngleOut]


class ConstantShiftOut(_Strict):
    name: str = Field(description="the constant (engine.params.SENSITIVITY_RANGES)")
    label: str
    unit: str
    values: Pair = Field(description="the two ends of its plausible range")
    fast_fraction: Pair = Field(description="R the fit gives with the constant at each end")
    one_rm_kg: Pair = Field(description="M* [kg] at each end")


class SystematicBandOut(_Strict):
    fast_fraction: Pair = Field(description="R's band [low, high]: shifts added in quadrature")
    one_rm_kg: Pair = Field(description="M*'s band [kg]")
    constants: list[ConstantShiftOut]


class GoodnessOut(_Strict):
    shared_misfit: Number
    shared_misfit_limit: float
    coherence: Number
    relative_rms: float
    n_reps: int
    misfit: bool


class DayInputsOut(_Strict):
    body_mass_kg: float
    limb_length_m: float
    moment_arm_ratio: float
    ramp_angle_rad: float
    chair_mass_kg: float
    friction_n: float
    loads_kg: list[float]
    knee_angles_deg: list[float]
    samples_per_rep: list[int]


class LoadVelocityLineOut(_Strict):
    slope_m_s_per_kg: float
    intercept_m_s: float
    r_squared: Number = Field(description="null with two points")
    n_points: int
    n_loads: int
    minimal_velocity_threshold_m_s: float
    one_rm_kg: float = Field(description="the load-velocity e1RM [kg]")
    load_at_zero_velocity_kg: float


class RepCurveOut(_Strict):
    rep_id: int | None
    load_kg: float
    knee_angle_deg: float
    rms_residual_m_s: float
    t_s: list[float]
    v_m_s: list[float]
    model_v_m_s: list[float]
    model_t_s: list[float]
    model_curve_v_m_s: list[float]


class RProfileOut(_Strict):
    fast_fraction: list[float] = Field(description="R [-] at which rise is given")
    rise: list[float] = Field(
        description="the profiled SSE's rise over its minimum in units of R's threshold: "
        "<= 1 inside R's 95 % interval"
    )
    correlation: Number = Field(description="corr(R, log M*) of the estimates")
    sigma_m_s: float = Field(description="residual standard deviation [m/s]")
    long_run_factor: float = Field(description="variance inflation for autocorrelation")
    n_samples: int
    threshold_m2_s2: float = Field(description="the model-based threshold [m^2/s^2]")
    thresholds_m2_s2: Pair = Field(description="the thresholds of R and log M* used [m^2/s^2]")
    variance_ratios: Pair = Field(description="cluster-robust over model-based variance")


class DayResultOut(_Strict):
    """One test day's result (engine.day.DayResult), in stored-form version ``schema_version``."""

    # engine.day.SCHEMA_VERSION; a new version of the engine's form fails from_day until
    # this mirror follows it
    schema_version: Literal[3] = Field(description="version of this form (engine.day)")
    model_version: str
    fast_fraction: IntervalEstimateOut = Field(description="fast-twitch fraction R [-]")
    one_rm_kg: IntervalEstimateOut = Field(description="model 1RM M* [kg]")
    one_rm_at_start_angle_kg: IntervalEstimateOut
    start_knee_angle_deg: float
    rms_residual_m_s: float
    reps_used: int
    reps_excluded: list[ExclusionOut] = Field(description="reps the fit left out, and why")
    quality: str = Field(
        description='"good", "poor_fit", "r_undetermined", or "flagged_reps" (the curves fit '
        'but the fit used a rep flagged for its quality: never called "good")'
    )
    message: str
    engine_verdict: VerdictOut = Field(description="the engine's own verdict on the curves")
    inputs: DayInputsOut
    load_velocity_profile: LoadVelocityLineOut | None = Field(
        description="the coaches' profile on the reps the fit used; null below two loads"
    )
    load_velocity_error: str | None
    start_angles: StartAnglesOut | None
    sensitivity: SystematicBandOut | None
    goodness_of_fit: GoodnessOut | None
    reps: list[RepCurveOut]
    r_profile: RProfileOut | None = Field(
        description="what R's interval was read from (a pooled fit starts from it); null "
        "for results stored before version 3"
    )

    @classmethod
    def from_day(cls, day: DayResult) -> DayResultOut:
        return cls.model_validate(day.to_json())
