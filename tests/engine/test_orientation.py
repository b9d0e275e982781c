"""Orientation: the vertical of a phone that tilts or turns, with and without a gyroscope.

Synthetic phones with a known rotation, and the real IMU set with a Vicon reference in
``../shared/fixtures/reference/kmove-vicon-squat-average`` (read from there, never copied).
"""

from __future__ import annotations

import json
import pathlib

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from engine.filters import lowpass
from engine.orientation import (
    TILT_FLAG_DEG,
    _interpolate,
    integrate_gyro,
    magnitude_vertical_acceleration,
    tilt_without_gyro,
    vertical_specific_force,
)

G = 9.81
#: The phone's attitude before it turns: tilted about two axes.
START = Rotation.from_euler("xy", [15.0, -10.0], degrees=True)
ROOT = pathlib.Path(__file__).resolve().parents[2]
REFERENCE = ROOT.parent / "shared" / "fixtures" / "reference" / "kmove-vicon-squat-average"


# --- synthetic phones ------------------------------------------------------------------


def rep_acceleration(t: np.ndarray, period: float = 4.0, duration: float = 1.2) -> np.ndarray:
    """Vertical acceleration [m/s²] of reps: up and back down each ``period``, a full-cycle
    sine pulse (the velocity starts and ends at zero, the stack returns where it started)."""
    phase = np.mod(t - 2.0, period)
    inside = (t >= 2.0) & (phase < duration)
    return np.where(inside, 6.0 * np.sin(2.0 * np.pi * phase / duration), 0.0)


def rotating_phone(
    fs: float,
    duration: float,
    angle_rad,
    axis=(1.0, 1.0, 0.0),
    start: Rotation = START,
):
    """A phone turning by ``angle_rad(t)`` about a fixed world ``axis`` while the stack
    accelerates vertically: times, specific force and gyroscope in the phone's axes, the
    true vertical acceleration, and the true orientation (phone to world)."""
    t = np.arange(round(duration * fs)) / fs
    a = rep_acceleration(t)
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    theta = angle_rad(t)
    rate = np.gradient(theta, t)
    truth = Rotation.from_rotvec(theta[:, None] * axis) * start
    world_force = np.column_stack([np.zeros_like(t), np.zeros_like(t), G + a])
    acc = truth.inv().apply(world_force)
    gyro = truth.inv().apply(rate[:, None] * axis)  # the body rate is the world rate, rotated
    return t, acc, gyro, a, truth


def swing(amplitude_rad: float, period: float = 4.0):
    """A tilt that grows and returns each rep, on top of a slow turn away."""
    return lambda t: amplitude_rad * np.sin(np.pi * np.mod(t, period) / period) ** 2 + 0.004 * t


