"""The sensor clock under jittered, batched and drifting timestamps (engine.clock).

Each recording is built as a phone makes it: a regular hardware clock (or an irregular
software timer), each sample the mean acceleration over its interval, then stamped late or
jittered; the grid's plain cumulative sum must give the pushes' velocity within the goals
of issue 11 (per rep: peak error <= 1.5 % median and 5 % at worst here, mean velocity error
<= 0.02 m/s median and 0.06 m/s at worst).
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from engine.clock import (
    JITTERED_CORRELATION,
    find_clock,
    interval_correlation,
    regular_times,
    sample_grid,
)
from engine.errors import RecordingError
from engine.params import Athlete, Lift, Machine
from engine.signal import analyze_bytes
from engine.synthetic import PhoneArtifacts, synthesize_set
from engine.synthetic_writers import write_recording

#: Jitter [periods] of the heaviest recordings of the signal benchmark (it draws 0-0.2).
HEAVY_JITTER = 0.19
#: (start [s], duration [s], peak velocity [m/s]) of the pushes of every test recording.
PUSHES = ((2.0, 0.6, 0.6), (6.0, 0.9, 1.2), (11.0, 1.2, 0.9), (16.0, 0.5, 1.5), (21.0, 0.8, 1.0))


def _velocity(t: np.ndarray, pushes=PUSHES) -> np.ndarray:
    """Stack velocity [m/s]: skewed sin² pushes, each lowered again 0.4 s after it."""
    v = np.zeros_like(t)
    for start, duration, peak in pushes:
        x = np.clip((t - start) / duration, 0.0, 1.0)
        v += peak * np.sin(np.pi * x**1.4) ** 2
        y = np.clip((t - start - duration - 0.4) / (1.8 * duration), 0.0, 1.0)
        v -= 0.58 * peak * np.sin(np.pi * y) ** 2  # the travel of the push, down again
    return v


def _phone(true_s: np.ndarray, keep: np.ndarray | None = None, pushes=PUSHES):
    """Samples at ``true_s`` [s], each the mean acceleration over its interval (m/s², N x 1)."""
    mid = 0.5 * (true_s[1:] + true_s[:-1])
    edges = np.concatenate(([2 * true_s[0] - mid[0]], mid, [2 * true_s[-1] - mid[-1]]))
    v = _velocity(edges, pushes)
    acc = (np.diff(v) / np.diff(edges))[:, None]
    return acc if keep is None else acc[keep]


def _errors(grid, t0_s: float, pushes=PUSHES, tick_times_s=None) -> tuple[np.ndarray, np.ndarray]:
    """|peak error| [%] and |mean velocity error| [m/s] per push of a grid whose 0 is at
    true time ``t0_s`` (or whose points are at ``tick_times_s``), after a plain cumulative
    sum anchored in the rest before each push."""
    v = np.cumsum(grid.acc_m_s2[:, 0]) / grid.rate_hz
    t_v = (t0_s + grid.t_s if tick_times_s is None else tick_times_s) + 0.5 / grid.rate_hz
    peaks, means = [], []
    for start, duration, peak in pushes:
        anchor = np.mean(v[(t_v > start - 0.6) & (t_v < start - 0.1)])
        window = (t_v > start - 0.1) & (t_v < start + duration + 0.1)
        peaks.append(100 * abs(v[window].max() - anchor - peak) / peak)
        fine = np.linspace(start, start + duration, 400)
        means.append(abs(np.mean(np.interp(fine, t_v, v) - anchor - _velocity(fine, pushes))))
    return np.array(peaks), np.array(means)


def _assert_within_goals(grid, t0_s: float, pushes=PUSHES, tick_times_s=None) -> None:
    peaks, means = _errors(grid, t0_s, pushes, tick_times_s)
    assert np.median(peaks) <= 1.5 and peaks.max() <= 5.0, peaks
    assert np.median(means) <= 0.02 and means.max() <= 0.06, means


def _jitter(rng, n: int, kind: str, periods: float) -> np.ndarray:
    """Jitter of standard deviation ``periods`` (uniform: +-1.73 times that)."""
    if kind == "gauss":
        return rng.normal(0.0, periods, n)
    return rng.uniform(-1.0, 1.0, n) * periods * np.sqrt(3.0)


# --- the cases of issue 11 --------------------------------------------------------------


def test_ordinary_jitter_at_200_hz_is_analysed_on_the_clock():
    """200 Hz stamped with Gaussian jitter of 1 ms (0.2 periods) over 30 s: before issue 11
    the clock fit rejected itself (its largest residual, 3.5 sigma, passed 0.6 periods) and
    the file was refused as "too irregular to trust", in every one of these seeds."""
    for seed in range(5):
        rng = np.random.default_rng(seed)
        true = np.arange(6000) * 0.005
        stamps = np.sort(true + rng.normal(0.0, 0.001, true.size))
        ticks = regular_times(stamps)[2]  # what engine.signal calls today
        assert ticks is not None, f"seed {seed}: clock lost"
        np.testing.assert_array_equal(ticks, np.arange(true.size))
        grid = sample_grid(stamps, _phone(true), max_rate_hz=500.0)
        assert grid.clock == "regular" and grid.rate_hz == pytest.approx(200.0, rel=1e-5)
        assert grid.jitter_periods == pytest.approx(0.2, abs=0.02)
        assert not grid.missing.any()
        _assert_within_goals(grid, true[0])


@pytest.mark.parametrize("rate", [25.0, 200.0, 500.0])
@pytest.mark.parametrize("periods", [0.2, 0.3])
@pytest.mark.parametrize("kind", ["gauss", "uniform"])
def test_jitter_up_to_03_periods_is_analysed_within_the_goals(kind, periods, rate):
    """Gaussian or uniform jitter of 0.2-0.3 periods (standard deviation; uniform 0.3 spans
    +-0.52 periods) at 25-500 Hz over 30 s, the stamps sorted as the phone wrote them."""
    rng = np.random.default_rng(int(rate) + int(100 * periods))
    true = np.arange(int(30 * rate)) / rate
    stamps = np.sort(true + _jitter(rng, true.size, kind, periods) / rate)
    grid = sample_grid(stamps, _phone(true), max_rate_hz=500.0)
    assert grid.clock == "regular"
    assert grid.rate_hz == pytest.approx(rate, rel=1e-4)
    assert abs(grid.t_s.size - true.size) <= 1  # every tick found (an end may gain one)
    _assert_within_goals(grid, true[0])


def test_a_rate_off_its_nominal_value_is_found():
    """A "100 Hz" phone whose clock runs at 98.7 Hz, jitter 0.25 periods: the grid runs at
    98.7 Hz (at 100 Hz every velocity would be 1.3 % short)."""
    rng = np.random.default_rng(4)
    true = np.arange(3000) / 98.7
    stamps = np.sort(true + rng.normal(0.0, 0.25 / 98.7, true.size))
    grid = sample_grid(stamps, _phone(true), max_rate_hz=500.0)
    assert grid.rate_hz == pytest.approx(98.7, rel=1e-4)
    _assert_within_goals(grid, true[0])


def test_dropped_samples_are_missing_ticks():
    """Gaps of 1-20 samples (0.5 % of samples start one) and two long gaps in rests, 200 Hz,
    jitter 0.3 periods: each dropped sample is a missing tick, filled, and the rest kept."""
    rng = np.random.default_rng(11)
    rate = 200.0
    true = np.arange(int(30 * rate)) / rate
    keep = np.ones(true.size, dtype=bool)
    for start in np.flatnonzero(rng.uniform(size=true.size) < 0.005)[1:-1]:
        keep[start : start + rng.integers(1, 21)] = False
    keep[int(4.5 * rate) : int(5.3 * rate)] = False  # rests: 0.8 s and 0.5 s missing
    keep[int(14.0 * rate) : int(14.5 * rate)] = False
    keep[:5] = keep[-5:] = True
    stamps = np.sort(true + rng.normal(0.0, 0.3 / rate, true.size))[keep]
    grid = sample_grid(stamps, _phone(true, keep), max_rate_hz=500.0)
    assert grid.clock == "regular"
    assert grid.missing.sum() == pytest.approx(np.count_nonzero(~keep), abs=2)
    assert abs(grid.t_s.size - true.size) <= 1  # an end may gain a tick
    dropped = np.flatnonzero(~keep)
    assert np.mean(grid.missing[dropped]) > 0.98  # the gaps sit where they were
    _assert_within_goals(grid, true[0])


@pytest.mark.parametrize("rate", [100.0, 500.0])
@pytest.mark.parametrize("late", [0.1, 1.0])
def test_batch_delivery_is_read_on_the_clock_under_it(rate, late):
    """Android batching: bursts of 1-10 samples delivered up to ``late`` periods after the
    burst's last sample, all stamped alike (equal stamps are samples, not duplicates)."""
    rng = np.random.default_rng(int(rate))
    true = np.arange(int(30 * rate)) / rate
    stamps = np.empty(true.size)
    i = 0
    while i < true.size:
        j = min(i + int(rng.integers(1, 11)), true.size)
        stamps[i:j] = true[j - 1] + rng.uniform(0.0, late) / rate
        i = j
    assert np.mean(np.diff(stamps) == 0) > 0.5
    grid = sample_grid(stamps, _phone(true), max_rate_hz=500.0)
    assert grid.clock == "batched"
    assert grid.rate_hz == pytest.approx(rate, rel=1e-4)
    assert grid.t_s.size == true.size and not grid.missing.any()
    _assert_within_goals(grid, true[0])


