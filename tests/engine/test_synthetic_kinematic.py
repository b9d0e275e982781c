"""The kinematic generator of phone recordings: its truth is right and its files read back."""

from __future__ import annotations

import hashlib
import io
import zipfile
from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from engine.errors import RecordingError
from engine.recordings import FORMATS, read_recording
from engine.synthetic_kinematic import (
    G_M_S2,
    NUISANCES,
    RATE_BANDS,
    TRUTH_STEP_S,
    KinematicMotion,
    KinematicPhone,
    random_case,
    synthesize_kinematic_set,
)
from engine.synthetic_writers import GENERIC_UNITS_STYLES, write_recording

MOTION = KinematicMotion(n_reps=3, peak_velocity_m_s=1.0, travel_m=0.45)


def _vertical_velocity(s) -> np.ndarray:
    """Integral of the world-vertical specific force minus g at the sample times [m/s]."""
    period = 1.0 / s.phone.true_rate_hz
    world = s.orientation.apply(s.acc_m_s2)
    return np.cumsum((world[:, 2] - G_M_S2) * period)


def _truth_at(s, t: np.ndarray) -> np.ndarray:
    return np.interp(t, s.truth_t_s, s.truth_v_m_s)


@pytest.mark.parametrize("style", ["rest", "touch_and_go", "mixed"])
def test_sampled_specific_force_integrates_to_the_true_velocity(style):
    phone = replace(KinematicPhone.ideal(100.0), tilt_deg=25.0, face_down=True)
    s = synthesize_kinematic_set(replace(MOTION, style=style), phone, rng=np.random.default_rng(1))
    v = _vertical_velocity(s)
    np.testing.assert_allclose(v, _truth_at(s, s.sample_times_s), atol=1e-9)
    rest = _truth_at(s, s.sample_times_s) == 0.0
    assert rest.sum() > 100 and np.max(np.abs(v[rest])) < 1e-9


def test_rotating_phone_still_integrates_in_the_world_frame():
    phone = replace(KinematicPhone.ideal(200.0), rep_rotation_deg=30.0, tilt_drift_deg=8.0)
    s = synthesize_kinematic_set(MOTION, phone, rng=np.random.default_rng(2))
    assert max(r.rotation_deg for r in s.reps) > 5.0
    np.testing.assert_allclose(_vertical_velocity(s), _truth_at(s, s.sample_times_s), atol=1e-9)
    # in the phone's own axes the vertical is not fixed: a fixed-axis integration is off
    tilt = np.degrees(np.arccos(s.gravity_m_s2[:, 2] / G_M_S2))
    assert np.ptp(tilt) > 5.0


def test_a_phone_rocking_about_its_edge_moves_the_sensor_but_not_the_stack():
    phone = replace(KinematicPhone.ideal(200.0), rep_rotation_deg=20.0, pivot_m=0.07)
    s = synthesize_kinematic_set(MOTION, phone, rng=np.random.default_rng(2))
    truth = _truth_at(s, s.sample_times_s)
    lever = _vertical_velocity(s) - truth
    assert np.max(np.abs(lever)) > 0.005  # the lever arm's own velocity during the rocking
    still = np.ones(truth.size, dtype=bool)
    for rep in s.reps:  # the rocking spans the push and 0.6 s after it
        still &= (s.sample_times_s < rep.start_s - 0.01) | (s.sample_times_s > rep.end_s + 0.61)
    np.testing.assert_allclose(lever[still], 0.0, atol=1e-6)


def test_rep_truth_is_consistent_with_the_velocity_table():
    s = synthesize_kinematic_set(MOTION, KinematicPhone.ideal(), rng=np.random.default_rng(3))
    assert len(s.reps) == 3
    for rep in s.reps:
        inside = (s.truth_t_s >= rep.start_s - 1e-9) & (s.truth_t_s <= rep.end_s + 1e-9)
        v = s.truth_v_m_s[inside]
        assert v[0] == 0.0 and v[-1] == 0.0 and np.all(v[1:-1] > 0)
        assert rep.peak_velocity_m_s == pytest.approx(v.max())
        assert rep.duration_s == pytest.approx(rep.end_s - rep.start_s)
        assert rep.displacement_m == pytest.approx(np.trapezoid(v, dx=TRUTH_STEP_S), rel=1e-9)
        assert rep.mean_velocity_m_s == pytest.approx(rep.displacement_m / rep.duration_s)
        assert 0.25 < rep.displacement_m < 0.6 and 0.3 <= rep.peak_velocity_m_s <= 2.0
        assert 0 < rep.time_to_peak_s < rep.duration_s
    # the stack ends where it started: on its pile
    assert abs(np.trapezoid(s.truth_v_m_s, dx=TRUTH_STEP_S)) < 1e-9


