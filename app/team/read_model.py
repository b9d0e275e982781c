"""One read model of an athlete's progress and the team overview, verdicts included.

The API (:mod:`app.team.service`) and the pages (:mod:`app.team.pages`) both render
what :func:`athlete_progress` and :func:`team_overview` return, so they cannot disagree. Both
read only precomputed summaries (the sessions' latest-fit columns, the included reps' mean
velocities, each latest fit's stored verdict) as Core rows: team tools poll them.

The rules where the API and the pages used to disagree (issue 13):

- **Body mass of a test day**: the one its fit used (the session's ``body_mass_kg``); for a day
  without one, the measures valid on that day. An athlete without a fitted day shows their
  latest measured body mass.
- **Measures valid on a date**: the latest measured on or before it, else the earliest (the
  rule the fit itself uses, :func:`app.athletes.queries.anthropometrics_on`).
- **Pooled R** (:class:`PooledR`, app.sessions.pooling): the plan window's pooled fit, in the
  progress beside each day's own R, and the overview's ``r`` where it covers the latest test
  (``r_source`` says which); the day's own R stays in ``day_r`` and drives the change verdicts.
- **Velocity per load**: loads rounded to 0.5 kg (220 lb = 99.8 kg and 100 kg are one load),
  the mean of the included reps of that load on that day.

Trust travels with the number: every day and athlete carries its fit's ``quality``. Only good
fits (quality ``"good"``) enter the trends and the team's smallest worthwhile changes (and the
leaderboards, :func:`leaderboards`), each of which says how many fits it left out:

- a day's change is judged against the previous day with a good fit, and only when its own
  fit is good;
- the overview judges the latest fit, when good, against the athlete's previous good fit
  (the same pair as the progress's last change);
- velocity per load is judged over the days with a good fit only (a recording that fits
  poorly, hand gestures say, has no real reps to compare).
"""

from __future__ import annotations

import dataclasses
import datetime as dt
import functools
import statistics
import weakref
from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

from sqlalchemy.orm import Session

from app.accounts import queries as account_queries
from app.athletes import queries as athlete_queries
from app.models import TrainingPlan
from app.plans import queries as plan_queries
from app.sessions import pooling
from app.team import queries, trends
from app.team.trends import Change

GOOD = "good"
#: How a quality code reads beside a number (the stored message says why).
QUALITY_LABELS = {
    GOOD: "good fit",
    "poor_fit": "poor fit",
    "r_undetermined": "R undetermined",
    "flagged_reps": "used flagged reps",
}
# Floors of the smallest worthwhile change when the team is too small to estimate it.
SWC_FLOOR_R = 0.05
SWC_FLOOR_M_STAR_KG = 5.0
SWC_FLOOR_VELOCITY_M_S = 0.03
LOAD_STEP_KG = 0.5


def quality_label(quality: str | None) -> str:
    """The quality code in words ("no verdict stored" for a fit stored without one)."""
    return QUALITY_LABELS.get(quality or "", quality or "no verdict stored")


@dataclass(frozen=True)
class Interval:
    """A value with its 95 % interval; any may be missing."""

    value: float | None
    low: float | None
    high: float | None

    def bounds(self) -> tuple[float, float]:
        """(low, high), the value standing in for a missing end (a fit without an interval)."""
        assert self.value is not None
        return (
            self.low if self.low is not None else self.value,
            self.high if self.high is not None else self.value,
        )


@dataclass(frozen=True)
class Thresholds:
    """The team's smallest worthwhile changes, from the latest good fits only."""

    r: float
    m_star_kg: float
    velocity_m_s: float
    fits_used: int
    fits_left_out: int


