"""`legpress analyze` through the real console script, in subprocesses."""

from __future__ import annotations

import itertools
import json
import pathlib
import subprocess
import sys

import pytest

LEGPRESS = pathlib.Path(sys.executable).parent / "legpress"
REP_KEYS = {
    "start_s",
    "end_s",
    "peak_velocity_m_s",
    "time_to_peak_s",
    "mean_velocity_m_s",
    "duration_s",
    "displacement_m",
}


def run(*args: str | pathlib.Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(LEGPRESS), "analyze", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )


@pytest.mark.parametrize(
    "name,fmt",
    [
        ("phyphox-resaved-excel-walking.csv", "phyphox-csv"),
        ("sensorlogger-android-TotalAcceleration-driving.csv", "sensorlogger-total"),
        ("physicstoolbox-android-gestures.csv", "physicstoolbox-gforce"),
    ],
)
def test_json_contract_on_real_exports(real_fixtures, name, fmt):
    result = run(real_fixtures / name, "--json")
    assert result.returncode == 0, result.stderr
    payload = json.loads(result.stdout)
    assert payload["format"] == fmt
    assert payload["sample_rate_hz"] > 40
    assert isinstance(payload["reps"], list)
    for rep in payload["reps"]:
        assert set(rep) >= REP_KEYS
        assert rep["end_s"] > rep["start_s"]


def test_rest_only_recording_exits_0_with_message(real_fixtures):
    result = run(real_fixtures / "phyphox-android-with-g-still.zip", "--json")
    assert result.returncode == 0, result.stderr
    payload = json.loads(result.stdout)
    assert payload["format"] == "phyphox-zip"
    assert payload["reps"] == []
    assert "rest" in payload["message"]


def test_jumping_is_not_a_set_and_the_table_says_why(real_fixtures):
    """A person jumping gave 36 overlapping "reps" with metres of travel; now none, in words."""
    result = run(real_fixtures / "phyphox-ios-without-g-jumping.csv")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0] == "phyphox-ios-without-g-jumping.csv: phyphox-csv, 99.8 Hz, 0 rep(s)"
    assert lines[1].startswith("this does not look like a leg-press set")
    assert "upload the recording of the set" in lines[1].lower()
    payload = json.loads(run(real_fixtures / "phyphox-ios-without-g-jumping.csv", "--json").stdout)
    assert payload["reps"] == [] and payload["message"] == lines[1]