def test_an_hour_at_500_hz_is_fast_and_followed_through_drift():
    """1.8 M samples at 500 Hz, jitter 0.3 periods, 1 % dropped, and a clock whose rate walks
    randomly by ~0.05 % over the hour: a straight line through the hour would be many
    periods off. Every tick is found; the grid takes about 0.5 s of CPU (1-3 s of wall time
    on a machine shared by seven), and pushes at the start and the end are measured within
    the goals (on the ticks' own times: the grid's uniform time runs off the true time by
    the drift, as the sensor's does)."""
    rate = 500.0
    rng = np.random.default_rng(8)
    n = int(3600 * rate)
    walk = np.cumsum(rng.normal(0.0, 5e-4 / np.sqrt(n), n))
    true = np.cumsum(np.full(n, 1.0 / rate) * (1.0 + walk))
    keep = rng.uniform(size=n) >= 0.01
    keep[:5] = True
    pushes = ((3.0, 0.7, 1.0), (8.0, 0.9, 0.8), (3590.0, 0.8, 1.2), (3594.0, 0.6, 0.7))
    stamps = np.sort(true + rng.normal(0.0, 0.3 / rate, n))[keep]
    acc = np.zeros((n, 1))
    for part in (slice(0, 10000), slice(n - 10000, n)):  # the rest of the hour is still
        acc[part] = _phone(true[part], pushes=pushes)
    started = time.process_time()  # CPU time: the machine running the tests may be busy
    grid = sample_grid(stamps, acc[keep], max_rate_hz=500.0)
    assert time.process_time() - started < 2.0
    assert grid.clock == "regular" and grid.t_s.size == n
    assert grid.missing.sum() == np.count_nonzero(~keep)
    assert np.mean(grid.missing == ~keep) > 0.995  # a drop may land a sample or two off
    _assert_within_goals(grid, true[0], pushes, tick_times_s=true)