@dataclass(frozen=True)
class LoadVelocity:
    """The included reps of one load (rounded to 0.5 kg) on one test day."""

    load_kg: float
    velocities_m_s: tuple[float, ...]
    #: Each rep's peak velocity [m/s] and time to peak [s] (the thesis' figures 14/15).
    peak_velocities_m_s: tuple[float, ...] = ()
    times_to_peak_s: tuple[float, ...] = ()

    @functools.cached_property
    def mean_velocity_m_s(self) -> float:
        return statistics.fmean(self.velocities_m_s)

    @property
    def mean_peak_velocity_m_s(self) -> float | None:
        return statistics.fmean(self.peak_velocities_m_s) if self.peak_velocities_m_s else None

    @property
    def mean_time_to_peak_s(self) -> float | None:
        return statistics.fmean(self.times_to_peak_s) if self.times_to_peak_s else None

    @property
    def reps(self) -> int:
        return len(self.velocities_m_s)


class _Estimate:
    """What a day's fitted estimate says of its trust, for :class:`Day` and
    :class:`AthleteOverview` (both carry ``r``, ``m_star_kg``, ``quality`` and ``fit_status``)."""

    r: Interval
    m_star_kg: Interval
    quality: str | None
    fit_status: str | None

    @property
    def fitted(self) -> bool:
        return self.r.value is not None and self.m_star_kg.value is not None

    @property
    def good(self) -> bool:
        return self.fitted and self.quality == GOOD

    @property
    def fit_stale(self) -> bool:
        """The estimate shown is of inputs that changed since (TestSession.fit_stale)."""
        return self.fitted and self.fit_status != "done"

    @property
    def quality_label(self) -> str:
        return quality_label(self.quality)


@dataclass(frozen=True)
class Day(_Estimate):
    """One test day of an athlete: its latest fit, its verdict, velocity per load, changes."""

    session_id: int
    test_date: dt.date
    fit_status: str | None
    quality: str | None
    quality_message: str | None
    r: Interval
    m_star_kg: Interval
    e1rm_kg: float | None
    body_mass_kg: float | None
    mean_velocity_by_load: tuple[LoadVelocity, ...]
    #: Since the previous day with a good fit; None unless this fit and an earlier one are good.
    r_change: Change | None = None
    m_star_change: Change | None = None
    #: The 1RM from the day's start knee angle (the training number); value None if not stored.
    one_rm_at_start_kg: Interval = Interval(None, None, None)
    #: The included reps' mean peak velocity [m/s] and time to peak [s] (figures 14/15).
    mean_peak_velocity_m_s: float | None = None
    mean_time_to_peak_s: float | None = None


@dataclass(frozen=True)
class PooledDay:
    """One test day of a pooled fit: its own R beside the pool's, its M* at the pooled R."""

    session_id: int
    test_date: dt.date
    own_r: Interval
    m_star_kg: Interval


@dataclass(frozen=True)
class PooledR:
    """The pooled R of an athlete's test days in a window (app.sessions.pooling): one R shared
    by the days, M* free per day; narrower than any day's own interval."""

    window_start: dt.date
    window_end: dt.date
    #: The latest run's status; the estimate is of its latest finished run.
    status: str | None
    #: An estimate is shown and a re-pool of changed days has not landed.
    stale: bool
    error: str | None
    r: Interval | None
    days: tuple[PooledDay, ...]
    consistent: bool | None
    agreement_p: float | None
    message: str | None


def pooled_r(state: pooling.PooledState) -> PooledR:
    """What API and pages show of a window's pooled fit (computed once, here)."""
    result, run = state.result, state.run
    days: tuple[PooledDay, ...] = ()
    if result is not None and run is not None and run.inputs is not None:
        days = tuple(
            PooledDay(
                session_id=record["session_id"],
                test_date=dt.date.fromisoformat(record["test_date"]),
                own_r=_interval(day.own_fast_fraction),
                m_star_kg=_interval(day.one_rm_kg),
            )
            for record, day in zip(run.inputs["days"], result.days, strict=True)
        )
    return PooledR(
        window_start=state.window[0],
        window_end=state.window[1],
        status=state.status,
        stale=state.stale,
        error=state.error,
        r=_interval(result.fast_fraction) if result is not None else None,
        days=days,
        consistent=result.consistent if result is not None else None,
        agreement_p=result.agreement_p if result is not None else None,
        message=result.message if result is not None else None,
    )


