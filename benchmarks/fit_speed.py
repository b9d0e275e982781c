"""Speed of fit_lifts on one test day, side by side with a naive baseline.

Issue 4, item 5: one session (3 loads at about 50/70/85 % of M*, 3 reps each,
read from synthetic phone files by the signal chain) must fit in <= 0.5 s
median on one core, intervals included. The baseline, run here on the same
sessions: ``scipy.optimize.least_squares`` (trf, 2-point finite differences,
bounds R in [0, 1] and M* above the feasibility bound) over R, M* and every
rep's start-time offset, from a mid-range start (R = 0.5, M* at the geometric
middle of the fitter's search range, offsets 0), each evaluation integrating
every load with ``solve_ivp`` (Radau via engine.simulate.simulate, rtol 1e-6;
evaluations that only move an offset reuse the last integration). It fits
the same residuals (same fit windows) and gives no intervals. A baseline
optimum is "worse" when its sum of squares, re-evaluated by the fitter's own
objective, exceeds the fitter's by more than 1 %.

Times are medians; wall time and CPU time (time.process_time) of this
process are both shown: the machine is shared, so CPU time is the fairer
figure for "one core". numpy's element-wise kernels run on one core.

Measured (issue 12 follow-up; 4 sessions, seed 4, the tree before and after run back to back
on a shared 2-core machine at load 6-8.5): fit_lifts 1.119 -> 0.384 s CPU median, of which
the sensitivity band 0.123 -> 0.058 s; the least of 3 runs per session over 12 sessions, load
4-5: 1.102 -> 0.301 s. The start-angle passes had made the fit 3 full
searches and 3 stage-5 evaluations (0.43 -> 1.4 s); now: a step of the batched simulator
costs about 90 numpy calls instead of 200, the passes start where the last one ended, and
stage 5 runs once (engine.fit, stage 6).

    python benchmarks/fit_speed.py            # 4 sessions (the baseline takes ~20 s CPU each)
    python benchmarks/fit_speed.py --full     # 12 sessions
"""

from __future__ import annotations

import argparse
import math
import os
import pathlib
import platform
import statistics
import tempfile
import time

import numpy as np
from scipy.optimize import least_squares

from engine.calibration import CASE_FORMATS
from engine.domain import LIMB_LENGTH_M, MOMENT_ARM_RATIO
from engine.errors import LegpressError
from engine.fit import DEFAULT_MACHINE, MeasuredLift, _setup, fit_lifts
from engine.params import Athlete, Lift
from engine.sensitivity import sensitivity_band
from engine.signal import analyze_bytes
from engine.simulate import simulate
from engine.synthetic import PhoneArtifacts, synthesize_set, write_recording


def session(rng: np.random.Generator, folder: pathlib.Path, index: int):
    """A 3-load, 3-reps-per-load synthetic session read back from phone files."""
    R, M, bm = rng.uniform(0.1, 0.9), rng.uniform(140, 260), rng.uniform(60, 100)
    athlete = Athlete(bm, M, R)
    lifts = []
    for k, fraction in enumerate((0.5, 0.7, 0.85)):
        load = round(fraction * M / 2.5) * 2.5
        rec = synthesize_set(
            athlete,
            DEFAULT_MACHINE,
            Lift(load),
            n_reps=3,
            artifacts=PhoneArtifacts.random(rng, sample_rate_hz=100.0),
            rng=rng,
        )
        path = folder / f"s{index}-{k}.csv"
        path.write_bytes(write_recording(rec, CASE_FORMATS[(index + k) % len(CASE_FORMATS)]))
        lifts += [MeasuredLift.from_rep(r, load) for r in analyze_bytes(path.read_bytes()).reps]
    return R, M, bm, lifts


