"""Request and response bodies of the REST API (``/api/v1``).

Units are in the field names (``_kg``, ``_m``, ``_deg``, ``_m_s``); the API
stores and answers kg, and accepts a load in lb where a load is entered.
"""

from __future__ import annotations

import datetime as dt
import re
from typing import Annotated, Any, Generic, Literal, TypeVar

from fastapi import Path, Query
from pydantic import (
    AfterValidator,
    AliasChoices,
    BaseModel,
    ConfigDict,
    Field,
    TypeAdapter,
    model_validator,
)

from app.day_result_schema import DayResultOut
from engine import domain

Sex = Literal["female", "male", "other"]
JobStatus = Literal["queued", "running", "done", "failed"]
#: Acceleration units a coach may state for a file (app.models.ACCELERATION_UNITS).
AccelerationUnit = Literal["m/s^2", "g"]
StartKind = Literal["rest", "touch_and_go"]
LB_TO_KG = 0.45359237
#: Largest id a table holds (PostgreSQL INTEGER); larger ids are refused as input.
MAX_DB_ID = 2**31 - 1
DbId = Annotated[int, Field(ge=1, le=MAX_DB_ID)]
PathId = Annotated[int, Path(ge=1, le=MAX_DB_ID)]
QueryId = Annotated[int | None, Query(ge=1, le=MAX_DB_ID)]
Offset = Annotated[int, Query(ge=0, le=MAX_DB_ID)]
T = TypeVar("T")

# --- text input ------------------------------------------------------------------------------

#: Control characters (C0, DEL, C1) and lone surrogates: no database stores every one of them
#: (PostgreSQL refuses NUL in text, UTF-8 has no surrogates) and no person types them.
_CONTROL_IN_LINE = re.compile(r"[\x00-\x1f\x7f-\x9f\ud800-\udfff]")
#: The same, less the tab and the line breaks (a browser's textarea sends CR LF).
_CONTROL_IN_TEXT = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f\ud800-\udfff]")


def _refuse(pattern: re.Pattern[str], what: str):
    def check(value: str) -> str:
        found = pattern.search(value)
        if found is not None:
            raise ValueError(
                f"holds a control character (U+{ord(found.group()):04X}, at position "
                f"{found.start() + 1}), which {what}: remove it and send the text again"
            )
        return value

    return AfterValidator(check)


#: One line of text typed by a person (a name, an e-mail): no control character at all.
Line = Annotated[str, _refuse(_CONTROL_IN_LINE, "a one-line field cannot hold")]
#: Free text (notes, goals): tabs and line breaks, but no other control character.
Text = Annotated[str, _refuse(_CONTROL_IN_TEXT, "text cannot hold (tabs and line breaks are fine)")]
_LINE = TypeAdapter(Line)

# --- dates -----------------------------------------------------------------------------------

#: The dates a plan, a phase, a test day or a measure may have: every real one, and none at the
#: calendar's ends (9999-12-31 overflowed the day after it in the charts).
MIN_DATE, MAX_DATE = dt.date(1900, 1, 1), dt.date(2100, 12, 31)


def _in_range(value: dt.date) -> dt.date:
    if not MIN_DATE <= value <= MAX_DATE:
        raise ValueError(
            f"{value.isoformat()} is outside the dates this app keeps "
            f"({MIN_DATE.isoformat()} to {MAX_DATE.isoformat()}): check the year"
        )
    return value


def _not_ahead(value: dt.date) -> dt.date:
    # One day of slack: a coach east of the server may already be on tomorrow's date.
    today = dt.date.today()
    if value > today + dt.timedelta(days=domain.TEST_DATE_AHEAD_DAYS):
        raise ValueError(
            f"{value.isoformat()} is in the future (today is {today.isoformat()}): "
            "give the day the test was done"
        )
    return value


#: A calendar date of a plan, a phase or a measure (1900-01-01 to 2100-12-31).
InputDate = Annotated[dt.date, AfterValidator(_in_range)]
#: The day a test was done: an :data:`InputDate` at most a day after today.
TestDate = Annotated[dt.date, AfterValidator(_in_range), AfterValidator(_not_ahead)]