def _at_start(stored: Sequence[Any]) -> Interval:
    """The stored 1RM at the start angle (estimate, low, high) as an Interval (all None when
    the stored fit has none)."""
    value, low, high = [*stored, None, None, None][:3]
    return Interval(value, low, high) if value is not None else Interval(None, None, None)


def _interval(estimate: Any) -> Interval:
    """An engine IntervalEstimate as an Interval (nan bounds missing)."""
    low, high = estimate.ci95
    return Interval(estimate.estimate, low if low == low else None, high if high == high else None)


@dataclass(frozen=True)
class VelocityChange(Change):
    """Mean velocity at one load: the last good-fit day against the one before."""

    load_kg: float


@dataclass(frozen=True)
class Progress:
    """An athlete's test days, oldest first, with the verdicts on their changes."""

    athlete_id: int
    name: str
    plan: TrainingPlan | None
    points: tuple[Day, ...]
    thresholds: Thresholds
    typical_error_m_s: float | None
    velocity_changes: tuple[VelocityChange, ...]
    #: Fitted days whose fit is not good: in the table, not in the trends.
    fits_left_out: int
    #: The pooled R over the athlete's plan window; None without a plan or a pooled run.
    pooled: PooledR | None = None


class SeasonPoint(NamedTuple):
    """One fitted test day of an athlete's season (the team home's sparklines): a named tuple,
    as a team's seasons are thousands of days built per request (a third of a frozen
    dataclass's cost)."""

    test_date: dt.date
    r: float
    m_star_kg: float
    one_rm_at_start_kg: float | None
    good: bool


@dataclass(frozen=True)
class Season:
    """An athlete's season and its first good fit (the baseline of the changes since the
    plan's start: a season row, None without a good fit)."""

    points: tuple[SeasonPoint, ...]
    first_good: Any | None


NO_SEASON = Season((), None)


@dataclass(frozen=True)
class AthleteOverview(_Estimate):
    """An athlete with their latest fitted test and the verdict on the change since the one
    before (the fields the API lists, plus the latest fit's setup for the team map)."""

    athlete_id: int
    name: str
    tests: int
    last_test_date: dt.date | None
    body_mass_kg: float | None
    session_id: int | None
    fit_status: str | None
    quality: str | None
    quality_message: str | None
    r: Interval
    m_star_kg: Interval
    e1rm_kg: float | None
    previous_test_date: dt.date | None
    previous_quality: str | None
    r_verdict: Change | None
    m_star_verdict: Change | None
    trend_note: str | None
    mean_peak_velocity_m_s: float | None
    mean_time_to_peak_s: float | None
    machine_id: int | None
    start_knee_angle_deg: float | None
    #: The latest day's own R, whatever ``r`` shows.
    day_r: Interval | None = None
    #: Where ``r`` comes from: "pooled" (the plan window's pooled fit) or "day".
    r_source: str = "day"
    pooled: PooledR | None = None
    #: The 1RM from the latest fit's start knee angle, the training number (value None when the
    #: stored fit has none); M* is the model's strength at the fully bent knee.
    one_rm_at_start_kg: Interval = Interval(None, None, None)
    plan_id: int | None = None
    plan_name: str | None = None
    #: The plan's phase the latest test fell in.
    phase: str | None = None
    #: The fitted test days of the plan's window (without a plan: the twelve weeks to the
    #: last test).
    season: tuple[SeasonPoint, ...] = ()
    #: The first good fit of the plan's window, the baseline of the changes since the start.
    plan_start_test_date: dt.date | None = None
    r_since_plan_start: Change | None = None
    m_star_since_plan_start: Change | None = None

    @property
    def m_star_per_kg_interval(self) -> Interval:
        """M* per kg of body mass with its 95 % interval [kg/kg] (value None without either)."""
        m, bm = self.m_star_kg, self.body_mass_kg
        if m.value is None or not bm:
            return Interval(None, None, None)
        low, high = m.bounds()
        return Interval(m.value / bm, low / bm, high / bm)

    @property
    def m_star_per_kg(self) -> float | None:
        m, bm = self.m_star_kg.value, self.body_mass_kg
        return m / bm if m and bm else None

    @property
    def r_change(self) -> float | None:
        return self.r_verdict.delta if self.r_verdict else None

    @property
    def m_star_change_kg(self) -> float | None:
        return self.m_star_verdict.delta if self.m_star_verdict else None


