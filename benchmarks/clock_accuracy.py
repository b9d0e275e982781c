"""Velocity error of the clock step, per stamping class and rate (issue 11, item 2).

Acceleration of known velocity (pushes: smooth bumps of 0.5-1.5 m/s peak over 0.5-1.2 s,
each lowered again, with rests between) is sampled as a phone does: a hardware clock
(regular, or drifting as a random walk of its rate, or an irregular software timer), each
sample the mean acceleration over its interval, some samples dropped; then stamped (jitter,
delivery delay, batch delivery). Each recording goes through :func:`engine.clock.sample_grid`
and a plain cumulative sum (as :func:`engine.signal.integrate_samples`), anchored to zero in
the rest before each push. Printed per class and rate: the median, 95th percentile and
maximum of |peak velocity error| [%] and |mean velocity error over the push| [m/s], and how
often the recording was refused; the baseline in the same run is the clock step before
issue 11 (``baseline_grid``: a copy of the old ``regular_times`` and ``_clock_grid``).
Jitter levels are standard deviations in sample periods (uniform jitter of 0.3 periods
spans +-0.52 periods). Goals per rep: peak 1.5 % median / 5 % p95, mean 0.02 / 0.06 m/s.

    .venv/bin/python benchmarks/clock_accuracy.py            # ~3 min
    .venv/bin/python benchmarks/clock_accuracy.py --quick    # one seed per cell
"""

from __future__ import annotations

import argparse
import contextlib
import time
import tracemalloc
from collections.abc import Callable

import numpy as np
from scipy.optimize import isotonic_regression

from engine.clock import sample_grid
from engine.errors import RecordingError

GOALS = {"peak_median_pct": 1.5, "peak_p95_pct": 5.0, "mean_median": 0.02, "mean_p95": 0.06}
RATES_HZ = (25.0, 50.0, 100.0, 200.0, 500.0)
DURATION_S = 30.0
MAX_RATE_HZ = 500.0


# --- the truth ---------------------------------------------------------------------------


def _pushes(rng: np.random.Generator) -> list[tuple[float, float, float]]:
    """(start [s], duration [s], peak [m/s]) of each push, a lowering and a rest after it."""
    out, t = [], 2.0
    while t < DURATION_S - 6.0:
        duration, peak = rng.uniform(0.5, 1.2), rng.uniform(0.5, 1.5)
        out.append((t, duration, peak))
        t += duration + 0.4 + 1.8 * duration + rng.uniform(1.5, 3.0)
    return out


def _velocity(t: np.ndarray, pushes: list[tuple[float, float, float]]) -> np.ndarray:
    """Stack velocity [m/s]: each push a skewed sin² bump (slow start, quicker end), then a
    lowering of the same travel over 1.8 times as long, 0.4 s after the push."""
    v = np.zeros_like(t)
    for start, duration, peak in pushes:
        x = np.clip((t - start) / duration, 0.0, 1.0)
        v += peak * np.sin(np.pi * x**1.4) ** 2
        mean_push = peak * _mean_bump()
        down = 1.8 * duration
        y = np.clip((t - start - duration - 0.4) / down, 0.0, 1.0)
        v -= mean_push * duration / down / 0.5 * np.sin(np.pi * y) ** 2
    return v


def _mean_bump() -> float:
    x = np.linspace(0.0, 1.0, 100001)
    return float(np.mean(np.sin(np.pi * x**1.4) ** 2))


# --- the phone ---------------------------------------------------------------------------


def _sample_times(rate: float, clock: str, rng: np.random.Generator) -> np.ndarray:
    """True sample times [s] of the sensor's clock over the recording."""
    period = 1.0 / rate
    n = int(DURATION_S * rate)
    if clock == "irregular":  # a software timer: independent intervals of 0.5-1.5 periods
        return np.cumsum(rng.uniform(0.5, 1.5, n)) * period
    if clock == "drift":  # the rate a random walk, ~0.1 % over the recording
        walk = np.cumsum(rng.normal(0.0, 1e-3 / np.sqrt(n), n))
        return np.cumsum(period * (1.0 + walk))
    return np.arange(n) * period * (1.0 + rng.uniform(-0.015, 0.015))  # off its nominal rate


