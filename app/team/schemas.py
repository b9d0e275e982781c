"""Response bodies of the team's read model: an athlete's progress and the team overview."""

from __future__ import annotations

import datetime as dt
from typing import Any, Literal

from pydantic import (
    AliasChoices,
    BaseModel,
    Field,
)

from app.plans.schemas import PlanOut
from app.sessions.schemas import Interval, JobStatus

# --- progress and overview -------------------------------------------------------------------


class LoadVelocity(BaseModel):
    load_kg: float = Field(description="the load, rounded to 0.5 kg (app.team.read_model)")
    mean_velocity_m_s: float
    mean_peak_velocity_m_s: float | None = Field(description="the included reps' mean [m/s]")
    mean_time_to_peak_s: float | None = Field(description="the included reps' mean [s]")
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


class PooledDayOut(BaseModel):
    session_id: int
    test_date: dt.date
    own_r: Interval = Field(description="the day's own fit: R and its 95 % interval")
    m_star_kg: Interval = Field(description="M* of the day at the pooled R, 95 % interval")


class PooledFitOut(BaseModel):
    """One R shared by an athlete's test days in a window, M* free per day (engine.pooled)."""

    window_start: dt.date
    window_end: dt.date
    status: JobStatus | None = Field(
        description="the latest pooled run's status; null: none was ever requested"
    )
    stale: bool = Field(
        description="the estimate is of test days changed since: a re-pool is queued, running "
        "or failed, and replaces it when it lands"
    )
    error: str | None = Field(description="why the latest run failed, when it did")
    r: Interval | None = Field(description="the pooled R, 95 % interval; null until one lands")
    days: list[PooledDayOut] = Field(description="the test days it pooled, oldest first")
    consistent: bool | None = Field(description="whether the days agree with one R")
    agreement_p: float | None = Field(description="p-value of the days' agreement test")
    message: str | None


_AT_START = (
    "the 1RM from the fit's start knee angle [kg] with its 95 % interval: the load to train "
    "from (M* is the model's strength at the fully bent knee); null where the stored fit has none"
)


class SeasonPointOut(BaseModel):
    """One fitted test day of the athlete's season (the team home's sparklines)."""

    test_date: dt.date
    r: float
    m_star_kg: float
    one_rm_at_start_kg: float | None
    good: bool = Field(description="the fit is good: only good fits enter the changes")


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
    one_rm_at_start_kg: Interval = Field(description=_AT_START)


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
    pooled: PooledFitOut | None = Field(
        description="the pooled R of the plan's test days; null without a plan or a pooled run"
    )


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
    r: Interval = Field(
        description="R: the pooled R of the plan's test days where one covers the latest test "
        "(r_source 'pooled'), else the latest day's own (r_source 'day')"
    )
    r_source: Literal["pooled", "day"]
    day_r: Interval | None = Field(description="the latest day's own R, whatever r shows")
    m_star_kg: Interval
    m_star_per_kg: float | None
    m_star_per_kg_interval: Interval = Field(
        description="M* per kg of body mass with its 95 % interval (the team map's x)"
    )
    one_rm_at_start_kg: Interval = Field(description=_AT_START)
    e1rm_kg: float | None
    plan_id: int | None
    plan_name: str | None
    phase: str | None = Field(description="the plan's phase the latest test fell in")
    season: list[SeasonPointOut] = Field(
        description="the fitted test days of the plan's window (without a plan: the twelve "
        "weeks up to the last test), oldest first"
    )
    plan_start_test_date: dt.date | None = Field(
        description="the first good fit of the plan's window: the baseline of the changes "
        "since the plan's start"
    )
    r_since_plan_start: ChangeOut | None = Field(
        description="the latest fit, when good, against the plan's first good fit; null "
        "without a plan or either fit"
    )
    m_star_since_plan_start: ChangeOut | None = Field(description="as r_since_plan_start")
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
