"""Bad input never crashes and never silently succeeds: one documented error type.

The property tests run 200 examples each; set ``LEGPRESS_HYPOTHESIS_EXAMPLES``
for more (e.g. 5000 before a release).
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from engine.errors import RecordingError
from engine.recordings import Recording, read_recording
from engine.signal import analyze, analyze_bytes

EXAMPLES = int(os.environ.get("LEGPRESS_HYPOTHESIS_EXAMPLES", "200"))
PROPERTY = settings(
    max_examples=EXAMPLES,
    deadline=None,
    # CI's examples are fixed (a green main stays green); developers' runs stay random.
    derandomize=os.environ.get("CI", "").lower() in ("1", "true"),
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
#: Bytes kept of each real export for the mutation test (a few hundred rows).
HEAD_BYTES = 12_000

HEADER = '"Time (s)","Acceleration x (m/s^2)","Acceleration y (m/s^2)","Acceleration z (m/s^2)"'


def rows(n: int, *, start: float = 0.0, step: float = 0.01, gyro: bool = False) -> str:
    rates = ",0.5,0.6,0.7" if gyro else ""
    return "\n".join(f"{start + i * step:.4f},0.1,0.2,9.8{rates}" for i in range(n))


@pytest.mark.parametrize(
    "data,needle",
    [
        (b"", "empty"),
        (b"   \n\n \r\n", "empty"),
        (HEADER.encode() + b"\n", "no data rows"),
        (bytes(range(256)) * 40, "binary"),
        (b"\x1f\x8b\x08\x00" + bytes(500), "binary"),
        (b"name,comment\nfoo,bar\nbaz,qux\n", "numbers"),
        (b"just one line of words without separators\n", "columns"),
        ((HEADER + "\n" + "\n".join("NaN,NaN,NaN,NaN" for _ in range(50))).encode(), "numbers"),
        (
            (HEADER + "\n" + "\n".join(f"{i * 0.01},NaN,NaN,NaN" for i in range(50))).encode(),
            "no numbers",
        ),
        ((HEADER + "\n" + rows(30) + "\n" + rows(30, start=0.1)).encode(), "backwards"),
        ((HEADER + "\n" + rows(5)).encode(), "only 5 valid samples"),
        (("t (s),ax (furlongs),ay (furlongs),az (furlongs)\n" + rows(40)).encode(), "unknown"),
        (("t (h),ax (g),ay (g),az (g)\n" + rows(40)).encode(), "time unit"),
        (("t,ax (m/s^2),ay (m/s^2),az (m/s^2)\n" + rows(40, step=10.0)).encode(), "seconds"),
        (b"PK\x03\x04" + bytes(100), "zip"),
        ((HEADER + "\n" + rows(40) + "\n1e9,0.1,0.2,9.8\n").encode(), "far longer than a set"),
        ((HEADER + "\n" + rows(40) + "\n" + rows(40, start=500.0)).encode(), "mostly gaps"),
        # the real fault first, however the units are written (issue 11)
        (("t,ax,ay,az\n" + rows(30) + "\n" + rows(30)).encode(), "backwards"),
        (("time_s,ax_m_s2,ay_m_s2,az_m_s2\n" + rows(2)).encode(), "only 2 valid samples"),
        (("t (s),ax (ft/s^2),ay,az\n" + rows(2)).encode(), "only 2 valid samples"),
        (
            ("time_s,ax_g,ay_g,az_g,gx (rpm),gy (rpm),gz (rpm)\n" + rows(40, gyro=True)).encode(),
            "unknown gyroscope unit 'rpm'",
        ),
        (b"t,ax\n" + b"0,1\n" * 2_000_100, "more than the 2,000,000 samples"),
    ],
)
def test_bad_files_raise_one_clear_error(data, needle):
    with pytest.raises(RecordingError, match=needle):
        analyze_bytes(data)


def test_too_short_to_analyse():
    data = (HEADER + "\n" + rows(60)).encode()  # 0.6 s
    with pytest.raises(RecordingError, match="too short"):
        analyze_bytes(data)


def test_rest_only_is_not_an_error():
    data = (HEADER + "\n" + rows(800)).encode()
    result = analyze_bytes(data)
    assert result.reps == ()
    assert "rest" in result.message


def test_all_constant_acceleration_without_gravity():
    t = np.arange(0, 5, 0.01)
    acc = np.zeros((t.size, 3))
    result = analyze(Recording("generic-csv", t, acc, False, 100.0))
    assert result.reps == () and result.message


@PROPERTY
@given(st.binary(max_size=4000))
def test_arbitrary_bytes_raise_nothing_but_recording_error(data):
    try:
        result = analyze_bytes(data)
    except RecordingError as exc:
        assert str(exc)
    else:
        assert result.reps == () or all(r.duration_s > 0 for r in result.reps)


@PROPERTY
@given(st.text(alphabet='0123456789.,;\t-eE\nNaN "', max_size=3000))
def test_arbitrary_csv_like_text(data):
    try:
        analyze_bytes(data.encode())
    except RecordingError as exc:
        assert str(exc)


def _real_heads(directory) -> list[bytes]:
    heads = []
    for path in sorted(directory.glob("*.csv")):
        heads.append(path.read_bytes()[:HEAD_BYTES])
    return heads


mutation = st.tuples(
    st.sampled_from(["flip", "insert", "delete", "truncate", "duplicate"]),
    st.floats(0.0, 1.0),
    st.floats(0.0, 1.0),
    st.binary(min_size=1, max_size=20),
)


@PROPERTY
@given(index=st.integers(0, 10), edits=st.lists(mutation, min_size=1, max_size=6))
def test_mutated_real_files_raise_nothing_but_recording_error(real_fixtures, index, edits):
    heads = _real_heads(real_fixtures)
    data = bytearray(heads[index % len(heads)])
    for kind, where, length, payload in edits:
        if not data:
            break
        at = int(where * (len(data) - 1))
        span = max(1, int(length * 200))
        if kind == "flip":
            data[at] ^= payload[0] or 1
        elif kind == "insert":
            data[at:at] = payload
        elif kind == "delete":
            del data[at : at + span]
        elif kind == "truncate":
            del data[at:]
        else:
            data[at:at] = data[at : at + span]
    try:
        analyze_bytes(bytes(data))
    except RecordingError as exc:
        assert str(exc)


@pytest.mark.parametrize("fmt", ["phyphox-csv", "sensorlog-ios", "physicstoolbox-linear"])
def test_forcing_any_format_on_any_real_file_is_safe(real_fixtures, fmt):
    for path in sorted(real_fixtures.glob("*.csv")):
        try:
            read_recording(path.read_bytes()[:HEAD_BYTES], format=fmt)
        except RecordingError as exc:
            assert str(exc)