@dataclass(frozen=True)
class Overview:
    team_id: int
    team_name: str
    thresholds: Thresholds
    athletes: tuple[AthleteOverview, ...]


# --- body mass ------------------------------------------------------------------------------


def measures_on(masses: Sequence[tuple[dt.date, float]], day: dt.date) -> float | None:
    """Body mass valid on ``day`` from (measured on, body mass) oldest first: the latest on or
    before it, else the earliest."""
    before = [mass for measured_on, mass in masses if measured_on <= day]
    if before:
        return before[-1]
    return masses[0][1] if masses else None


def _masses_by_athlete(
    db: Session, team_id: int, athlete_id: int | None = None
) -> dict[int, list[tuple[dt.date, float]]]:
    out: dict[int, list[tuple[dt.date, float]]] = defaultdict(list)
    for row in queries.body_masses(db, team_id, athlete_id):
        out[row.athlete_id].append((row.measured_on, row.body_mass_kg))
    return out


# --- each fit's stored verdict ----------------------------------------------------------

#: (quality, message) of each session's latest fit, per database engine, by (session id, the
#: time that fit landed). A fit's verdict never changes, and each new fit of a session lands at
#: a new time, so a session's verdict is read from its stored JSON (which the database parses
#: whole, curves and all: ~20 ms for a team's 400) once per fit and process.
_VERDICTS: weakref.WeakKeyDictionary[Any, dict[tuple[int, Any], tuple[Any, Any]]] = (
    weakref.WeakKeyDictionary()
)
_VERDICTS_KEPT = 200_000


def fit_verdicts(db: Session, fits: Iterable[tuple[Any, Any]]) -> dict[int, tuple[Any, Any]]:
    """(quality, message) of each (session id, fitted at)'s latest stored fit; sessions
    without one are left out (a fit without its landing time is read every time)."""
    keys = [(session_id, at) for session_id, at in fits if session_id is not None]
    cache = _VERDICTS.setdefault(db.get_bind(), {})
    missing = [key for key in keys if key not in cache]
    read = queries.latest_verdicts(db, [session_id for session_id, _at in missing])
    if len(cache) > _VERDICTS_KEPT:
        cache.clear()
    cache.update({key: read[key[0]] for key in missing if key[1] is not None and key[0] in read})
    return read | {key[0]: cache[key] for key in keys if key in cache}


# --- the verdicts ---------------------------------------------------------------------------


def change_between(
    what: str, before: Interval, after: Interval, swc: float, *, digits: int, unit: str = ""
) -> Change:
    """The verdict on ``after - before`` of two fits, noise from their 95 % intervals."""
    assert before.value is not None and after.value is not None
    return trends.classify(
        what,
        before.value,
        after.value,
        noise=trends.noise_of_difference_from_intervals(before.bounds(), after.bounds()),
        smallest_worthwhile=swc,
        digits=digits,
        unit=unit,
        noise_source="from the two fits' 95 % intervals",
    )


def _r_change(before: Interval, after: Interval, t: Thresholds) -> Change:
    return change_between("R", before, after, t.r, digits=2)


def _m_star_change(before: Interval, after: Interval, t: Thresholds) -> Change:
    return change_between("M*", before, after, t.m_star_kg, digits=1, unit="kg")


def _thresholds(rows: Iterable[Any], verdicts: dict[int, tuple[Any, Any]]) -> Thresholds:
    """SWCs of the team's latest fits that are good; the others are counted, not used."""
    good, left_out = [], 0
    for row in rows:
        if row.session_id is None or row.r is None or row.m_star_kg is None:
            continue
        if verdicts.get(row.session_id, (None, None))[0] == GOOD:
            good.append(row)
        else:
            left_out += 1
    velocities = [r.mean_peak_velocity_m_s for r in good if r.mean_peak_velocity_m_s is not None]
    return Thresholds(
        r=trends.smallest_worthwhile_change([r.r for r in good], SWC_FLOOR_R),
        m_star_kg=trends.smallest_worthwhile_change(
            [r.m_star_kg for r in good], SWC_FLOOR_M_STAR_KG
        ),
        velocity_m_s=trends.smallest_worthwhile_change(velocities, SWC_FLOOR_VELOCITY_M_S),
        fits_used=len(good),
        fits_left_out=left_out,
    )