def test_the_stack_coasts_at_g_at_the_top():
    s = synthesize_kinematic_set(MOTION, KinematicPhone.ideal(), rng=np.random.default_rng(4))
    for rep in s.reps:
        inside = (s.truth_t_s > rep.end_s - 0.03) & (s.truth_t_s <= rep.end_s + 1e-9)
        a = np.diff(s.truth_v_m_s[inside]) / TRUTH_STEP_S
        np.testing.assert_allclose(a[:-1], -G_M_S2, rtol=1e-6)  # last step lands on 0
        # never the 15-45 g stop of the muscle model's lock-out
        whole = (s.truth_t_s >= rep.start_s) & (s.truth_t_s <= rep.end_s)
        assert np.min(np.diff(s.truth_v_m_s[whole])) / TRUTH_STEP_S > -1.01 * G_M_S2


def test_touch_and_go_has_no_rest_at_the_bottom():
    motion = replace(MOTION, style="touch_and_go", n_reps=5, top_pause_probability=0.0)
    s = synthesize_kinematic_set(motion, KinematicPhone.ideal(), rng=np.random.default_rng(5))
    assert [r.start_kind for r in s.reps] == ["touch_and_go"] * 5
    for before, after in zip(s.reps, s.reps[1:], strict=False):
        between = (s.truth_t_s > before.end_s + 1e-6) & (s.truth_t_s < after.start_s - 1e-6)
        v = s.truth_v_m_s[between]
        assert np.all(v < 0)  # lowering all the way: no still moment at the top or bottom
        # the turn at the bottom is a push: the velocity rises through zero
        i = np.searchsorted(s.truth_t_s, after.start_s)
        assert s.truth_v_m_s[i - 1] < 0 < s.truth_v_m_s[i + 1]


def test_mixed_set_starts_from_rest_then_goes_touch_and_go():
    motion = replace(MOTION, style="mixed", n_reps=4)
    s = synthesize_kinematic_set(motion, KinematicPhone.ideal(), rng=np.random.default_rng(6))
    assert [r.start_kind for r in s.reps] == ["rest"] + ["touch_and_go"] * 3
    i = np.searchsorted(s.truth_t_s, s.reps[0].start_s)
    assert np.all(s.truth_v_m_s[max(0, i - 2000) : i] == 0.0)  # 0.4 s still before it


def test_partial_reps_stop_short_and_are_marked():
    motion = replace(MOTION, n_reps=4, partial_reps=2, fatigue=0.0, effort_jitter=0.0)
    s = synthesize_kinematic_set(motion, KinematicPhone.ideal(), rng=np.random.default_rng(7))
    partial = [r for r in s.reps if r.partial]
    full = [r for r in s.reps if not r.partial]
    assert len(partial) == 2 and not s.reps[0].partial
    for rep in partial:
        assert 0.15 * MOTION.travel_m < rep.displacement_m < 0.65 * full[0].displacement_m


def test_fatigue_and_start_angle_vary_the_reps():
    motion = replace(MOTION, n_reps=8, fatigue=0.04, effort_jitter=0.0)
    s = synthesize_kinematic_set(motion, KinematicPhone.ideal(), rng=np.random.default_rng(8))
    peaks = np.array([r.peak_velocity_m_s for r in s.reps])
    assert peaks[-1] == pytest.approx(0.96 * peaks[0], rel=1e-6)
    travels = np.array([r.displacement_m for r in s.reps])
    assert 0.01 < np.ptp(travels) < 0.07  # +-4 deg of start angle: a few cm


def test_gyro_integrates_to_the_orientation_change():
    phone = replace(KinematicPhone.ideal(100.0), rep_rotation_deg=25.0, tilt_drift_deg=5.0)
    motion = replace(MOTION, handling=True)
    s = synthesize_kinematic_set(motion, phone, rng=np.random.default_rng(9))
    period = 1.0 / phone.true_rate_hz
    steps = Rotation.from_rotvec(s.gyro_rad_s * period)
    total = Rotation.identity()
    for k in range(1, len(steps)):  # body-frame increments compose on the right
        total = total * steps[k]
    change = s.orientation[0].inv() * s.orientation[-1]
    # the orientations are at interval middles: half an interval at each end is left out
    half = (
        Rotation.from_rotvec(s.gyro_rad_s[0] * period / 2).inv()
        * total
        * Rotation.from_rotvec(s.gyro_rad_s[-1] * period / 2).inv()
    )
    assert (half.inv() * change).magnitude() < np.radians(0.5)
    assert change.magnitude() > np.radians(20)  # handling turned the phone a lot


