"""legpress's own recording format (issue 17, item 3): the recording page's JSON document
is read like any export, and a set in it is analysed as the same set in another format."""

from __future__ import annotations

import json

import numpy as np
import pytest

from engine.errors import RecordingError
from engine.formats.legpress_json import COLUMNS
from engine.params import Athlete, Lift, Machine
from engine.recordings import read_recording
from engine.signal import analyze_bytes
from engine.synthetic import PhoneArtifacts, SyntheticSet, synthesize_set
from engine.synthetic_writers import write_recording

ATHLETE = Athlete(80.0, 220.0, 0.5)


@pytest.fixture(scope="module")
def handled_set() -> SyntheticSet:
    """Five reps at 100 Hz with the phone put on the stack and taken off (a gyroscope)."""
    return synthesize_set(
        ATHLETE,
        Machine(),
        Lift(150.0),
        n_reps=5,
        artifacts=PhoneArtifacts(
            sample_rate_hz=100.0, noise_m_s2=0.05, tilt_deg=10.0, handling_s=(1.0, 2.0)
        ),
        rng=np.random.default_rng(17),
    )


def _same_reps(a, b) -> None:
    assert len(a.reps) == len(b.reps) > 0
    for x, y in zip(a.reps, b.reps, strict=True):
        assert x.start_s == pytest.approx(y.start_s, abs=0.002)
        assert x.end_s == pytest.approx(y.end_s, abs=0.002)
        assert x.mean_velocity_m_s == pytest.approx(y.mean_velocity_m_s, rel=1e-4)
        assert x.peak_velocity_m_s == pytest.approx(y.peak_velocity_m_s, rel=1e-4)


def test_a_set_in_our_format_is_analysed_as_the_same_set_in_a_csv(handled_set) -> None:
    assert handled_set.gyro_rad_s is not None
    ours = analyze_bytes(write_recording(handled_set, "legpress-recording"))
    csv = analyze_bytes(write_recording(handled_set, "generic-csv"))
    assert ours.format == "legpress-recording"
    _same_reps(ours, csv)
    assert len(ours.reps) == len(handled_set.reps)


@pytest.mark.parametrize(
    "options", [{"ios": True}, {"gravity": False}], ids=["ios-sign", "gravity-free"]
)
def test_a_reversed_sign_or_a_gravity_free_recording_gives_the_same_reps(
    handled_set, options
) -> None:
    plain = analyze_bytes(write_recording(handled_set, "legpress-recording"))
    other = analyze_bytes(write_recording(handled_set, "legpress-recording", **options))
    _same_reps(other, plain)


def test_the_rotation_rate_is_read_as_the_gyroscope_in_x_y_z(handled_set) -> None:
    rec = read_recording(write_recording(handled_set, "legpress-recording"))
    assert rec.includes_gravity
    assert rec.t_s[0] == 0.0
    np.testing.assert_allclose(rec.t_s, handled_set.t_s - handled_set.t_s[0], atol=6e-5)
    np.testing.assert_allclose(rec.gyro_rad_s, handled_set.gyro_rad_s, atol=1e-9)
    np.testing.assert_allclose(rec.acc_m_s2, handled_set.acc_m_s2, atol=1e-9)
    without = read_recording(write_recording(handled_set, "legpress-recording", gyro=False))
    assert without.gyro_rad_s is None


def test_the_recordings_id_user_agent_and_interval_are_kept(handled_set) -> None:
    rec = read_recording(write_recording(handled_set, "legpress-recording"))
    assert rec.metadata["client_id"] == "6f1c2d3e-0000-4000-8000-00000000beef"
    assert rec.metadata["user_agent"].startswith("Mozilla/5.0")
    assert float(rec.metadata["interval_ms"]) == pytest.approx(10.0)
    assert rec.columns[0] == "time_stamp_ms"


def _document(**changes: object) -> bytes:
    rows = [[10.0 * k, 10.0, 0.0, 0.0, 9.8, 0.0, 0.0, 0.0, None, None, None] for k in range(100)]
    doc = {"format": "legpress-recording", "version": 1, "columns": list(COLUMNS)}
    doc["samples"] = rows
    doc.update(changes)
    return json.dumps(doc).encode()


def test_nulls_are_read_as_missing_and_a_phone_without_gyroscope_has_none() -> None:
    rec = read_recording(_document())
    assert rec.gyro_rad_s is None and rec.n_samples == 100
    assert rec.sample_rate_hz == pytest.approx(100.0)


@pytest.mark.parametrize(
    "data,message",
    [
        (_document(version=2), "version 2"),
        (_document(samples=[[1.0, 2.0]] * 30), "must hold its 11 columns"),
        (_document(samples=[["a"] * 11] * 30), "not rows of numbers"),
        (_document(columns=["interval_ms", *COLUMNS[1:]]), "no 'time_stamp_ms'"),
        (_document(format="kinovea"), "names no recording format"),
        (b'{"format": "legpress-recording", "samples": [1, 2', "not valid JSON"),
    ],
    ids=["version", "short-rows", "strings", "no-time", "other-format", "truncated"],
)
def test_a_broken_document_is_refused_with_what_to_do(data: bytes, message: str) -> None:
    with pytest.raises(RecordingError, match=message):
        read_recording(data)


def test_forcing_our_format_on_a_csv_names_the_mismatch(handled_set) -> None:
    with pytest.raises(RecordingError, match="not a JSON document"):
        read_recording(write_recording(handled_set, "generic-csv"), format="legpress-recording")
