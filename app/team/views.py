"""From the team's read model (:mod:`app.team.read_model`) to the team pages' charts.

Pure functions: no query is run here, and no number is computed that the API does not give.
"""

from __future__ import annotations

import datetime as dt
import statistics
from collections import Counter, defaultdict
from collections.abc import Sequence
from dataclasses import dataclass

from app import charts
from app.charts import Estimate
from app.models import TrainingPlan
from app.team.read_model import AthleteOverview, Day, Entry, Interval, Overview, Progress
from engine import domain

DEFAULT_KNEE_ANGLE_DEG = domain.KNEE_ANGLE_DEG


def estimate(interval: Interval) -> Estimate | None:
    """The chart's estimate of an interval (None when there is no value)."""
    if interval.value is None:
        return None
    return Estimate(interval.value, *interval.bounds())


def plan_phases(plan: TrainingPlan | None) -> list[charts.Phase]:
    if plan is None:
        return []
    return [charts.Phase(p.name, p.start_date, p.end_date) for p in plan.phases]


def progress_figure(progress: Progress) -> charts.Figure | None:
    """R and M* per fitted day; fits that are not good are drawn apart, outside the band."""
    days = [
        charts.TestDay(d.test_date, estimate(d.r), estimate(d.m_star_kg), d.e1rm_kg, d.good)
        for d in progress.points
        if d.fitted
    ]
    if not days:
        return None
    return charts.progress(days, plan_phases(progress.plan), pooled_band(progress))


def pooled_band(progress: Progress) -> charts.PooledBand | None:
    """The plan window's pooled R as the R chart's band (None until one landed)."""
    pooled = progress.pooled
    if pooled is None or pooled.r is None or (r := estimate(pooled.r)) is None:
        return None
    return charts.PooledBand(pooled.window_start, pooled.window_end, r, stale=pooled.stale)


def velocity_per_load_figure(progress: Progress) -> charts.Figure | None:
    series: dict[float, list[tuple[dt.date, float]]] = defaultdict(list)
    for d in progress.points:
        for lv in d.mean_velocity_by_load:
            series[lv.load_kg].append((d.test_date, lv.mean_velocity_m_s))
    return charts.velocity_per_load(series, plan_phases(progress.plan)) if series else None


def typical_setup(overview: Overview) -> tuple[int | None, float]:
    """The machine id most latest fits were made on, and their median start knee angle [deg]."""
    latest = [a for a in overview.athletes if a.machine_id is not None]
    if not latest:
        return None, DEFAULT_KNEE_ANGLE_DEG
    machine_id = Counter(a.machine_id for a in latest).most_common(1)[0][0]
    knee = statistics.median(a.start_knee_angle_deg or DEFAULT_KNEE_ANGLE_DEG for a in latest)
    return machine_id, round(float(knee))


def team_map_points(overview: Overview) -> list[charts.MapPoint]:
    """Each athlete's latest fit on the map; one that is not good is marked so."""
    return [
        charts.MapPoint(
            a.name, a.mean_time_to_peak_s, a.mean_peak_velocity_m_s, a.r.value, good=a.good
        )
        for a in overview.athletes
        if a.fitted and a.mean_time_to_peak_s is not None and a.mean_peak_velocity_m_s is not None
    ]


def board_rows(entries: tuple[Entry, ...]) -> list[tuple[str, Estimate]]:
    return [(e.name, Estimate(e.value, e.low, e.high)) for e in entries]


def scatter_points(overview: Overview) -> list[charts.ScatterPoint]:
    """Each fitted athlete with a body mass on the team scatter (R, M* per kg), in the
    overview's order; a latest fit that is not good is marked so."""
    out = []
    for a in overview.athletes:
        r, per_kg = estimate(a.r), estimate(a.m_star_per_kg_interval)
        if a.fitted and r is not None and per_kg is not None:
            out.append(charts.ScatterPoint(a.athlete_id, a.name, r, per_kg, good=a.good))
    return out


@dataclass(frozen=True)
class Sparkline:
    """A season's values as an inline SVG polyline (no script, no library)."""

    points: str
    #: (x, y) of the latest value, marked with a dot.
    last: tuple[float, float]
    label: str
    width: int
    height: int


SPARK_WIDTH, SPARK_HEIGHT, SPARK_PAD = 96, 24, 3


def sparkline(
    series: Sequence[tuple[dt.date, float]], what: str, digits: int, unit: str = ""
) -> Sparkline | None:
    """The season of one number, oldest first, scaled into a small box (None under 2 days):
    time runs left to right by date, the lowest value at the bottom."""
    if len(series) < 2:
        return None
    first, last = series[0][0], series[-1][0]
    span_days = max((last - first).days, 1)
    values = [v for _d, v in series]
    low, high = min(values), max(values)
    spread = (high - low) or 1.0
    inner_w, inner_h = SPARK_WIDTH - 2 * SPARK_PAD, SPARK_HEIGHT - 2 * SPARK_PAD

    def xy(day: dt.date, value: float) -> tuple[float, float]:
        x = SPARK_PAD + inner_w * (day - first).days / span_days
        y = SPARK_PAD + inner_h * (1 - (value - low) / spread)
        return round(x, 1), round(y, 1)

    coords = [xy(d, v) for d, v in series]
    suffix = f" {unit}" if unit else ""
    label = (
        f"{what} over the season: {len(series)} tests from {first.isoformat()} to "
        f"{last.isoformat()}, from {values[0]:.{digits}f}{suffix} to {values[-1]:.{digits}f}"
        f"{suffix} (lowest {low:.{digits}f}, highest {high:.{digits}f})"
    )
    return Sparkline(
        " ".join(f"{x},{y}" for x, y in coords), coords[-1], label, SPARK_WIDTH, SPARK_HEIGHT
    )


def season_sparklines(a: AthleteOverview) -> dict[str, Sparkline | None]:
    """The R and training-number sparklines of an athlete's season (the 1RM from the start
    angle where every day has one stored, else M*)."""
    days = a.season
    r = sparkline([(d.test_date, d.r) for d in days], "R", 2)
    if days and all(d.one_rm_at_start_kg is not None for d in days):
        series = [(d.test_date, d.one_rm_at_start_kg) for d in days]
        strength = sparkline(series, "1RM from the start angle", 0, "kg")  # type: ignore[arg-type]
    else:
        strength = sparkline([(d.test_date, d.m_star_kg) for d in days], "M*", 0, "kg")
    return {"r": r, "strength": strength}


def athlete_map_points(day: Day) -> list[charts.MapPoint]:
    """One test day on the athlete's own figure 14/15: a dot per load, the mean time to peak
    and peak velocity of its included reps, named by the load."""
    return [
        charts.MapPoint(
            f"{lv.load_kg:g} kg",
            lv.mean_time_to_peak_s,
            lv.mean_peak_velocity_m_s,
            day.r.value,
            good=day.good,
        )
        for lv in day.mean_velocity_by_load
        if lv.mean_time_to_peak_s is not None and lv.mean_peak_velocity_m_s is not None
    ]