def _drops(n: int, rate: float, pushes, rng: np.random.Generator, heavy: bool) -> np.ndarray:
    """Kept samples: gaps of 1-20 samples (0.5 % of samples start one), and two long gaps of
    0.3-1.5 s in rests when ``heavy``."""
    keep = np.ones(n, dtype=bool)
    starts = np.flatnonzero(rng.uniform(size=n) < 0.005)
    for s in starts[(starts > 5) & (starts < n - 30)]:
        keep[s : s + rng.integers(1, 21)] = False
    if heavy:
        for start, duration, _ in pushes[:2]:
            gap_start = start + 2.8 * duration + 0.5
            keep[int(gap_start * rate) : int((gap_start + rng.uniform(0.3, 1.0)) * rate)] = False
    keep[:5] = keep[-5:] = True
    return keep


def _stamp(true: np.ndarray, period: float, stamping: str, level: float, rng) -> np.ndarray:
    """The stamps of every tick, in sample order (non-decreasing, as the readers require);
    a burst is delivered after its last tick, whether or not its samples are dropped."""
    n = true.size
    if stamping == "gauss":
        s = true + rng.normal(0.0, level * period, n)
    elif stamping == "uniform":
        s = true + rng.uniform(-1.0, 1.0, n) * level * period * np.sqrt(3.0)
    elif stamping == "delay":  # late by an exponential delivery delay
        s = true + rng.exponential(level * period, n)
    elif stamping == "batched":  # bursts of 1-10 samples, stamped on delivery (+1 us each)
        s = np.empty(n)
        i = 0
        while i < n:
            size = int(rng.integers(1, 11))
            j = min(i + size, n)
            delivered = true[j - 1] + rng.uniform(0.0, level * period)
            s[i:j] = delivered + 1e-6 * np.arange(j - i)
            i = j
    else:
        s = true.copy()
    return np.sort(s)


# --- the clock step before issue 11 (the baseline) ----------------------------------------


def baseline_regular_times(t_s: np.ndarray) -> tuple[np.ndarray, float, np.ndarray | None]:
    """``engine.clock.regular_times`` before issue 11 (its residual bounds reject the fit)."""
    median = float(np.median(np.diff(t_s)))
    if t_s.size < 3:
        return t_s, median, None
    period = _baseline_coherent_period(t_s[:400], median)
    n = min(400, t_s.size)
    phasor = np.mean(np.exp(2j * np.pi * (t_s[:n] - t_s[0]) / period))
    start = float(t_s[0] + period * np.angle(phasor) / (2 * np.pi))
    while True:
        k = _baseline_ticks(t_s[:n], start, period)
        period, start = np.polyfit(k, t_s[:n], 1)
        if n == t_s.size:
            break
        n = min(2 * n, t_s.size)
    for _ in range(3):
        settled = _baseline_ticks(t_s, start, period)
        if np.array_equal(settled, k):
            break
        k = settled
        period, start = np.polyfit(k, t_s, 1)
    fitted = start + period * k
    residual = t_s - fitted
    if np.std(residual) > 0.3 * period or np.max(np.abs(residual)) > 0.6 * period:
        return t_s, median, None
    return fitted - fitted[0], float(period), (k - k[0]).astype(np.int64)


def _baseline_coherent_period(t_s: np.ndarray, guess: float) -> float:
    trial = guess * (1.0 + np.linspace(-0.05, 0.05, 1001))
    phase = np.exp(2j * np.pi * (t_s - t_s[0])[None, :] / trial[:, None])
    return float(trial[int(np.argmax(np.abs(phase.mean(axis=1))))])


def _baseline_ticks(t_s: np.ndarray, start_s: float, period_s: float) -> np.ndarray:
    steps = np.arange(t_s.size)
    return np.round(isotonic_regression((t_s - start_s) / period_s - steps).x) + steps


