"""Pooled R across test days (engine.pooled): interval width, coverage and speed (issue 16, item 3).

Synthetic athletes, each with 8 test days of one training block: M* rises by a
fraction drawn from 0-10 % over the block and R drifts by up to ±0.03 (both linear
in the day), the body mass scatters by 0.5 kg from day to day. Each day is
engine.calibration's session: about 50/70/85 % of that day's M*, 1-4 reps per load,
50-100 Hz, random phone artifacts, each set written as a phone export (the formats in
turn), read back by the signal chain and assessed knowing only the nominal loads, 70°
and the body mass (engine.day.assess, as the app's worker does), its result kept in its
stored JSON form. The first 2, the first 4 and all 8 days of each athlete are pooled as
the app's pooled-fit worker pools them: engine.pooled.fit_pooled on the days' stored
results read back (DayResult.from_json); the truth of a pool is the mean R of its days.

Printed, with PASS/FAIL against issue 16's goals:

- the pooled R interval's width beside one day's (the days' own fits, same run: the
  baseline), medians and tails; goal: the median over 4 days at most half one day's;
- coverage of the true mean R by the pooled 95 % interval (Wilson 95 % interval on
  it); goal 90-98 %; one day's own coverage of its own R beside it;
- the time of a pooled fit of 12 test days (CPU, time.process_time) on the app's path:
  from the days' stored results (reading their JSON included; goal <= 3 s) and, beside
  it, from scratch: the 12 single-day fits it needs when no result is kept (the baseline,
  what the worker did before the results kept the R profile);
- per-day M* at the pooled R: its width and coverage beside the day's own fit.

Measured, pooling from the days' stored results (the worker's path since DayResult
version 3; seed 16, 20 athletes = 160 days, 314 s CPU, load 8-13 on a shared 2-core machine):

- one day: median R width 0.102 (p95 0.192), coverage 100 % (Wilson 97.7-100);
- pooled R width 2 / 4 / 8 days: median 0.065 / 0.043 / 0.031, 0.64 / 0.43 / 0.31 of
  one day's: 4 days PASS (<= 0.5);
- coverage of the mean R: 100 % (20 of 20; Wilson 83.9-100) / 95.0 % (76.4-99.1) /
  95.0 % (76.4-99.1): 4 and 8 days PASS; the 2-day 100 % is 20 athletes' sampling
  (the 58-athlete run below: 96.6 %);
- M* per day at the pooled R: width 1.7 / 1.2 / 1.1 % of M* against 2.4 % alone,
  coverage 100 / 98.8 / 92.5 % (own: 100 %);
- no pooled fit failed; a pooled fit of 12 days from their stored results (reading
  the JSON included) 0.60 s CPU median (max 0.68, PASS), from scratch 7.7 s (the 12
  day fits 7.1 s): the worker's time before the results kept the R profile.

Before (engine.pooled as of c96b1ee, pooling the days' FitResults; two runs, seeds 16
and 17, 29 athletes each = 58 athletes, 464 days, load 13-16):

- one day: median R width 0.097 (p95 0.195), coverage 99.8 %: the day's intervals are
  wide for R (errors' SD ≈ 0.76 of what the width implies);
- pooled R width 2 / 4 / 8 days: median 0.065 / 0.043 / 0.030 (p95 0.129 / 0.075 /
  0.053), 0.68 / 0.45 / 0.31 of one day's: 4 days PASS (<= 0.5);
- coverage of the mean R: 96.6 % (Wilson 88.3-99.0) / 94.8 % (85.9-98.2) / 91.4 %
  (81.4-96.3): PASS, seed 16 100/97/97 %, seed 17 93/93/86 %; the 8-day figure is
  limited by the single-day fit's own bias, R̂ − R = +0.009 (SE 0.001; +0.017 for
  R > 0.65), which pooling cannot average away (8-day error: mean +0.009, SD 0.010);
- M* per day at the pooled R: width 1.65 / 1.27 / 1.10 % of M* against 2.4 % from the
  day alone; coverage 96.6 / 95.7 / 91.2 % (own: 100 / 99.6 / 99.6 %);
- pooling 12 days given their fits 1.29 s CPU median (load 16), the 12 day fits 14.2 s.

    python benchmarks/pool_accuracy.py                 # 20 athletes (~4 min CPU)
    nice python benchmarks/pool_accuracy.py --cases 120
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import platform
import statistics
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from engine.calibration import CASE_FORMATS, SESSION_LOAD_FRACTIONS
from engine.day import Body, DayLift, DayResult, assess
from engine.errors import LegpressError
from engine.fit import MeasuredLift
from engine.intervals import crossing_interval
from engine.params import Athlete, Lift, Machine
from engine.pooled import PooledDay, PooledResult, fit_pooled
from engine.signal import analyze_bytes
from engine.synthetic import PhoneArtifacts, synthesize_set, write_recording

#: Test days per athlete, and the pools (first n days) fitted.
DAYS_PER_ATHLETE = 8
POOL_SIZES = (2, 4, 8)
#: The block's drifts: R by up to this much [-], M* up by up to this fraction [-].
MAX_R_DRIFT = 0.03
MAX_ONE_RM_RISE = 0.10
#: Day-to-day scatter of the body mass [kg].
BODY_MASS_SCATTER_KG = 0.5
#: Goals (issue 16, item 3).
WIDTH_RATIO_GOAL = 0.5
COVERAGE_GOAL = (0.90, 0.98)
TWELVE_DAY_SECONDS_GOAL = 3.0


@dataclass(frozen=True)
class Day:
    """One synthetic test day: its truth, inputs, its result's stored form and that read
    back (None when the fit failed), and the CPU seconds of its fit."""

    fast_fraction: float
    one_rm_kg: float
    pooled_day: PooledDay
    stored: dict[str, object] | None
    error: str | None
    fit_seconds: float = math.nan

    @property
    def fit(self) -> DayResult | None:
        return DayResult.from_json(self.stored) if self.stored is not None else None


def wilson(p: float, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a proportion."""
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def athlete_days(rng: np.random.Generator, n_days: int, index: int) -> list[Day]:
    """One athlete's test days of a block (module docstring), each fitted on its own."""
    r0 = float(rng.uniform(0.05, 0.95))
    drift = float(rng.uniform(-MAX_R_DRIFT, MAX_R_DRIFT))
    m0 = float(rng.uniform(130.0, 280.0))
    rise = float(rng.uniform(0.0, MAX_ONE_RM_RISE))
    body_mass = float(rng.uniform(60.0, 100.0))
    rate = float(rng.uniform(50.0, 100.0))
    days = []
    for k in range(n_days):
        share = k / max(n_days - 1, 1)
        R = float(np.clip(r0 + drift * share, 0.0, 1.0))
        M = m0 * (1.0 + rise * share)
        bm = body_mass + BODY_MASS_SCATTER_KG * float(rng.standard_normal())
        days.append(_day(rng, R, M, bm, rate, f"athlete{index}-day{k}", index + k))
    return days


