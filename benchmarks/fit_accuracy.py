"""Accuracy and interval coverage of fit_lifts, end to end from synthetic phone files, per protocol.

Issue 4, items 2 and 3, and issue 12 (finding 1): sessions of 3 loads, 1-4 reps
each, 50-100 Hz, phone artifacts over issue 3's ranges (noise 0.03-0.2 m/s²,
offsets <= 0.1 m/s², tilt <= 30°, jitter, dropped samples, touchdown ringing,
±4° knee-angle variation between reps unless ``--angle-scatter`` says otherwise),
each set written as a phone export (phyphox, Sensor Logger, Physics Toolbox,
SensorLog, generic CSV in turn), read back by the signal chain and fitted knowing
only the nominal loads, 70° and the body mass. Three protocols, on the same
athletes (one seed, the same draws in the same order):

- default: about 50/70/85 % of M* (engine.calibration's session, run by it);
- heavy:   90/100/110 % of M* (all liftable from 70°, where the 1RM is ≈ 1.28 M*);
- wide:    30/70/110 % of M*.

For each it prints median |M* error| (%), median |R error|, median interval widths,
and the coverage of the 95 % intervals of R and M* (with a Wilson 95 % interval of
the coverage itself), beside the load-velocity profile's 1RM error (against the
true 1RM from 70°) for comparison. ``--noiseless`` adds the same table for
noiseless model curves fitted directly (no phone, no signal chain; issue 12's
first finding: before the fix heavy sets covered 17 % / 50 % there).

    python benchmarks/fit_accuracy.py                 # 16 cases per protocol (~3 min CPU)
    python benchmarks/fit_accuracy.py --full          # 200 cases per protocol
    python benchmarks/fit_accuracy.py --protocols default --cases 40
    python benchmarks/fit_accuracy.py --angle-scatter 0 --noiseless
    python benchmarks/fit_accuracy.py --compare-angles 4 0 --angles-only --cases 24

``--compare-angles`` fits the default protocol's days twice on the same reps (issue 12,
finding 3): every rep at the protocol's 70° (``start_angles="as_given"``, the fit
before) and each rep at the angle read off its travel (``"from_travel"``, the default),
with the rep angles' errors against the truth and the goal (median R width <= 0.15,
coverage 90-98 %) at each scatter given.

16 cases give a coverage to ±20 % or so (the Wilson interval is printed); use
``--full`` before drawing conclusions.
"""

from __future__ import annotations

import argparse
import math
import os
import pathlib
import platform
import tempfile
import time
from collections.abc import Sequence

import numpy as np

from engine.calibration import (
    CASE_FORMATS,
    SESSION_LOAD_FRACTIONS,
    CaseResult,
    Summary,
    run_case,
    summarize,
)
from engine.domain import LIMB_LENGTH_M, MOMENT_ARM_RATIO
from engine.errors import LegpressError
from engine.fit import DEFAULT_MACHINE, MeasuredLift, fit_lifts
from engine.fit_problem import _FINE_DT_S, _setup
from engine.params import Athlete, Lift, Machine
from engine.profile import load_velocity_profile
from engine.signal import analyze_bytes
from engine.simulate import one_rm_at_start_angle_kg, simulate_batch
from engine.synthetic import PhoneArtifacts, SetTiming, synthesize_set, write_recording

#: Loads of each protocol as fractions of M*.
PROTOCOLS: dict[str, tuple[float, ...]] = {
    "default": SESSION_LOAD_FRACTIONS,
    "heavy": (0.90, 1.00, 1.10),
    "wide": (0.30, 0.70, 1.10),
}
#: Rep-to-rep start-angle scatter of the synthetic sets by default [deg] (the synthetic phone's).
DEFAULT_ANGLE_SCATTER_DEG = 4.0