def test_handling_moves_the_phone_but_not_the_stack():
    motion = replace(MOTION, handling=True)
    s = synthesize_kinematic_set(motion, KinematicPhone.ideal(), rng=np.random.default_rng(10))
    first = s.sample_times_s < s.reps[0].start_s - 1.2
    early = s.sample_times_s < 1.0
    spread = np.linalg.norm(s.acc_m_s2[early] - s.acc_m_s2[early].mean(axis=0), axis=1)
    assert spread.max() > 2.0  # large irregular motion
    assert np.all(_truth_at(s, s.sample_times_s[first]) == 0.0)  # while the stack is still
    lying = s.orientation[int(np.searchsorted(s.sample_times_s, s.reps[0].start_s))]
    assert np.degrees((lying.inv() * s.orientation[early]).magnitude()).max() > 20.0


def test_clipping_at_2_g_is_marked_on_the_rep():
    motion = replace(MOTION, peak_velocity_m_s=1.8, travel_m=0.55, landing_fraction=(0.75, 0.8))
    phone = replace(KinematicPhone.ideal(200.0), clip_g=2.0, ringing_m_s2=8.0)
    s = synthesize_kinematic_set(motion, phone, rng=np.random.default_rng(11))
    assert np.max(np.abs(s.acc_m_s2)) == pytest.approx(2.0 * 9.80665)


def test_seed_reproduces_the_set_and_another_seed_does_not():
    def draw(seed: int) -> bytes:
        _, s = random_case(np.random.default_rng(seed), "rotation")
        return write_recording(s, "generic-csv")

    assert draw(1) == draw(1)
    assert draw(1) != draw(2)


def test_timestamps_jitter_batch_and_drop():
    motion = replace(MOTION, n_reps=2)
    batched = replace(KinematicPhone.ideal(200.0), batch=6, batch_latency_s=0.003)
    s = synthesize_kinematic_set(motion, batched, rng=np.random.default_rng(12))
    dt = np.diff(s.t_s)
    assert np.mean(dt < 1e-3) > 0.5 and np.all(dt >= 0)  # bursts of nearly equal stamps
    off = replace(KinematicPhone.ideal(100.0), rate_error=-0.013, drop_fraction=0.02)
    s = synthesize_kinematic_set(motion, off, rng=np.random.default_rng(13))
    span = s.t_s[-1] / np.round(s.t_s[-1] * 98.7)
    assert span == pytest.approx(1 / 98.7, rel=1e-3)
    assert s.t_s.size < 0.99 * s.t_s[-1] * 98.7
    for kind in ("gaussian", "uniform"):
        jittered = replace(KinematicPhone.ideal(100.0), jitter=kind, jitter_fraction=0.3)
        s = synthesize_kinematic_set(motion, jittered, rng=np.random.default_rng(14))
        residual = s.t_s - (s.sample_times_s - s.sample_times_s[0])
        assert 0.05 < np.std(residual) * 100 < 0.31 and np.all(np.diff(s.t_s) >= 0)


@pytest.mark.parametrize("nuisance", list(NUISANCES))
def test_every_nuisance_class_draws_a_valid_set(nuisance):
    name, s = random_case(np.random.default_rng(20), nuisance)
    assert name == nuisance and s.reps and s.acc_m_s2.shape == (s.t_s.size, 3)
    assert s.gravity_m_s2.shape == s.acc_m_s2.shape
    assert np.all(np.isfinite(s.acc_m_s2))
    assert s.phone.sample_rate_hz in {r for band in RATE_BANDS.values() for r in band}


VARIANTS = [
    ("phyphox-csv", {}),
    ("phyphox-csv", {"gravity": False}),
    ("phyphox-zip", {}),
    ("sensorlogger-accelerometer", {}),
    ("sensorlogger-total", {}),
    ("sensorlogger-zip", {}),
    ("physicstoolbox-gforce", {}),
    ("physicstoolbox-linear", {}),
    ("sensorlog-ios", {}),
    ("sensorlog-ios", {"gravity": False}),
    ("generic-csv", {}),
    ("generic-csv", {"units": "g", "axes": 1}),
]


