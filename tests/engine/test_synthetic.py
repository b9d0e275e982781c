"""The synthetic phone recordings: truth from the forward model, every writer read back."""

from __future__ import annotations

import math

import numpy as np
import pytest

from engine.errors import ModelError, RecordingError
from engine.params import Athlete, Lift, Machine
from engine.recordings import FORMATS, read_recording
from engine.signal import analyze, analyze_bytes, regular_times
from engine.simulate import simulate
from engine.synthetic import PhoneArtifacts, SetTiming, synthesize_set, write_recording
from engine.synthetic_writers import PHYPHOX_DIALECTS

ATHLETE = Athlete(body_mass_kg=80.0, one_rm_kg=200.0, fast_fraction=0.5)
MACHINE = Machine()
LIFT = Lift(load_kg=140.0)
NO_JITTER = SetTiming(knee_angle_jitter_deg=0.0)


@pytest.fixture(scope="module")
def clean_set():
    artifacts = PhoneArtifacts(sample_rate_hz=100.0, noise_m_s2=0.05, tilt_deg=20.0)
    return synthesize_set(
        ATHLETE, MACHINE, LIFT, n_reps=3, artifacts=artifacts, rng=np.random.default_rng(11)
    )


def test_seed_reproduces_the_set_exactly():
    a = synthesize_set(ATHLETE, MACHINE, LIFT, n_reps=2, rng=np.random.default_rng(5))
    b = synthesize_set(ATHLETE, MACHINE, LIFT, n_reps=2, rng=np.random.default_rng(5))
    c = synthesize_set(ATHLETE, MACHINE, LIFT, n_reps=2, rng=np.random.default_rng(6))
    assert write_recording(a, "phyphox-csv") == write_recording(b, "phyphox-csv")
    assert write_recording(a, "phyphox-csv") != write_recording(c, "phyphox-csv")


def test_truth_is_the_simulator():
    s = synthesize_set(
        ATHLETE, MACHINE, LIFT, n_reps=2, timing=NO_JITTER, rng=np.random.default_rng(1)
    )
    metrics = simulate(ATHLETE, MACHINE, LIFT).metrics
    assert len(s.reps) == 2
    for rep in s.reps:
        assert rep.peak_velocity_m_s == metrics.peak_velocity_m_s
        assert rep.time_to_peak_s == metrics.time_to_peak_s
        assert rep.duration_s == pytest.approx(rep.end_s - rep.start_s)
        # the set's velocity trace holds the simulated concentric phase at the rep's start
        inside = (s.truth_t_s >= rep.start_s) & (s.truth_t_s < rep.end_s - 0.002)
        expected = np.interp(s.truth_t_s[inside] - rep.start_s, rep.t_s, rep.v_m_s)
        np.testing.assert_allclose(s.truth_v_m_s[inside], expected, atol=1e-6)
    assert s.reps[1].start_s > s.reps[0].end_s + 0.8


def test_stack_returns_to_rest_and_to_its_start():
    s = synthesize_set(ATHLETE, MACHINE, LIFT, n_reps=3, rng=np.random.default_rng(2))
    assert s.truth_v_m_s[0] == 0.0 and abs(s.truth_v_m_s[-1]) < 1e-6
    displacement = np.trapezoid(s.truth_v_m_s, s.truth_t_s)
    assert abs(displacement) < 1e-3  # the eccentric lowers the stack by what the rep lifted


def test_phone_reads_gravity_at_its_tilt(clean_set):
    s = clean_set
    still = s.t_s < 0.8
    reading = s.acc_m_s2[still].mean(axis=0)
    assert np.linalg.norm(reading) == pytest.approx(9.81, abs=0.12)
    tilt = math.degrees(math.acos(abs(reading[2]) / np.linalg.norm(reading)))
    assert tilt == pytest.approx(20.0, abs=1.0)
    noise = s.acc_m_s2[still].std(axis=0)
    np.testing.assert_allclose(noise, 0.05, rtol=0.3)


def test_timestamps_jitter_and_drops():
    artifacts = PhoneArtifacts(sample_rate_hz=50.0, jitter_fraction=0.2, drop_fraction=0.05)
    s = synthesize_set(
        ATHLETE, MACHINE, LIFT, n_reps=1, artifacts=artifacts, rng=np.random.default_rng(3)
    )
    intervals = np.diff(s.t_s) * 50.0
    assert intervals.min() > 0.0
    assert np.std(intervals) > 0.2  # jittered
    _, period, ticks = regular_times(s.t_s)  # the regular clock under the jitter
    assert period == pytest.approx(0.02, rel=1e-3)
    dropped = 1.0 - ticks.size / (ticks[-1] + 1)
    assert dropped == pytest.approx(0.05, abs=0.02)


