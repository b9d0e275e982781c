"""Sets as people lift them (issue 11, item 3): touch-and-go, partial reps, clipping, a
phone that turns, and the real IMU set with a motion-capture reference."""

from __future__ import annotations

import json
import pathlib
import statistics

import numpy as np
import pytest

from engine.params import Athlete, Lift, Machine
from engine.rep_quality import clipped_times
from engine.signal import analyze, analyze_bytes
from engine.simulate import one_rm_at_start_angle_kg
from engine.synthetic import PhoneArtifacts, SetTiming, SyntheticSet, synthesize_set
from engine.synthetic_writers import write_recording

REFERENCE = (
    pathlib.Path(__file__).resolve().parents[3]
    / "shared/fixtures/reference/kmove-vicon-squat-average"
)


def _set(seed: int, **timing: object) -> SyntheticSet:
    rng = np.random.default_rng(seed)
    athlete = Athlete(80.0, float(rng.uniform(170, 260)), float(rng.uniform(0.2, 0.8)))
    top = one_rm_at_start_angle_kg(athlete, Machine(), 70.0)
    return synthesize_set(
        athlete,
        Machine(),
        Lift(round(float(rng.uniform(0.45, 0.8)) * top, 1)),
        n_reps=5,
        timing=SetTiming(**timing),
        artifacts=PhoneArtifacts(noise_m_s2=0.08, tilt_deg=12.0, jitter_fraction=0.05),
        rng=rng,
    )


def _three_reps(base: SyntheticSet, artifacts: PhoneArtifacts, seed: int) -> SyntheticSet:
    """Three reps of ``base``'s athlete, machine and load, recorded with ``artifacts``."""
    return synthesize_set(
        base.athlete,
        base.machine,
        base.lift,
        n_reps=3,
        artifacts=artifacts,
        rng=np.random.default_rng(seed),
    )


def _matched(found, truth):
    """Each true rep with the found rep that overlaps it most (None if none does)."""
    pairs = []
    for true in truth:
        best = max(found, key=lambda r: min(r.end_s, true.end_s) - max(r.start_s, true.start_s))
        overlap = min(best.end_s, true.end_s) - max(best.start_s, true.start_s)
        pairs.append((true, best if overlap > 0 else None))
    return pairs


def test_touch_and_go_sets_are_counted_and_marked_touch_and_go():
    # a steady lowering is as quiet as a rest: taken for one, it merged two reps (0.9-1.5 m)
    exact, errors = 0, []
    for seed in range(8):
        s = _set(seed, style="touch_and_go")
        analysis = analyze_bytes(write_recording(s, "generic-csv"))
        exact += len(analysis.reps) == len(s.reps)
        for true, rep in _matched(analysis.reps, s.reps):
            assert rep is not None
            assert rep.start_kind == "touch_and_go"
            assert not rep.fittable
            errors.append(abs(rep.peak_velocity_m_s / true.peak_velocity_m_s - 1))
    assert exact >= 7
    assert statistics.median(errors) < 0.03


def test_reps_from_a_dead_stop_start_from_rest_and_are_fitted():
    s = _set(3, style="rest")
    analysis = analyze_bytes(write_recording(s, "phyphox-csv"))
    assert len(analysis.reps) == len(s.reps)
    assert all(rep.start_kind == "rest" for rep in analysis.reps)
    assert all(rep.fitted_by_default for rep in analysis.reps)


def test_a_mixed_set_tells_its_first_rep_from_the_rest():
    s = _set(5, style="mixed")
    analysis = analyze_bytes(write_recording(s, "generic-csv"))
    kinds = [rep.start_kind for rep in analysis.reps]
    assert kinds == [true.start_kind for true in s.reps]
    assert kinds[0] == "rest" and set(kinds[1:]) == {"touch_and_go"}


def test_a_partial_rep_is_flagged_partial_and_never_fitted():
    s = _set(1, style="rest", partial_probability=0.3)
    partial = [true.partial for true in s.reps]
    assert any(partial) and not all(partial)
    analysis = analyze_bytes(write_recording(s, "generic-csv"))
    for true, rep in _matched(analysis.reps, s.reps):
        assert rep is not None
        assert ("partial" in rep.flags) == true.partial
        assert rep.fittable != true.partial


