"""Readers: every common way of writing units in a header, and refusals that name the real fault."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.errors import RecordingError
from engine.formats.units import (
    acceleration_factor,
    angular_rate_factor,
    read_column_name,
    time_factor,
)
from engine.recordings import read_recording
from engine.signal import analyze_bytes

G0 = 9.80665


def _csv(header: str, rows: list[str]) -> bytes:
    return ("\n".join([header, *rows]) + "\n").encode()


def _rows(n: int = 40, *, step: float = 0.01, z: float = 1.0) -> list[str]:
    return [f"{i * step:.6f},0.1,0.2,{z}" for i in range(n)]


@pytest.mark.parametrize(
    "header,factor",
    [
        ("time_s,ax_m_s2,ay_m_s2,az_m_s2", 1.0),
        ("time_s,ax_mps2,ay_mps2,az_mps2", 1.0),
        ("time,ax (m/s²),ay (m/s²),az (m/s²)", 1.0),
        ("time,ax [m/s^2],ay [m/s^2],az [m/s^2]", 1.0),
        ("time_s,acc_x_m_s_2,acc_y_m_s_2,acc_z_m_s_2", 1.0),
        ("t,accX (m s-2),accY (m s-2),accZ (m s-2)", 1.0),
        ("time_s,ax_g,ay_g,az_g", G0),
        ("time,ax (g),ay (g),az (g)", G0),
        ("time,accel_x (G),accel_y (G),accel_z (G)", G0),
        ("time_s,accel_x_g,accel_y_g,accel_z_g", G0),
    ],
)
def test_acceleration_units_in_every_common_spelling(header, factor):
    rec = read_recording(_csv(header, _rows()))
    assert rec.format == "generic-csv"
    assert rec.acc_m_s2.shape == (40, 3)
    np.testing.assert_allclose(rec.acc_m_s2[0], np.array([0.1, 0.2, 1.0]) * factor)
    assert rec.sample_rate_hz == pytest.approx(100.0)


@pytest.mark.parametrize(
    "time_name,step,rate",
    [
        ("time_s", 0.01, 100.0),
        ("t_ms", 10.0, 100.0),
        ("timestamp_ns", 5e6, 200.0),
        ("timestamp (us)", 2000.0, 500.0),
        ("Time [ms]", 20.0, 50.0),
        ("t", 0.004, 250.0),
    ],
)
def test_time_units_in_every_common_spelling(time_name, step, rate):
    header = f"{time_name},ax_m_s2,ay_m_s2,az_m_s2"
    rec = read_recording(_csv(header, _rows(step=step)))
    assert rec.sample_rate_hz == pytest.approx(rate)
    assert rec.duration_s == pytest.approx(39 / rate)


@pytest.mark.parametrize("names", ["accX,accY,accZ", "acc_x,acc_y,acc_z", "ax,ay,az"])
def test_axis_names_without_unit_take_the_stated_unit(names):
    data = _csv(f"timestamp,{names}", _rows(z=-1.0))
    rec = read_recording(data, units="g")
    assert rec.acc_m_s2[0, 2] == pytest.approx(-G0)


def test_axes_are_taken_by_name_not_position():
    header = "time_s,az_m_s2,temperature,ax_m_s2,ay_m_s2"
    rows = [f"{i * 0.01:.2f},9.8,21.5,0.1,0.2" for i in range(40)]
    rec = read_recording(_csv(header, rows))
    np.testing.assert_allclose(rec.acc_m_s2[0], [0.1, 0.2, 9.8])
    assert rec.columns == ("time_s", "ax_m_s2", "ay_m_s2", "az_m_s2")


# --- the refusal names the real fault ---------------------------------------------------


def test_time_running_backwards_is_named_before_a_missing_unit():
    rows = _rows(30) + _rows(30)  # the second half starts again at 0
    with pytest.raises(RecordingError, match="time runs backwards"):
        read_recording(_csv("t,ax,ay,az", rows))


def test_two_rows_are_named_before_a_missing_unit():
    with pytest.raises(RecordingError, match="only 2 valid samples"):
        read_recording(_csv("t,ax,ay,az", _rows(2)))


def test_two_rows_are_named_before_an_unknown_unit():
    with pytest.raises(RecordingError, match="only 2 valid samples"):
        read_recording(_csv("t (s),ax (ft/s^2),ay (ft/s^2),az (ft/s^2)", _rows(2)))


def test_empty_acceleration_is_named_before_a_missing_unit():
    rows = [f"{i * 0.01:.2f},NaN,NaN,NaN" for i in range(40)]
    with pytest.raises(RecordingError, match="no acceleration column with numbers"):
        read_recording(_csv("t,vertical,lateral,forward", rows))


def test_wrong_rate_is_named_before_an_unknown_unit():
    with pytest.raises(RecordingError, match="per second"):
        read_recording(_csv("t,ax (furlongs),ay (furlongs),az (furlongs)", _rows(step=10.0)))


def test_project_style_header_with_two_rows_says_so():
    with pytest.raises(RecordingError, match="only 2 valid samples"):
        read_recording(_csv("time_s,ax_m_s2,ay_m_s2,az_m_s2", _rows(2)))


def test_missing_unit_says_where_to_state_it():
    with pytest.raises(RecordingError) as err:
        read_recording(_csv("time,vertical", [f"{i * 0.01},0.1" for i in range(40)]))
    message = str(err.value)
    assert "upload form" in message and "'units'" in message and "--units" in message
    assert "\n" not in message


def test_unknown_units_are_named():
    with pytest.raises(RecordingError, match="unknown acceleration unit 'ft/s\\^2'"):
        read_recording(_csv("t (s),ax (ft/s^2),ay (ft/s^2),az (ft/s^2)", _rows()))
    with pytest.raises(RecordingError, match="unknown time unit 'h'"):
        read_recording(_csv("t (h),ax (g),ay (g),az (g)", _rows()))


def test_mixed_units_are_refused():
    with pytest.raises(RecordingError, match="different units"):
        read_recording(_csv("time_s,ax_g,ay_m_s2,az_m_s2", _rows()))


def test_refusals_reach_analyze_in_the_same_words():
    with pytest.raises(RecordingError, match="time runs backwards"):
        analyze_bytes(_csv("t,ax,ay,az", _rows(30) + _rows(30)))


# --- the grammar, over every combination it names -----------------------------------

_ACC_NAMES = ["a", "acc", "accel", "acceleration", "Acc", "ACCEL", "linear_acc"]
_GYRO_NAMES = ["g", "gyro", "gyroscope", "Gyro", "w", "rotationRate"]
_JOINS = ["", "_", " ", "-"]
_ACC_UNITS = [
    ("_m_s2", 1.0),
    ("_m_s_2", 1.0),
    ("_mps2", 1.0),
    (" (m/s²)", 1.0),
    (" [m/s^2]", 1.0),
    ("(m/s2)", 1.0),
    ("_g", G0),
    (" (g)", G0),
    ("[G]", G0),
    ("", None),
]
_GYRO_UNITS = [
    ("_rad_s", 1.0),
    (" (rad/s)", 1.0),
    ("_deg_s", np.pi / 180),
    (" (deg/s)", np.pi / 180),
]


@settings(max_examples=300, deadline=None)
@given(
    st.sampled_from(_ACC_NAMES),
    st.sampled_from(_JOINS),
    st.sampled_from("xyzXYZ"),
    st.sampled_from(_ACC_UNITS),
)
def test_grammar_reads_any_acceleration_name(prefix, join, axis, unit_and_factor):
    unit, factor = unit_and_factor
    name = read_column_name(f"{prefix}{join}{axis}{unit}")
    assert (name.quantity, name.axis) == ("acceleration", axis.lower())
    if factor is None:
        assert name.unit is None
    else:
        assert acceleration_factor(name.unit) == pytest.approx(factor)


@settings(max_examples=200, deadline=None)
@given(
    st.sampled_from(_GYRO_NAMES),
    st.sampled_from(_JOINS),
    st.sampled_from("xyz"),
    st.sampled_from(_GYRO_UNITS),
)
def test_grammar_reads_any_gyroscope_name(prefix, join, axis, unit_and_factor):
    unit, factor = unit_and_factor
    name = read_column_name(f"{prefix}{join}{axis}{unit}")
    assert (name.quantity, name.axis) == ("angular rate", axis)
    assert angular_rate_factor(name.unit) == pytest.approx(factor)


@pytest.mark.parametrize(
    "name,factor",
    [("time_s", 1.0), ("t_ms", 1e-3), ("timestamp_ns", 1e-9), ("Time (s)", 1.0), ("t [us]", 1e-6)],
)
def test_grammar_reads_time_names(name, factor):
    column = read_column_name(name)
    assert column.quantity == "time"
    assert time_factor(column.unit) == pytest.approx(factor)