def wilson(p: float, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a proportion."""
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def run_protocol_case(
    rng: np.random.Generator,
    folder: pathlib.Path,
    index: int,
    fractions: Sequence[float],
    angle_scatter_deg: float,
) -> CaseResult:
    """One synthetic test day at ``fractions`` of M*.

    The same draws, in the same order, as :func:`engine.calibration.run_case`, so
    that one seed gives the same athletes, reps, rates and phones at every
    protocol; only the loads (and, if asked, the start-angle scatter) differ.
    """
    R = float(rng.uniform(0.05, 0.95))
    M = float(rng.uniform(130.0, 280.0))
    body_mass = float(rng.uniform(60.0, 100.0))
    rate = float(rng.uniform(50.0, 100.0))
    athlete = Athlete(body_mass, M, R)
    machine = Machine()
    timing = SetTiming(knee_angle_jitter_deg=angle_scatter_deg)
    lifts: list[MeasuredLift] = []
    mean_v: list[float] = []
    recorded = 0
    start_1rm = one_rm_at_start_angle_kg(athlete, machine, 70.0)
    error = None
    for k, fraction in enumerate(fractions):
        load = round(fraction * M / 2.5) * 2.5
        n_reps = int(rng.integers(1, 5))
        recorded += n_reps
        artifacts = PhoneArtifacts.random(rng, sample_rate_hz=rate)
        try:
            recording = synthesize_set(
                athlete,
                machine,
                Lift(load),
                n_reps=n_reps,
                artifacts=artifacts,
                timing=timing,
                rng=rng,
            )
            fmt = CASE_FORMATS[(index + k) % len(CASE_FORMATS)]
            path = folder / f"case{index}-{k}.csv"
            path.write_bytes(write_recording(recording, fmt))
            analysis = analyze_bytes(path.read_bytes(), filename=path.name)
        except LegpressError as exc:
            error = error or f"set {k}: {exc}"
            continue
        lifts += [MeasuredLift.from_rep(rep, load) for rep in analysis.reps]
        mean_v += [rep.mean_velocity_m_s for rep in analysis.reps]
    return _fit_case(R, M, body_mass, rate, recorded, lifts, mean_v, start_1rm, error)


def _fit_case(
    R, M, body_mass, rate, recorded, lifts, mean_v, start_1rm, error, start_angles="from_travel"
) -> CaseResult:
    lv = None
    if mean_v:
        try:
            lv = load_velocity_profile([lift.load_kg for lift in lifts], mean_v).one_rm_kg
        except LegpressError:
            lv = None
    started = time.process_time()
    fit = None
    if lifts:
        try:
            fit = fit_lifts(lifts, body_mass_kg=body_mass, start_angles=start_angles)
        except LegpressError as exc:
            error = str(exc)
    else:
        error = error or "no rep read back"
    seconds = time.process_time() - started
    return CaseResult(R, M, body_mass, rate, recorded, fit, error, seconds, lv, start_1rm)


def run_angle_case(
    rng: np.random.Generator,
    folder: pathlib.Path,
    index: int,
    fractions: Sequence[float],
    angle_scatter_deg: float,
) -> tuple[CaseResult, CaseResult, list[tuple[float, float, float]]]:
    """One synthetic test day fitted both ways: today's fit told the protocol's 70° for
    every rep (``start_angles="as_given"``), and each rep's angle from its travel
    (``"from_travel"``, issue 12 finding 3), on the same reps.

    Returns both cases and, per rep whose set was read back rep for rep, (estimated angle,
    true angle, stated uncertainty) [deg].
    """
    R = float(rng.uniform(0.05, 0.95))
    M = float(rng.uniform(130.0, 280.0))
    body_mass = float(rng.uniform(60.0, 100.0))
    rate = float(rng.uniform(50.0, 100.0))
    athlete = Athlete(body_mass, M, R)
    timing = SetTiming(knee_angle_jitter_deg=angle_scatter_deg)
    lifts: list[MeasuredLift] = []
    truths: list[float | None] = []
    mean_v: list[float] = []
    recorded, error = 0, None
    for k, fraction in enumerate(fractions):
        load = round(fraction * M / 2.5) * 2.5
        n_reps = int(rng.integers(1, 5))
        recorded += n_reps
        artifacts = PhoneArtifacts.random(rng, sample_rate_hz=rate)
        try:
            recording = synthesize_set(
                athlete,
                Machine(),
                Lift(load),
                n_reps=n_reps,
                artifacts=artifacts,
                timing=timing,
                rng=rng,
            )
            data = write_recording(recording, CASE_FORMATS[(index + k) % len(CASE_FORMATS)])
            analysis = analyze_bytes(data, filename=f"case{index}-{k}.csv")
        except LegpressError as exc:
            error = error or f"set {k}: {exc}"
            continue
        same = len(analysis.reps) == len(recording.reps)
        lifts += [MeasuredLift.from_rep(rep, load) for rep in analysis.reps]
        truths += (
            [t.knee_angle_deg for t in recording.reps] if same else [None] * len(analysis.reps)
        )
        mean_v += [rep.mean_velocity_m_s for rep in analysis.reps]
    start_1rm = one_rm_at_start_angle_kg(athlete, Machine(), 70.0)
    cases = [
        _fit_case(R, M, body_mass, rate, recorded, lifts, mean_v, start_1rm, error, mode)
        for mode in ("as_given", "from_travel")
    ]
    angles = []
    fit = cases[1].fit
    if fit is not None and fit.start_angles is not None:
        used = [i for i in range(len(lifts)) if i not in {e.index for e in fit.excluded}]
        for i, a in zip(used, fit.start_angles.reps, strict=True):
            if truths[i] is not None:
                angles.append((a.estimate_deg, float(truths[i]), a.sd_deg))
    return cases[0], cases[1], angles


def _print_angle_comparison(scatter_deg: float, results, fractions: Sequence[float]) -> None:
    given = [r[0] for r in results]
    travel = [r[1] for r in results]
    angles = np.array([a for r in results for a in r[2]], dtype=float).reshape(-1, 3)
    loads = "/".join(f"{100 * f:g}" for f in fractions)
    print(
        f"== start angles at ±{scatter_deg:g}° scatter ({loads} % M*), the same reps fitted twice"
    )
    _print_summary("today: every rep at the protocol's 70° (as_given)", summarize(given), [])
    s = summarize(travel)
    _print_summary("each rep's angle from its travel (from_travel)", s, [])
    if angles.size:
        error = angles[:, 0] - angles[:, 1]
        within = np.mean(np.abs(error) <= 2.0 * angles[:, 2])
        print(
            f"   rep angle error [deg] over {len(error)} reps: median |e| "
            f"{np.median(np.abs(error)):.2f}, p95 {np.percentile(np.abs(error), 95):.2f}, "
            f"max {np.max(np.abs(error)):.2f}, mean {np.mean(error):+.2f}; stated SD median "
            f"{np.nanmedian(angles[:, 2]):.2f}; within 2 SD {100 * within:.0f} %"
        )
    limits = sum(bool(c.fit.start_angles.limits_r) for c in travel if c.fit and c.fit.start_angles)
    print(f"   fits whose message tells the coach to fix seat and feet: {limits}/{len(travel)}")
    shared = sum(bool(c.fit.start_angles.shared) for c in travel if c.fit and c.fit.start_angles)
    print(f"   fits whose reps shared one angle (travels agreeing): {shared}/{len(travel)}")
    low, high = wilson(s.coverage_r, s.n_fitted)
    width_ok = s.median_r_width <= 0.15
    coverage = (
        "within"
        if 0.90 <= s.coverage_r <= 0.98
        else "consistent with (Wilson interval overlaps)"
        if low <= 0.98 and high >= 0.90
        else "outside"
    )
    print(
        f"   goal: median R width <= 0.15: {'PASS' if width_ok else 'FAIL'} "
        f"({s.median_r_width:.3f}); R coverage {100 * s.coverage_r:.1f} % "
        f"(Wilson {100 * low:.1f}-{100 * high:.1f} %) is {coverage} 90-98 %"
    )


def run_noiseless_case(
    rng: np.random.Generator, fractions: Sequence[float], reps_per_load: int = 3
) -> tuple[CaseResult, float]:
    """Noiseless model curves (0.5 ms reference step, 100 Hz, 3 reps per load, fixed 70°)
    fitted directly: issue 12's reproduction of the heavy-load search bug.

    Returns the case and SSE(estimate)/SSE(truth) on the fit's own objective (≤ ≈ 1
    when the search found the minimum: the truth is a candidate it could have found).
    """
    R = float(rng.uniform(0.2, 0.8))
    M = float(rng.uniform(150.0, 300.0))
    body_mass = float(rng.uniform(60.0, 100.0))
    loads = np.array(fractions) * M
    batch = simulate_batch(
        fast_fraction=R,
        one_rm_kg=M,
        load_kg=loads,
        body_mass_kg=body_mass,
        dt_s=5e-4,
        max_duration_s=10.0,
    )
    lifts = []
    for i, load in enumerate(loads):
        v = np.nan_to_num(batch.v_m_s[i])
        for _ in range(reps_per_load):
            shift = rng.uniform(-0.02, 0.03)
            t = np.arange(0.0, batch.duration_s[i] - shift, 0.01)
            samples = np.interp(t + shift, batch.t_s, v, left=0.0, right=0.0)
            lifts.append(MeasuredLift(float(load), 70.0, t, samples))
    start_1rm = one_rm_at_start_angle_kg(Athlete(body_mass, M, R), Machine(), 70.0)
    case = _fit_case(R, M, body_mass, 100.0, len(lifts), lifts, [], start_1rm, None)
    if case.fit is None:
        return case, math.nan
    setup = _setup(lifts, body_mass, LIMB_LENGTH_M, MOMENT_ARM_RATIO, DEFAULT_MACHINE)
    estimate = case.fit.fast_fraction.estimate, case.fit.one_rm_kg.estimate
    sse, _, _ = setup.sse(np.array([R, estimate[0]]), np.array([M, estimate[1]]), _FINE_DT_S)
    return case, float(sse[1] / sse[0])


def _print_summary(name: str, s: Summary, failed: list[str]) -> None:
    print(f"-- {name}: {s.n_cases} cases, {s.n_fitted} fitted")
    print(f"   median |M* error|            {s.median_abs_one_rm_error_pct:6.2f} %   (goal <= 3 %)")
    print(f"   median |R error|             {s.median_abs_r_error:6.3f}")
    print(f"   median R interval width     {s.median_r_width:6.3f}")
    print(f"   median M* interval width    {s.median_one_rm_width_pct:6.2f} % of M*")
    for label, cov in (("R", s.coverage_r), ("M*", s.coverage_one_rm)):
        lo, hi = wilson(cov, s.n_fitted)
        print(
            f"   coverage of 95 % {label:<2} interval {100 * cov:6.1f} %   "
            f"(Wilson 95 %: {100 * lo:.1f}-{100 * hi:.1f} %; goal 90-98 %)"
        )
    print(
        f"     same intervals at half width: R {100 * s.coverage_r_half_width:.1f} %, "
        f"M* {100 * s.coverage_one_rm_half_width:.1f} %"
    )
    if not math.isnan(s.median_abs_lv_error_pct):
        print(
            f"   load-velocity profile 1RM (MVT 0.21 m/s) vs true 1RM from 70°: median |error| "
            f"{s.median_abs_lv_error_pct:.1f} %"
        )
    print(f"   quality verdicts: {s.quality_counts}")
    print(f"   median fit CPU time: {s.median_fit_cpu_s:.3f} s")
    if failed:
        print(f"   not fitted ({len(failed)}): {failed[:3]}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="200 cases per protocol")
    parser.add_argument("--cases", type=int, default=None, help="cases per protocol")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument(
        "--protocols", nargs="+", choices=sorted(PROTOCOLS), default=list(PROTOCOLS)
    )
    parser.add_argument(
        "--angle-scatter",
        type=float,
        default=DEFAULT_ANGLE_SCATTER_DEG,
        help="rep-to-rep start-angle scatter [deg] of the phone sets (0: held fixed)",
    )
    parser.add_argument(
        "--noiseless", action="store_true", help="also fit noiseless model curves per protocol"
    )
    parser.add_argument(
        "--compare-angles",
        nargs="*",
        type=float,
        metavar="SCATTER",
        help="also fit the default protocol's sets with the protocol's angle and with each "
        "rep's angle from its travel, at these start-angle scatters [deg] (default 4)",
    )
    parser.add_argument(
        "--angles-only", action="store_true", help="only the --compare-angles tables"
    )
    args = parser.parse_args()
    n = args.cases or (200 if args.full else 16)
    print(
        f"fit_accuracy: {n} synthetic sessions per protocol (seed {args.seed}), "
        f"start-angle scatter ±{args.angle_scatter:g}°"
    )
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cpus, "
        f"python {platform.python_version()}"
    )
    scatters = args.compare_angles
    if scatters == [] or (scatters is None and args.angles_only):
        scatters = [DEFAULT_ANGLE_SCATTER_DEG]
    for scatter in scatters or []:
        rng = np.random.default_rng(args.seed)
        with tempfile.TemporaryDirectory(prefix="legpress-angles-") as tmp:
            results = [
                run_angle_case(rng, pathlib.Path(tmp), i, PROTOCOLS["default"], scatter)
                for i in range(n)
            ]
        _print_angle_comparison(scatter, results, PROTOCOLS["default"])
    if args.angles_only:
        return
    for name in args.protocols:
        fractions = PROTOCOLS[name]
        rng = np.random.default_rng(args.seed)
        with tempfile.TemporaryDirectory(prefix="legpress-accuracy-") as tmp:
            folder = pathlib.Path(tmp)
            if name == "default" and args.angle_scatter == DEFAULT_ANGLE_SCATTER_DEG:
                cases = [run_case(rng, folder, i) for i in range(n)]  # engine.calibration's own
            else:
                cases = [
                    run_protocol_case(rng, folder, i, fractions, args.angle_scatter)
                    for i in range(n)
                ]
        label = f"{name} ({'/'.join(f'{100 * f:g}' for f in fractions)} % M*)"
        _print_summary(label, summarize(cases), [c.error for c in cases if c.fit is None])
    if args.noiseless:
        print(
            "noiseless model curves (3 reps per load, fixed 70°, fitted directly): the intervals "
            "shrink to the forward model's own time-step error (about ±0.0005 in R) and miss at "
            "every protocol; what tells whether the search found the minimum is 'exact' "
            "(|R error| <= 0.01 and |M* error| <= 0.5 %) and SSE(estimate)/SSE(truth)"
        )
        for name in args.protocols:
            rng = np.random.default_rng(args.seed)
            results = [run_noiseless_case(rng, PROTOCOLS[name]) for _ in range(n)]
            cases = [c for c, _ in results]
            ratios = np.array([r for _, r in results if math.isfinite(r)])
            fitted = [c for c in cases if c.fit is not None]
            exact = np.mean(
                [
                    abs(c.fit.fast_fraction.estimate - c.fast_fraction) <= 0.01
                    and abs(c.fit.one_rm_kg.estimate / c.one_rm_kg - 1) <= 0.005
                    for c in fitted
                ]
            )
            _print_summary(f"{name}, noiseless", summarize(cases), [])
            print(
                f"   exact recoveries {100 * exact:.0f} %; SSE(estimate)/SSE(truth) median "
                f"{np.median(ratios):.3g}, max {np.max(ratios):.3g}"
            )


if __name__ == "__main__":
    main()
