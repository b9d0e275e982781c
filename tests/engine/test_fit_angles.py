"""Each rep's start knee angle from its travel (issue 12, finding 3).

With the start angle scattering ±4° from rep to rep (the synthetic phone's, and the
demo's), a fit told only the protocol's 70° gave a median R interval 0.35 wide. The
fit now reads each rep's angle off its measured travel (engine.fit_angles) and fits
every rep at its own angle. The days here go the whole way: synthetic set, phone
export, signal chain, fit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from engine.errors import FitError
from engine.fit import MeasuredLift, fit_lifts
from engine.fit_angles import (
    SCATTER_LIMITS_R_DEG,
    StartAngle,
    StartAngles,
    ballistic_apex_m,
    estimate_start_angles,
    lock_out_travel_m,
    share_if_consistent,
)
from engine.params import Athlete, Lift, Machine
from engine.signal import analyze_bytes
from engine.simulate import simulate_batch
from engine.synthetic import PhoneArtifacts, SetTiming, synthesize_set, write_recording

#: (R, M* [kg], body mass [kg]) of the test days' athletes.
ATHLETES = ((0.25, 240.0, 85.0), (0.45, 200.0, 75.0), (0.65, 170.0, 65.0), (0.8, 260.0, 95.0))
LOAD_FRACTIONS = (0.50, 0.70, 0.85)
SCATTER_DEG = 4.0


def _day(R, M, bm, *, seed, reps=3, scatter_deg=SCATTER_DEG):
    """One test day through the phone: lifts at the protocol's 70° and each rep's true angle."""
    rng = np.random.default_rng(seed)
    athlete = Athlete(bm, M, R)
    lifts, truth = [], []
    for k, fraction in enumerate(LOAD_FRACTIONS):
        load = round(fraction * M / 2.5) * 2.5
        recording = synthesize_set(
            athlete,
            Machine(),
            Lift(load),
            n_reps=reps,
            artifacts=PhoneArtifacts.random(rng, sample_rate_hz=100.0),
            timing=SetTiming(knee_angle_jitter_deg=scatter_deg),
            rng=rng,
        )
        fmt = ("phyphox-csv", "sensorlogger-accelerometer", "generic-csv")[k]
        analysis = analyze_bytes(write_recording(recording, fmt), filename=f"set{k}.csv")
        assert len(analysis.reps) == reps
        lifts += [MeasuredLift.from_rep(rep, load) for rep in analysis.reps]
        truth += [rep.knee_angle_deg for rep in recording.reps]
    return lifts, np.array(truth)


@pytest.fixture(scope="module")
def days():
    """Each athlete's day fitted both ways: the protocol's angle for every rep, and each
    rep's angle from its travel (the default)."""
    out = []
    for k, (R, M, bm) in enumerate(ATHLETES):
        lifts, truth = _day(R, M, bm, seed=10 + k)
        given = fit_lifts(lifts, body_mass_kg=bm, start_angles="as_given")
        travel = fit_lifts(lifts, body_mass_kg=bm)
        out.append((R, M, truth, given, travel))
    return out


def test_with_angles_from_the_travel_the_r_interval_is_narrow_and_covers_the_truth(days):
    widths = [travel.fast_fraction.width for *_, travel in days]
    given = [g.fast_fraction.width for *_, g, _ in days]
    assert np.median(widths) <= 0.15, (widths, given)
    for R, M, _, _, travel in days:
        assert travel.fast_fraction.contains(R), (R, travel.fast_fraction)
        assert travel.one_rm_kg.contains(M), (M, travel.one_rm_kg)
    # the same reps at the protocol's 70°: what a coach got before
    assert np.median(widths) < 0.5 * np.median(given), (widths, given)


def test_each_reps_angle_is_recovered_within_its_stated_uncertainty(days):
    errors, sds = [], []
    for *_, truth, _, travel in days:
        angles = travel.start_angles
        assert angles is not None and len(angles.reps) == truth.size
        assert [a.reading for a in angles.reps] == ["coast"] * truth.size
        assert [r.knee_angle_deg for r in travel.reps] == list(angles.estimates_deg)
        errors += [a.estimate_deg - t for a, t in zip(angles.reps, truth, strict=True)]
        sds += [a.sd_deg for a in angles.reps]
    errors, sds = np.abs(errors), np.array(sds)
    assert np.all(sds > 0.3) and np.all(sds < 1.5), sds
    assert np.all(errors <= 3.0 * sds), (errors, sds)
    assert np.mean(errors <= 2.0 * sds) >= 0.9, (errors, sds)
    # the scatter read off the reps is the set's (three angles: 66°, 70°, 74°)
    for *_, truth, _, travel in days:
        assert travel.start_angles.scatter_deg == pytest.approx(np.std(truth, ddof=1), abs=1.0)


def test_the_day_keeps_the_protocols_angle_and_reports_the_estimates(days):
    *_, travel = days[0]
    assert travel.start_knee_angle_deg == 70.0
    assert set(travel.inputs.knee_angles_deg) == {70.0}
    out = travel.to_dict()
    assert out["loads_used"] == 3
    reps = out["start_angles"]["reps"]
    assert len(reps) == len(travel.reps)
    assert {"protocol_deg", "estimate_deg", "sd_deg", "travel_m", "reading"} <= set(reps[0])