def test_accelerometer_clipping_on_touchdown_flags_the_reps_it_touches():
    s = _set(2, style="rest")
    clipped = _three_reps(s, PhoneArtifacts(clip_g=2.0, ringing_m_s2=30.0, tilt_deg=5.0), 4)
    assert np.any(np.abs(clipped.acc_m_s2) >= 2.0 * 9.80665 - 1e-6)
    analysis = analyze_bytes(write_recording(clipped, "generic-csv"))
    hits = clipped_times(clipped.t_s - clipped.t_s[0], clipped.acc_m_s2)
    assert hits.size
    rest_ends = [end for _, end in analysis.rests]
    rest_starts = [start for start, _ in analysis.rests]
    for rep in analysis.reps:
        # the stretch between the rests around the rep, whose velocity its anchors set
        lo = max(end for end in rest_ends if end <= rep.start_s)
        hi = min(start for start in rest_starts if start >= rep.end_s)
        touched = bool(np.any((hits >= lo) & (hits <= hi)))
        assert ("clipped" in rep.flags) == touched
    assert any("clipped" in rep.flags for rep in analysis.reps)
    clean = analyze_bytes(write_recording(s, "generic-csv"))
    assert not any("clipped" in rep.flags for rep in clean.reps)


# --- the real IMU set (shared/fixtures/reference) ----------------------------------------


def _reference():
    if not (REFERENCE / "imu.csv").exists():
        pytest.skip(f"the reference recording is not at {REFERENCE}")
    return (REFERENCE / "imu.csv").read_bytes(), json.loads(
        (REFERENCE / "reference.json").read_text()
    )["reps"]


def test_the_real_continuous_set_gives_every_rep_within_the_goals():
    # 8 squats without a rest, the sensor turning ~25 deg a rep: today 0 reps ('no rest')
    data, truth = _reference()
    analysis = analyze_bytes(data, filename="imu.csv")
    assert len(analysis.reps) == len(truth) == 8
    peak, mean = [], []
    for true, rep in zip(truth, analysis.reps, strict=True):
        assert abs(rep.start_s - true["start_s"]) < 0.05
        peak.append(abs(rep.peak_velocity_m_s / true["peak_velocity_m_s"] - 1))
        mean.append(abs(rep.mean_velocity_m_s - true["mean_velocity_m_s"]))
        assert rep.start_kind == "touch_and_go"
    assert statistics.median(peak) <= 0.05
    assert statistics.median(mean) <= 0.05


def test_without_its_gyroscope_the_turning_sensor_is_named_on_every_rep():
    data, truth = _reference()
    from engine.recordings import read_recording

    recording = read_recording(data, filename="imu.csv")
    assert recording.gyro_rad_s is not None
    from dataclasses import replace

    analysis = analyze(replace(recording, gyro_rad_s=None))
    assert len(analysis.reps) == len(truth)
    assert all("rotation" in rep.flags for rep in analysis.reps)
    with_gyro = analyze(recording)
    assert not any("rotation" in rep.flags for rep in with_gyro.reps)


def test_the_phone_put_down_and_picked_up_makes_no_rep():
    # handling before the first rest and after the last gave two extra "reps" (seed 0)
    s = _three_reps(_set(0), PhoneArtifacts(handling_s=(1.5, 3.0), noise_m_s2=0.08), 0)
    analysis = analyze_bytes(write_recording(s, "generic-csv"))
    assert len(analysis.reps) == 3
    assert [true is not None for true, _ in _matched(analysis.reps, s.reps)] == [True] * 3
    assert "phone being put down or picked up" in analysis.message


def test_batched_stamps_are_read_not_refused():
    # Android delivers samples in bursts stamped alike: refused as '5e+04 per second'
    s = _three_reps(_set(6), PhoneArtifacts(sample_rate_hz=100.0, batch_size=(2, 10)), 6)
    assert np.any(np.diff(s.t_s) < 1e-3)  # bursts
    analysis = analyze_bytes(write_recording(s, "generic-csv"))
    assert len(analysis.reps) == 3
    for true, rep in _matched(analysis.reps, s.reps):
        assert rep.peak_velocity_m_s == pytest.approx(true.peak_velocity_m_s, rel=0.05)