def fixed_axis(acc: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """Today's projection: the vertical is the mean specific force at rest."""
    mean = acc[rest].mean(axis=0)
    return acc @ (mean / np.linalg.norm(mean)) - np.linalg.norm(mean)


def rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def test_prefix_product_composes_like_a_sequential_loop():
    rng = np.random.default_rng(1)
    n, fs = 700, 100.0
    t = np.arange(n) / fs
    gyro = rng.normal(0.0, 2.0, (n, 3))
    expected = [Rotation.identity()]
    for k in range(n - 1):
        expected.append(expected[-1] * Rotation.from_rotvec(0.5 * (gyro[k] + gyro[k + 1]) / fs))
    got = Rotation.from_quat(integrate_gyro(t, gyro))
    error = (got * Rotation.concatenate(expected).inv()).magnitude()
    assert error.max() < 1e-9


def test_grid_interpolation_matches_numpy():
    rng = np.random.default_rng(2)
    for n, step in [(1000, 10), (1001, 10), (1009, 7), (50, 1), (12, 3)]:
        grid = np.append(np.arange(0, n - 1, step), n - 1)
        values = rng.normal(size=(4, grid.size))
        expected = np.array([np.interp(np.arange(n), grid, row) for row in values])
        assert np.allclose(_interpolate(grid, values), expected, atol=1e-12)


@pytest.mark.parametrize("fs", [50.0, 200.0, 500.0])
def test_a_phone_turning_40_degrees_gives_the_vertical_acceleration(fs):
    # 40 deg about a tilted axis during each rep (and back), plus a slow turn away
    t, acc, gyro, a, truth = rotating_phone(fs, 40.0, swing(np.radians(40.0)))
    rest = t < 1.0
    result = vertical_specific_force(t, acc, gyro, quiet=rest)
    moving = t > 1.5
    assert rms(result.vertical_acceleration_m_s2 - a) < 0.01
    assert abs(result.gravity_m_s2 - G) < 1e-3
    # the fixed axis reads gravity's leak into it as acceleration
    assert rms(fixed_axis(acc, rest)[moving] - a[moving]) > 1.0
    # how far the phone turned, and up in its axes
    true_turn = (truth * truth[0].inv()).magnitude()
    assert np.abs(result.rotation_rad - true_turn).max() < np.radians(0.5)
    true_up = truth.inv().apply([0.0, 0.0, 1.0])
    assert np.degrees(np.arccos(np.sum(result.up_sensor * true_up, axis=1).clip(-1, 1))).max() < 0.5


def test_a_gyroscope_biased_by_0p02_rad_s_over_60_s_still_gives_the_vertical():
    fs = 200.0
    t, acc, gyro, a, truth = rotating_phone(fs, 60.0, swing(np.radians(30.0)))
    bias = np.array([0.02, -0.02, 0.02])
    result = vertical_specific_force(t, acc, gyro + bias, quiet=t < 1.0)
    # the gyroscope alone turns the vertical by 0.02·√3·60 s = 2.1 rad over the minute;
    # stated bound: up within 1 deg and the vertical within 0.01 m/s² RMS (measured:
    # 0.25 deg, 3e-5 m/s²; the same as with an unbiased gyroscope)
    true_up = truth.inv().apply([0.0, 0.0, 1.0])
    up_error = np.arccos(np.sum(result.up_sensor * true_up, axis=1).clip(-1.0, 1.0))
    assert np.degrees(up_error).max() < 1.0
    assert rms(result.vertical_acceleration_m_s2 - a) < 0.01
    # the bias across the phone's vertical is observable and found (along it, it is
    # barely seen while the phone keeps its tilt, and harmless)
    miss = result.gyro_bias_rad_s - bias
    across = miss - (miss @ true_up[0]) * true_up[0]
    assert np.linalg.norm(across) < 0.003


def test_a_still_phone_gives_zero_and_its_gravity_without_a_quiet_mask():
    rng = np.random.default_rng(3)
    t = np.arange(3000) / 100.0
    up = np.array([0.1, -0.3, 0.95])
    up /= np.linalg.norm(up)
    acc = 9.78 * up + rng.normal(0.0, 0.05, (t.size, 3))
    gyro = 0.003 + rng.normal(0.0, 0.01, (t.size, 3))
    result = vertical_specific_force(t, acc, gyro)
    assert abs(result.gravity_m_s2 - 9.78) < 0.01
    assert rms(result.vertical_acceleration_m_s2) < 0.06
    assert np.degrees(result.tilt_rad).max() < 1.0


def test_a_recording_shorter_than_the_window_is_handled():
    t, acc, gyro, a, _ = rotating_phone(100.0, 5.0, swing(np.radians(20.0)))
    result = vertical_specific_force(t, acc, gyro, quiet=t < 1.0)
    assert np.all(result.gyro_bias_rad_s == 0.0)
    assert rms(result.vertical_acceleration_m_s2 - a) < 0.05


def test_mismatched_inputs_are_refused():
    t = np.arange(10) / 10.0
    with pytest.raises(ValueError, match="must match"):
        vertical_specific_force(t, np.zeros((10, 3)), np.zeros((9, 3)))


# --- without a gyroscope ---------------------------------------------------------------


def test_magnitude_is_exact_for_vertical_motion_at_any_orientation():
    _, acc, _, a, _ = rotating_phone(100.0, 20.0, swing(np.radians(60.0)))
    assert np.abs(magnitude_vertical_acceleration(acc, G) - a).max() < 1e-9


def test_magnitude_limits_horizontal_acceleration_and_free_fall():
    horizontal = 2.0
    acc = np.array([[horizontal, 0.0, G], [0.0, 0.0, G - 12.0]])
    got = magnitude_vertical_acceleration(acc, G)
    # a horizontal 2 m/s² reads as about a_h²/2g = 0.2 m/s² upwards
    assert got[0] == pytest.approx(horizontal**2 / (2 * G), rel=0.02)
    # falling at 12 m/s² (2.19 m/s² beyond free fall) folds: -2g - a instead of a
    assert got[1] == pytest.approx(-2 * G + 12.0)


def test_a_fixed_phone_shows_no_tilt():
    rng = np.random.default_rng(4)
    fs = 100.0
    t, acc, _, _, _ = rotating_phone(fs, 30.0, lambda t: 0.0 * t)
    acc = acc + np.array([0.15, -0.1, 0.2]) + rng.normal(0.0, 0.05, acc.shape)
    quiet = rep_acceleration(t) == 0.0
    tilt = tilt_without_gyro(acc, quiet, fs)
    assert tilt.max_deg < 2.0
    assert tilt.max_deg < TILT_FLAG_DEG


def stepping_tilt(swing_rad: float, step_rad: float, period: float = 4.0, duration: float = 1.2):
    """Still at rest; during each rep a tilt out and back of ``swing_rad`` and a lasting
    one of ``step_rad`` more (the phone ends each rep further over)."""

    def angle(t):
        reps_done = np.clip(np.floor((t - 2.0) / period), -1.0, None) + 1.0
        phase = np.mod(t - 2.0, period)
        inside = (t >= 2.0) & (phase < duration)
        fraction = np.where(inside, phase / duration, 0.0)
        out = np.where(inside, swing_rad * np.sin(np.pi * fraction) ** 2, 0.0)
        return out + step_rad * (reps_done - 1.0 + np.where(inside, fraction, 1.0)).clip(0.0)

    return angle


def test_a_tilting_phone_is_detected_during_reps_and_between_rests():
    fs = 100.0
    t, acc, _, _, _ = rotating_phone(
        fs, 30.0, stepping_tilt(np.radians(12.0), np.radians(2.0)), axis=(1.0, 0.0, 0.0)
    )
    acc = acc + np.random.default_rng(5).normal(0.0, 0.05, acc.shape)
    quiet = rep_acceleration(t) == 0.0
    first_rest = acc[t < 1.0].mean(axis=0)
    tilt = tilt_without_gyro(acc, quiet, fs, vertical=first_rest)
    assert tilt.max_deg > TILT_FLAG_DEG
    # each rest sits 2 deg further from the first
    assert np.allclose(np.diff(tilt.rest_angles_deg), 2.0, atol=0.3)
    # the second rep (6.0-7.2 s) tilts out by 12 deg from 2 deg
    inside = np.flatnonzero((t > 6.0) & (t < 7.2))
    assert 11.0 < tilt.max_between(inside[0], inside[-1] + 1) < 16.0


# --- the real reference: an IMU with a Vicon reference -----------------------------------


@pytest.fixture(scope="module")
def reference():
    if not REFERENCE.is_dir():
        pytest.skip(f"reference set not found at {REFERENCE}")
    imu = np.loadtxt(REFERENCE / "imu.csv", delimiter=",", skiprows=1)
    ref = np.loadtxt(REFERENCE / "reference_velocity.csv", delimiter=",", skiprows=1)
    reps = json.loads((REFERENCE / "reference.json").read_text())["reps"]
    t = imu[:, 0]
    # the reference's vertical acceleration on the IMU clock, low-passed as the IMU is
    fs_ref = 1.0 / np.median(np.diff(ref[:, 0]))
    a_ref = np.interp(t, ref[:, 0], lowpass(np.gradient(ref[:, 2], ref[:, 0]), fs_ref, 6.0))
    return t, imu[:, 1:4], imu[:, 4:7], a_ref, reps


def per_rep_velocity(t, a, reps, *, anchored: bool = False):
    """Peak and mean velocity [m/s] of each rep, integrated from its reference start
    (v = 0); ``anchored`` also brings it to zero at the reference end (a linear drift
    off, as a touch-and-go rep's turnarounds are anchored)."""
    peaks, means = [], []
    for rep in reps:
        inside = (t > rep["start_s"]) & (t < rep["end_s"])
        times = np.concatenate([[rep["start_s"]], t[inside], [rep["end_s"]]])
        acc = np.interp(times, t, a)
        v = np.concatenate([[0.0], np.cumsum(0.5 * (acc[1:] + acc[:-1]) * np.diff(times))])
        if anchored:
            v = v - v[-1] * (times - times[0]) / (times[-1] - times[0])
        peaks.append(v.max())
        means.append(np.trapezoid(v, times) / (times[-1] - times[0]))
    return np.array(peaks), np.array(means)


def vertical_by_method(t, acc, gyro):
    rest = t < 1.0
    gravity = np.linalg.norm(acc[rest].mean(axis=0))
    return {
        "fixed": fixed_axis(acc, rest),
        "magnitude": magnitude_vertical_acceleration(acc, gravity),
        "gyro": vertical_specific_force(t, acc, gyro, quiet=rest).vertical_acceleration_m_s2,
    }


def test_reference_gyro_world_frame_matches_vicon_where_the_fixed_axis_fails(reference):
    t, acc, gyro, a_ref, reps = reference
    fs = 1.0 / np.median(np.diff(t))
    sets = (t > 3.5) & (t < 23.0)
    peak_ref = np.array([rep["peak_velocity_m_s"] for rep in reps])
    mean_ref = np.array([rep["mean_velocity_m_s"] for rep in reps])
    errors, peak, mean, anchored_peak, anchored_mean = {}, {}, {}, {}, {}
    for name, a in vertical_by_method(t, acc, gyro).items():
        smooth = lowpass(a, fs, 6.0)
        errors[name] = rms(smooth[sets] - a_ref[sets])
        peaks, means = per_rep_velocity(t, smooth, reps)
        peak[name], mean[name] = np.abs(peaks / peak_ref - 1.0), np.abs(means - mean_ref)
        peaks, means = per_rep_velocity(t, smooth, reps, anchored=True)
        anchored_peak[name] = np.abs(peaks / peak_ref - 1.0)
        anchored_mean[name] = np.abs(means - mean_ref)
    # measured: RMS gyro 0.20 m/s², fixed axis 0.55, magnitude 0.76; free peaks 4.0 %,
    # 19 %, 4.7 %; anchored peaks 0.5 %, 7.8 %, 5.8 %; anchored MCV 0.006, 0.09, 0.07 m/s
    assert errors["gyro"] < 0.3 < errors["fixed"]
    assert errors["gyro"] < errors["magnitude"]
    assert np.median(peak["gyro"]) < 0.05 < 0.10 < np.min(peak["fixed"])
    assert peak["gyro"].max() < 0.07
    assert np.median(mean["gyro"]) < 0.08 < 0.15 < np.min(mean["fixed"])
    # both ends anchored, as the pipeline does: the goals (5 %, 0.05 m/s) with room
    assert np.median(anchored_peak["gyro"]) < 0.02 < 0.05 < np.median(anchored_peak["fixed"])
    assert anchored_peak["gyro"].max() < 0.03
    assert np.median(anchored_mean["gyro"]) < 0.02 < 0.05 < np.median(anchored_mean["fixed"])


def test_reference_rotation_is_seen_with_and_without_the_gyroscope(reference):
    t, acc, gyro, _, reps = reference
    fs = 1.0 / np.median(np.diff(t))
    # the README: the sensor rotates 25-35 deg during each rep
    result = vertical_specific_force(t, acc, gyro, quiet=t < 1.0)
    tilt = tilt_without_gyro(acc, t < 1.0, fs)
    for rep in reps:
        inside = np.flatnonzero((t >= rep["start_s"]) & (t <= rep["end_s"]))
        assert 15.0 < np.degrees(result.rotation_rad[inside].max()) < 40.0
        assert tilt.max_between(inside[0], inside[-1] + 1) > TILT_FLAG_DEG


def test_reference_tilt_agrees_with_the_sensors_own_orientation(reference):
    """The K-Move computes its own orientation on board (raw/IMU_averageSquat.csv, columns
    1-4: quaternion w, x, y, z as uint16, (raw - 32768) / 16384, unit norm to 1e-4): an
    independent AHRS. The rows are those of imu.csv (its accelerometer matches to 1e-5)."""
    t, acc, gyro, _, reps = reference
    raw = np.loadtxt(REFERENCE / "raw" / "IMU_averageSquat.csv", delimiter=",", usecols=range(8))
    raw = raw[: t.size]
    assert np.abs((raw[:, 5:8] - 32768) * 8 / 32768 * 9.80665 - acc).max() < 0.01
    quat = (raw[:, 1:5] - 32768) / 16384.0
    assert np.abs(np.linalg.norm(quat, axis=1) - 1.0).max() < 1e-3
    device_up = Rotation.from_quat(quat[:, [1, 2, 3, 0]]).inv().apply([0.0, 0.0, 1.0])
    device_tilt = np.arccos(np.clip(device_up @ device_up[0], -1.0, 1.0))
    result = vertical_specific_force(t, acc, gyro, quiet=t < 1.0)
    for rep in reps:
        inside = (t >= rep["start_s"]) & (t <= rep["end_s"])
        # measured: 18-27 deg a rep, within 0.4 deg of the device's
        ours, theirs = result.tilt_rad[inside].max(), device_tilt[inside].max()
        assert np.degrees(abs(ours - theirs)) < 1.0
        assert np.degrees(theirs) > 15.0