def _baseline_correlation(t_s: np.ndarray) -> float:
    d = np.diff(t_s)
    median = float(np.median(d))
    x = d - median
    pairs = (d[1:] < 1.5 * median) & (d[:-1] < 1.5 * median)
    spread = float(np.sum((x[:-1] ** 2)[pairs]))
    return float(np.sum((x[1:] * x[:-1])[pairs]) / spread) if spread > 0 else 0.0


def baseline_grid(t_s: np.ndarray, acc: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """``engine.signal._clock_grid`` before issue 11: (grid [s], acc, rate [Hz])."""
    distinct = np.concatenate(([True], np.diff(t_s) > 0))  # engine.recordings drops these
    t_s, acc = t_s[distinct] - t_s[distinct][0], acc[distinct]
    t_regular, period, ticks = baseline_regular_times(t_s)
    if ticks is None and _baseline_correlation(t_s) < -0.2:
        raise RecordingError("too irregular")
    fs = min(1.0 / period, MAX_RATE_HZ)
    if t_regular[-1] * fs > 4 * t_s.size + 1000:
        raise RecordingError("mostly gaps")
    on_clock = ticks is not None and fs == 1.0 / period
    if on_clock:
        grid = np.arange(int(ticks[-1]) + 1) / fs
    else:
        grid = np.arange(0.0, t_regular[-1] + 0.5 / fs, 1.0 / fs)
        grid = grid[grid <= t_regular[-1]]
    return grid, np.interp(grid, t_regular, acc), fs


def new_grid(t_s: np.ndarray, acc: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    grid = sample_grid(t_s - t_s[0], acc, MAX_RATE_HZ)
    return grid.t_s, grid.acc_m_s2, grid.rate_hz


def oracle_grid(t_s: np.ndarray, acc: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """The floor: handed the true sample times (on the clock: true ticks, dropped ones filled
    by the same interpolation), what the drops and the sampling alone cost."""
    return new_grid(t_s, acc)


# --- one recording -----------------------------------------------------------------------


def errors(
    grid_fn: Callable,
    rate: float,
    clock: str,
    stamping: str,
    level: float,
    drops: str,
    seed: int,
) -> tuple[list[float], list[float]] | None:
    """|peak error| [%] and |mean velocity error| [m/s] of each push, or None if refused."""
    rng = np.random.default_rng(seed)
    pushes = _pushes(rng)
    true = _sample_times(rate, clock, rng)
    edges = np.concatenate(([1.5 * true[0] - 0.5 * true[1]], 0.5 * (true[1:] + true[:-1])))
    edges = np.concatenate((edges, [1.5 * true[-1] - 0.5 * true[-2]]))
    if clock == "irregular":  # a timer's sample is the mean since the one before
        edges = np.concatenate(([true[0] - (true[1] - true[0])], true))
    v_edges = _velocity(edges, pushes)
    acc = np.diff(v_edges) / np.diff(edges)  # the mean acceleration over each interval
    keep = _drops(true.size, rate, pushes, rng, heavy=drops == "long") if drops else None
    if keep is None:
        keep = np.ones(true.size, dtype=bool)
    stamps = _stamp(true, 1.0 / rate, stamping, level, rng)[keep]
    if grid_fn is oracle_grid:
        stamps = true[keep]
    try:
        grid, a, fs = grid_fn(stamps, acc[keep])
    except RecordingError:
        return None
    v = np.cumsum(a) / fs
    t_v = true[keep][0] + grid + 0.5 / fs  # the velocity at each interval's end
    peaks, means = [], []
    for start, duration, peak in pushes:
        before = (t_v > start - 0.6) & (t_v < start - 0.1)
        anchor = float(np.mean(v[before])) if before.any() else 0.0
        window = (t_v > start - 0.1) & (t_v < start + duration + 0.1)
        peaks.append(100.0 * abs(float(np.max(v[window])) - anchor - peak) / peak)
        fine = np.linspace(start, start + duration, 400)
        est = np.interp(fine, t_v, v) - anchor
        means.append(abs(float(np.mean(est)) - peak * _MEAN_BUMP))
    return peaks, means


_MEAN_BUMP = _mean_bump()

#: (label, clock, stamping, jitter levels [periods], drops: "" none, "short" gaps of 1-20
#: samples, "long" those and two long gaps in rests) benchmarked. The clock runs 1.5 % off
#: its nominal rate at most (98.7 Hz for "100 Hz"), drifting in the "drift" class.
CLASSES = [
    ("gauss", "regular", "gauss", (0.0, 0.2, 0.3, 0.4, 0.5), ""),
    ("uniform", "regular", "uniform", (0.2, 0.3, 0.4, 0.5), ""),
    ("delay", "regular", "delay", (0.2, 0.3, 0.5), ""),
    ("gauss+drops", "regular", "gauss", (0.2, 0.3), "long"),
    ("batched", "regular", "batched", (0.1, 1.0), ""),
    ("batched+drops", "regular", "batched", (0.1, 1.0), "short"),
    ("drift+drops", "drift", "gauss", (0.2, 0.3), "short"),
    ("irregular", "irregular", "none", (0.0,), ""),
    ("irregular+jitter", "irregular", "gauss", (0.25, 0.5, 1.0), ""),
    ("gauss beyond", "regular", "gauss", (0.75, 1.0, 1.5), ""),
]


def hour_throughput() -> None:
    """Time (CPU and wall) and peak memory of the clock step on an hour at 500 Hz."""
    rng = np.random.default_rng(0)
    n = int(3600 * 500.0)
    true = np.arange(n) / 500.0
    keep = rng.uniform(size=n) >= 0.01
    stamps = np.sort(true + rng.normal(0.0, 0.3 / 500.0, n))[keep]
    acc = rng.normal(size=(stamps.size, 3))
    for name, fn in (("baseline", baseline_grid), ("new", new_grid)):
        cpu, wall = time.process_time(), time.perf_counter()
        try:
            fn(stamps, acc[:, 0] if name == "baseline" else acc)
            outcome = "analysed"
        except RecordingError:
            outcome = "refused"
        cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
        tracemalloc.start()
        with contextlib.suppress(RecordingError):
            fn(stamps, acc[:, 0] if name == "baseline" else acc)
        peak = tracemalloc.get_traced_memory()[1] / 1e6
        tracemalloc.stop()
        print(
            f"1 h at 500 Hz ({stamps.size} samples x 3 axes, jitter 0.3, 1 % dropped) {name}: "
            f"{outcome}, {cpu:.2f} s CPU, {wall:.2f} s wall, {peak:.0f} MB peak (tracemalloc)"
        )


def _row(label: str, values: list[float], refused: int, total: int, scale: str) -> str:
    if not values:
        return f"{label:<44} {'-':>7} {'-':>7} {'-':>7}   refused {refused}/{total}"
    a = np.asarray(values)
    return (
        f"{label:<44} {np.median(a):7{scale}} {np.percentile(a, 95):7{scale}} "
        f"{a.max():7{scale}}   refused {refused}/{total}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="one seed per cell")
    args = parser.parse_args()
    seeds = range(1) if args.quick else range(4)
    started = time.perf_counter()
    print(f"{'class, jitter [periods], rate':<44} {'median':>7} {'p95':>7} {'max':>7}")
    paths = (("baseline", baseline_grid), ("new", new_grid), ("oracle", oracle_grid))
    for label, clock, stamping, levels, drops in CLASSES:
        for level in levels:
            for rate in RATES_HZ:
                for name, fn in paths:
                    peaks, means, refused, total = [], [], 0, 0
                    for seed in seeds:
                        total += 1
                        got = errors(
                            fn, rate, clock, stamping, level, drops, 1000 * seed + int(rate)
                        )
                        if got is None:
                            refused += 1
                            continue
                        peaks += got[0]
                        means += got[1]
                    head = f"{label} {level:g} @{rate:g} Hz {name}"
                    print(_row(head + " peak %", peaks, refused, total, ".2f"))
                    print(_row(head + " mean m/s", means, refused, total, ".3f"))
    hour_throughput()
    print(f"goals: {GOALS}; {time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
