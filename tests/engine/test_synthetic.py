"""The synthetic phone recordings: truth from the forward model, every writer read back."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from engine.errors import ModelError, RecordingError
from engine.params import Athlete, Lift, Machine
from engine.recordings import FORMATS, read_recording
from engine.signal import analyze, analyze_bytes, regular_times
from engine.simulate import decoupling_time_s, simulate, stack_acceleration_m_s2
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
    ("legpress-recording", {}, True),
    ("legpress-recording", {"gravity": False}, False),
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


# --- lock-out: the stack coasts (MODEL.md) -----------------------------------------------

G = 9.81


@pytest.fixture(scope="module")
def plain_set():
    return synthesize_set(
        ATHLETE, MACHINE, LIFT, n_reps=2, timing=NO_JITTER, rng=np.random.default_rng(21)
    )


def test_decoupling_is_where_the_model_deceleration_first_exceeds_g():
    trajectory = simulate(ATHLETE, MACHINE, LIFT)
    t_d, v_d = decoupling_time_s(trajectory)
    a = stack_acceleration_m_s2(trajectory)
    # the analytic acceleration is the derivative of the velocity (away from the lock-out node)
    fd = np.gradient(trajectory.v_m_s, trajectory.t_s)
    np.testing.assert_allclose(a[1:-3], fd[1:-3], atol=0.02 * np.abs(fd).max())
    before, after = trajectory.t_s <= t_d, trajectory.t_s > t_d
    assert np.all(a[before] >= -G)
    assert a[after][0] < -G
    assert t_d < trajectory.metrics.duration_s - 0.01  # well before lock-out
    assert t_d > trajectory.metrics.time_to_peak_s  # and after the peak
    # an independent locating: a ten times finer simulation, its velocity differenced
    fine = simulate(ATHLETE, MACHINE, LIFT, dt_s=1e-4)
    a_fine = np.gradient(fine.v_m_s, fine.t_s)
    i = int(np.flatnonzero(a_fine < -G)[0])
    assert t_d == pytest.approx(fine.t_s[i], abs=2e-4)
    assert v_d == pytest.approx(np.interp(t_d, fine.t_s, fine.v_m_s), abs=1e-4)
    # a lower limit is reached earlier; a limit must be positive
    assert decoupling_time_s(trajectory, 5.0)[0] < t_d
    with pytest.raises(ModelError):
        decoupling_time_s(trajectory, 0.0)


def test_rep_coasts_at_exactly_g_to_rest(plain_set):
    trajectory = simulate(ATHLETE, MACHINE, LIFT)
    t_d, v_d = decoupling_time_s(trajectory)
    for rep in plain_set.reps:
        assert rep.end_kind == "coast" and rep.start_kind == "rest" and not rep.partial
        assert rep.decoupled_s == t_d
        coast = rep.t_s >= t_d
        slope = np.diff(rep.v_m_s[coast]) / np.diff(rep.t_s[coast])
        np.testing.assert_allclose(slope, -G, rtol=1e-9)
        assert rep.v_m_s[-1] == 0.0 and rep.v_m_s[:-1].min() >= 0.0
        # up to the decoupling the truth is the model's curve
        model = rep.t_s < t_d
        np.testing.assert_array_equal(rep.v_m_s[model], trajectory.v_m_s[trajectory.t_s < t_d])
        # the whole phase: it ends where v is back to 0, after the coast's rise
        assert rep.duration_s == pytest.approx(t_d + v_d / G, abs=1e-12)
        assert rep.end_s == pytest.approx(rep.start_s + rep.duration_s)
        rise = v_d**2 / (2 * G)
        assert rep.displacement_m == pytest.approx(
            np.interp(t_d, trajectory.t_s, trajectory.z_m) + rise, abs=1e-9
        )
        assert rep.displacement_m == pytest.approx(np.trapezoid(rep.v_m_s, rep.t_s), abs=1e-4)
        assert rep.displacement_m > trajectory.metrics.displacement_m + 0.1
        assert rep.mean_velocity_m_s == pytest.approx(rep.displacement_m / rep.duration_s)
        # the peak comes before the decoupling: the simulator's own
        assert rep.model_metrics == trajectory.metrics
        assert rep.peak_velocity_m_s == trajectory.metrics.peak_velocity_m_s
        # the propulsive phase ends at the decoupling, where the acceleration reaches -g
        prop = rep.t_s <= t_d
        mpv = np.trapezoid(rep.v_m_s[prop], rep.t_s[prop]) / t_d
        assert rep.mean_propulsive_velocity_m_s == pytest.approx(mpv, rel=1e-12)


def test_set_trace_coasts_at_g(plain_set):
    dt = plain_set.truth_t_s[1]
    for rep in plain_set.reps:
        inside = (plain_set.truth_t_s > rep.start_s + rep.decoupled_s + 2 * dt) & (
            plain_set.truth_t_s < rep.end_s - 2 * dt
        )
        slope = np.diff(plain_set.truth_v_m_s[inside]) / dt
        np.testing.assert_allclose(slope, -G, rtol=1e-6)
        # no jolt anywhere in the set: the stack never decelerates faster than it coasts
        # (the touchdown's ringing aside, which starts after the lowering)
        concentric = (plain_set.truth_t_s >= rep.start_s) & (plain_set.truth_t_s <= rep.end_s)
        assert np.diff(plain_set.truth_v_m_s[concentric]).min() / dt > -G * (1 + 1e-6)


def test_ease_off_slows_below_g_to_the_lock_out_travel():
    timing = replace(NO_JITTER, ease_off_probability=1.0)
    s = synthesize_set(
        ATHLETE, MACHINE, LIFT, n_reps=2, timing=timing, rng=np.random.default_rng(3)
    )
    trajectory = simulate(ATHLETE, MACHINE, LIFT)
    for rep in s.reps:
        assert rep.end_kind == "ease_off"
        assert rep.decoupled_s < decoupling_time_s(trajectory)[0]
        acc = np.diff(rep.v_m_s) / np.diff(rep.t_s)
        assert acc.min() > -timing.ease_off_deceleration_m_s2[1] - 0.05  # below g: no coast
        assert np.abs(np.diff(acc)).max() < 0.5  # smooth: the acceleration has no jump
        assert rep.v_m_s[-1] == 0.0
        assert rep.displacement_m == pytest.approx(trajectory.metrics.displacement_m, abs=1e-6)
        assert rep.displacement_m == pytest.approx(np.trapezoid(rep.v_m_s, rep.t_s), abs=1e-4)


# --- nuisance classes of issue 11 item 7 -------------------------------------------------


def _still_samples(s, t0, t1, tol=1e-3):
    window = (s.truth_t_s >= t0) & (s.truth_t_s <= t1)
    return int(np.sum(np.abs(s.truth_v_m_s[window]) < tol))


@pytest.mark.parametrize("style", ["touch_and_go", "mixed"])
def test_touch_and_go_has_no_still_phase_at_the_bottom(style):
    timing = replace(NO_JITTER, style=style, top_pause_probability=1.0)
    s = synthesize_set(
        ATHLETE, MACHINE, LIFT, n_reps=4, timing=timing, rng=np.random.default_rng(8)
    )
    kinds = [rep.start_kind for rep in s.reps]
    assert kinds == (
        ["touch_and_go"] * 4 if style == "touch_and_go" else ["rest"] + ["touch_and_go"] * 3
    )
    trajectory = simulate(ATHLETE, MACHINE, LIFT)
    a0 = stack_acceleration_m_s2(trajectory)[0]
    dt = s.truth_t_s[1]
    for rep in s.reps:
        if rep.start_kind == "rest":
            assert _still_samples(s, rep.start_s - 0.5, rep.start_s) > 400
            continue
        # the lowering turns straight into the push: v passes through 0 at the start only
        assert _still_samples(s, rep.start_s - 0.3, rep.start_s + 0.05) <= 3
        i = round(rep.start_s / dt)
        assert s.truth_v_m_s[i - 50 : i].max() < 0.0  # still lowering just before
        assert s.truth_v_m_s[i - 1] == pytest.approx(-a0 * dt, rel=0.05)  # braking at a0
        # and the push is the model's curve from rest (the synthetic approximation)
        np.testing.assert_allclose(
            s.truth_v_m_s[i : i + 300], np.interp(s.truth_t_s[:300], rep.t_s, rep.v_m_s), atol=1e-9
        )
    for rep, following in zip(s.reps, s.reps[1:], strict=False):
        # a short pause at the top at most: the lowering starts within 0.3 s of the rep's end
        after = (s.truth_t_s > rep.end_s) & (s.truth_t_s < following.start_s)
        lowering_starts = s.truth_t_s[after][np.argmax(s.truth_v_m_s[after] < -1e-6)]
        assert lowering_starts - rep.end_s <= 0.3 + 2 * dt


def test_partial_reps_travel_less_and_stop_smoothly():
    timing = replace(NO_JITTER, partial_probability=1.0)
    s = synthesize_set(
        ATHLETE, MACHINE, LIFT, n_reps=3, timing=timing, rng=np.random.default_rng(4)
    )
    full = simulate(ATHLETE, MACHINE, LIFT).metrics
    for rep in s.reps:
        assert rep.partial and rep.end_kind == "partial"
        fraction = rep.displacement_m / full.displacement_m
        assert 0.2 - 1e-6 <= fraction <= 0.6 + 1e-6
        assert rep.displacement_m == pytest.approx(np.trapezoid(rep.v_m_s, rep.t_s), abs=1e-4)
        assert rep.v_m_s[-1] == 0.0 and rep.v_m_s.min() >= 0.0
        acc = np.diff(rep.v_m_s) / np.diff(rep.t_s)
        assert acc.min() > -timing.partial_deceleration_m_s2[1] - 0.05
        assert rep.duration_s < full.duration_s + 0.5
    # and each is lowered back by what it rose
    assert abs(np.trapezoid(s.truth_v_m_s, s.truth_t_s)) < 1e-3


def test_fatigue_lowers_the_strength_over_the_set():
    timing = replace(NO_JITTER, fatigue_fraction=0.04)
    s = synthesize_set(
        ATHLETE, MACHINE, LIFT, n_reps=3, timing=timing, rng=np.random.default_rng(5)
    )
    np.testing.assert_allclose([r.one_rm_kg for r in s.reps], [200.0, 196.0, 192.0])
    peaks = [r.peak_velocity_m_s for r in s.reps]
    assert peaks[0] > peaks[1] > peaks[2]
    assert (
        peaks[2]
        == simulate(replace(ATHLETE, one_rm_kg=192.0), MACHINE, LIFT).metrics.peak_velocity_m_s
    )


def test_start_angle_varies_by_the_jitter():
    s = synthesize_set(ATHLETE, MACHINE, LIFT, n_reps=8, rng=np.random.default_rng(6))
    angles = {r.knee_angle_deg for r in s.reps}
    assert angles <= {66.0, 70.0, 74.0} and len(angles) > 1


def test_handling_moves_and_turns_the_phone_but_lifts_no_stack():
    artifacts = PhoneArtifacts(
        handling_s=(1.0, 3.0), noise_m_s2=0.0, offset_m_s2=0.0, gravity_removal_error_m_s2=0.0
    )
    s = synthesize_set(
        ATHLETE,
        MACHINE,
        LIFT,
        n_reps=2,
        artifacts=artifacts,
        timing=NO_JITTER,
        rng=np.random.default_rng(7),
    )
    (a0, a1), (b0, b1) = s.handling_intervals_s
    assert a0 == 0.0 and 1.0 <= a1 <= 3.0 + 1e-3 and 1.0 - 1e-3 <= b1 - b0 <= 3.0
    assert b1 == s.truth_t_s[-1]
    assert s.reps[0].start_s > a1 + 0.9 and s.reps[-1].end_s < b0
    for t0, t1 in s.handling_intervals_s:
        window = (s.truth_t_s >= t0) & (s.truth_t_s <= t1)
        assert np.abs(s.truth_v_m_s[window]).max() < 1e-9  # the stack is still
    lying = s.gravity_samples_m_s2[np.argmin(np.abs(s.t_s - (a1 + 0.5)))]
    np.testing.assert_allclose(lying, s.gravity_m_s2, atol=1e-12)
    for t0, t1, pick_up in ((a0, a1, False), (b0, b1, True)):
        inside = (s.t_s >= t0) & (s.t_s <= t1)
        grav = s.gravity_samples_m_s2[inside]
        turned = np.degrees(np.arccos(np.clip(grav @ lying / G**2, -1, 1)))
        assert turned.max() > 15.0  # the phone turns in the hand
        linear = s.linear_acc_m_s2[inside]
        assert np.abs(linear).max() > 3.0  # and moves a lot
        # its vertical motion: a_z = f . up - g, integrated from the end that is at rest
        a_z = np.einsum("ij,ij->i", s.acc_m_s2[inside], grav) / G - G
        t = s.t_s[inside]
        if not pick_up:
            a_z, t = -a_z[::-1], t[-1] - t[::-1]
        v = np.concatenate(([0.0], np.cumsum(0.5 * (a_z[1:] + a_z[:-1]) * np.diff(t))))
        z = np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))))
        assert np.ptp(z) < 0.2  # nothing like a rep's 0.3-0.6 m push
        assert np.abs(v).max() < 0.6


def test_batched_stamps_come_in_bursts_on_a_regular_clock():
    artifacts = PhoneArtifacts(sample_rate_hz=100.0, batch_size=(2, 10), jitter_fraction=0.1)
    s = synthesize_set(
        ATHLETE, MACHINE, LIFT, n_reps=1, artifacts=artifacts, rng=np.random.default_rng(9)
    )
    np.testing.assert_allclose(np.diff(s.sensor_t_s), 0.01, rtol=1e-9)  # the hardware clock
    d = np.diff(s.t_s)
    assert d.min() > 0.0
    within = d < 1e-4  # nearly equal stamps
    assert 0.5 < within.mean() < 0.95
    assert d[within].max() == pytest.approx(artifacts.batch_spacing_s, rel=1e-6)
    gaps = d[~within] / 0.01
    assert gaps.min() > 1.0 and gaps.max() < 10.5
    bursts = np.diff(np.flatnonzero(np.concatenate(([True], ~within, [True]))))
    assert bursts[1:-1].min() >= 2 and bursts.max() <= 10 and len(set(bursts[1:-1])) > 5
    assert abs(np.mean(s.t_s - s.sensor_t_s)) < 0.05 * 0.01  # no delay on average


def test_real_rate_off_the_nominal():
    artifacts = PhoneArtifacts(sample_rate_hz=100.0, actual_rate_hz=98.7, jitter_fraction=0.1)
    s = synthesize_set(
        ATHLETE, MACHINE, LIFT, n_reps=1, artifacts=artifacts, rng=np.random.default_rng(10)
    )
    assert s.sample_rate_hz == 100.0
    np.testing.assert_allclose(np.diff(s.sensor_t_s), 1 / 98.7, rtol=1e-9)
    _, period, _ = regular_times(s.t_s)
    assert period == pytest.approx(1 / 98.7, rel=1e-4)


def test_fastest_rate_recording_reads_back():
    artifacts = PhoneArtifacts(sample_rate_hz=450.0)
    s = synthesize_set(
        ATHLETE,
        MACHINE,
        LIFT,
        n_reps=2,
        artifacts=artifacts,
        timing=NO_JITTER,
        rng=np.random.default_rng(12),
    )
    result = analyze_bytes(write_recording(s, "generic-csv"))
    assert len(result.reps) == 2
    for rep, truth in zip(result.reps, s.reps, strict=True):
        assert rep.peak_velocity_m_s == pytest.approx(truth.peak_velocity_m_s, rel=0.03)
        assert rep.mean_velocity_m_s == pytest.approx(truth.mean_velocity_m_s, abs=0.03)


def test_clipping_saturates_each_axis_at_2_g():
    artifacts = PhoneArtifacts(ringing_m_s2=25.0, ringing_hz=15.0, tilt_deg=0.0, clip_g=2.0)
    clipped = synthesize_set(
        ATHLETE, MACHINE, LIFT, n_reps=3, artifacts=artifacts, rng=np.random.default_rng(13)
    )
    free = synthesize_set(
        ATHLETE,
        MACHINE,
        LIFT,
        n_reps=3,
        artifacts=replace(artifacts, clip_g=None),
        rng=np.random.default_rng(13),
    )
    full_scale = 2.0 * 9.80665
    over = np.abs(free.acc_m_s2) > full_scale
    assert over.sum() >= 3  # touchdowns exceed the sensor's range
    np.testing.assert_array_equal(np.abs(clipped.acc_m_s2[over]), full_scale)
    np.testing.assert_array_equal(clipped.acc_m_s2[~over], free.acc_m_s2[~over])


def test_random_nuisances_cover_every_class():
    rng = np.random.default_rng(14)
    drawn = [PhoneArtifacts.random(rng, nuisances=True) for _ in range(60)]
    assert any(400.0 <= a.sample_rate_hz <= 500.0 for a in drawn)
    assert any(a.sample_rate_hz == 25.0 for a in drawn)
    assert any(a.batch_size for a in drawn) and any(a.clip_g == 2.0 for a in drawn)
    assert any(a.handling_s for a in drawn) and any(a.actual_rate_hz for a in drawn)
    assert max(a.jitter_fraction for a in drawn) > 0.2
    # without nuisances: issue 3's draws, as before
    plain = PhoneArtifacts.random(np.random.default_rng(1))
    assert plain.batch_size is None and plain.clip_g is None and plain.handling_s is None
    assert plain == PhoneArtifacts.random(np.random.default_rng(1))
    timings = [SetTiming.random(rng) for _ in range(30)]
    assert {t.style for t in timings} == {"rest", "touch_and_go", "mixed"}
    assert all(0.0 <= t.fatigue_fraction <= 0.04 for t in timings)
    with pytest.raises(ModelError):
        SetTiming(style="bounce")
    with pytest.raises(ModelError):
        PhoneArtifacts(clip_g=0.5)


def test_seed_reproduces_a_set_with_every_nuisance_exactly():
    def draw(seed):
        rng = np.random.default_rng(seed)
        artifacts = replace(
            PhoneArtifacts.random(rng, sample_rate_hz=100.0, nuisances=True),
            handling_s=(1.0, 2.0),
            batch_size=(2, 6),
            clip_g=2.0,
        )
        timing = replace(SetTiming.random(rng), style="mixed", partial_probability=0.3)
        return synthesize_set(
            ATHLETE, MACHINE, LIFT, n_reps=3, artifacts=artifacts, timing=timing, rng=rng
        )

    a, b, c = draw(15), draw(15), draw(16)
    for name in ("t_s", "acc_m_s2", "truth_v_m_s", "sensor_t_s", "gravity_samples_m_s2"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert [r.start_s for r in a.reps] == [r.start_s for r in b.reps]
    assert [r.partial for r in a.reps] == [r.partial for r in b.reps]
    assert a.acc_m_s2.shape != c.acc_m_s2.shape or not np.array_equal(a.acc_m_s2, c.acc_m_s2)


def test_handled_phone_gyroscope_turns_its_gravity():
    artifacts = PhoneArtifacts(
        handling_s=(1.5, 2.0), jitter_fraction=0.0, gravity_removal_error_m_s2=0.0
    )
    s = synthesize_set(
        ATHLETE,
        MACHINE,
        LIFT,
        n_reps=1,
        artifacts=artifacts,
        timing=NO_JITTER,
        rng=np.random.default_rng(17),
    )
    gyro, grav, t = s.gyro_rad_s, s.gravity_samples_m_s2, s.sensor_t_s
    in_hand = np.zeros(t.size, dtype=bool)
    for t0, t1 in s.handling_intervals_s:
        in_hand |= (t >= t0) & (t <= t1)
    assert np.abs(gyro[~in_hand]).max() < 1e-9  # the stack does not turn
    assert np.linalg.norm(gyro[in_hand], axis=1).max() > 1.0
    # a vector fixed in the world turns in the phone's axes as dg/dt = -ω × g
    i = np.flatnonzero(in_hand[1:-1] & in_hand[2:] & in_hand[:-2]) + 1
    dg = (grav[i + 1] - grav[i - 1]) / (t[i + 1] - t[i - 1])[:, None]
    expected = -np.cross(gyro[i], grav[i])
    assert np.abs(dg - expected).max() < 0.05 * np.abs(expected).max()
    # and the writers that can carry a gyroscope carry it
    rec = read_recording(write_recording(s, "generic-csv"))
    assert rec.gyro_rad_s is not None and rec.gyro_rad_s.shape == (s.t_s.size, 3)
