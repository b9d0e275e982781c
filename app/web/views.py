"""From rows to what a page shows: estimates, verdicts on changes, chart figures.

Pure functions over the model rows that :mod:`app.web.queries` returns; no
query is run here.
"""

from __future__ import annotations

import datetime as dt
import statistics
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from app import charts
from app.charts import Estimate
from app.models import TestSession, TrainingPlan
from app.web import trends
from app.web.queries import AthleteSummary
from engine.day import DayResult
from engine.profile import LEG_PRESS_MVT_M_S

# Floors of the smallest worthwhile change when the team is too small to estimate it.
SWC_FLOOR_R = 0.05
SWC_FLOOR_M_STAR_KG = 5.0
SWC_FLOOR_VELOCITY_M_S = 0.03


def r_estimate(s: TestSession) -> Estimate | None:
    if s.fit_r is None:
        return None
    low = s.fit_r_low if s.fit_r_low is not None else s.fit_r
    high = s.fit_r_high if s.fit_r_high is not None else s.fit_r
    return Estimate(s.fit_r, low, high)


def m_star_estimate(s: TestSession) -> Estimate | None:
    if s.fit_m_star_kg is None:
        return None
    low = s.fit_m_star_low_kg if s.fit_m_star_low_kg is not None else s.fit_m_star_kg
    high = s.fit_m_star_high_kg if s.fit_m_star_high_kg is not None else s.fit_m_star_kg
    return Estimate(s.fit_m_star_kg, low, high)


# --- changes ----------------------------------------------------------------------


@dataclass(frozen=True)
class TeamThresholds:
    """Smallest worthwhile changes of the team (0.2 x between-athlete SD, with floors)."""

    r: float
    m_star_kg: float
    velocity_m_s: float


def team_thresholds(summaries: Sequence[AthleteSummary]) -> TeamThresholds:
    latest = [s.latest for s in summaries if s.latest is not None]
    r_values = [s.fit_r for s in latest if s.fit_r is not None]
    m_values = [s.fit_m_star_kg for s in latest if s.fit_m_star_kg is not None]
    v_values = [s.mean_peak_velocity_m_s for s in latest if s.mean_peak_velocity_m_s is not None]
    return TeamThresholds(
        r=trends.smallest_worthwhile_change(r_values, SWC_FLOOR_R),
        m_star_kg=trends.smallest_worthwhile_change(m_values, SWC_FLOOR_M_STAR_KG),
        velocity_m_s=trends.smallest_worthwhile_change(v_values, SWC_FLOOR_VELOCITY_M_S),
    )


def estimate_change(
    what: str,
    before: Estimate | None,
    after: Estimate | None,
    swc: float,
    *,
    digits: int,
    unit: str = "",
) -> trends.Change | None:
    if before is None or after is None:
        return None
    noise = trends.noise_of_difference_from_intervals(
        (before.low, before.high), (after.low, after.high)
    )
    return trends.classify(
        what,
        before.value,
        after.value,
        noise=noise,
        smallest_worthwhile=swc,
        digits=digits,
        unit=unit,
        noise_source="from the two fits' 95 % intervals",
    )


def session_changes(
    previous: TestSession | None, latest: TestSession | None, thresholds: TeamThresholds
) -> dict[str, trends.Change | None]:
    if previous is None or latest is None:
        return {"r": None, "m_star": None}
    return {
        "r": estimate_change("R", r_estimate(previous), r_estimate(latest), thresholds.r, digits=2),
        "m_star": estimate_change(
            "M*",
            m_star_estimate(previous),
            m_star_estimate(latest),
            thresholds.m_star_kg,
            digits=1,
            unit="kg",
        ),
    }


# --- velocity per load --------------------------------------------------------------


@dataclass(frozen=True)
class LoadDay:
    """The kept reps of one load on one test day."""

    date: dt.date
    load_kg: float
    velocities_m_s: tuple[float, ...]

    @property
    def mean(self) -> float:
        return statistics.fmean(self.velocities_m_s)


def load_days(sessions: Sequence[TestSession]) -> list[LoadDay]:
    """Mean concentric velocity of the kept reps per (test day, load), loads rounded to 0.5 kg."""
    groups: dict[tuple[dt.date, float], list[float]] = defaultdict(list)
    for s in sessions:
        for rec in s.recordings:
            load = round(rec.load_kg * 2) / 2
            for rep in rec.reps:
                if not rep.excluded:
                    groups[(s.test_date, load)].append(rep.mean_velocity_m_s)
    return [LoadDay(date, load, tuple(values)) for (date, load), values in sorted(groups.items())]