def check_line(value: str) -> str:
    """``value`` as a :data:`Line` (for form fields read without a schema); ValueError if not."""
    from pydantic import ValidationError

    try:
        return _LINE.validate_python(value)
    except ValidationError as exc:
        raise ValueError(str(exc.errors()[0]["msg"]).removeprefix("Value error, ")) from None


def _rep_flags() -> dict[str, str]:
    from engine.signal import REP_FLAGS

    return REP_FLAGS


class Out(BaseModel):
    model_config = ConfigDict(from_attributes=True)


class ErrorBody(BaseModel):
    code: str = Field(description="machine-readable kind of error, e.g. not_found, invalid")
    message: str = Field(description="what went wrong and what to do, for a person")
    field: str | None = Field(default=None, description="the input at fault, if one")
    fields: list[dict[str, str]] | None = Field(
        default=None, description="every invalid input with its message (validation errors)"
    )


class ErrorResponse(BaseModel):
    """The one error shape of the API."""

    error: ErrorBody


class Page(BaseModel, Generic[T]):
    items: list[T]
    total: int
    limit: int
    offset: int


# --- auth ------------------------------------------------------------------------------------


class LoginIn(BaseModel):
    email: Line = Field(min_length=3, max_length=254)
    password: str = Field(min_length=1, max_length=1024)


class CoachOut(Out):
    id: int
    email: str
    name: str
    role: str
    team_id: int


class LoginOut(BaseModel):
    coach: CoachOut
    csrf_token: str = Field(description="send as X-CSRF-Token on every cookie-authenticated write")


class MeOut(BaseModel):
    team_id: int
    team_name: str
    coach: CoachOut | None
    via: Literal["session", "token"]


class TokenIn(BaseModel):
    name: Line = Field(min_length=1, max_length=120)


class TokenOut(Out):
    id: int
    name: str
    prefix: str
    created_at: dt.datetime
    revoked_at: dt.datetime | None


class TokenCreated(TokenOut):
    token: str = Field(description="the token itself: shown this once, store it now")


# --- athletes --------------------------------------------------------------------------------


def _within(bound: domain.Bound, **extra: Any) -> Any:
    """A field bounded by one of the model's domain bounds (engine.domain)."""
    description = f"{bound.what}, {bound.describe()}"
    return Field(ge=bound.low, le=bound.high, description=description, **extra)


class AnthropometricsIn(BaseModel):
    measured_on: InputDate = Field(default_factory=dt.date.today)
    body_mass_kg: float = _within(domain.BODY_MASS_KG)
    limb_length_m: float = _within(domain.LIMB_LENGTH_RANGE_M, default=domain.LIMB_LENGTH_M)
    moment_arm_ratio: float = _within(
        domain.MOMENT_ARM_RATIO_RANGE, default=domain.MOMENT_ARM_RATIO
    )


class AnthropometricsOut(Out):
    id: int
    measured_on: dt.date
    body_mass_kg: float
    limb_length_m: float
    moment_arm_ratio: float


class AthleteCreate(BaseModel):
    name: Line = Field(min_length=1, max_length=200)
    sex: Sex | None = None
    birth_year: int | None = Field(default=None, ge=1900, le=2100)
    notes: Text = Field(default="", max_length=10_000)
    plan_id: DbId | None = None
    anthropometrics: AnthropometricsIn


class AthleteUpdate(BaseModel):
    name: Line | None = Field(default=None, min_length=1, max_length=200)
    sex: Sex | None = None
    birth_year: int | None = Field(default=None, ge=1900, le=2100)
    notes: Text | None = Field(default=None, max_length=10_000)
    plan_id: DbId | None = None


class AthleteOut(Out):
    id: int
    name: str
    sex: Sex | None
    birth_year: int | None
    notes: str
    plan_id: int | None
    created_at: dt.datetime
    anthropometrics: list[AnthropometricsOut]


# --- machines --------------------------------------------------------------------------------


