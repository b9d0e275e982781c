"""The sensor clock under heavily jittered timestamps (engine.clock)."""

from __future__ import annotations

import numpy as np
import pytest

from engine.clock import JITTERED_CORRELATION, interval_correlation, regular_times
from engine.errors import RecordingError
from engine.params import Athlete, Lift, Machine
from engine.recordings import read_recording
from engine.signal import analyze_bytes
from engine.synthetic import PhoneArtifacts, synthesize_set
from engine.synthetic_writers import write_recording

#: Jitter [periods] of the heaviest recordings of the benchmark (it draws 0-0.2).
HEAVY_JITTER = 0.19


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


@pytest.mark.parametrize(("jitter", "drop"), [(0.35, 0.03), (0.4, 0.0), (0.4, 0.03)])
def test_stamps_too_jittered_for_the_clock_are_refused_not_interpolated(jitter, drop):
    """Jitter of 0.35-0.4 periods hides the clock; interpolating the stamps instead kept reps
    with mean velocities up to 0.6 m/s off, or merged them, and said nothing."""
    artifacts = PhoneArtifacts(
        sample_rate_hz=100.0, noise_m_s2=0.08, jitter_fraction=jitter, drop_fraction=drop
    )
    lost = 0
    for seed in range(3):
        s = _set_at_120_kg(artifacts, n_reps=3, seed=seed)
        data = write_recording(s, "generic-csv")
        if regular_times(read_recording(data).t_s)[2] is not None:
            continue  # the clock was found under the jitter: analysed on it
        lost += 1
        with pytest.raises(RecordingError, match=r"too irregular to trust.*sensor rate"):
            analyze_bytes(data)
    assert lost >= 2


def test_irregular_stamps_that_are_the_sample_times_are_still_interpolated():
    """Stamps of irregular sampling (intervals uncorrelated) are the sample times: kept."""
    rng = np.random.default_rng(5)
    stamps = np.cumsum(rng.uniform(0.004, 0.016, 3000))
    assert regular_times(stamps)[2] is None
    assert interval_correlation(stamps) > JITTERED_CORRELATION
    jittered = np.arange(3000) * 0.01 + rng.normal(0.0, 0.003, 3000)
    assert interval_correlation(np.sort(jittered)) < JITTERED_CORRELATION