def _day(
    rng: np.random.Generator, R: float, M: float, bm: float, rate: float, label: str, index: int
) -> Day:
    athlete, machine = Athlete(bm, M, R), Machine()
    lifts: list[DayLift] = []
    try:
        for k, fraction in enumerate(SESSION_LOAD_FRACTIONS):
            load = round(fraction * M / 2.5) * 2.5
            artifacts = PhoneArtifacts.random(rng, sample_rate_hz=rate)
            recording = synthesize_set(
                athlete,
                machine,
                Lift(load),
                n_reps=int(rng.integers(1, 5)),
                artifacts=artifacts,
                rng=rng,
            )
            fmt = CASE_FORMATS[(index + k) % len(CASE_FORMATS)]
            analysis = analyze_bytes(write_recording(recording, fmt), filename=f"{label}-{k}.csv")
            lifts += [
                DayLift(MeasuredLift.from_rep(rep, load), rep.mean_velocity_m_s)
                for rep in analysis.reps
            ]
        day = PooledDay(label, tuple(lift.lift for lift in lifts), bm, machine)
        started = time.process_time()
        result = assess(lifts, Body(bm), machine)
        seconds = time.process_time() - started
        stored = json.loads(json.dumps(result.to_json(), allow_nan=False))
        return Day(R, M, day, stored, None, seconds)
    except LegpressError as exc:
        lifts_only = tuple(lift.lift for lift in lifts)
        return Day(R, M, PooledDay(label, lifts_only, bm, machine), None, str(exc))