def test_irregular_sampling_is_rebinned_keeping_the_velocity():
    """A software timer at 100 Hz (intervals 5-15 ms, stamps the sample times): no clock
    under it, the samples rebinned from their stamps; interpolating the samples instead
    weighs each by the grid's period, not by its own interval."""
    rng = np.random.default_rng(5)
    true = np.cumsum(rng.uniform(0.005, 0.015, 3000))
    edges = np.concatenate(([true[0] - 0.01], true))  # each the mean since the one before
    acc = (np.diff(_velocity(edges)) / np.diff(edges))[:, None]
    clock = find_clock(true)
    assert clock.kind == "irregular" and clock.ticks is None
    assert clock.jitter_periods < 0.05
    assert interval_correlation(true) > JITTERED_CORRELATION
    grid = sample_grid(true, acc, max_rate_hz=500.0)
    assert grid.clock == "irregular"
    _assert_within_goals(grid, true[0])


def test_jittered_stamps_hiding_a_slow_clock_are_refused():
    """25 Hz stamped with Gaussian jitter of a whole period (40 ms), sorted: no clock can be
    found under them, and the stamps as given miss the goals at so low a rate (peak errors
    of 10-14 % at the 95th percentile in ``benchmarks/clock_accuracy.py``)."""
    rng = np.random.default_rng(6)
    true = np.arange(750) / 25.0
    stamps = np.sort(true + rng.normal(0.0, 0.04, true.size))
    assert find_clock(stamps).kind == "irregular"
    with pytest.raises(RecordingError, match=r"too irregular to trust.*100 Hz or more"):
        sample_grid(stamps, _phone(true), max_rate_hz=500.0)


def test_a_slow_software_timer_is_not_refused():
    """25 Hz from a software timer (intervals 30-50 ms, stamps the sample times): analysed."""
    rng = np.random.default_rng(12)
    true = np.cumsum(rng.uniform(0.03, 0.05, 750))
    edges = np.concatenate(([true[0] - 0.04], true))
    acc = (np.diff(_velocity(edges)) / np.diff(edges))[:, None]
    grid = sample_grid(true, acc, max_rate_hz=500.0)
    assert grid.clock == "irregular"
    _assert_within_goals(grid, true[0])


def test_a_recording_of_mostly_gaps_is_refused():
    """A 100 Hz clock delivering 0.5 s of every 3 s: 83 % of its samples missing."""
    true = np.arange(6000) / 100.0
    keep = (np.arange(true.size) % 300) < 50
    with pytest.raises(RecordingError, match=r"mostly gaps.*foreground"):
        sample_grid(true[keep], _phone(true, keep), max_rate_hz=500.0)