def velocity_changes(days: Sequence[LoadDay], swc: float) -> list[tuple[float, trends.Change]]:
    """For each load seen on two or more days: last vs previous day, against the typical error."""
    te = trends.typical_error([d.velocities_m_s for d in days])
    by_load: dict[float, list[LoadDay]] = defaultdict(list)
    for d in days:
        by_load[d.load_kg].append(d)
    out = []
    for load, series in sorted(by_load.items()):
        if len(series) < 2 or te is None:
            continue
        before, after = series[-2], series[-1]
        noise = trends.noise_of_difference_of_means(
            te, len(before.velocities_m_s), len(after.velocities_m_s)
        )
        change = trends.classify(
            f"Mean velocity at {load:g} kg",
            before.mean,
            after.mean,
            noise=noise,
            smallest_worthwhile=swc,
            digits=3,
            unit="m/s",
            noise_source=f"typical error {te:.3f} m/s from repeated reps",
        )
        out.append((load, change))
    return out


# --- figures ------------------------------------------------------------------------


def plan_phases(plan: TrainingPlan | None) -> list[charts.Phase]:
    if plan is None:
        return []
    return [charts.Phase(p.name, p.start_date, p.end_date) for p in plan.phases]


def progress_figure(sessions: Sequence[TestSession], plan: TrainingPlan | None) -> dict:
    days = [
        charts.TestDay(s.test_date, r_estimate(s), m_star_estimate(s), s.e1rm_kg)
        for s in sessions
        if s.fit_r is not None
    ]
    return charts.progress(days, plan_phases(plan))


def velocity_per_load_figure(days: Sequence[LoadDay], plan: TrainingPlan | None) -> dict:
    series: dict[float, list[tuple[dt.date, float]]] = defaultdict(list)
    for d in days:
        series[d.load_kg].append((d.date, d.mean))
    return charts.velocity_per_load(series, plan_phases(plan))


def recording_figure(recording) -> dict:
    """The recording's velocity with its reps shaded.

    The whole reconstructed trace when the recording stores it (``trace_t_s``,
    ``trace_v_m_s``); otherwise each rep's velocity at its place on the time line.
    """
    spans = [
        charts.RepSpan(rep.index + 1, rep.start_s, rep.end_s, rep.peak_velocity_m_s, rep.excluded)
        for rep in recording.reps
    ]
    trace_t, trace_v = recording.trace_t_s, recording.trace_v_m_s
    if trace_t is not None and trace_v is not None and len(trace_t):
        # float32 storage: milliseconds and 0.1 mm/s are all it holds, and keep the page small
        return charts.velocity_trace(_series(trace_t, 3), _series(trace_v, 4), spans)
    t: list[float | None] = []
    v: list[float | None] = []
    for rep in recording.reps:
        ts = [rep.start_s + float(x) - float(rep.t_s[0]) for x in rep.t_s] if len(rep.t_s) else []
        t.extend([*ts, None])
        v.extend([*(float(x) for x in rep.v_m_s), None])
    return charts.velocity_trace(t[:-1], v[:-1], spans)


def _series(value: Any, digits: int | None = None) -> list[float]:
    if value is None:
        return []
    return (
        [round(float(x), digits) for x in value]
        if digits is not None
        else [float(x) for x in value]
    )


def fit_curves(session: TestSession, day: DayResult | None) -> list[charts.Curve]:
    """Each fitted rep's measured velocity and the model's curve for it, from the stored fit.

    The day result holds, per rep used, the measured series (time from the rep's start)
    and the model's curve at the estimate with that rep's start angle and time offset;
    a result stored without them (``legpress fit`` without curves) draws the kept reps alone.
    """
    if day is not None and day.reps:
        counts: dict[float, int] = defaultdict(int)
        curves = []
        for rep in day.reps:
            counts[rep.load_kg] += 1
            curves.append(
                charts.Curve(
                    label=f"{rep.load_kg:g} kg rep {counts[rep.load_kg]}",
                    load_kg=rep.load_kg,
                    t_s=list(rep.t_s),
                    v_m_s=list(rep.v_m_s),
                    model_t_s=list(rep.model_t_s),
                    model_v_m_s=list(rep.model_curve_v_m_s),
                )
            )
        return curves
    curves = []
    for rec in session.recordings:
        for rep in rec.reps:
            if rep.excluded or not len(rep.t_s):
                continue
            t0 = float(rep.t_s[0])
            curves.append(
                charts.Curve(
                    label=f"{rec.load_kg:g} kg rep {rep.index + 1}",
                    load_kg=rec.load_kg,
                    t_s=[float(x) - t0 for x in rep.t_s],
                    v_m_s=_series(rep.v_m_s),
                )
            )
    return curves


def _reps(n: int) -> str:
    return f"{n} rep{'s' if n != 1 else ''}"


def _kinds(reps: Sequence[Any]) -> str:
    return ", ".join(sorted({flag for rep in reps for flag in rep.flags}))


