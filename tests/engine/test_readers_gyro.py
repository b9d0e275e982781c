"""Readers: the gyroscope, where an export carries one, on the acceleration's times."""

from __future__ import annotations

import io
import math
import pathlib
import zipfile

import numpy as np
import pytest

from engine.errors import RecordingError
from engine.recordings import read_recording

REFERENCE = (
    pathlib.Path(__file__).resolve().parents[2].parent
    / "shared"
    / "fixtures"
    / "reference"
    / "kmove-vicon-squat-average"
    / "imu.csv"
)
EPOCH_NS = 1_707_663_721_334_068_000


def _csv(header: str, rows: list[str]) -> bytes:
    return ("\n".join([header, *rows]) + "\n").encode()


def test_real_imu_reference_reads_with_its_gyroscope():
    if not REFERENCE.is_file():
        pytest.skip(f"reference recording not found at {REFERENCE}")
    rec = read_recording(REFERENCE.read_bytes(), filename="imu.csv")
    assert rec.format == "generic-csv"
    assert rec.includes_gravity
    assert rec.sample_rate_hz == pytest.approx(75.0, rel=0.01)
    assert rec.acc_m_s2.shape == (rec.n_samples, 3) and rec.n_samples == 2047
    assert rec.gyro_rad_s is not None and rec.gyro_rad_s.shape == (rec.n_samples, 3)
    # second data row: 0.01333,-0.08619,-9.27035,-1.98479,-0.00213,0.00852,0.00000
    np.testing.assert_allclose(rec.acc_m_s2[1], [-0.08619, -9.27035, -1.98479])
    np.testing.assert_allclose(rec.gyro_rad_s[1], [-0.00213, 0.00852, 0.0])
    assert rec.columns[:4] == ("time_s", "ax_m_s2", "ay_m_s2", "az_m_s2")


@pytest.mark.parametrize(
    "gyro_names,factor",
    [
        ("gx,gy,gz", 1.0),
        ("gyro_x,gyro_y,gyro_z", 1.0),
        ("gyroX,gyroY,gyroZ", 1.0),
        ("gx_rad_s,gy_rad_s,gz_rad_s", 1.0),
        ("gx (deg/s),gy (deg/s),gz (deg/s)", math.pi / 180),
        ("gyro_x_deg_s,gyro_y_deg_s,gyro_z_deg_s", math.pi / 180),
    ],
)
def test_generic_gyroscope_in_rad_s_or_deg_s(gyro_names, factor):
    rows = [f"{i * 0.01:.2f},0.1,0.2,9.8,1.5,-3.0,{i}" for i in range(40)]
    rec = read_recording(_csv(f"time_s,ax_m_s2,ay_m_s2,az_m_s2,{gyro_names}", rows))
    np.testing.assert_allclose(rec.acc_m_s2[0], [0.1, 0.2, 9.8])
    assert rec.gyro_rad_s is not None
    np.testing.assert_allclose(rec.gyro_rad_s[5], np.array([1.5, -3.0, 5.0]) * factor)


def test_gyroscope_columns_are_never_taken_for_acceleration():
    # gyroscope first, acceleration named only by position: the unnamed column is the acceleration
    rows = [f"{i * 0.01:.2f},0.5,0.6,0.7,9.8" for i in range(40)]
    rec = read_recording(_csv("time,gx,gy,gz,vertical", rows), units="m/s^2")
    assert rec.acc_m_s2.shape == (40, 1)
    assert rec.acc_m_s2[0, 0] == pytest.approx(9.8)
    np.testing.assert_allclose(rec.gyro_rad_s[0], [0.5, 0.6, 0.7])


def test_gyroscope_before_acceleration_columns():
    rows = [f"{i * 0.01:.2f},0.5,0.6,0.7,0.1,0.2,9.8" for i in range(40)]
    rec = read_recording(_csv("time_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_g,ay_g,az_g", rows))
    np.testing.assert_allclose(rec.acc_m_s2[0], np.array([0.1, 0.2, 9.8]) * 9.80665)
    np.testing.assert_allclose(rec.gyro_rad_s[0], [0.5, 0.6, 0.7])


