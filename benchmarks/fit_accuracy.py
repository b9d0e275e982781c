"""Accuracy and interval coverage of fit_lifts, end to end from synthetic phone files.

Issue 4, items 2 and 3: sessions of 3 loads (about 50/70/85 % of M*), 1-4 reps
each, 50-100 Hz, phone artifacts over issue 3's ranges (noise 0.03-0.2 m/s²,
offsets <= 0.1 m/s², tilt <= 30°, jitter, dropped samples, touchdown ringing,
±4° knee-angle variation between reps), each set written as a phone export
(phyphox, Sensor Logger, Physics Toolbox, SensorLog, generic CSV in turn), read
back by the signal chain and fitted knowing only the nominal loads, 70° and the
body mass (engine.calibration). Prints median |M* error| (%), median |R error|,
median R interval width, and the coverage of the 95 % intervals of R and M*
(with a Wilson 95 % interval of the coverage itself), beside the load-velocity
profile's 1RM error (against the true 1RM from 70°) for comparison.

    python benchmarks/fit_accuracy.py            # 40 cases (a few minutes)
    python benchmarks/fit_accuracy.py --full     # 200 cases
"""

from __future__ import annotations

import argparse
import math
import os
import platform

from engine.calibration import run_cases, summarize


def wilson(p: float, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a proportion."""
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="200 cases")
    parser.add_argument("--cases", type=int, default=None, help="number of cases")
    parser.add_argument("--seed", type=int, default=2026)
    args = parser.parse_args()
    n = args.cases or (200 if args.full else 40)
    cases = run_cases(n, args.seed)
    s = summarize(cases)
    failed = [c.error for c in cases if c.fit is None]
    print(f"fit_accuracy: {s.n_cases} synthetic sessions (seed {args.seed}), {s.n_fitted} fitted")
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cpus, "
        f"python {platform.python_version()}"
    )
    print(f"median |M* error|            {s.median_abs_one_rm_error_pct:6.2f} %   (goal <= 3 %)")
    print(f"median |R error|             {s.median_abs_r_error:6.3f}")
    print(f"median R interval width     {s.median_r_width:6.3f}")
    print(f"median M* interval width    {s.median_one_rm_width_pct:6.2f} % of M*")
    for name, cov in (("R", s.coverage_r), ("M*", s.coverage_one_rm)):
        lo, hi = wilson(cov, s.n_fitted)
        print(
            f"coverage of 95 % {name:<2} interval {100 * cov:6.1f} %   "
            f"(Wilson 95 %: {100 * lo:.1f}-{100 * hi:.1f} %; goal 90-98 %)"
        )
    print(
        f"  same intervals at half width: R {100 * s.coverage_r_half_width:.1f} %, "
        f"M* {100 * s.coverage_one_rm_half_width:.1f} %"
    )
    print(
        f"load-velocity profile 1RM (MVT 0.21 m/s) vs true 1RM from 70°: median |error| "
        f"{s.median_abs_lv_error_pct:.1f} %"
    )
    print(f"quality verdicts: {s.quality_counts}")
    print(f"median fit CPU time: {s.median_fit_cpu_s:.3f} s")
    if failed:
        print(f"not fitted ({len(failed)}): {failed[:3]}")


if __name__ == "__main__":
    main()