@dataclass(frozen=True)
class Pool:
    """One pooled fit: its size, truth and result (None when it failed)."""

    size: int
    true_mean_r: float
    days: tuple[Day, ...]
    result: PooledResult | None
    error: str | None
    seconds: float


def pool(days: Sequence[Day], size: int) -> Pool:
    fitted = [d for d in days[:size] if d.stored is not None]
    truth = float(np.mean([d.fast_fraction for d in fitted])) if fitted else math.nan
    started = time.process_time()
    try:
        result, error = pool_stored(fitted), None
    except LegpressError as exc:
        result, error = None, str(exc)
    return Pool(size, truth, tuple(fitted), result, error, time.process_time() - started)


def pool_stored(days: Sequence[Day]) -> PooledResult:
    """The app's pooled-fit worker's path: the days' stored results read back, then pooled."""
    return fit_pooled([d.pooled_day for d in days], [d.fit for d in days])


def own_quantile_interval(fits: Sequence[DayResult]) -> tuple[float, float]:
    """The baseline pooling: the days' noise-scaled profiles summed, each day at its own
    95 % quantile (no pooled degrees of freedom), interval where the sum rises by 1."""
    r = np.linspace(0.0, 1.0, 1001)
    profiles = [f.r_profile for f in fits if f.r_profile is not None]
    total = sum(CubicSpline(p.fast_fraction, p.rise)(r) for p in profiles)
    k = int(np.argmin(total))
    return crossing_interval(r, total - total[k], float(r[k]), 1.0)


def tails(values: Sequence[float]) -> str:
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return "n/a"
    return (
        f"median {np.median(v):.3f}  p95 {np.percentile(v, 95):.3f}  max {np.max(v):.3f}  "
        f"(min {np.min(v):.3f}, n={v.size})"
    )