def test_the_models_travel_with_its_coast_is_the_synthetic_reps_travel():
    # A coasting stack rises to the ballistic apex max(z + v²/2g) of the model's lift; the
    # synthetic generator coasts its reps from the decoupling at g, so the two agree.
    athlete = Athlete(80.0, 200.0, 0.5)
    recording = synthesize_set(
        athlete,
        Machine(),
        Lift(120.0),
        n_reps=3,
        timing=SetTiming(knee_angle_jitter_deg=6.0),
        rng=np.random.default_rng(3),
    )
    for rep in recording.reps:
        batch = simulate_batch(
            fast_fraction=0.5,
            one_rm_kg=200.0,
            load_kg=120.0,
            knee_angle_deg=rep.knee_angle_deg,
            body_mass_kg=80.0,
            dt_s=5e-4,
        )
        apex = float(ballistic_apex_m(batch.v_m_s, batch.z_m, 9.81)[0])
        assert rep.end_kind == "coast"
        assert apex == pytest.approx(rep.displacement_m, abs=1e-3)
        # and the model's own lift ends at lock-out: 2L(1 − cos φ₀)
        assert batch.displacement_m[0] == pytest.approx(
            lock_out_travel_m(rep.knee_angle_deg, 0.48), abs=1e-4
        )


def _rest_to_rest(t_end_s: float, travel_m: float, fs: float = 100.0):
    """A smooth velocity bump from rest to rest with the given travel."""
    t = np.arange(0.0, t_end_s + 1e-9, 1.0 / fs)
    v = travel_m / t_end_s * (1.0 - np.cos(2.0 * np.pi * t / t_end_s))
    return t, v


def test_a_stack_stopped_at_lock_out_is_read_by_the_geometry():
    # An athlete who eases off and stops the stack at lock-out: the travel is 2L(1 − cos φ₀).
    travel = float(lock_out_travel_m(73.0, 0.48))
    t, v = _rest_to_rest(1.2, travel)
    (angle,) = estimate_start_angles(
        [MeasuredLift(100.0, 70.0, t, v)],
        fast_fraction=0.5,
        one_rm_kg=200.0,
        body_mass_kg=80.0,
        limb_length_m=0.48,
        moment_arm_ratio=0.075,
        machine=Machine(),
    )
    assert angle.reading == "lock_out"
    assert angle.estimate_deg == pytest.approx(73.0, abs=0.05)


def test_a_trace_that_is_not_a_whole_rep_keeps_the_protocols_angle():
    kwargs = dict(
        fast_fraction=0.5,
        one_rm_kg=200.0,
        body_mass_kg=80.0,
        limb_length_m=0.48,
        moment_arm_ratio=0.075,
        machine=Machine(),
    )
    t, v = _rest_to_rest(1.2, 0.45)
    cut = MeasuredLift(100.0, 70.0, t[:90], v[:90])  # stops mid-push
    jolt = MeasuredLift(100.0, 70.0, t[:61], np.where(t[:61] < 0.6, v[:61], 0.0))  # 1 m/s to 0
    implausible = MeasuredLift(100.0, 70.0, *_rest_to_rest(1.2, 1.5))  # 1.5 m: no 70° rep
    for lift in (cut, jolt, implausible):
        (angle,) = estimate_start_angles([lift], **kwargs)
        assert angle.reading == "protocol"
        assert angle.estimate_deg == 70.0 and math.isnan(angle.sd_deg)


def test_the_coach_is_told_to_fix_seat_and_feet_only_when_the_scatter_limits_r():
    reps = (StartAngle(70.0, 66.0, 0.7, 0.6, "coast"), StartAngle(70.0, 74.0, 0.7, 0.55, "coast"))
    assert StartAngles(reps, 5.7, limits_r=False).sentence() == ""
    sentence = StartAngles(reps, 5.7, limits_r=True).sentence()
    assert "5.7°" in sentence and "seat" in sentence and "feet" in sentence
    assert SCATTER_LIMITS_R_DEG > 1.0


def test_an_unknown_start_angle_mode_is_refused():
    t, v = _rest_to_rest(1.0, 0.5)
    with pytest.raises(FitError, match="start_angles must be one of"):
        fit_lifts([MeasuredLift(100.0, 70.0, t, v)], body_mass_kg=80.0, start_angles="guess")


def test_reps_whose_travels_agree_share_one_angle():
    agree = [StartAngle(70.0, a, 0.7, 0.6, "coast") for a in (69.6, 70.5, 70.1, 69.9)]
    shared, is_shared = share_if_consistent(agree)
    assert is_shared
    assert [a.estimate_deg for a in shared] == [pytest.approx(70.025)] * 4
    assert shared[0].sd_deg == pytest.approx(0.35) and shared[0].own_deg == 69.6
    scattered = [StartAngle(70.0, a, 0.7, 0.6, "coast") for a in (66.0, 70.0, 74.0)]
    kept, is_shared = share_if_consistent(scattered)
    assert not is_shared and [a.estimate_deg for a in kept] == [66.0, 70.0, 74.0]
    # a rep at the protocol's angle (no reading) takes no part and keeps it
    mixed = [*agree, StartAngle(70.0, 70.0, math.nan, 0.3, "protocol")]
    shared, is_shared = share_if_consistent(mixed)
    assert is_shared and math.isnan(shared[-1].sd_deg)
