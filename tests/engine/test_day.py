"""engine.day: one test day assessed, its typed result and its stored form (and old ones)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from engine.day import (
    FLAGGED_QUALITY,
    SCHEMA_VERSION,
    Body,
    DayLift,
    DayResult,
    assess,
)
from engine.fit import MeasuredLift, fit_lifts
from engine.params import Athlete, Lift, Machine
from engine.profile import load_velocity_profile
from engine.signal import analyze_bytes
from engine.synthetic import PhoneArtifacts, synthesize_set, write_recording

ATHLETE = Athlete(body_mass_kg=80.0, one_rm_kg=200.0, fast_fraction=0.6)


@pytest.fixture(scope="module")
def lifts() -> list[DayLift]:
    """Three sets' reps from rest, and a rep of two pushes flagged for drift (rep id 99)."""
    rng = np.random.default_rng(11)
    out = []
    for load in (100.0, 140.0, 170.0):
        recording = synthesize_set(
            ATHLETE,
            Machine(),
            Lift(load),
            n_reps=3,
            artifacts=PhoneArtifacts(sample_rate_hz=100.0, noise_m_s2=0.05),
            rng=rng,
        )
        analysis = analyze_bytes(write_recording(recording, "phyphox-csv"), filename="set.csv")
        out += [
            DayLift(
                MeasuredLift.from_rep(rep, load, 70.0), rep.mean_velocity_m_s, rep_id=len(out) + i
            )
            for i, rep in enumerate(analysis.reps)
            if rep.fitted_by_default
        ]
    t = np.linspace(0.0, 1.5, 150)
    two_pushes = MeasuredLift(120.0, 70.0, t, 0.8 * np.abs(np.sin(2 * np.pi * t / 1.5 * 2)))
    # a mean velocity far off the line: the profile would move if it took this rep
    return [*out, DayLift(two_pushes, 0.2, ("drift",), rep_id=99)]


@pytest.fixture(scope="module")
def day(lifts) -> DayResult:
    return assess(lifts, Body(80.0), Machine())


def test_the_reps_the_fit_left_out_are_named_and_leave_the_profile_and_the_verdict(
    lifts, day
) -> None:
    (excluded,) = day.reps_excluded
    assert excluded.rep_id == 99 and excluded.index == len(lifts) - 1
    assert "pushes" in excluded.reason
    used = lifts[:-1]
    profile = load_velocity_profile(
        [x.lift.load_kg for x in used], [x.mean_velocity_m_s for x in used]
    )
    assert day.e1rm_kg == profile.one_rm_kg
    assert day.load_velocity_profile.n_points == len(used) == day.reps_used
    # the flagged rep was not used, so it does not cost the fit its "good"
    assert day.quality == day.engine_verdict.quality == "good", day.message
    assert day.used_rep_ids == tuple(x.rep_id for x in used)
    assert [a.rep_id for a in day.start_angles.reps] == list(day.used_rep_ids)


def test_a_flagged_rep_the_fit_used_costs_it_its_good(lifts) -> None:
    flagged = [DayLift(x.lift, x.mean_velocity_m_s, ("clipped",)) for x in lifts[:1]]
    day = assess(flagged + lifts[1:-1], Body(80.0), Machine())
    assert day.engine_verdict.quality == "good"
    assert day.quality == FLAGGED_QUALITY and "used 1 flagged rep (clipped)" in day.message


def test_the_estimates_are_the_fits(lifts, day) -> None:
    fit = fit_lifts([x.lift for x in lifts], body_mass_kg=80.0)
    assert day.fast_fraction.estimate == fit.fast_fraction.estimate
    assert day.one_rm_kg.ci95 == (fit.one_rm_kg.ci95_low, fit.one_rm_kg.ci95_high)
    assert day.sensitivity.one_rm_kg == fit.sensitivity.one_rm_kg
    assert day.inputs.loads_kg == fit.inputs.loads_kg


def test_the_stored_form_is_json_and_reads_back(day) -> None:
    stored = json.loads(json.dumps(day.to_json(), allow_nan=False))
    assert stored["schema_version"] == SCHEMA_VERSION
    again = DayResult.from_json(stored)
    assert again.to_json() == day.to_json()
    assert again.start_angles == day.start_angles and again.reps[0] == day.reps[0]
    assert "reps" not in day.to_json(curves=False)


def test_a_result_stored_before_the_version_reads_as_a_day(lifts, day) -> None:
    """Version 1: the engine's FitResult.to_dict() with the app's verdict and profile, as the
    worker wrote it before engine.day."""
    fit = fit_lifts([x.lift for x in lifts], body_mass_kg=80.0)
    old = json.loads(json.dumps(fit.to_dict(), default=float).replace("NaN", "null"))
    old["load_velocity_profile"] = {"one_rm_kg": None, "error": "the velocity does not fall"}
    del old["inputs"]["friction_n"]  # made before friction
    old["sensitivity"] = old["goodness_of_fit"] = None
    read = DayResult.from_json(old)
    assert read.schema_version == SCHEMA_VERSION
    assert read.fast_fraction == day.fast_fraction and read.reps_used == day.reps_used
    assert read.engine_verdict.quality == read.quality == fit.quality
    assert read.load_velocity_profile is None
    assert read.load_velocity_error == "the velocity does not fall"
    assert read.inputs.friction_n == 0.0 and read.sensitivity is None
    assert read.reps[0].rep_id is None and len(read.reps) == fit.reps_used
    assert math.isnan(read.start_angles.reps[-1].sd_deg) or read.start_angles.reps[-1].sd_deg > 0


def test_the_r_profile_is_the_fit_s(lifts, day) -> None:
    fit = fit_lifts([x.lift for x in lifts], body_mass_kg=80.0)
    stored = day.r_profile
    assert stored.fast_fraction == tuple(fit.profile_fast_fraction.values)
    assert stored.rise == tuple(fit.profile_fast_fraction.relative_rise)
    assert stored.thresholds_m2_s2 == fit.robust.thresholds
    assert stored.threshold_m2_s2 == fit.noise.threshold
    assert stored.n_samples == fit.noise.n_samples and stored.correlation == fit.correlation
    # R's interval is where the stored profile lies within one threshold
    inside = [r for r, q in zip(stored.fast_fraction, stored.rise, strict=True) if q <= 1.0]
    assert min(inside) == pytest.approx(day.fast_fraction.ci95[0], abs=0.011)
    assert max(inside) == pytest.approx(day.fast_fraction.ci95[1], abs=0.011)


def test_a_version_2_result_reads_without_an_r_profile(day) -> None:
    old = {k: v for k, v in day.to_json().items() if k != "r_profile"} | {"schema_version": 2}
    read = DayResult.from_json(json.loads(json.dumps(old)))
    assert read.schema_version == SCHEMA_VERSION and read.r_profile is None
    assert read.fast_fraction == day.fast_fraction and read.reps[0] == day.reps[0]


def test_an_unknown_version_or_a_non_result_is_refused(day) -> None:
    with pytest.raises(ValueError, match="version"):
        DayResult.from_json(day.to_json() | {"schema_version": SCHEMA_VERSION + 1})
    with pytest.raises(ValueError, match="not a day result"):
        DayResult.from_json({})