def baseline(lifts, body_mass_kg: float):
    """least_squares over (R, M*, offsets) with solve_ivp in every evaluation."""
    setup = _setup(lifts, body_mass_kg, LIMB_LENGTH_M, MOMENT_ARM_RATIO, DEFAULT_MACHINE)
    reps = setup.reps
    m_low = math.exp(setup.log_m_low)
    cache: dict[tuple[float, float], list] = {}

    def curves(R: float, M: float):
        key = (R, M)
        if key not in cache:
            cache.clear()
            out = []
            for load, knee in zip(setup.loads_kg, setup.knees_deg, strict=True):
                athlete = Athlete(body_mass_kg, M, R)
                try:
                    tr = simulate(
                        athlete,
                        DEFAULT_MACHINE,
                        Lift(load, knee),
                        rtol=1e-6,
                        atol=1e-8,
                        max_duration_s=setup.max_duration_s + 5,
                    )
                    out.append((tr.t_s, tr.v_m_s))
                except LegpressError:
                    out.append((np.array([0.0, 1.0]), np.zeros(2)))
            cache[key] = out
        return cache[key]

    def residuals(x):
        R, M, offsets = x[0], x[1], x[2:]
        model = curves(float(R), float(M))
        res = []
        for i in range(reps.n_reps):
            t = reps.t_s[i][reps.mask[i]]
            tm, vm = model[reps.condition[i]]
            pred = np.interp(t - offsets[i], tm, vm, left=0.0, right=0.0)
            res.append(reps.v_m_s[i][reps.mask[i]] - pred)
        return np.concatenate(res)

    x0 = np.r_[0.5, m_low * math.sqrt(8.0), np.zeros(reps.n_reps)]
    lower = np.r_[0.0, m_low, np.full(reps.n_reps, -0.4)]
    upper = np.r_[1.0, np.inf, np.full(reps.n_reps, 1.0)]
    sol = least_squares(
        residuals,
        x0,
        bounds=(lower, upper),
        x_scale=np.r_[0.1, 10.0, np.full(reps.n_reps, 0.01)],
        method="trf",
    )
    return float(sol.x[0]), float(sol.x[1]), setup


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="12 sessions")
    parser.add_argument("--sessions", type=int, default=None)
    parser.add_argument("--seed", type=int, default=4)
    args = parser.parse_args()
    n = args.sessions or (12 if args.full else 4)
    rng = np.random.default_rng(args.seed)
    with tempfile.TemporaryDirectory() as tmp:
        sessions = [session(rng, pathlib.Path(tmp), i) for i in range(n)]
    fit_lifts(sessions[0][3], body_mass_kg=sessions[0][2])  # warm-up (imports, caches)
    fast_wall, fast_cpu, base_wall, base_cpu, worse, d_r = [], [], [], [], 0, []
    band_cpu: list[float] = []
    for _, _, bm, lifts in sessions:
        w, c = time.perf_counter(), time.process_time()
        fit = fit_lifts(lifts, body_mass_kg=bm)
        fast_wall.append(time.perf_counter() - w)
        fast_cpu.append(time.process_time() - c)
        c = time.process_time()  # the sensitivity band fit_lifts computed, timed on its own
        sensitivity_band(fit)
        band_cpu.append(time.process_time() - c)
        w, c = time.perf_counter(), time.process_time()
        R_b, M_b, setup = baseline(lifts, bm)
        base_wall.append(time.perf_counter() - w)
        base_cpu.append(time.process_time() - c)
        if fit.excluded:  # compare on the same reps
            keep = [i for i in range(len(lifts)) if i not in {e.index for e in fit.excluded}]
            setup = _setup(
                [lifts[i] for i in keep], bm, LIMB_LENGTH_M, MOMENT_ARM_RATIO, DEFAULT_MACHINE
            )
        est = np.array([fit.fast_fraction.estimate, R_b]), np.array([fit.one_rm_kg.estimate, M_b])
        sse, _, _ = setup.sse(*est, 2e-3)
        worse += bool(sse[1] > 1.01 * sse[0] + 1e-9)
        d_r.append(abs(R_b - fit.fast_fraction.estimate))
    med = statistics.median
    print(
        f"fit_speed: {n} sessions of 3 loads x 3 reps (seed {args.seed}), "
        f"median reps fitted {med(len(s[3]) for s in sessions)}"
    )
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cpus, "
        f"python {platform.python_version()}, load average {os.getloadavg()[0]:.1f}"
    )
    print(
        f"fit_lifts (grid + profile + intervals): median {med(fast_wall):.3f} s wall, "
        f"{med(fast_cpu):.3f} s CPU   (goal <= 0.5 s)"
    )
    print(
        f"  of which the sensitivity band (engine.sensitivity): median {med(band_cpu):.3f} s CPU; "
        f"fit without it {med(f - b for f, b in zip(fast_cpu, band_cpu, strict=True)):.3f} s CPU"
    )
    print(
        f"naive baseline (least_squares + solve_ivp, no intervals): median "
        f"{med(base_wall):.2f} s wall, {med(base_cpu):.2f} s CPU"
    )
    print(
        f"speed ratio (baseline / fit_lifts, CPU): {med(base_cpu) / med(fast_cpu):.1f}x   "
        f"(wall: {med(base_wall) / med(fast_wall):.1f}x; goal >= 20x)"
    )
    print(
        f"baseline in a worse optimum (SSE > 1.01 x fit_lifts'): {worse}/{n}; "
        f"median |R_baseline - R_fit| {med(d_r):.3f}"
    )


if __name__ == "__main__":
    main()