def _team_rows(db: Session, team_id: int) -> tuple[list[Any], dict[int, tuple[Any, Any]]]:
    rows = queries.overview_rows(db, team_id)
    fits = [(row.session_id, row.fitted_at) for row in rows]
    fits += [(row.previous_session_id, row.previous_fitted_at) for row in rows]
    return rows, fit_verdicts(db, fits)


# --- an athlete's progress ------------------------------------------------------------------


def _load_days(rows: Iterable[Any]) -> dict[int, tuple[LoadVelocity, ...]]:
    """Included reps per session and load rounded to 0.5 kg."""
    groups: dict[int, dict[float, list[tuple[float, float, float]]]] = defaultdict(
        lambda: defaultdict(list)
    )
    for session_id, load, velocity, peak, time_to_peak in rows:
        load_kg = round(load / LOAD_STEP_KG) * LOAD_STEP_KG
        groups[session_id][load_kg].append((velocity, peak, time_to_peak))
    return {
        session_id: tuple(
            LoadVelocity(load, *(tuple(column) for column in zip(*reps, strict=True)))
            for load, reps in sorted(by_load.items())
        )
        for session_id, by_load in groups.items()
    }


def _changes_since(
    before: Day | None, r: Interval, m: Interval, t: Thresholds
) -> tuple[Change | None, Change | None]:
    if before is None:
        return None, None
    return _r_change(before.r, r, t), _m_star_change(before.m_star_kg, m, t)


def velocity_changes(
    days: Sequence[Day], swc: float
) -> tuple[float | None, tuple[VelocityChange, ...]]:
    """(typical error, per load seen on two or more good-fit days: last against previous)."""
    good = [d for d in days if d.good]
    te = trends.typical_error([lv.velocities_m_s for d in good for lv in d.mean_velocity_by_load])
    by_load: dict[float, list[LoadVelocity]] = defaultdict(list)
    for d in good:
        for lv in d.mean_velocity_by_load:
            by_load[lv.load_kg].append(lv)
    out = []
    for load, series in sorted(by_load.items()):
        if len(series) < 2 or te is None:
            continue
        before, after = series[-2], series[-1]
        change = trends.classify(
            f"Mean velocity at {load:g} kg",
            before.mean_velocity_m_s,
            after.mean_velocity_m_s,
            noise=trends.noise_of_difference_of_means(te, before.reps, after.reps),
            smallest_worthwhile=swc,
            digits=3,
            unit="m/s",
            noise_source=f"typical error {te:.3f} m/s from repeated reps",
        )
        out.append(VelocityChange(**dataclasses.asdict(change), load_kg=load))
    return te, tuple(out)