class MachineCreate(BaseModel):
    name: Line = Field(min_length=1, max_length=200)
    ramp_angle_deg: float = _within(domain.RAMP_ANGLE_RANGE_DEG, default=domain.RAMP_ANGLE_DEG)
    chair_mass_kg: float = _within(domain.CHAIR_MASS_KG, default=0.0)
    friction_n: float = Field(
        default=0.0,
        ge=domain.FRICTION_N.low,
        le=domain.FRICTION_N.high,
        description="measured friction of the sled or stack [N], a constant force against the "
        "motion (pull the unloaded stack up slowly with a spring scale: the reading above its "
        "weight); 0 when not measured",
    )
    notes: Text = Field(default="", max_length=10_000)


class MachineUpdate(BaseModel):
    name: Line | None = Field(default=None, min_length=1, max_length=200)
    ramp_angle_deg: float | None = _within(domain.RAMP_ANGLE_RANGE_DEG, default=None)
    chair_mass_kg: float | None = _within(domain.CHAIR_MASS_KG, default=None)
    friction_n: float | None = _within(domain.FRICTION_N, default=None)
    notes: Text | None = Field(default=None, max_length=10_000)


class MachineOut(Out):
    id: int
    name: str
    ramp_angle_deg: float
    chair_mass_kg: float
    friction_n: float
    notes: str


# --- plans -----------------------------------------------------------------------------------


class _DateRange(BaseModel):
    start_date: InputDate
    end_date: InputDate

    @model_validator(mode="after")
    def _ordered(self) -> _DateRange:
        if self.end_date < self.start_date:
            raise ValueError("end_date is before start_date")
        return self


class PhaseIn(_DateRange):
    name: Line = Field(min_length=1, max_length=200)
    goal: Text = Field(default="", max_length=10_000)


class PhaseOut(Out):
    id: int
    name: str
    start_date: dt.date
    end_date: dt.date
    goal: str


class PlanCreate(_DateRange):
    name: Line = Field(min_length=1, max_length=200)
    goal: Text = Field(default="", max_length=10_000)
    notes: Text = Field(default="", max_length=10_000)
    phases: list[PhaseIn] = Field(default_factory=list, max_length=100)


class PlanUpdate(BaseModel):
    name: Line | None = Field(default=None, min_length=1, max_length=200)
    start_date: InputDate | None = None
    end_date: InputDate | None = None
    goal: Text | None = Field(default=None, max_length=10_000)
    notes: Text | None = Field(default=None, max_length=10_000)
    phases: list[PhaseIn] | None = Field(
        default=None, max_length=100, description="replaces every phase when given"
    )


class PlanOut(Out):
    id: int
    name: str
    start_date: dt.date
    end_date: dt.date
    goal: str
    notes: str
    phases: list[PhaseOut]


# --- sessions, recordings, reps --------------------------------------------------------------


class SessionCreate(BaseModel):
    athlete_id: DbId
    machine_id: DbId
    test_date: TestDate = Field(default_factory=dt.date.today)
    start_knee_angle_deg: float = _within(
        domain.KNEE_ANGLE_RANGE_DEG, default=domain.KNEE_ANGLE_DEG
    )
    notes: Text = Field(default="", max_length=10_000)


class SessionUpdate(BaseModel):
    machine_id: DbId | None = None
    test_date: TestDate | None = None
    start_knee_angle_deg: float | None = _within(domain.KNEE_ANGLE_RANGE_DEG, default=None)
    notes: Text | None = Field(default=None, max_length=10_000)


class SessionOut(Out):
    id: int
    athlete_id: int
    machine_id: int
    test_date: dt.date
    start_knee_angle_deg: float
    notes: str
    rep_count: int
    fit_status: JobStatus | None
    stale: bool = Field(
        validation_alias=AliasChoices("stale", "fit_stale"),
        description="the estimate shown is of inputs changed since (reps, recordings, body "
        "measures of the date, machine, knee angle, date): a re-fit is queued, running or "
        "failed; read fit_r and fit_m_star_kg as the old ones until it is false",
    )
    fit_r: float | None
    fit_m_star_kg: float | None
    e1rm_kg: float | None


