"""Does the verdict see a misfit? Catch rate per misspecified truth, false flags on sound ones.

Issue 12, finding 2. Synthetic test days (3 loads at about 50/70/85 % of M*, 1-4
reps each, 50-100 Hz, issue 3's phone artifacts, ±4° start-angle scatter) are
written as phone exports, read back by the signal chain and fitted knowing only
the nominal loads, 70° and the body mass, exactly as ``benchmarks/fit_accuracy.py``
does; only the truth differs:

- ``well``: the model the fit assumes (the false-flag rate: goal ≤ 5 %);
- ``coupling``: the work-consistent coupling ṽ = −2Gφ̇ (MODEL.md) in the truth;
- ``tau6`` / ``tau3``: τ₁/τ₂ = 6 or 3 in the truth (the fit assumes Wilkie's 4);
- ``angle+5`` / ``angle-5``: every rep starts 5° off the 70° the fit is told;
- ``chair40``: an unmodelled 40 kg chair; ``friction100``: an unmodelled 100 N friction.

For each it prints how often the verdict is ``poor_fit`` (goal ≥ 80 % for the first
three misspecifications), the shared misfit and coherence C (engine.fit_verdict) and relative
RMS, the bias of R̂ and M̂*, and how often the sensitivity band (engine.sensitivity)
reaches the truth where the 95 % interval does not. Each fit's CPU time is printed
with and without the band.

    python benchmarks/fit_verdict.py                       # 16 cases per truth
    python benchmarks/fit_verdict.py --cases 40 --truths well coupling
    python benchmarks/fit_verdict.py --start-angles as_given
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import time
from collections import Counter
from dataclasses import dataclass, replace

import numpy as np

from engine.calibration import CASE_FORMATS, SESSION_LOAD_FRACTIONS
from engine.errors import LegpressError
from engine.fit import MeasuredLift, fit_lifts
from engine.fit_verdict import SHARED_MISFIT_LIMIT, goodness_of_fit
from engine.params import Athlete, FibreProperties, Lift, Machine
from engine.signal import analyze_bytes
from engine.synthetic import PhoneArtifacts, synthesize_set, write_recording

#: The truths: (coupling, τ₁/τ₂, start angle [deg], chair [kg], friction [N]).
TRUTHS: dict[str, tuple[str, float, float, float, float]] = {
    "well": ("thesis", 4.0, 70.0, 0.0, 0.0),
    "coupling": ("work-consistent", 4.0, 70.0, 0.0, 0.0),
    "tau6": ("thesis", 6.0, 70.0, 0.0, 0.0),
    "tau3": ("thesis", 3.0, 70.0, 0.0, 0.0),
    "angle+5": ("thesis", 4.0, 75.0, 0.0, 0.0),
    "angle-5": ("thesis", 4.0, 65.0, 0.0, 0.0),
    "chair40": ("thesis", 4.0, 70.0, 40.0, 0.0),
    "friction100": ("thesis", 4.0, 70.0, 0.0, 100.0),
}


@dataclass(frozen=True)
class Case:
    fast_fraction: float
    one_rm_kg: float
    fit: object | None
    shared_misfit: float
    coherence: float
    relative_rms: float
    seconds: float
    band_seconds: float
    error: str | None


def run_case(rng: np.random.Generator, index: int, truth: str, start_angles: str | None) -> Case:
    """One synthetic test day under ``truth``, fitted as the app fits it."""
    coupling, tau_ratio, angle, chair, friction = TRUTHS[truth]
    R = float(rng.uniform(0.05, 0.95))
    M = float(rng.uniform(130.0, 280.0))
    body_mass = float(rng.uniform(60.0, 100.0))
    rate = float(rng.uniform(50.0, 100.0))
    athlete = replace(Athlete(body_mass, M, R), fibres=FibreProperties(tau_ratio=tau_ratio))
    machine = Machine(chair_mass_kg=chair, friction_n=friction)
    lifts: list[MeasuredLift] = []
    for k, fraction in enumerate(SESSION_LOAD_FRACTIONS):
        load = round(fraction * M / 2.5) * 2.5
        n_reps = int(rng.integers(1, 5))
        artifacts = PhoneArtifacts.random(rng, sample_rate_hz=rate)
        try:
            recording = synthesize_set(
                athlete,
                machine,
                Lift(load, angle),
                n_reps=n_reps,
                artifacts=artifacts,
                rng=rng,
                coupling=coupling,
            )
            fmt = CASE_FORMATS[(index + k) % len(CASE_FORMATS)]
            analysis = analyze_bytes(write_recording(recording, fmt), filename=f"c{k}.csv")
        except LegpressError:
            continue
        lifts += [MeasuredLift.from_rep(rep, load) for rep in analysis.reps]
    if not lifts:
        return Case(R, M, None, math.nan, math.nan, math.nan, 0.0, 0.0, "no rep read back")
    started = time.process_time()
    try:
        options = {"start_angles": start_angles} if start_angles else {}
        fit = fit_lifts(lifts, body_mass_kg=body_mass, **options)
    except LegpressError as exc:
        return Case(R, M, None, math.nan, math.nan, math.nan, 0.0, 0.0, str(exc))
    seconds = time.process_time() - started
    from engine.sensitivity import sensitivity_band

    started = time.process_time()
    sensitivity_band(fit)
    band_seconds = time.process_time() - started
    goodness = goodness_of_fit(fit.reps, fit.rms_residual_m_s)
    return Case(
        R,
        M,
        fit,
        goodness.shared_misfit,
        goodness.coherence,
        goodness.relative_rms,
        seconds,
        band_seconds,
        None,
    )


def _inside(value: float, low: float, high: float) -> bool:
    return low <= value <= high


def report(truth: str, cases: list[Case]) -> None:
    fitted = [c for c in cases if c.fit is not None]
    n = len(fitted)
    if not n:
        print(f"-- {truth}: nothing fitted ({cases[0].error if cases else 'no cases'})")
        return
    poor = np.mean([c.fit.quality == "poor_fit" for c in fitted])
    coherence = np.array([c.coherence for c in fitted])
    shared = np.array([c.shared_misfit for c in fitted])
    rel = np.array([c.relative_rms for c in fitted])
    d_r = np.array([c.fit.fast_fraction.estimate - c.fast_fraction for c in fitted])
    d_m = np.array([c.fit.one_rm_kg.estimate / c.one_rm_kg - 1 for c in fitted])
    cover_r = np.mean([c.fit.fast_fraction.contains(c.fast_fraction) for c in fitted])
    cover_m = np.mean([c.fit.one_rm_kg.contains(c.one_rm_kg) for c in fitted])
    band_r = np.mean([_inside(c.fast_fraction, *_band(c.fit, "fast_fraction")) for c in fitted])
    band_m = np.mean([_inside(c.one_rm_kg, *_band(c.fit, "one_rm_kg")) for c in fitted])
    goal = "goal <= 5 %" if truth == "well" else "caught"
    print(f"-- {truth}: {n} fitted of {len(cases)}")
    print(f"   called poor_fit            {100 * poor:5.1f} %   ({goal})")
    print(
        f"   shared misfit median {np.nanmedian(shared):.4f}, "
        f"p95 {np.nanpercentile(shared, 95):.4f}, max {np.nanmax(shared):.4f} "
        f"(limit {SHARED_MISFIT_LIMIT})"
    )
    print(
        f"   coherence C median {np.nanmedian(coherence):.2f}, "
        f"p95 {np.nanpercentile(coherence, 95):.2f}"
        f"; relative RMS median {np.median(rel):.4f}, p95 {np.percentile(rel, 95):.4f}"
    )
    print(f"   R bias median {np.median(d_r):+.3f}, M* bias median {100 * np.median(d_m):+.1f} %")
    print(
        f"   truth inside: 95 % interval R {100 * cover_r:.0f} %, M* {100 * cover_m:.0f} %; "
        f"interval or sensitivity band R {100 * band_r:.0f} %, M* {100 * band_m:.0f} %"
    )
    widths = np.array(
        [
            (c.fit.sensitivity.fast_fraction[1] - c.fit.sensitivity.fast_fraction[0], *_pct(c.fit))
            for c in fitted
            if c.fit.sensitivity
        ]
    )
    if widths.size:
        print(
            f"   sensitivity band median width: R {np.median(widths[:, 0]):.2f}, "
            f"M* {np.median(widths[:, 1]):.1f} % of M̂*"
        )
    print(
        f"   fit CPU median {np.median([c.seconds for c in fitted]):.2f} s, of which the band "
        f"{np.median([c.band_seconds for c in fitted]):.2f} s"
    )
    print(f"   verdicts: {dict(Counter(str(c.fit.quality) for c in fitted))}")


def _pct(fit) -> tuple[float]:
    low, high = fit.sensitivity.one_rm_kg
    return (100 * (high - low) / fit.one_rm_kg.estimate,)


def _band(fit, which: str) -> tuple[float, float]:
    interval = getattr(fit, which)
    band = getattr(fit.sensitivity, which) if fit.sensitivity else (math.inf, -math.inf)
    return min(interval.ci95_low, band[0]), max(interval.ci95_high, band[1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=16, help="cases per truth")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--truths", nargs="+", choices=list(TRUTHS), default=list(TRUTHS))
    parser.add_argument(
        "--start-angles",
        choices=("from_travel", "as_given"),
        default=None,
        help="how the fit takes each rep's start angle (default: fit_lifts' default)",
    )
    args = parser.parse_args()
    print(
        f"fit_verdict: {args.cases} synthetic sessions per truth (seed {args.seed}), "
        f"start angles {args.start_angles or 'as fit_lifts does by default'}"
    )
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cpus, "
        f"python {platform.python_version()}"
    )
    for truth in args.truths:
        rng = np.random.default_rng(args.seed)  # the same athletes under every truth
        report(truth, [run_case(rng, i, truth, args.start_angles) for i in range(args.cases)])


if __name__ == "__main__":
    main()