def athlete_progress(db: Session, team_id: int, athlete_id: int) -> Progress:
    """R, M* (with intervals and quality), e1RM and velocity per load per test day, and the
    verdicts on their changes (raises NotFoundError for another team's athlete)."""
    athlete = athlete_queries.athlete_header(db, team_id, athlete_id)
    rows = queries.progress_rows(db, athlete.id)
    team, team_verdicts = _team_rows(db, team_id)
    thresholds = _thresholds(team, team_verdicts)
    verdicts = fit_verdicts(db, [(row.id, row.fitted_at) for row in rows])
    loads = _load_days(queries.included_velocities(db, athlete.id))
    masses = _masses_by_athlete(db, team_id, athlete.id).get(athlete.id, [])
    days: list[Day] = []
    before: Day | None = None  # the latest good day so far
    for row in rows:
        quality, message, *at_start = verdicts.get(row.id, (None, None))
        r = Interval(row.fit_r, row.fit_r_low, row.fit_r_high)
        m = Interval(row.fit_m_star_kg, row.fit_m_star_low_kg, row.fit_m_star_high_kg)
        good = r.value is not None and m.value is not None and quality == GOOD
        # each good day against the previous good one
        r_change, m_change = _changes_since(before, r, m, thresholds) if good else (None, None)
        day = Day(
            session_id=row.id,
            test_date=row.test_date,
            fit_status=row.fit_status,
            quality=quality,
            quality_message=message,
            r=r,
            m_star_kg=m,
            e1rm_kg=row.e1rm_kg,
            body_mass_kg=row.body_mass_kg or measures_on(masses, row.test_date),
            mean_velocity_by_load=loads.get(row.id, ()),
            r_change=r_change,
            m_star_change=m_change,
            one_rm_at_start_kg=_at_start(at_start),
            mean_peak_velocity_m_s=row.mean_peak_velocity_m_s,
            mean_time_to_peak_s=row.mean_time_to_peak_s,
        )
        days.append(day)
        before = day if day.good else before
    te, by_load = velocity_changes(days, thresholds.velocity_m_s)
    plan = plan_queries.plan(db, team_id, athlete.plan_id) if athlete.plan_id else None
    pooled = pooling.plan_states(db, team_id, athlete.id).get(athlete.id)
    return Progress(
        athlete_id=athlete.id,
        name=athlete.name,
        plan=plan,
        points=tuple(days),
        thresholds=thresholds,
        typical_error_m_s=te,
        velocity_changes=by_load,
        fits_left_out=sum(1 for d in days if d.fitted and not d.good),
        pooled=pooled_r(pooled) if pooled is not None else None,
    )


def athlete_pooled(
    db: Session, team_id: int, athlete_id: int, window: pooling.Window | None = None
) -> PooledR:
    """The pooled R over ``window`` (the athlete's plan by default); raises NotFoundError for
    another team's athlete, or when there is no window (no plan and none given)."""
    from app.core.errors import NotFoundError

    athlete = athlete_queries.athlete_header(db, team_id, athlete_id)
    if window is None:
        plan = plan_queries.plan(db, team_id, athlete.plan_id) if athlete.plan_id else None
        if plan is None:
            raise NotFoundError("the athlete has no training plan: give a start and an end")
        window = (plan.start_date, plan.end_date)
    return pooled_r(pooling.state(db, athlete.id, window))


# --- the team -------------------------------------------------------------------------------


def _earlier_good_fit(db: Session, row: Any) -> tuple[Interval, Interval] | None:
    """(R, M*) of the athlete's latest good fit before their latest one, when the previous fit
    is not good (rare: the athlete's other days are read only then)."""
    days = queries.progress_rows(db, row.athlete_id)
    before = [d for d in days if (d.test_date, d.id) < (row.last_test_date, row.session_id)]
    fitted = [d for d in before if d.fit_r is not None and d.fit_m_star_kg is not None]
    verdicts = fit_verdicts(db, [(d.id, d.fitted_at) for d in fitted])
    for d in reversed(fitted):
        if verdicts.get(d.id, (None, None))[0] == GOOD:
            return (
                Interval(d.fit_r, d.fit_r_low, d.fit_r_high),
                Interval(d.fit_m_star_kg, d.fit_m_star_low_kg, d.fit_m_star_high_kg),
            )
    return None


def _trend(
    db: Session, row: Any, quality: Any, previous_quality: Any, t: Thresholds
) -> tuple[Change | None, Change | None, str | None]:
    """(R verdict, M* verdict, why none) of the latest fit against the previous good one."""
    if row.r is None or row.m_star_kg is None or row.previous_r is None:
        return None, None, "needs two fitted tests"
    if quality != GOOD:
        return None, None, f"not judged: the latest fit is not good ({quality_label(quality)})"
    if previous_quality == GOOD:
        before = (
            Interval(row.previous_r, row.previous_r_low, row.previous_r_high),
            Interval(
                row.previous_m_star_kg, row.previous_m_star_low_kg, row.previous_m_star_high_kg
            ),
        )
    elif (earlier := _earlier_good_fit(db, row)) is not None:
        before = earlier
    else:
        return None, None, "not judged: no earlier fit is good"
    return (
        _r_change(before[0], Interval(row.r, row.r_low, row.r_high), t),
        _m_star_change(
            before[1], Interval(row.m_star_kg, row.m_star_low_kg, row.m_star_high_kg), t
        ),
        None,
    )