def test_time_running_backwards_is_refused():
    stamps = np.arange(1000) / 100.0
    stamps[500:] -= 2.0
    with pytest.raises(RecordingError, match=r"time runs backwards"):
        sample_grid(stamps, np.zeros((1000, 3)), max_rate_hz=500.0)


def test_other_columns_are_carried_alike_and_a_fast_clock_is_rebinned():
    """A gyroscope's columns beside the acceleration come out on the same grid; at 1 kHz
    with a 500 Hz cap the samples are rebinned, the velocity kept."""
    rng = np.random.default_rng(9)
    true = np.arange(30000) / 1000.0
    stamps = np.sort(true + rng.normal(0.0, 0.2e-3, true.size))
    acc = _phone(true)
    both = np.hstack((acc, rng.normal(size=(true.size, 3))))
    grid = sample_grid(stamps, both, max_rate_hz=500.0)
    assert grid.acc_m_s2.shape == (grid.t_s.size, 4)
    assert grid.rate_hz == 500.0 and grid.clock_rate_hz == pytest.approx(1000.0, rel=1e-5)
    alone = sample_grid(stamps, acc[:, 0], max_rate_hz=500.0)
    assert alone.acc_m_s2.shape == grid.t_s.shape
    np.testing.assert_allclose(alone.acc_m_s2, grid.acc_m_s2[:, 0])
    _assert_within_goals(grid, true[0])


# --- the clock through the whole pipeline ------------------------------------------------


def _set_at_120_kg(artifacts: PhoneArtifacts, *, n_reps: int, seed: int):
    """A synthetic set of an 80 kg athlete (1RM 200 kg, R 0.5) at 120 kg."""
    athlete = Athlete(body_mass_kg=80.0, one_rm_kg=200.0, fast_fraction=0.5)
    return synthesize_set(
        athlete,
        Machine(),
        Lift(load_kg=120.0),
        n_reps=n_reps,
        artifacts=artifacts,
        rng=np.random.default_rng(seed),
    )


def test_regular_times_keeps_every_tick_under_heavy_jitter():
    """Stamps jittered by 0.2 periods, bounded at 0.45 like the synthetic phone's, 2 % dropped.

    A stamp pushed just past half a period used to push every later sample on by a tick up
    to the next drop, and the clock was lost (about one recording in eight).
    """
    period = 0.01
    for seed in range(20):
        rng = np.random.default_rng(seed)
        true = np.arange(3000) * period
        jitter = np.clip(rng.normal(0.0, 0.2 * period, true.size), -0.45 * period, 0.45 * period)
        keep = rng.uniform(size=true.size) >= 0.02
        keep[0] = True
        fitted, fitted_period, ticks = regular_times(np.sort(true + jitter)[keep])
        assert ticks is not None, f"seed {seed}: clock lost"
        np.testing.assert_array_equal(ticks, np.flatnonzero(keep))
        assert fitted_period == pytest.approx(period, rel=1e-4)
        np.testing.assert_allclose(fitted, true[keep], atol=0.05 * period)


@pytest.mark.parametrize(
    ("seed", "fmt"),
    [(16, "phyphox-csv"), (16, "generic-csv"), (37, "sensorlogger-total"), (37, "generic-csv")],
)
def test_heavy_jitter_is_analysed_on_the_sensor_clock(seed, fmt):
    """Six reps at 100 Hz with heavy jitter and drops: all found and measured.

    With the clock lost the stamps were interpolated and dropped samples went unnoticed:
    reps merged with drift into movements of 1.3-4.9 m, or kept with mean velocities
    0.5 m/s off.
    """
    artifacts = PhoneArtifacts(
        sample_rate_hz=100.0,
        noise_m_s2=0.15,
        jitter_fraction=HEAVY_JITTER,
        drop_fraction=0.025,
        ringing_m_s2=6.0,
        ringing_hz=17.0,
        ringing_decay_s=0.1,
    )
    s = _set_at_120_kg(artifacts, n_reps=6, seed=seed)
    analysis = analyze_bytes(write_recording(s, fmt))
    assert np.median(np.diff(analysis.t_s)) == pytest.approx(0.01, rel=1e-4)  # on the clock
    assert len(analysis.reps) == 6
    for rep, truth in zip(analysis.reps, s.reps, strict=True):
        assert rep.peak_velocity_m_s == pytest.approx(truth.peak_velocity_m_s, rel=0.03)
        assert rep.mean_velocity_m_s == pytest.approx(truth.mean_velocity_m_s, abs=0.04)
        assert rep.time_to_peak_s == pytest.approx(truth.time_to_peak_s, abs=0.03)
