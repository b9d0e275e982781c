"""`legpress fit` through the real console script, in subprocesses, on synthetic phone files."""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from engine.params import Athlete, Lift, Machine
from engine.synthetic import PhoneArtifacts, synthesize_set, write_recording

LEGPRESS = pathlib.Path(sys.executable).parent / "legpress"
ATHLETE = Athlete(body_mass_kg=80.0, one_rm_kg=200.0, fast_fraction=0.6)
LOADS = (100.0, 140.0, 170.0)


def run(*args: str | pathlib.Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(LEGPRESS), "fit", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


@pytest.fixture(scope="module")
def set_files(tmp_path_factory) -> list[str]:
    """Three phyphox CSVs, 3 reps each, at 50/70/85 % of M*; returns FILE:LOAD arguments."""
    folder = tmp_path_factory.mktemp("sets")
    rng = np.random.default_rng(11)
    args = []
    for load in LOADS:
        recording = synthesize_set(
            ATHLETE,
            Machine(),
            Lift(load),
            n_reps=3,
            artifacts=PhoneArtifacts(sample_rate_hz=100.0, noise_m_s2=0.05),
            rng=rng,
        )
        path = folder / f"set-{load:g}kg.csv"
        path.write_bytes(write_recording(recording, "phyphox-csv"))
        args.append(f"{path}:{load:g}")
    return args


def test_json_contract(set_files) -> None:
    result = run("--body-mass-kg", "80", *set_files, "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    for key in ("fast_fraction", "one_rm_kg"):
        low, high = out[key]["ci95"]
        assert low <= out[key]["estimate"] <= high
    assert 0.0 <= out["fast_fraction"]["ci95"][0] <= out["fast_fraction"]["ci95"][1] <= 1.0
    assert out["one_rm_kg"]["estimate"] == pytest.approx(200.0, rel=0.08)
    assert out["one_rm_kg"]["ci95"][1] - out["one_rm_kg"]["ci95"][0] < 60.0
    found = [f["reps"] for f in out["files"]]
    assert all(n >= 3 for n in found)  # 3 reps recorded per set (a phantom rep may add one)
    assert out["reps_used"] + len(out["reps_excluded"]) == sum(found)
    assert out["rms_residual_m_s"] < 0.1
    assert out["quality"] in {"good", "poor_fit", "r_undetermined"}
    assert out["message"]
    assert out["load_velocity_profile"]["one_rm_kg"] > 170.0
    assert out["inputs"]["body_mass_kg"] == 80.0
    assert "reps" not in out  # curves only with --curves


def test_machine_options_reach_the_fit(set_files) -> None:
    result = run(
        "--body-mass-kg",
        "80",
        "--ramp-deg",
        "45",
        "--chair-mass-kg",
        "15",
        "--knee-deg",
        "80",
        "--limb-length-m",
        "0.45",
        "--moment-arm-ratio",
        "0.08",
        set_files[1],
        "--json",
        "--curves",
    )
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["inputs"]["ramp_angle_rad"] == pytest.approx(np.radians(45.0))
    assert out["inputs"]["chair_mass_kg"] == 15.0
    assert out["inputs"]["limb_length_m"] == 0.45
    assert set(out["inputs"]["knee_angles_deg"]) == {80.0}
    assert out["start_knee_angle_deg"] == 80.0
    assert len(out["reps"]) == out["reps_used"]
    assert len(out["reps"][0]["model_v_m_s"]) == len(out["reps"][0]["t_s"]) > 10
    assert out["load_velocity_profile"] is None  # one load: no profile


def test_human_summary(set_files) -> None:
    result = run("--body-mass-kg", "80", *set_files)
    assert result.returncode == 0, result.stderr
    assert "fast-twitch fraction R" in result.stdout
    assert "model 1RM M*" in result.stdout
    assert "load-velocity 1RM" in result.stdout


def test_bad_input_exits_2_with_one_line(set_files, tmp_path) -> None:
    garbage = tmp_path / "garbage.csv"
    garbage.write_bytes(bytes(range(256)) * 4)
    rest = tmp_path / "rest.csv"
    rest_only = synthesize_set(
        ATHLETE, Machine(), Lift(100.0), n_reps=0, rng=np.random.default_rng(1)
    )
    rest.write_bytes(write_recording(rest_only, "phyphox-csv"))
    path = set_files[0].rsplit(":", 1)[0]
    cases = [
        (["--body-mass-kg", "80", path], "FILE:LOAD_KG"),
        (["--body-mass-kg", "80", f"{path}:heavy"], "not a number"),
        (["--body-mass-kg", "80", str(tmp_path / "missing.csv") + ":100"], "cannot read"),
        (["--body-mass-kg", "80", f"{garbage}:100"], ""),
        (["--body-mass-kg", "80", f"{rest}:100"], "no reps found"),
        (["--body-mass-kg", "5", set_files[0]], "body mass"),
        (["--body-mass-kg", "80", "--ramp-deg", "120", set_files[0]], "ramp"),
        ([set_files[0]], "body-mass-kg"),
    ]
    for args, words in cases:
        result = run(*args)
        assert result.returncode == 2, (args, result.stdout, result.stderr)
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("legpress: error:"), result.stderr
        assert words in lines[0], (args, lines[0])
        assert "Traceback" not in result.stderr


def test_a_real_export_that_is_not_a_leg_press_never_crashes(real_fixtures) -> None:
    name = "phyphox-ios-without-g-jumping.csv"
    result = run("--body-mass-kg", "80", f"{real_fixtures / name}:100", "--json")
    assert "Traceback" not in result.stderr
    if result.returncode == 0:  # something fitted: the verdict must not call it good silently
        out = json.loads(result.stdout)
        assert out["quality"] in {"good", "poor_fit", "r_undetermined"} and out["message"]
    else:
        assert result.returncode == 2
        assert len(result.stderr.strip().splitlines()) == 1


def test_only_reps_from_rest_are_fitted_and_a_flagged_one_only_when_asked(set_files) -> None:
    from tests.app.test_cli_analyze import run_marked

    one = set_files[0]
    every = {str(i): {"start_kind": "touch_and_go"} for i in range(8)}
    refused = run_marked(every, "fit", "--body-mass-kg", "80", one)
    assert refused.returncode == 2 and "Traceback" not in refused.stderr
    (line,) = refused.stderr.strip().splitlines()
    assert line.startswith("legpress: error: no rep to fit") and "starts from rest" in line

    marks = {"0": {"start_kind": "touch_and_go"}, "1": {"flags": ["drift"]}}
    left_out = run_marked(marks, "fit", "--body-mass-kg", "80", one, "--json")
    assert left_out.returncode == 0, left_out.stderr
    (f,) = json.loads(left_out.stdout)["files"]
    assert [x["rep"] for x in f["reps_not_fitted"]] == [1, 2]
    assert f["reps_fitted"] == f["reps"] - 2 and f["reps"] == len(f["mean_velocity_m_s"])

    done = run_marked(marks, "fit", "--body-mass-kg", "80", one, "--include-flagged", "--json")
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert [x["rep"] for x in out["files"][0]["reps_not_fitted"]] == [1]  # touch-and-go: never
    assert out["quality"] != "good" and "used 1 flagged rep (drift)" in out["message"]