#: The season of an athlete without a plan: the twelve weeks up to their last test (a plan's
#: usual length; a year of weekly tests made the overview 3x slower to answer).
SEASON_WITHOUT_PLAN = dt.timedelta(weeks=12)


def _season_window(plan: TrainingPlan | None, last_test: dt.date | None) -> tuple[dt.date, dt.date]:
    if plan is not None:
        return plan.start_date, plan.end_date
    end = last_test or dt.date.today()
    return end - SEASON_WITHOUT_PLAN, end


def _phase_on(plan: TrainingPlan | None, day: dt.date | None) -> str | None:
    if plan is None or day is None:
        return None
    return next((p.name for p in plan.phases if p.start_date <= day <= p.end_date), None)


def _seasons(
    db: Session, team_id: int, rows: Sequence[Any], plans: dict[int, TrainingPlan]
) -> dict[int, Season]:
    """Each athlete's fitted days in their season window, oldest first, with their stored
    verdicts, and the first good one: one pass over the season rows, as plain tuples."""
    windows = {
        row.athlete_id: _season_window(plans.get(row.plan_id), row.last_test_date) for row in rows
    }
    if not windows:
        return {}
    days = queries.fitted_days(db, team_id, min(start for start, _end in windows.values()))
    # by position (queries.fitted_days' column order): a Row's attributes cost several times more
    verdicts = fit_verdicts(db, [(d[1], d[3]) for d in days])
    points: dict[int, list[SeasonPoint]] = defaultdict(list)
    first_good: dict[int, Any] = {}
    outside = (dt.date.max, dt.date.min)
    for day in days:
        athlete_id, session_id, test_date, _at, r, _r_low, _r_high, m_star = day[:8]
        start, end = windows.get(athlete_id, outside)
        if not start <= test_date <= end:
            continue
        quality, _message, *at_start = verdicts.get(session_id, (None, None))
        good = quality == GOOD
        points[athlete_id].append(
            SeasonPoint(test_date, r, m_star, at_start[0] if at_start else None, good)
        )
        if good and athlete_id not in first_good:
            first_good[athlete_id] = day
    return {a: Season(tuple(p), first_good.get(a)) for a, p in points.items()}


def _since_plan_start(
    season: Season, row: Any, quality: Any, t: Thresholds
) -> tuple[dt.date | None, Change | None, Change | None]:
    """(baseline date, R verdict, M* verdict) of the latest fit, when good, against the first
    good fit of the plan's window; Nones without a plan, a good latest fit or an earlier one."""
    if row.plan_id is None or quality != GOOD or row.r is None or row.m_star_kg is None:
        return None, None, None
    first = season.first_good
    if first is None or (first.test_date, first.session_id) >= (
        row.last_test_date,
        row.session_id,
    ):
        return None, None, None
    before_r = Interval(first.r, first.r_low, first.r_high)
    before_m = Interval(first.m_star_kg, first.m_star_low_kg, first.m_star_high_kg)
    return (
        first.test_date,
        _r_change(before_r, Interval(row.r, row.r_low, row.r_high), t),
        _m_star_change(before_m, Interval(row.m_star_kg, row.m_star_low_kg, row.m_star_high_kg), t),
    )