class RepOut(Out):
    id: int
    index: int
    start_s: float
    end_s: float
    peak_velocity_m_s: float
    time_to_peak_s: float
    mean_velocity_m_s: float
    mean_propulsive_velocity_m_s: float
    duration_s: float
    displacement_m: float
    excluded: bool = Field(description="left out of the fit (by default, or by the coach)")
    start_kind: StartKind = Field(
        description='"rest" (the stack still before it) or "touch_and_go" (turned straight from '
        "the lowering); the model starts from rest, so only reps from rest are fitted"
    )
    flags: list[str] = Field(
        description="quality findings; a flagged rep is left out of the fit unless included: "
        + "; ".join(f'"{key}": {text}' for key, text in _rep_flags().items())
    )
    confidence: float = Field(ge=0, le=1, description="how far its figures can be trusted, 0-1")
    fittable: bool = Field(
        description="whether it may be fitted at all (false: touch-and-go or partial)"
    )
    start_knee_angle_deg: float | None = Field(
        default=None,
        description="this rep's start knee angle [deg] as the session's latest fit read it off "
        "the rep's travel (the angle scatters from rep to rep; the session's angle is the "
        "protocol's); null until a fit used the rep",
    )
    start_knee_angle_sd_deg: float | None = Field(
        default=None,
        description="standard uncertainty of that angle [deg]; null where the fit kept the "
        "session's angle because the travel could not be read",
    )


class RepUpdate(BaseModel):
    excluded: bool
    refit: bool = Field(default=True, description="re-fit the session after the change")


class RecordingOut(Out):
    id: int
    session_id: int
    original_filename: str
    sha256: str
    size_bytes: int
    format: str
    sample_rate_hz: float | None
    load_kg: float
    units: AccelerationUnit | None = Field(
        description="acceleration unit stated at upload; null: read from the file"
    )
    message: str
    created_at: dt.datetime
    reps: list[RepOut]


class UploadOut(BaseModel):
    recording: RecordingOut
    fit_job_id: int | None = Field(
        description="the fit enqueued for the session; null while no rep of it can be fitted"
    )


# --- fits ------------------------------------------------------------------------------------


class FitJobOut(Out):
    id: int
    status: JobStatus
    attempts: int
    enqueued_at: dt.datetime
    started_at: dt.datetime | None
    finished_at: dt.datetime | None
    error: str | None


class Interval(BaseModel):
    value: float | None
    low: float | None
    high: float | None


class SensitivityConstantOut(BaseModel):
    name: str = Field(description="the constant (engine.params.SENSITIVITY_RANGES)")
    label: str
    unit: str
    values: list[float] = Field(description="the two ends of its plausible range")
    r: list[float | None] = Field(description="R the fit gives with the constant at each end")
    m_star_kg: list[float | None] = Field(description="M* [kg] at each end")


class SensitivityOut(BaseModel):
    """Systematic error beside the statistical 95 % interval (issue 12, finding 4)."""

    r: list[float] = Field(description="R's band [low, high]: shifts added in quadrature")
    m_star_kg: list[float] = Field(description="M*'s band [kg]")
    constants: list[SensitivityConstantOut]


class FitResultOut(BaseModel):
    job_id: int
    model_version: str
    r: Interval
    m_star_kg: Interval
    sensitivity: SensitivityOut | None = Field(
        default=None,
        description="how far R and M* move over the plausible ranges of the model's and the "
        "machine's constants (tau1/tau2, r/L, chair mass, friction, start angle): systematic "
        "error, beside the 95 % interval; null for fits made before it existed",
    )
    e1rm_kg: float | None
    created_at: dt.datetime
    quality: str | None = Field(
        default=None,
        description='"good", "poor_fit", "r_undetermined", or "flagged_reps" (the curves fit '
        'but the fit used a rep flagged for its quality: never called "good")',
    )
    message: str | None = Field(default=None, description="the verdict in words, for the coach")
    inputs: dict[str, Any]
    result: DayResultOut | None = Field(
        description="the test day's result (engine.day.DayResult, versioned by its "
        "schema_version); null when the stored result holds none"
    )


class FitOut(BaseModel):
    session_id: int
    status: JobStatus | None = Field(description="None when the session has no fit yet")
    job: FitJobOut | None
    result: FitResultOut | None


# --- progress and overview -------------------------------------------------------------------


class LoadVelocity(BaseModel):
    load_kg: float = Field(description="the load, rounded to 0.5 kg (app.team.read_model)")
    mean_velocity_m_s: float
    reps: int


ChangeKind = Literal["increase", "decrease", "no change"]