def left_out_notes(session: TestSession) -> list[str]:
    """Why reps of the session are shown but not fitted, or fitted despite a flag, in words.

    Reps the coach excluded are marked on their rows; these notes are about the reps the
    app left out (or the coach included) because of how they started or their flags.
    """
    reps = [rep for rec in session.recordings for rep in rec.reps]
    touch = [r for r in reps if r.start_kind != "rest"]
    never = [r for r in reps if r.start_kind == "rest" and "partial" in r.flags]
    flagged = [r for r in reps if r.fittable and r.flags]
    left_out = [r for r in flagged if r.excluded and not r.coach_decided]
    included = [r for r in flagged if not r.excluded]
    notes = []
    if touch:
        n = len(touch)
        notes.append(
            f"{n} touch-and-go rep{'s' if n != 1 else ''} {'is' if n == 1 else 'are'} shown "
            "but not fitted: the model starts from rest."
        )
    if never:
        n = len(never)
        notes.append(
            f"{n} partial rep{'s' if n != 1 else ''} {'is' if n == 1 else 'are'} shown but "
            "not fitted: partial reps are never fitted."
        )
    if left_out:
        it = "it" if len(left_out) == 1 else "them"
        notes.append(
            f"{_reps(len(left_out))} flagged: {_kinds(left_out)} — left out; include {it} "
            f"if you trust {it}."
        )
    if included:
        notes.append(
            f"{_reps(len(included))} flagged ({_kinds(included)}) included by you: the fit is "
            "not called good while it uses flagged reps."
        )
    return notes


def rep_state(rep: Any) -> str:
    """How a rep's row is marked: "" (fitted), "excluded" (by the coach), "left out" (flagged,
    by default) or "not fitted" (touch-and-go or partial: never)."""
    if not rep.fittable:
        return "not fitted"
    if not rep.excluded:
        return ""
    return "left out" if rep.flags and not rep.coach_decided else "excluded"


def quality_of(day: DayResult | None) -> tuple[str, str]:
    """(quality flag, sentence) of the fit, from the stored day result."""
    return (day.quality, day.message) if day is not None else ("", "")


def load_velocity_figure(session: TestSession, day: DayResult | None) -> dict:
    loads, velocities = [], []
    for rec in session.recordings:
        for rep in rec.reps:
            if not rep.excluded:
                loads.append(rec.load_kg)
                velocities.append(rep.mean_velocity_m_s)
    profile = day.load_velocity_profile if day is not None else None
    return charts.load_velocity_profile(
        loads,
        velocities,
        slope=profile.slope_m_s_per_kg if profile else None,
        intercept=profile.intercept_m_s if profile else None,
        min_velocity_m_s=profile.minimal_velocity_threshold_m_s if profile else LEG_PRESS_MVT_M_S,
        e1rm_kg=profile.one_rm_kg if profile else None,
        model_one_rm=m_star_estimate(session),
    )


def typical_setup(summaries: Sequence[AthleteSummary]) -> tuple[Any, float]:
    """The machine most latest tests were done on, and their median start knee angle [deg]."""
    latest = [s.latest for s in summaries if s.latest is not None]
    if not latest:
        return None, 70.0
    counts: dict[int, int] = defaultdict(int)
    for s in latest:
        counts[s.machine_id] += 1
    machine_id = max(counts, key=counts.__getitem__)
    machine = next(s.machine for s in latest if s.machine_id == machine_id)
    knee = statistics.median(s.start_knee_angle_deg for s in latest)
    return machine, round(float(knee))


def team_map_points(summaries: Sequence[AthleteSummary]) -> list[charts.MapPoint]:
    return [
        charts.MapPoint(
            s.athlete.name,
            s.latest.mean_time_to_peak_s,
            s.latest.mean_peak_velocity_m_s,
            s.latest.fit_r,
        )
        for s in summaries
        if s.latest is not None
        and s.latest.mean_time_to_peak_s is not None
        and s.latest.mean_peak_velocity_m_s is not None
    ]


@dataclass(frozen=True)
class Leaderboards:
    m_star: list[tuple[str, Estimate]]
    m_star_per_kg: list[tuple[str, Estimate]]
    r: list[tuple[str, Estimate]]


def leaderboards(summaries: Sequence[AthleteSummary]) -> Leaderboards:
    m, mk, r = [], [], []
    for s in summaries:
        if s.latest is None:
            continue
        name = s.athlete.name
        me = m_star_estimate(s.latest)
        re_ = r_estimate(s.latest)
        if me is not None:
            m.append((name, me))
            if s.body_mass_kg:
                bm = s.body_mass_kg
                mk.append((name, Estimate(me.value / bm, me.low / bm, me.high / bm)))
        if re_ is not None:
            r.append((name, re_))

    def order(rows):
        return sorted(rows, key=lambda row: row[1].value, reverse=True)

    return Leaderboards(order(m), order(mk), order(r))


def fit_overlay_figure(session: TestSession, day: DayResult | None) -> dict:
    return charts.fit_overlay(fit_curves(session, day))