@pytest.mark.parametrize(
    "content,needle",
    [
        (b"", "empty"),
        (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\x00\x00", "binary"),
        (b'"Time (s)","Acceleration x (m/s^2)","Acceleration y (m/s^2)"\n', "no data"),
        (b"hello world\nthis is text\n", "columns"),
    ],
)
def test_bad_files_exit_2_with_one_line(tmp_path, content, needle):
    path = tmp_path / "upload.csv"
    path.write_bytes(content)
    result = run(path, "--json")
    assert result.returncode == 2
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("legpress: error:")
    assert needle in lines[0]
    assert "Traceback" not in result.stderr


def test_metadata_file_and_forced_format(real_fixtures):
    result = run(real_fixtures / "sensorlogger-android-Metadata-driving.csv")
    assert result.returncode == 2 and "Metadata" in result.stderr
    result = run(real_fixtures / "phyphox-resaved-excel-walking.csv", "--format", "bogus")
    assert result.returncode == 2 and "unknown format" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_missing_file(tmp_path):
    result = run(tmp_path / "nope.csv")
    assert result.returncode == 2
    assert "cannot read" in result.stderr and "Traceback" not in result.stderr


def test_synthetic_set_reps_match_the_truth(tmp_path):
    import numpy as np

    from engine.params import Athlete, Lift, Machine
    from engine.synthetic import synthesize_set, write_recording

    s = synthesize_set(
        Athlete(body_mass_kg=75.0, one_rm_kg=180.0, fast_fraction=0.6),
        Machine(),
        Lift(load_kg=110.0),
        n_reps=4,
        sample_rate_hz=100.0,
        rng=np.random.default_rng(21),
    )
    path = tmp_path / "set.csv"
    path.write_bytes(write_recording(s, "phyphox-csv", separator=";", decimal=","))
    result = run(path, "--json", "--format", "phyphox-csv")
    assert result.returncode == 0, result.stderr
    payload = json.loads(result.stdout)
    assert payload["format"] == "phyphox-csv" and payload["message"] is None
    assert len(payload["reps"]) == 4
    for rep, truth in zip(payload["reps"], s.reps, strict=True):
        assert abs(rep["start_s"] - truth.start_s) < 0.03
        assert abs(rep["peak_velocity_m_s"] / truth.peak_velocity_m_s - 1) < 0.03
    for rep, after in itertools.pairwise(payload["reps"]):
        assert rep["end_s"] <= after["start_s"]
    table = run(path, "--format", "phyphox-csv").stdout.splitlines()
    assert table[0].startswith("set.csv: phyphox-csv, ") and table[0].endswith(" Hz, 4 rep(s)")
    assert "peak v [m/s]" in table[1] and len(table) == 2 + 4
    first = table[2].split()
    # the table prints 3 decimals, the JSON 4
    assert first[0] == "1" and abs(float(first[1]) - payload["reps"][0]["start_s"]) <= 5e-4


#: Runs the real `legpress` entry point in a fresh process with the reps of the analysis
#: marked as the signal stage will mark them (argv[1]: JSON {rep index: fields}); every
#: other rep a sound rep from rest.
MARKED_CLI = """
import dataclasses, json, sys
import engine.signal as signal
marks = {int(k): v for k, v in json.loads(sys.argv[1]).items()}
real = signal.analyze_bytes
sound = {"start_kind": "rest", "flags": (), "confidence": 1.0}
def analyze_bytes(*args, **kwargs):
    analysis = real(*args, **kwargs)
    reps = tuple(
        dataclasses.replace(rep, **(sound | {k: tuple(v) if k == "flags" else v
                                             for k, v in marks.get(i, {}).items()}))
        for i, rep in enumerate(analysis.reps)
    )
    return dataclasses.replace(analysis, reps=reps)
signal.analyze_bytes = analyze_bytes
from app.cli import main
main(sys.argv[2:])
"""


def run_marked(marks: dict, *args: str | pathlib.Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", MARKED_CLI, json.dumps(marks), *map(str, args)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


@pytest.fixture(scope="module")
def synthetic_set(tmp_path_factory) -> pathlib.Path:
    import numpy as np

    from engine.params import Athlete, Lift, Machine
    from engine.synthetic import synthesize_set, write_recording

    s = synthesize_set(
        Athlete(body_mass_kg=75.0, one_rm_kg=180.0, fast_fraction=0.6),
        Machine(),
        Lift(load_kg=110.0),
        n_reps=3,
        rng=np.random.default_rng(5),
    )
    path = tmp_path_factory.mktemp("cli") / "set.csv"
    path.write_bytes(write_recording(s, "phyphox-csv"))
    return path


def test_each_rep_says_how_it_started_its_flags_and_confidence(synthetic_set):
    marks = {"0": {"start_kind": "touch_and_go"}, "1": {"flags": ["drift"], "confidence": 0.5}}
    done = run_marked(marks, "analyze", synthetic_set, "--json")
    assert done.returncode == 0, done.stderr
    reps = json.loads(done.stdout)["reps"]
    assert [
        (r["start_kind"], r["flags"], r["confidence"], r["fitted_by_default"]) for r in reps
    ] == [
        ("touch_and_go", [], 1.0, False),
        ("rest", ["drift"], 0.5, False),
        ("rest", [], 1.0, True),
    ]
    table = run_marked(marks, "analyze", synthetic_set).stdout.splitlines()
    assert table[1].split()[-3:] == ["start", "conf", "flags"]
    assert table[2].endswith("touch-and-go  1.00  -")
    assert table[3].endswith("from rest     0.50  drift")
    from engine.signal import REP_FLAGS

    assert f"drift: {REP_FLAGS['drift']}" in table
    assert table[-1].startswith("not fitted by default: rep 1, 2 (touch-and-go and partial")


def test_units_read_a_csv_whose_header_states_none(tmp_path, synthetic_set):
    import numpy as np

    from engine.recordings import read_recording

    recording = read_recording(synthetic_set.read_bytes(), filename="set.csv")
    rows = [
        ",".join(f"{x:.6f}" for x in (t, *(a / 9.80665)))
        for t, a in zip(recording.t_s, np.asarray(recording.acc_m_s2), strict=True)
    ]
    path = tmp_path / "unitless.csv"
    path.write_text("\n".join(["t,x,y,z", *rows]) + "\n")
    refused = run(path)
    assert refused.returncode == 2 and "unit" in refused.stderr
    assert len(refused.stderr.strip().splitlines()) == 1
    done = run(path, "--units", "g", "--json")
    assert done.returncode == 0, done.stderr
    payload = json.loads(done.stdout)
    assert payload["format"] == "generic-csv" and len(payload["reps"]) == 3
    bogus = run(path, "--units", "furlongs")
    assert bogus.returncode == 2 and "furlongs" in bogus.stderr and "Traceback" not in bogus.stderr
    assert len(bogus.stderr.strip().splitlines()) == 1