def verdict(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def report_pools(pools: Sequence[Pool], one_day_width: float) -> dict[int, tuple[float, float]]:
    """Width and coverage per pool size; returns {size: (width ratio, coverage)}."""
    out = {}
    for size in POOL_SIZES:
        done = [p for p in pools if p.size == size and p.result is not None]
        failed = [p for p in pools if p.size == size and p.result is None]
        if not done:
            print(f"\n{size} days: no pooled fit ({len(failed)} failed)")
            continue
        widths = [_width(p.result.fast_fraction) for p in done if p.result]
        covered = [_contains(p.result.fast_fraction, p.true_mean_r) for p in done if p.result]
        errors = [abs(p.result.fast_fraction.estimate - p.true_mean_r) for p in done if p.result]
        own_median = [
            statistics.median(_width(d.own_fast_fraction) for d in p.result.days)
            for p in done
            if p.result
        ]
        per_athlete = [w / o for w, o in zip(widths, own_median, strict=True)]
        ratio = float(np.median(widths)) / one_day_width
        coverage = float(np.mean(covered))
        low, high = wilson(coverage, len(covered))
        agree = [p.result.consistent for p in done if p.result]
        base = [own_quantile_interval([f for d in p.days if (f := d.fit)]) for p in done]
        base_widths = [high - low for low, high in base]
        base_cov = float(
            np.mean(
                [low <= p.true_mean_r <= high for (low, high), p in zip(base, done, strict=True)]
            )
        )
        print(f"\n{size} days pooled ({len(done)} athletes, {len(failed)} pooled fits failed)")
        print(f"  pooled R width:              {tails(widths)}")
        print(f"  / one day's median width:    {ratio:.2f}")
        print(f"  / the athlete's median day:  {tails(per_athlete)}")
        print(f"  |R̂ - true mean R|:           {tails(errors)}")
        print(
            f"  coverage of the mean R:      {100 * coverage:.1f} % "
            f"(Wilson 95 %: {100 * low:.1f}-{100 * high:.1f} %)"
        )
        print(f"  days said to agree:          {100 * float(np.mean(agree)):.0f} %")
        b_low, b_high = wilson(base_cov, len(base))
        print(f"  baseline, each day at its own quantile: width {tails(base_widths)}")
        print(
            f"    width / one day's {float(np.median(base_widths)) / one_day_width:.2f}, coverage "
            f"{100 * base_cov:.1f} % (Wilson 95 %: {100 * b_low:.1f}-{100 * b_high:.1f} %)"
        )
        m_width = [
            _width(d.one_rm_kg) / d.one_rm_kg.estimate
            for p in done
            if p.result
            for d in p.result.days
        ]
        m_own = [
            _width(d.own_one_rm_kg) / d.own_one_rm_kg.estimate
            for p in done
            if p.result
            for d in p.result.days
        ]
        m_cov = [
            _contains(r.one_rm_kg, day.one_rm_kg)
            for p in done
            if p.result
            for r, day in zip(p.result.days, p.days, strict=True)
        ]
        m_own_cov = [
            _contains(r.own_one_rm_kg, day.one_rm_kg)
            for p in done
            if p.result
            for r, day in zip(p.result.days, p.days, strict=True)
        ]
        print(f"  M* width / M* at pooled R:   {tails(m_width)}")
        print(f"  M* width / M*, own fit:      {tails(m_own)}")
        print(
            f"  M* coverage, pooled / own:   {100 * float(np.mean(m_cov)):.1f} % / "
            f"{100 * float(np.mean(m_own_cov)):.1f} %"
        )
        print(f"  pooling CPU time [s]:        {tails([p.seconds for p in done])}")
        out[size] = (ratio, coverage)
    return out


def _width(estimate) -> float:
    return float(estimate.ci95[1] - estimate.ci95[0])


def _contains(estimate, value: float) -> bool:
    return bool(estimate.ci95[0] <= value <= estimate.ci95[1])


def time_twelve_days(rng: np.random.Generator, repeats: int) -> tuple[list[float], float, int]:
    """CPU seconds of the pooling of 12 days from their stored results (``repeats`` runs,
    reading the results included), the 12 single-day fits' total, and the days pooled."""
    days = [d for d in athlete_days(rng, 12, 10_000) if d.stored is not None]
    runs = []
    for _ in range(repeats):
        started = time.process_time()
        pool_stored(days)
        runs.append(time.process_time() - started)
    return runs, sum(d.fit_seconds for d in days), len(days)


def record(index: int, days: Sequence[Day], pools: Sequence[Pool]) -> dict[str, object]:
    """One athlete's days and pools as JSON (to follow a long run, or combine runs)."""
    return {
        "athlete": index,
        "days": [
            {"R": d.fast_fraction, "M": d.one_rm_kg, "own": d.stored["fast_fraction"]}
            for d in days
            if d.stored is not None
        ],
        "pools": [
            {
                "size": p.size,
                "true_mean_r": p.true_mean_r,
                "result": p.result.to_json() if p.result else None,
                "error": p.error,
                "seconds": p.seconds,
            }
            for p in pools
        ],
    }


def report_days(all_days: Sequence[Day], pools: Sequence[Pool]) -> dict[int, tuple[float, float]]:
    """One day alone (the baseline), then the pools; {size: (width ratio, coverage)}."""
    fitted = [d.fit for d in all_days if d.stored is not None]
    truths = [d.fast_fraction for d in all_days if d.stored is not None]
    print(
        f"\nOne day alone (the baseline): {len(fitted)} of {len(all_days)} days fitted "
        f"({len(all_days) - len(fitted)} failed)"
    )
    own_widths = [_width(f.fast_fraction) for f in fitted if f]
    own_cov = float(
        np.mean([_contains(f.fast_fraction, r) for f, r in zip(fitted, truths, strict=True) if f])
    )
    low, high = wilson(own_cov, len(fitted))
    one_day_width = float(np.median(own_widths))
    print(f"  own R width:                 {tails(own_widths)}")
    print(
        f"  own R coverage of its R:     {100 * own_cov:.1f} % "
        f"(Wilson 95 %: {100 * low:.1f}-{100 * high:.1f} %)"
    )
    return report_pools(pools, one_day_width)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=20, help="athletes (8 test days each)")
    parser.add_argument("--seed", type=int, default=16)
    parser.add_argument("--timing-repeats", type=int, default=3)
    parser.add_argument(
        "--records", type=pathlib.Path, help="append one JSON line per athlete's pools here"
    )
    args = parser.parse_args()
    print(__doc__.splitlines()[0])
    print(
        f"python {platform.python_version()}, {os.cpu_count()} CPUs, load "
        f"{os.getloadavg()[0]:.1f}; {args.cases} athletes x {DAYS_PER_ATHLETE} days, "
        f"seed {args.seed}"
    )
    rng = np.random.default_rng(args.seed)
    started = time.process_time()
    pools: list[Pool] = []
    all_days: list[Day] = []
    for i in range(args.cases):
        days = athlete_days(rng, DAYS_PER_ATHLETE, i)
        all_days += days
        athlete_pools = [pool(days, size) for size in POOL_SIZES]
        pools += athlete_pools
        if args.records:
            with args.records.open("a") as out:
                out.write(json.dumps(record(i, days, athlete_pools)) + "\n")
        if (i + 1) % 10 == 0:
            print(f"  ... {i + 1} athletes, {time.process_time() - started:.0f} s CPU", flush=True)

    figures = report_days(all_days, pools) if any(d.stored for d in all_days) else {}

    runs, fit_seconds, n_days = time_twelve_days(rng, args.timing_repeats)
    print(
        f"\nA pooled fit of {n_days} test days (CPU s), from their stored results as the "
        f"worker pools them: {tails(runs)}"
    )
    print(
        f"  baseline, the {n_days} single-day fits it needs when no result is kept: "
        f"{fit_seconds:.2f} s"
    )

    print("\nGoals (issue 16, item 3)")
    if 4 in figures:
        ratio = figures[4][0]
        print(
            f"  median pooled R width over 4 days / one day's = {ratio:.2f} "
            f"(goal <= {WIDTH_RATIO_GOAL}): {verdict(ratio <= WIDTH_RATIO_GOAL)}"
        )
    for size, (_, coverage) in sorted(figures.items()):
        ok = COVERAGE_GOAL[0] <= coverage <= COVERAGE_GOAL[1]
        print(
            f"  coverage of the mean R over {size} days = {100 * coverage:.1f} % "
            f"(goal {100 * COVERAGE_GOAL[0]:.0f}-{100 * COVERAGE_GOAL[1]:.0f} %): {verdict(ok)}"
        )
    worst = max(runs)
    print(
        f"  pooled fit of {n_days} days from their stored results: max {worst:.2f} s "
        f"(goal <= {TWELVE_DAY_SECONDS_GOAL} s): {verdict(worst <= TWELVE_DAY_SECONDS_GOAL)}"
    )
    total = fit_seconds + statistics.median(runs)
    print(
        f"  baseline, {n_days} days from scratch (day fits included; the worker's path before "
        f"the results kept the R profile): {total:.2f} s"
    )
    print(f"\ntotal CPU {time.process_time() - started:.0f} s")


if __name__ == "__main__":
    main()