def test_cleaning_drops_the_same_rows_of_the_gyroscope():
    times = [i * 0.01 for i in range(50)]
    times[10] = times[9]  # a repeated time: the second row is dropped
    rows = [f"{t:.2f},0.1,0.2,9.8,{i},0,0" for i, t in enumerate(times)]
    rows[20] = f"{times[20]:.2f},NaN,NaN,NaN,20,0,0"  # no acceleration: dropped
    rec = read_recording(_csv("time_s,ax_m_s2,ay_m_s2,az_m_s2,gx,gy,gz", rows))
    kept = [i for i in range(50) if i not in (10, 20)]
    assert rec.n_samples == 48
    np.testing.assert_array_equal(rec.gyro_rad_s[:, 0], kept)


def test_missing_gyroscope_values_are_interpolated_not_dropped():
    rows = [f"{i * 0.01:.2f},0.1,0.2,9.8,{i},0,0" for i in range(40)]
    rows[7] = f"{0.07:.2f},0.1,0.2,9.8,NaN,NaN,NaN"
    rec = read_recording(_csv("time_s,ax_m_s2,ay_m_s2,az_m_s2,gx,gy,gz", rows))
    assert rec.n_samples == 40
    assert rec.gyro_rad_s[7, 0] == pytest.approx(7.0)


def test_no_gyroscope_means_none():
    rows = [f"{i * 0.01:.2f},0.1,0.2,9.8" for i in range(40)]
    assert read_recording(_csv("time_s,ax_m_s2,ay_m_s2,az_m_s2", rows)).gyro_rad_s is None


# --- phyphox ---------------------------------------------------------------------------


def _phyphox_with_gyro(separator: str = ",", decimal: str = ".") -> str:
    names = ["Time (s)", *(f"Acceleration {a} (m/s^2)" for a in "xyz")]
    names += [f"Gyroscope {a} (rad/s)" for a in "xyz"]
    lines = [separator.join(f'"{n}"' for n in names)]
    for i in range(60):
        values = [i * 0.01, 0.1, -0.2, 9.8, 0.01 * i, 0.5, -0.5]
        cells = [f"{x:.9E}".replace(".", decimal) for x in values]
        if i == 4:
            cells[4:7] = ["NaN"] * 3  # phyphox pads one sensor's gaps with NaN
        if i == 9:
            cells[1:4] = ["NaN"] * 3
        lines.append(separator.join(cells))
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("separator,decimal", [(",", "."), (";", ","), ("\t", ",")])
def test_phyphox_table_with_gyroscope_columns(separator, decimal):
    rec = read_recording(_phyphox_with_gyro(separator, decimal).encode())
    assert rec.format == "phyphox-csv"
    assert rec.n_samples == 59  # the row without acceleration is dropped
    assert rec.gyro_rad_s is not None and rec.gyro_rad_s.shape == (59, 3)
    assert rec.gyro_rad_s[4, 0] == pytest.approx(0.04)  # interpolated over the gap
    assert rec.gyro_rad_s[9, 0] == pytest.approx(0.10)  # row 9 was dropped, so index 9 is row 10
    np.testing.assert_allclose(rec.gyro_rad_s[0, 1:], [0.5, -0.5])


def test_phyphox_zip_with_gyroscope_columns():
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        archive.writestr("Raw Data.csv", _phyphox_with_gyro())
        archive.writestr("meta/device.csv", '"property","value"\n"deviceModel","test"\n')
    rec = read_recording(buffer.getvalue())
    assert rec.format == "phyphox-zip"
    assert rec.metadata["phyphox deviceModel"] == "test"
    assert rec.gyro_rad_s is not None and rec.gyro_rad_s.shape == (59, 3)


# --- Sensor Logger zip -----------------------------------------------------------------


