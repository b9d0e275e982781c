"""The sensor clock under heavily jittered timestamps (engine.clock)."""

from __future__ import annotations

import numpy as np
import pytest

from engine.clock import regular_times
from engine.params import Athlete, Lift, Machine
from engine.signal import analyze_bytes
from engine.synthetic import PhoneArtifacts, synthesize_set
from engine.synthetic_writers import write_recording

#: Jitter [periods] of the heaviest recordings of the benchmark (it draws 0-0.2).
HEAVY_JITTER = 0.19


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
    athlete = Athlete(body_mass_kg=80.0, one_rm_kg=200.0, fast_fraction=0.5)
    s = synthesize_set(
        athlete,
        Machine(),
        Lift(load_kg=120.0),
        n_reps=6,
        artifacts=artifacts,
        rng=np.random.default_rng(seed),
    )
    analysis = analyze_bytes(write_recording(s, fmt))
    assert np.median(np.diff(analysis.t_s)) == pytest.approx(0.01, rel=1e-4)  # on the clock
    assert len(analysis.reps) == 6
    for rep, truth in zip(analysis.reps, s.reps, strict=True):
        assert rep.peak_velocity_m_s == pytest.approx(truth.peak_velocity_m_s, rel=0.03)
        assert rep.mean_velocity_m_s == pytest.approx(truth.mean_velocity_m_s, abs=0.04)
        assert rep.time_to_peak_s == pytest.approx(truth.time_to_peak_s, abs=0.03)
