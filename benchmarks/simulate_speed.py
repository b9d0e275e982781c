"""Throughput and accuracy of the batched simulator against a loop of solve_ivp calls.

Issue 2, item 7: ≥ 5,000 lifts/s on one core and ≥ 50× a loop of
``scipy.integrate.solve_ivp`` calls on the same cases, at the accuracy of item
4 (within 0.2 % of peak velocity and 1 ms of time to peak of Radau, rtol 1e-9,
over R ∈ [0, 1], loads 20-95 % of M*, body mass 50-120 kg, limb length
0.40-0.55 m). Both sides run here, in one process, on the same cases; times
are medians over repeats. numpy's element-wise kernels run on one core.

    python benchmarks/simulate_speed.py            # modest default (about a minute)
    python benchmarks/simulate_speed.py --full     # the full accuracy grid (several minutes)
"""

from __future__ import annotations

import argparse
import itertools
import os
import pathlib
import platform
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

from engine.dynamics import jacobian, rhs
from engine.params import Athlete, Lift, Machine, nondimensionalise
from engine.simulate import simulate, simulate_batch


def _cases(n: int, seed: int = 0) -> dict[str, np.ndarray]:
    """A mix of athletes and loads spanning item 4's ranges."""
    rng = np.random.default_rng(seed)
    bm = rng.uniform(50, 120, n)
    m_star = bm * rng.uniform(1.5, 3.0, n)
    return {
        "fast_fraction": rng.uniform(0, 1, n),
        "one_rm_kg": m_star,
        "load_kg": m_star * rng.uniform(0.20, 0.95, n),
        "body_mass_kg": bm,
        "limb_length_m": rng.uniform(0.40, 0.55, n),
    }


def _solve_ivp_lift(case: dict[str, float], rtol: float, atol: float):
    """One lift with a bare solve_ivp call (Radau, analytic Jacobian, end events)."""
    athlete = Athlete(
        case["body_mass_kg"],
        case["one_rm_kg"],
        case["fast_fraction"],
        limb_length_m=case["limb_length_m"],
    )
    p = nondimensionalise(athlete, Machine(), Lift(case["load_kg"]))

    def lockout(t, y, *_):
        return y[0]

    def stall(t, y, *_):
        return -y[1]

    lockout.terminal = stall.terminal = True
    lockout.direction = stall.direction = -1
    return solve_ivp(
        rhs,
        (0.0, 200.0),
        [p.phi0_rad, 0.0, 1.0, 0.0],
        method="Radau",
        args=(p, "thesis"),
        jac=jacobian,
        rtol=rtol,
        atol=atol,
        events=(lockout, stall),
    )


def _throughput(n: int, repeats: int) -> tuple[float, float]:
    """Lifts per second of wall time and of this process's CPU time (medians)."""
    cases = _cases(n)
    simulate_batch(**{k: v[:50] for k, v in cases.items()})  # warm-up
    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        batch = simulate_batch(**cases)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    assert batch.finished.all() and not batch.failed.any()
    return n / statistics.median(wall), n / statistics.median(cpu)


def _loop(n: int, rtol: float, atol: float) -> tuple[float, float]:
    cases = _cases(n)
    wall, cpu = [], []
    for i in range(n):
        case = {k: float(v[i]) for k, v in cases.items()}
        t0, c0 = time.perf_counter(), time.process_time()
        sol = _solve_ivp_lift(case, rtol, atol)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        assert sol.status == 1, sol.message
    return 1.0 / statistics.median(wall), 1.0 / statistics.median(cpu)


def _accuracy(full: bool) -> tuple[float, float, int]:
    if full:
        grid = (
            np.linspace(0, 1, 6),
            np.linspace(0.20, 0.95, 6),
            np.linspace(50, 120, 4),
            np.linspace(0.40, 0.55, 4),
            (1.5, 3.0),
        )
    else:
        grid = ((0.0, 0.5, 1.0), (0.2, 0.5, 0.8, 0.95), (50.0, 120.0), (0.40, 0.55), (2.0,))
    cases = np.array(list(itertools.product(*grid)))
    R, frac, bm, L, strength = cases.T
    m_star = strength * bm
    batch = simulate_batch(
        fast_fraction=R, one_rm_kg=m_star, load_kg=frac * m_star, body_mass_kg=bm, limb_length_m=L
    )
    rel, dt = [], []
    for i in range(len(cases)):
        ref = simulate(
            Athlete(bm[i], m_star[i], R[i], limb_length_m=L[i]),
            Machine(),
            Lift(frac[i] * m_star[i]),
            rtol=1e-9,
            atol=1e-12,
        ).metrics
        rel.append(abs(batch.peak_velocity_m_s[i] / ref.peak_velocity_m_s - 1))
        dt.append(abs(batch.time_to_peak_s[i] - ref.time_to_peak_s))
    return max(rel), max(dt), len(cases)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="full accuracy grid (1152 lifts)")
    parser.add_argument("--lifts", type=int, default=5000, help="batch size for throughput")
    parser.add_argument("--loop-lifts", type=int, default=40, help="solve_ivp calls timed")
    parser.add_argument("--repeats", type=int, default=5, help="batch repeats (median)")
    args = parser.parse_args()

    cpuinfo = pathlib.Path("/proc/cpuinfo")
    lines = cpuinfo.read_text().splitlines() if cpuinfo.exists() else []
    cpu = next(
        (ln.split(":", 1)[1].strip() for ln in lines if "model name" in ln),
        platform.processor(),
    )
    print(
        f"machine: {cpu}; {os.cpu_count()} cores; Python {platform.python_version()}; "
        f"numpy {np.__version__}; OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}"
    )
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"load average at start: {load:.1f} (other processes share the cores; the CPU-time "
        "figures count this process only)"
    )
    batch_rate, batch_cpu = _throughput(args.lifts, args.repeats)
    ref_rate, ref_cpu = _loop(args.loop_lifts, rtol=1e-9, atol=1e-12)
    loose_rate, loose_cpu = _loop(args.loop_lifts, rtol=1e-6, atol=1e-9)
    print(
        f"batched simulate_batch (dt 2 ms), {args.lifts} lifts: {batch_rate:,.0f} lifts/s wall, "
        f"{batch_cpu:,.0f} lifts/s CPU (median of {args.repeats})"
    )
    for name, wall, cpu in (
        ("Radau rtol 1e-9 (reference)", ref_rate, ref_cpu),
        ("Radau rtol 1e-6", loose_rate, loose_cpu),
    ):
        print(
            f"loop of solve_ivp {name}, {args.loop_lifts} lifts: {wall:,.1f} lifts/s wall, "
            f"{cpu:,.1f} CPU -> batch is {batch_rate / wall:,.0f}x (wall), "
            f"{batch_cpu / cpu:,.0f}x (CPU)"
        )
    small = min(500, args.lifts)
    small_rate, small_cpu = _throughput(small, args.repeats)
    print(
        f"  (per-step overhead: with {small} lifts per call {small_rate:,.0f} lifts/s wall, "
        f"{small_cpu:,.0f} CPU)"
    )
    rel, dt, n = _accuracy(args.full)
    print(
        f"accuracy vs Radau rtol 1e-9 over {n} lifts: max |peak velocity error| "
        f"{100 * rel:.3f} % (goal 0.2 %), max |time-to-peak error| {1e3 * dt:.3f} ms (goal 1 ms)"
    )
    goals = batch_rate >= 5000 and batch_rate / loose_rate >= 50 and rel <= 2e-3 and dt <= 1e-3
    print("goals met" if goals else "GOALS NOT MET")


if __name__ == "__main__":
    main()
