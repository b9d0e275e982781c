"""``legpress simulate``: the CLI contract of issue 2 item 5, through the real console script."""

from __future__ import annotations

import json
import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from engine import Athlete, Lift, Machine, simulate

LEGPRESS = pathlib.Path(sys.executable).with_name("legpress")
BASE = ["--body-mass-kg", "80", "--load-kg", "120", "--one-rm-kg", "200", "--fast-fraction", "0.5"]


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(LEGPRESS), "simulate", *args], capture_output=True, text=True, check=False, timeout=60
    )


def test_json_output_holds_the_trajectory_and_metrics_of_the_engine() -> None:
    result = _run(*BASE, "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    for key in ("t_s", "v_m_s", "z_m"):
        assert isinstance(out[key], list) and len(out[key]) == len(out["t_s"]) > 100
    expected = simulate(Athlete(80, 200, 0.5), Machine(), Lift(120)).metrics
    for key in (
        "peak_velocity_m_s",
        "time_to_peak_s",
        "duration_s",
        "mean_velocity_m_s",
        "displacement_m",
    ):
        assert out[key] == pytest.approx(getattr(expected, key), rel=1e-6)
    assert max(out["v_m_s"]) == pytest.approx(out["peak_velocity_m_s"], rel=1e-3)
    assert out["t_s"][-1] == pytest.approx(out["duration_s"], abs=1e-6)


def test_options_change_the_machine_and_start_angle() -> None:
    args = [*BASE, "--ramp-deg", "45", "--knee-deg", "90", "--chair-mass-kg", "20"]
    args += ["--limb-length-m", "0.44", "--moment-arm-ratio", "0.08", "--json"]
    result = _run(*args)
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    athlete = Athlete(80, 200, 0.5, limb_length_m=0.44, moment_arm_ratio=0.08)
    machine = Machine(ramp_angle_rad=math.radians(45), chair_mass_kg=20)
    expected = simulate(athlete, machine, Lift(120, knee_angle_deg=90)).metrics
    assert out["peak_velocity_m_s"] == pytest.approx(expected.peak_velocity_m_s, rel=1e-6)
    # from a 90° start angle, lock-out moves the stack 2L(1 − cos 45°)
    assert out["displacement_m"] == pytest.approx(2 * 0.44 * (1 - math.cos(math.pi / 4)))
    assert np.all(np.diff(out["z_m"]) >= 0)


def test_human_summary_without_json() -> None:
    result = _run(*BASE)
    assert result.returncode == 0, result.stderr
    assert "peak velocity" in result.stdout and "m/s" in result.stdout
    with pytest.raises(json.JSONDecodeError):
        json.loads(result.stdout)


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (
            [
                "--body-mass-kg",
                "80",
                "--load-kg",
                "400",
                "--one-rm-kg",
                "200",
                "--fast-fraction",
                "0.5",
            ],
            "400.0 kg",
        ),
        ([*BASE[:-1], "1.5"], "fast_fraction"),
        (["--body-mass-kg", "heavy", *BASE[2:]], "--body-mass-kg"),
        (BASE[2:], "Missing option"),
        ([*BASE, "--knee-deg", "200"], "knee_angle_deg"),
    ],
)
def test_bad_arguments_and_failed_lifts_exit_2_with_one_line(args, words) -> None:
    result = _run(*args)
    assert result.returncode == 2
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0]
    assert "Traceback" not in result.stderr