class ChangeOut(BaseModel):
    """The verdict on a change between two good fits (app.team.trends.classify)."""

    delta: float = Field(description="later minus earlier, in the quantity's unit")
    noise: float = Field(description="95 % half-width of the difference's measurement noise")
    smallest_worthwhile: float = Field(description="the team's smallest worthwhile change")
    kind: ChangeKind
    sentence: str = Field(description="the verdict in words, as the pages show it")


class VelocityChangeOut(ChangeOut):
    load_kg: float


class ThresholdsOut(BaseModel):
    """The team's smallest worthwhile changes, from the latest good fits only."""

    r: float
    m_star_kg: float
    velocity_m_s: float
    fits_used: int = Field(description="athletes whose latest good fit set the thresholds")
    fits_left_out: int = Field(description="athletes whose latest fit is not good, left out")


_QUALITY = (
    'the fit\'s verdict: "good", "poor_fit", "r_undetermined", "flagged_reps"; '
    "null when no fit is stored. Only good fits enter trends and leaderboards"
)


def _quality() -> Any:
    return Field(default=None, description=_QUALITY)


class ProgressPoint(BaseModel):
    session_id: int
    test_date: dt.date
    fit_status: JobStatus | None
    stale: bool = Field(
        validation_alias=AliasChoices("stale", "fit_stale"),
        description="the estimate is of inputs changed since: a re-fit is queued, running or "
        "failed, and replaces it when it lands",
    )
    quality: str | None = _quality()
    quality_message: str | None = Field(description="the verdict in words")
    r: Interval
    m_star_kg: Interval
    e1rm_kg: float | None
    body_mass_kg: float | None
    mean_velocity_by_load: list[LoadVelocity]
    r_change: ChangeOut | None = Field(description="since the previous good fit; null if none")
    m_star_change: ChangeOut | None


class ProgressOut(BaseModel):
    athlete_id: int
    name: str
    plan: PlanOut | None
    points: list[ProgressPoint]
    thresholds: ThresholdsOut
    typical_error_m_s: float | None = Field(
        description="pooled within-day SD of the included reps' mean velocity at one load"
    )
    velocity_changes: list[VelocityChangeOut] = Field(
        description="per load seen on two or more days: the last day against the one before"
    )
    fits_left_out: int = Field(description="fitted days whose fit is not good: not in the trends")


class OverviewAthlete(BaseModel):
    athlete_id: int
    name: str
    tests: int
    last_test_date: dt.date | None
    body_mass_kg: float | None
    stale: bool = Field(
        validation_alias=AliasChoices("stale", "fit_stale"),
        description="the latest estimate is of inputs that changed since (a re-fit is due)",
    )
    quality: str | None = _quality()
    quality_message: str | None
    r: Interval
    m_star_kg: Interval
    m_star_per_kg: float | None
    e1rm_kg: float | None
    previous_test_date: dt.date | None
    previous_quality: str | None
    r_change: float | None = Field(
        description="the latest good fit against the previous good one; null unless both exist"
    )
    m_star_change_kg: float | None = Field(description="as r_change")
    r_verdict: ChangeOut | None = Field(description="the verdict on r_change")
    m_star_verdict: ChangeOut | None = Field(description="the verdict on m_star_change_kg")
    trend_note: str | None = Field(description="why no verdict is given, when none is")
    mean_peak_velocity_m_s: float | None
    mean_time_to_peak_s: float | None


class OverviewOut(BaseModel):
    team_id: int
    team_name: str
    thresholds: ThresholdsOut
    athletes: list[OverviewAthlete]


def load_in_kg(load_kg: float | None, load_lb: float | None) -> float:
    """The load in kg from exactly one of ``load_kg`` and ``load_lb``."""
    from app.core.errors import InvalidError

    if (load_kg is None) == (load_lb is None):
        raise InvalidError("give the load as exactly one of load_kg or load_lb", field="load_kg")
    value = load_kg if load_kg is not None else load_lb * LB_TO_KG  # type: ignore[operator]
    bound = domain.LOAD_KG
    if not bound.low < value < bound.high:
        raise InvalidError(
            f"the load must lie between {bound.low:g} and {bound.high:g} kg, got {value:g} kg",
            field="load_kg",
        )
    return value