def _sensorlogger_csv(t_s: np.ndarray, xyz: np.ndarray, *, zero_row: bool = False) -> str:
    lines = ["time,seconds_elapsed,z,y,x"]
    if zero_row:
        lines.append(f"{EPOCH_NS - 10_000_000},0.036,0,0,0")
    for t, (x, y, z) in zip(t_s.tolist(), xyz.tolist(), strict=True):
        lines.append(f"{EPOCH_NS + round(t * 1e9)},{t + 0.046!r},{z!r},{y!r},{x!r}")
    return "\n".join(lines) + "\n"


def _sensorlogger_zip(gyro_start_s: float = 0.0, gyro_end_s: float = 3.0) -> bytes:
    t_acc = np.arange(0.0, 3.0, 0.01)
    acc = np.column_stack([np.full(t_acc.size, 0.1), np.full(t_acc.size, 0.2), np.ones(t_acc.size)])
    t_gyro = np.arange(gyro_start_s, gyro_end_s, 0.02) + 0.003  # its own clock ticks
    gyro = np.column_stack([t_gyro, 2 * t_gyro, np.full(t_gyro.size, -1.0)])  # x = time [s]
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        archive.writestr("Accelerometer.csv", _sensorlogger_csv(t_acc, acc, zero_row=True))
        archive.writestr("Gyroscope.csv", _sensorlogger_csv(t_gyro, gyro))
        archive.writestr("Metadata.csv", "version,device name\n3,test\n")
    return buffer.getvalue()


def test_sensorlogger_zip_gyroscope_resampled_onto_the_accelerometer():
    rec = read_recording(_sensorlogger_zip(gyro_start_s=0.2, gyro_end_s=2.9))
    assert rec.format == "sensorlogger-zip" and rec.n_samples == 300
    gyro = rec.gyro_rad_s
    assert gyro is not None and gyro.shape == (300, 3)
    inside = (rec.t_s > 0.21) & (rec.t_s < 2.88)
    np.testing.assert_allclose(gyro[inside, 0], rec.t_s[inside], atol=1e-6)  # linear: exact
    np.testing.assert_allclose(gyro[inside, 1], 2 * rec.t_s[inside], atol=1e-6)
    np.testing.assert_allclose(gyro[:, 2], -1.0)
    assert gyro[0, 0] == pytest.approx(0.203)  # held at the gyroscope's first value
    assert gyro[-1, 0] == pytest.approx(gyro[inside, 0].max(), abs=0.03)


def test_sensorlogger_zip_gyroscope_missing_most_of_the_set_is_left_out():
    rec = read_recording(_sensorlogger_zip(gyro_start_s=0.0, gyro_end_s=1.0))
    assert rec.gyro_rad_s is None
    assert "not used" in rec.metadata["gyroscope"]


def test_sensorlogger_gyroscope_csv_alone_is_refused_with_advice():
    t = np.arange(0.0, 1.0, 0.01)
    data = _sensorlogger_csv(t, np.zeros((t.size, 3)) + 0.1).encode()
    with pytest.raises(RecordingError, match=r"Gyroscope\.csv, not an accelerometer"):
        read_recording(data, filename="Gyroscope.csv")


def test_physicstoolbox_multi_record_gyroscope(real_fixtures):
    rec = read_recording((real_fixtures / "physicstoolbox-android-gestures.csv").read_bytes())
    assert rec.gyro_rad_s is not None and rec.gyro_rad_s.shape == (rec.n_samples, 3)
    assert np.abs(rec.gyro_rad_s).max() > 0.1  # the phone turned during the gestures


def test_plain_axis_names_with_a_gyroscope_keep_it():
    # 'time,ax,ay,az' is Physics Toolbox's linear layout; its gx columns are still the gyroscope
    rows = [f"{i * 0.01:.2f},0.1,0.2,0.3,0.5,0.6,{i}" for i in range(40)]
    rec = read_recording(_csv("time,ax,ay,az,gx (deg/s),gy (deg/s),gz (deg/s)", rows))
    np.testing.assert_allclose(rec.acc_m_s2[0], [0.1, 0.2, 0.3])
    np.testing.assert_allclose(rec.gyro_rad_s[3], np.radians([0.5, 0.6, 3.0]))