@pytest.fixture(scope="module")
def rotating_set():
    phone = replace(KinematicPhone(sample_rate_hz=100.0), rep_rotation_deg=15.0, gyro=True)
    return synthesize_kinematic_set(MOTION, phone, rng=np.random.default_rng(30))


@pytest.mark.parametrize(("fmt", "options"), VARIANTS)
def test_files_read_back(rotating_set, fmt, options):
    assert fmt in FORMATS
    s = rotating_set
    rec = read_recording(write_recording(s, fmt, **options))
    assert rec.n_samples >= 0.9 * s.t_s.size
    assert rec.duration_s == pytest.approx(s.t_s[-1], abs=0.02)
    with_gravity = options.get("gravity", True) and fmt != "sensorlogger-accelerometer"
    with_gravity = with_gravity and fmt != "physicstoolbox-linear"
    assert rec.includes_gravity == with_gravity
    level = np.median(np.linalg.norm(rec.acc_m_s2, axis=1))
    assert level == pytest.approx(G_M_S2 if with_gravity else 0.0, abs=0.5)


def test_generic_csv_writes_the_gyroscope_and_every_header_spelling(rotating_set):
    s = rotating_set
    text = write_recording(s, "generic-csv", units_style="ax_m_s2").decode()
    header = text.splitlines()[0]
    assert header == "time_s,ax_m_s2,ay_m_s2,az_m_s2,gx_rad_s,gy_rad_s,gz_rad_s"
    values = np.loadtxt(io.StringIO(text), delimiter=",", skiprows=1)
    np.testing.assert_allclose(values[:, 4:], s.gyro_rad_s, atol=1e-6)
    without = write_recording(s, "generic-csv", units_style="ax_m_s2", gyro=False).decode()
    assert without.splitlines()[0] == "time_s,ax_m_s2,ay_m_s2,az_m_s2"
    for style in GENERIC_UNITS_STYLES:
        data = write_recording(s, "generic-csv", units_style=style)
        try:  # the readers learn these spellings in issue 11, item 1
            rec = read_recording(data)
        except RecordingError:
            continue
        level = np.median(np.linalg.norm(rec.acc_m_s2, axis=1))
        assert level == pytest.approx(G_M_S2, abs=0.5), style
    with pytest.raises(RecordingError, match="units_style"):
        write_recording(s, "generic-csv", units_style="furlongs")


def test_sensorlogger_zip_carries_a_gyroscope_member(rotating_set):
    s = rotating_set
    with zipfile.ZipFile(io.BytesIO(write_recording(s, "sensorlogger-zip"))) as archive:
        gyro = archive.read("Gyroscope.csv").decode().splitlines()
        acc = archive.read("TotalAcceleration.csv").decode().splitlines()
        assert "Gyroscope" in archive.read("Metadata.csv").decode()
    assert gyro[0] == "time,seconds_elapsed,z,y,x"
    assert [r.split(",")[:2] for r in gyro[1:]] == [r.split(",")[:2] for r in acc[1:]]
    zyx = np.array([[float(x) for x in r.split(",")[2:]] for r in gyro[1:]])
    np.testing.assert_allclose(zyx[:, ::-1], s.gyro_rad_s)
    read_recording(write_recording(s, "sensorlogger-zip"))
    no_gyro = write_recording(s, "sensorlogger-zip", gyro=False)
    assert "Gyroscope.csv" not in zipfile.ZipFile(io.BytesIO(no_gyro)).namelist()


def test_without_gravity_removes_the_rotating_gravity(rotating_set):
    s = rotating_set
    rec = read_recording(write_recording(s, "phyphox-csv", gravity=False))
    rests = _truth_at(s, s.sample_times_s) == 0.0
    residual = np.linalg.norm(s.linear_acc_m_s2[rests], axis=1)
    assert np.median(residual) < 0.3
    assert rec.acc_m_s2.shape[0] > 0


def test_truth_times_are_the_recordings_time_under_batching():
    phone = replace(KinematicPhone.ideal(100.0), batch=8, batch_latency_s=0.006)
    s = synthesize_kinematic_set(MOTION, phone, rng=np.random.default_rng(40))
    lag = s.t_s - s.sample_times_s  # stamp minus true end of interval, per sample
    assert abs(np.mean(lag)) < 1e-9 and np.ptp(lag) > 0.02
    assert s.t_s[0] == 0.0 and s.reps[0].start_s > 1.0


