"""Readers: the real phone exports in ../shared/fixtures/real and hand-written variants."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest

from engine.errors import RecordingError
from engine.recordings import FORMATS, read_recording

G0 = 9.80665

REAL = {
    # file: (format, includes_gravity, approximate rate [Hz], samples used)
    "phyphox-android-with-g-still.zip": ("phyphox-zip", True, 411.6, 7504),
    "phyphox-ios-without-g-jumping.csv": ("phyphox-csv", False, 99.8, 29466),
    "phyphox-resaved-excel-walking.csv": ("phyphox-csv", False, 100.1, 6235),
    "physicstoolbox-android-gestures.csv": ("physicstoolbox-gforce", True, 416.7, 23154),
    "sensorlogger-android-Accelerometer-driving.csv": (
        "sensorlogger-accelerometer",
        False,
        100,
        20295,
    ),
    "sensorlogger-android-TotalAcceleration-driving.csv": ("sensorlogger-total", True, 59.4, 12048),
}


@pytest.mark.parametrize("name", sorted(REAL))
def test_real_exports_are_detected_and_read(real_fixtures, name):
    fmt, gravity, rate, n = REAL[name]
    rec = read_recording((real_fixtures / name).read_bytes())
    assert rec.format == fmt
    assert rec.includes_gravity is gravity
    assert rec.sample_rate_hz == pytest.approx(rate, rel=0.01)
    assert rec.n_samples == n
    assert rec.acc_m_s2.shape == (n, 3)
    assert rec.t_s[0] == 0.0 and np.all(np.diff(rec.t_s) > 0)
    magnitude = np.median(np.linalg.norm(rec.acc_m_s2, axis=1))
    assert (8.5 < magnitude < 11.0) if gravity else (magnitude < 9.0)


def test_phyphox_zip_first_values_and_device(real_fixtures):
    rec = read_recording((real_fixtures / "phyphox-android-with-g-still.zip").read_bytes())
    # first data row: 3.352406400E-2,3.759722710E-1,3.349951655E-2,9.849455833E0
    np.testing.assert_allclose(rec.acc_m_s2[0], [0.3759722710, 0.03349951655, 9.849455833])
    assert rec.t_s[1] == pytest.approx(3.595385600e-2 - 3.352406400e-2)
    assert rec.metadata["phyphox deviceModel"] == "SM-G780G"


def test_sensorlogger_axis_order_and_zero_row(real_fixtures):
    rec = read_recording(
        (real_fixtures / "sensorlogger-android-Accelerometer-driving.csv").read_bytes()
    )
    # the zero first row is dropped; the file's columns are z,y,x
    # row 2: time, elapsed, z=-0.01996612548828125, y=0.8577847480773926, x=0.767469584941864
    np.testing.assert_allclose(
        rec.acc_m_s2[0], [0.767469584941864, 0.8577847480773926, -0.01996612548828125]
    )
    assert rec.sample_rate_hz == pytest.approx(100.0, rel=1e-3)


def test_sensorlogger_without_header_and_filename_decides(real_fixtures):
    text = (real_fixtures / "sensorlogger-android-TotalAcceleration-driving.csv").read_text()
    body = text.split("\n", 1)[1].encode()
    rec = read_recording(body)
    assert rec.format == "sensorlogger-total" and rec.includes_gravity
    forced = read_recording(body, format="sensorlogger-accelerometer")
    assert forced.format == "sensorlogger-accelerometer"


def test_physicstoolbox_multi_record_can_be_forced_to_linear(real_fixtures):
    data = (real_fixtures / "physicstoolbox-android-gestures.csv").read_bytes()
    rec = read_recording(data, format="physicstoolbox-linear")
    assert rec.format == "physicstoolbox-linear" and not rec.includes_gravity
    # sample-and-hold rows are removed: the linear sensor updates ~824 times in 56 s
    assert 700 < rec.n_samples < 900
    gforce = read_recording(data)
    np.testing.assert_allclose(gforce.acc_m_s2[0], np.array([0.3019, 0.7033, 0.7793]) * G0)


def test_metadata_csv_is_refused_with_advice(real_fixtures):
    data = (real_fixtures / "sensorlogger-android-Metadata-driving.csv").read_bytes()
    with pytest.raises(RecordingError, match="Metadata"):
        read_recording(data)


def _phyphox_text(separator: str, decimal: str, *, with_g: bool = True) -> str:
    prefix = "Acceleration" if with_g else "Linear Acceleration"
    names = ["Time (s)", *(f"{prefix} {a} (m/s^2)" for a in "xyz"), "Absolute acceleration (m/s^2)"]
    lines = [separator.join(f'"{n}"' for n in names)]
    for i in range(50):
        values = [i * 0.01, 0.1 * i, -0.02, 9.81 if with_g else 0.5, 9.9]
        cells = [f"{x:.9E}".replace(".", decimal) for x in values]
        if i == 3:
            cells[1:4] = ["NaN", "NaN", "NaN"]
        lines.append(separator.join(cells))
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(
    "separator,decimal", [(",", "."), ("\t", "."), (";", "."), ("\t", ","), (";", ",")]
)
def test_phyphox_all_five_dialects(separator, decimal):
    rec = read_recording(_phyphox_text(separator, decimal).encode())
    assert rec.format == "phyphox-csv" and rec.includes_gravity
    assert rec.n_samples == 49  # the NaN row is dropped
    assert rec.acc_m_s2[1, 0] == pytest.approx(0.1)
    assert rec.acc_m_s2[1, 2] == pytest.approx(9.81)
    assert rec.sample_rate_hz == pytest.approx(100.0)


def test_phyphox_without_g_is_flagged():
    rec = read_recording(_phyphox_text(";", ",", with_g=False).encode())
    assert not rec.includes_gravity


def test_sensorlog_ios_with_and_without_gravity():
    header = (
        "loggingTime(txt),loggingSample(N),accelerometerTimestamp_sinceReboot(s),"
        "accelerometerAccelerationX(G),accelerometerAccelerationY(G),accelerometerAccelerationZ(G),"
        "motionTimestamp_sinceReboot(s),motionUserAccelerationX(G),motionUserAccelerationY(G),"
        "motionUserAccelerationZ(G)"
    )
    rows = [
        f"2019-01-26 16:15:39.{i:03d} +0100,{i},{1000 + i * 0.01:.3f},0.01,-0.02,-1.0,"
        f"{1000 + i * 0.01:.3f},0.001,0.002,0.05"
        for i in range(40)
    ]
    data = ("\n".join([header, *rows]) + "\n").encode()
    rec = read_recording(data)
    assert rec.format == "sensorlog-ios" and rec.includes_gravity
    assert rec.acc_m_s2[0, 2] == pytest.approx(-G0)
    only_user = "\n".join(
        [",".join(header.split(",")[:2] + header.split(",")[6:])]
        + [",".join(r.split(",")[:2] + r.split(",")[6:]) for r in rows]
    )
    rec = read_recording(only_user.encode())
    assert not rec.includes_gravity
    assert rec.acc_m_s2[0, 2] == pytest.approx(0.05 * G0)


def test_physicstoolbox_ios_absolute_time_european():
    lines = ["time;gFx;gFy;gFz;TgF;"]
    for i in range(30):
        lines.append(
            f"2018-10-03 17:23:{55 + i // 100:02d}.{(i % 100) * 100:04d};0,01;0,02;1,00;1,00;"
        )
    rec = read_recording("\n".join(lines).encode())
    assert rec.format == "physicstoolbox-gforce"
    assert rec.sample_rate_hz == pytest.approx(100.0)
    assert rec.acc_m_s2[0, 2] == pytest.approx(G0)


@pytest.mark.parametrize(
    "header,factor",
    [
        ("t (s),ax (m/s^2),ay (m/s^2),az (m/s^2)", 1.0),
        ("time,ax [m/s2],ay [m/s2],az [m/s2]", 1.0),
        ("timestamp (ms),ax (g),ay (g),az (g)", G0),
    ],
)
def test_generic_units_from_header(header, factor):
    step = 10.0 if "(ms)" in header else 0.01
    rows = [f"{i * step},0.1,0.2,1.0" for i in range(30)]
    rec = read_recording(("\n".join([header, *rows])).encode())
    assert rec.format == "generic-csv"
    assert rec.acc_m_s2[0, 2] == pytest.approx(factor)
    assert rec.sample_rate_hz == pytest.approx(100.0)


def test_generic_single_axis_and_stated_unit():
    rows = [f"{i * 0.005},{0.01 * i}" for i in range(30)]
    data = ("time,vertical\n" + "\n".join(rows)).encode()
    with pytest.raises(RecordingError, match="unit"):
        read_recording(data)
    rec = read_recording(data, units="g")
    assert rec.acc_m_s2.shape == (30, 1)
    assert rec.acc_m_s2[2, 0] == pytest.approx(0.02 * G0)


def test_unknown_unit_is_named():
    rows = [f"{i * 0.01},1,2,3" for i in range(30)]
    data = ("t (s),ax (ft/s^2),ay (ft/s^2),az (ft/s^2)\n" + "\n".join(rows)).encode()
    with pytest.raises(RecordingError, match="ft/s"):
        read_recording(data)


def test_sensorlogger_zip(real_fixtures):
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name in ("TotalAcceleration", "Accelerometer", "Metadata"):
            path = real_fixtures / f"sensorlogger-android-{name}-driving.csv"
            archive.writestr(f"{name}.csv", path.read_bytes())
    rec = read_recording(buffer.getvalue())
    assert rec.format == "sensorlogger-zip" and rec.includes_gravity
    assert rec.n_samples == 12048


def test_forcing_a_wrong_format_says_so(real_fixtures):
    data = (real_fixtures / "phyphox-resaved-excel-walking.csv").read_bytes()
    with pytest.raises(RecordingError, match="not a SensorLog"):
        read_recording(data, format="sensorlog-ios")
    with pytest.raises(RecordingError, match="unknown format"):
        read_recording(data, format="nope")


def test_formats_list_is_complete():
    assert set(FORMATS) >= {
        "phyphox-csv",
        "phyphox-zip",
        "sensorlogger-accelerometer",
        "sensorlogger-total",
        "physicstoolbox-gforce",
        "physicstoolbox-linear",
        "sensorlog-ios",
        "generic-csv",
    }


def _zip_needing_version(version: int) -> bytes:
    """A phyphox-like zip whose central directory asks for zip ``version`` (x10) to extract."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        archive.writestr("Raw Data.csv", '"Time (s)","Acceleration x (m/s^2)"\n0,1\n')
    data = bytearray(buffer.getvalue())
    central = data.index(b"PK\x01\x02")
    data[central + 6 : central + 8] = version.to_bytes(2, "little")  # version needed to extract
    return bytes(data)


def test_zip_of_an_unreadable_zip_version_is_a_recording_error():
    # Found by the upload fuzzer: zipfile raises NotImplementedError for such a directory.
    with pytest.raises(RecordingError) as err:
        read_recording(_zip_needing_version(64), filename="export.zip")
    assert "zip" in str(err.value) and "export it again" in str(err.value)