def test_zero_reps_is_a_rest_only_recording():
    s = synthesize_set(ATHLETE, MACHINE, LIFT, n_reps=0, rng=np.random.default_rng(4))
    assert s.reps == ()
    result = analyze_bytes(write_recording(s, "sensorlogger-total"))
    assert result.reps == () and "rest" in result.message
    with pytest.raises(ModelError):
        synthesize_set(ATHLETE, MACHINE, LIFT, n_reps=-1)


VARIANTS = [
    ("phyphox-csv", {"separator": sep, "decimal": dec}, True) for sep, dec in PHYPHOX_DIALECTS
] + [
    ("phyphox-csv", {"resaved": True}, True),
    ("phyphox-csv", {"gravity": False}, False),
    ("phyphox-zip", {}, True),
    ("sensorlogger-total", {}, True),
    ("sensorlogger-total", {"header": False}, True),
    ("sensorlogger-accelerometer", {}, False),
    ("sensorlogger-zip", {}, True),
    ("physicstoolbox-gforce", {}, True),
    ("physicstoolbox-gforce", {"ios": True, "european": True}, True),
    ("physicstoolbox-linear", {}, False),
    ("physicstoolbox-linear", {"european": True}, False),
    ("sensorlog-ios", {}, True),
    ("sensorlog-ios", {"gravity": False}, False),
    ("generic-csv", {}, True),
    ("generic-csv", {"units": "g"}, True),
    ("generic-csv", {"axes": 1}, True),
]


@pytest.mark.parametrize("fmt,options,gravity", VARIANTS)
def test_every_writer_reads_back_and_analyses(clean_set, fmt, options, gravity):
    data = write_recording(clean_set, fmt, **options)
    filename = "Accelerometer.csv" if fmt == "sensorlogger-accelerometer" else None
    rec = read_recording(data, filename=filename)
    assert rec.format == fmt
    assert rec.includes_gravity is gravity
    assert rec.sample_rate_hz == pytest.approx(100.0, rel=0.02)
    expected = clean_set.acc_m_s2 if gravity else clean_set.linear_acc_m_s2
    if fmt == "sensorlog-ios":
        expected = -expected  # iOS reports the opposite sign
    if rec.acc_m_s2.shape[1] == 3:
        # compare a row in the middle (NaN rows of phyphox are dropped, so match by time)
        k = int(np.argmin(np.abs(rec.t_s - 3.0)))
        j = int(np.argmin(np.abs(clean_set.t_s - clean_set.t_s[0] - rec.t_s[k])))
        np.testing.assert_allclose(rec.acc_m_s2[k], expected[j], atol=0.002)
    result = analyze(rec)
    assert len(result.reps) == 3
    for rep, truth in zip(result.reps, clean_set.reps, strict=True):
        assert rep.start_s == pytest.approx(truth.start_s, abs=0.03)
        assert rep.peak_velocity_m_s == pytest.approx(truth.peak_velocity_m_s, rel=0.03)
        assert rep.mean_velocity_m_s == pytest.approx(truth.mean_velocity_m_s, abs=0.03)
        assert rep.time_to_peak_s == pytest.approx(truth.time_to_peak_s, abs=0.03)


def test_writer_refuses_an_unknown_format(clean_set):
    with pytest.raises(RecordingError, match="no writer"):
        write_recording(clean_set, "csv-from-mars")
    assert set(FORMATS) <= {fmt for fmt, _, _ in VARIANTS}


@pytest.mark.parametrize("rate", [50.0, 200.0])
def test_touchdown_ringing_makes_no_phantom_reps(rate):
    artifacts = PhoneArtifacts(
        sample_rate_hz=rate, noise_m_s2=0.1, ringing_m_s2=8.0, ringing_hz=15.0, ringing_decay_s=0.12
    )
    s = synthesize_set(
        ATHLETE, MACHINE, LIFT, n_reps=4, artifacts=artifacts, rng=np.random.default_rng(9)
    )
    assert len(analyze_bytes(write_recording(s, "generic-csv")).reps) == 4