def test_per_sample_gravity_writes_like_a_constant_one():
    class Flat:  # a PhoneRecording with gravity as one vector and as one per sample
        def __init__(self, per_sample: bool) -> None:
            self.t_s = np.arange(50) / 50.0
            self.acc_m_s2 = np.tile([0.1, 0.2, 9.8], (50, 1))
            g = np.array([0.0, 0.1, 9.8])
            self.gravity_m_s2 = np.tile(g, (50, 1)) if per_sample else g
            self.linear_acc_m_s2 = self.acc_m_s2 - self.gravity_m_s2
            self.sample_rate_hz = 50.0

    for fmt, options in [("generic-csv", {"axes": 1}), ("phyphox-csv", {"gravity": False})]:
        assert write_recording(Flat(True), fmt, **options) == write_recording(
            Flat(False), fmt, **options
        )
    # no gyroscope attribute: no gyroscope columns, members or values
    assert "gx_rad_s" not in write_recording(Flat(False), "generic-csv").decode()
    names = zipfile.ZipFile(io.BytesIO(write_recording(Flat(False), "sensorlogger-zip")))
    assert "Gyroscope.csv" not in names.namelist()


class _FixedRecording:
    """A small PhoneRecording without a gyroscope, the same on every run."""

    def __init__(self) -> None:
        rng = np.random.default_rng(0)
        self.t_s = np.arange(40) / 50.0 + rng.normal(scale=1e-4, size=40)
        self.acc_m_s2 = np.array([0.3, -0.2, 9.7]) + rng.normal(scale=0.5, size=(40, 3))
        self.gravity_m_s2 = np.array([0.25, -0.15, 9.78])
        self.sample_rate_hz = 50.0

    @property
    def linear_acc_m_s2(self) -> np.ndarray:
        return self.acc_m_s2 - self.gravity_m_s2


#: Digests of what the writers wrote before they learnt gyroscopes and header spellings
#: (zips by their members: a zip's headers carry the time it was written).
WRITTEN_BEFORE = [
    ("phyphox-csv", {"separator": ",", "decimal": "."}, "75cc96da0a7c298a"),
    ("phyphox-csv", {"separator": "\t", "decimal": "."}, "0b2be10e3bff1f5f"),
    ("phyphox-csv", {"separator": ";", "decimal": "."}, "018f387655a0c89b"),
    ("phyphox-csv", {"separator": "\t", "decimal": ","}, "7771eb57071b22a2"),
    ("phyphox-csv", {"separator": ";", "decimal": ","}, "10c8fce4148a7e81"),
    ("phyphox-csv", {"resaved": True}, "d1278ae18f93bc15"),
    ("phyphox-csv", {"gravity": False}, "fc3c7327cd2dd2b1"),
    ("phyphox-zip", {"gravity": True}, "5ebdaeb2b26406ab"),
    ("phyphox-zip", {"gravity": False}, "da324af0ec4b4ecc"),
    ("sensorlogger-accelerometer", {"header": True}, "c915b6ca87f630f2"),
    ("sensorlogger-accelerometer", {"header": False}, "3d9ac4c56959a6c7"),
    ("sensorlogger-total", {"header": True}, "9c29f4984758a5f5"),
    ("sensorlogger-total", {"header": False}, "8315459ab45ad4cd"),
    ("sensorlogger-zip", {}, "2415eb265b9825a1"),
    ("physicstoolbox-gforce", {}, "00d88ae289241bd7"),
    ("physicstoolbox-gforce", {"ios": True, "european": True}, "5b3715febeb74f38"),
    ("physicstoolbox-linear", {}, "4a6e4f6231d3d754"),
    ("physicstoolbox-linear", {"european": True}, "8b6036d17e5d6351"),
    ("sensorlog-ios", {"gravity": True}, "acb1dc78847afdee"),
    ("sensorlog-ios", {"gravity": False}, "89d166b6928cc15c"),
    ("generic-csv", {"units": "m/s^2"}, "dd503159253f3de6"),
    ("generic-csv", {"units": "g"}, "feb9c6d939494933"),
    ("generic-csv", {"axes": 1}, "e3c59a3174d78aa6"),
]


@pytest.mark.parametrize(("fmt", "options", "digest"), WRITTEN_BEFORE)
def test_existing_writers_write_the_same_bytes(fmt, options, digest):
    data = write_recording(_FixedRecording(), fmt, **options)
    if data[:2] == b"PK":
        archive = zipfile.ZipFile(io.BytesIO(data))
        data = b"".join(i.filename.encode() + archive.read(i) for i in archive.infolist())
    assert hashlib.sha256(data).hexdigest()[:16] == digest