def team_overview(db: Session, team_id: int) -> Overview:
    """Every athlete with their latest fitted test, its quality and the verdict on the change
    since the one before and since the plan's start, their plan, phase and season."""
    team_name = account_queries.team_name(db, team_id)
    rows, verdicts = _team_rows(db, team_id)
    thresholds = _thresholds(rows, verdicts)
    masses = _masses_by_athlete(db, team_id)
    pools = {a: pooled_r(state) for a, state in pooling.plan_states(db, team_id).items()}
    plans = {p.id: p for p in plan_queries.all_plans(db, team_id)}
    seasons = _seasons(db, team_id, rows, plans)
    athletes = []
    for row in rows:
        quality, message, *at_start = verdicts.get(row.session_id, (None, None))
        previous_quality = verdicts.get(row.previous_session_id, (None, None))[0]
        r_verdict, m_verdict, note = _trend(db, row, quality, previous_quality, thresholds)
        season = seasons.get(row.athlete_id, NO_SEASON)
        since = _since_plan_start(season, row, quality, thresholds)
        measured = masses.get(row.athlete_id, [])
        if row.last_test_date is not None:
            body_mass = row.body_mass_kg or measures_on(measured, row.last_test_date)
        else:
            body_mass = measured[-1][1] if measured else None
        day_r = Interval(row.r, row.r_low, row.r_high)
        pool = pools.get(row.athlete_id)
        # the pooled R of the plan where it exists and covers the latest test day
        pooled = (
            pool
            if pool is not None
            and pool.r is not None
            and row.session_id in {d.session_id for d in pool.days}
            else None
        )
        athletes.append(
            AthleteOverview(
                athlete_id=row.athlete_id,
                name=row.name,
                tests=row.test_count,
                last_test_date=row.last_test_date,
                body_mass_kg=body_mass,
                session_id=row.session_id,
                fit_status=row.fit_status,
                quality=quality if row.session_id else None,
                quality_message=message if row.session_id else None,
                r=pooled.r if pooled is not None and pooled.r is not None else day_r,
                m_star_kg=Interval(row.m_star_kg, row.m_star_low_kg, row.m_star_high_kg),
                e1rm_kg=row.e1rm_kg,
                previous_test_date=row.previous_test_date,
                previous_quality=previous_quality if row.previous_session_id else None,
                r_verdict=r_verdict,
                m_star_verdict=m_verdict,
                trend_note=note,
                mean_peak_velocity_m_s=row.mean_peak_velocity_m_s,
                mean_time_to_peak_s=row.mean_time_to_peak_s,
                machine_id=row.machine_id,
                start_knee_angle_deg=row.start_knee_angle_deg,
                day_r=day_r,
                r_source="pooled" if pooled is not None else "day",
                pooled=pool,
                one_rm_at_start_kg=_at_start(at_start),
                plan_id=row.plan_id,
                plan_name=plan.name if (plan := plans.get(row.plan_id)) else None,
                phase=_phase_on(plan, row.last_test_date),
                season=season.points,
                plan_start_test_date=since[0],
                r_since_plan_start=since[1],
                m_star_since_plan_start=since[2],
            )
        )
    return Overview(team_id, team_name, thresholds, tuple(athletes))


# --- leaderboards ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Entry:
    """One athlete on a leaderboard: the value and its 95 % interval."""

    name: str
    value: float
    low: float
    high: float


@dataclass(frozen=True)
class Leaderboards:
    """M*, M* per kg and R of the latest good fits, best first; ``left_out`` fits are not good."""

    m_star: tuple[Entry, ...]
    m_star_per_kg: tuple[Entry, ...]
    r: tuple[Entry, ...]
    left_out: tuple[AthleteOverview, ...]


def _entry(name: str, interval: Interval, per: float = 1.0) -> Entry:
    """A leaderboard entry of ``interval`` (divided by ``per``: M* per kg of body mass)."""
    assert interval.value is not None
    low, high = interval.bounds()
    return Entry(name, interval.value / per, low / per, high / per)


def leaderboards(overview: Overview) -> Leaderboards:
    """The latest good fits ranked; athletes whose latest fit is not good are left out."""
    good = [a for a in overview.athletes if a.good]

    def order(rows: Iterable[Entry]) -> tuple[Entry, ...]:
        return tuple(sorted(rows, key=lambda e: e.value, reverse=True))

    return Leaderboards(
        m_star=order(_entry(a.name, a.m_star_kg) for a in good),
        m_star_per_kg=order(
            _entry(a.name, a.m_star_kg, a.body_mass_kg) for a in good if a.body_mass_kg
        ),
        r=order(_entry(a.name, a.r) for a in good),
        left_out=tuple(a for a in overview.athletes if a.fitted and not a.good),
    )
