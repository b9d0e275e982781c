"""The inverse problem: fit_lifts recovers R and M* from model curves (MODEL.md)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from engine.errors import FitError
from engine.fit import MODEL_VERSION, MeasuredLift, fit_lifts, minimum_one_rm_kg
from engine.params import Machine
from engine.simulate import simulate_batch, start_angle_one_rm_ratio


def _reps(R, M, loads, *, body_mass_kg=80.0, fs=100.0, noise=0.0, reps=1, seed=0, knee=70.0):
    """Model velocity curves sampled like a phone would, each rep with its own start time."""
    rng = np.random.default_rng(seed)
    batch = simulate_batch(
        fast_fraction=R,
        one_rm_kg=M,
        load_kg=np.asarray(loads, float),
        knee_angle_deg=knee,
        body_mass_kg=body_mass_kg,
        dt_s=5e-4,
        max_duration_s=5.0,
    )
    lifts = []
    for i, load in enumerate(loads):
        v = np.nan_to_num(batch.v_m_s[i])
        for _ in range(reps):
            shift = rng.uniform(-0.02, 0.03)
            t = np.arange(0.0, batch.duration_s[i] - shift, 1.0 / fs)
            samples = np.interp(t + shift, batch.t_s, v, left=0.0, right=0.0)
            samples = samples + noise * rng.standard_normal(t.size)
            lifts.append(MeasuredLift(float(load), knee, t, samples))
    return lifts


@pytest.fixture(scope="module")
def three_load_fit():
    lifts = _reps(0.6, 200.0, [100.0, 140.0, 170.0], noise=0.01, reps=2, seed=1)
    return fit_lifts(lifts, body_mass_kg=80.0)


def test_recovers_r_and_m_star_from_three_loads(three_load_fit) -> None:
    fit = three_load_fit
    assert fit.fast_fraction.estimate == pytest.approx(0.6, abs=0.05)
    assert fit.one_rm_kg.estimate == pytest.approx(200.0, rel=0.01)
    assert fit.fast_fraction.contains(0.6)
    assert fit.one_rm_kg.contains(200.0)
    assert fit.quality == "good"
    assert fit.message.startswith("Good fit")
    assert fit.rms_residual_m_s < 0.02
    assert fit.reps_used == 6
    assert fit.model_version == MODEL_VERSION


def test_r_and_m_star_trade_off_negatively(three_load_fit) -> None:
    # a lower R with a higher M* gives a similar curve (MODEL.md)
    assert -1.0 <= three_load_fit.correlation < 0.0


def test_one_rm_at_start_angle_is_the_engine_s_mapping_of_m_star(three_load_fit) -> None:
    fit = three_load_fit
    m_a, mu_t = 16.0, 4.0
    expected = (
        start_angle_one_rm_ratio(
            fit.one_rm_kg.estimate / m_a, mu_t, math.pi / 6, (math.pi - math.radians(70.0)) / 2
        )
        * m_a
    )
    assert fit.one_rm_at_start_angle_kg.estimate == pytest.approx(float(expected))
    assert fit.one_rm_at_start_angle_kg.ci95_low < fit.one_rm_at_start_angle_kg.estimate
    assert fit.start_knee_angle_deg == 70.0


@pytest.mark.parametrize(("R", "M"), [(0.05, 150.0), (0.95, 260.0)])
def test_global_optimum_at_the_extremes_without_a_starting_guess(R, M) -> None:
    lifts = _reps(R, M, [0.5 * M, 0.7 * M, 0.85 * M], body_mass_kg=70.0, seed=2)
    fit = fit_lifts(lifts, body_mass_kg=70.0)
    assert fit.fast_fraction.estimate == pytest.approx(R, abs=0.05)
    assert fit.one_rm_kg.estimate == pytest.approx(M, rel=0.01)


def test_single_lift_works_with_a_wider_interval(three_load_fit) -> None:
    single = fit_lifts(_reps(0.6, 200.0, [140.0], noise=0.01, seed=1), body_mass_kg=80.0)
    assert single.reps_used == 1
    assert single.fast_fraction.contains(0.6)
    assert single.one_rm_kg.contains(200.0)
    assert single.fast_fraction.width > three_load_fit.fast_fraction.width
    assert single.one_rm_kg.width > three_load_fit.one_rm_kg.width


def test_order_of_the_lifts_does_not_matter() -> None:
    lifts = _reps(0.4, 180.0, [90.0, 150.0], noise=0.01, seed=3)
    a = fit_lifts(lifts, body_mass_kg=75.0)
    b = fit_lifts(lifts[::-1], body_mass_kg=75.0)
    assert a.fast_fraction.estimate == pytest.approx(b.fast_fraction.estimate, abs=1e-6)
    assert a.one_rm_kg.estimate == pytest.approx(b.one_rm_kg.estimate, rel=1e-6)


def test_a_later_rep_clock_shows_up_in_its_offset() -> None:
    lifts = _reps(0.5, 200.0, [100.0, 160.0], seed=4)
    shifted = [
        MeasuredLift(
            lift.load_kg, lift.knee_angle_deg, lift.t_s + (0.05 if i == 0 else 0.0), lift.v_m_s
        )
        for i, lift in enumerate(lifts)
    ]
    a = fit_lifts(lifts, body_mass_kg=80.0)
    b = fit_lifts(shifted, body_mass_kg=80.0)
    assert b.time_offsets_s[0] - a.time_offsets_s[0] == pytest.approx(0.05, abs=2e-3)
    assert b.time_offsets_s[1] == pytest.approx(a.time_offsets_s[1], abs=2e-3)


def test_model_curves_follow_the_measurement(three_load_fit) -> None:
    for rep in three_load_fit.reps:
        assert rep.model_v_m_s.shape == rep.t_s.shape
        assert rep.rms_residual_m_s < 0.03
        assert np.max(rep.model_curve_v_m_s) == pytest.approx(np.max(rep.v_m_s), rel=0.05)
        assert rep.t_s[0] <= rep.fitted_until_s <= rep.t_s[-1]


def test_to_dict_is_json(three_load_fit) -> None:
    data = json.loads(json.dumps(three_load_fit.to_dict()))
    assert data["fast_fraction"]["ci95"][0] <= data["fast_fraction"]["estimate"]
    assert set(data) >= {
        "one_rm_kg",
        "rms_residual_m_s",
        "reps_used",
        "quality",
        "message",
        "model_version",
        "inputs",
        "reps",
        "time_offsets_s",
        "correlation",
    }
    assert data["inputs"]["body_mass_kg"] == 80.0
    assert len(data["reps"]) == 6
    assert "reps" not in three_load_fit.to_dict(curves=False)


def test_r_undetermined_when_one_light_noisy_lift_cannot_tell() -> None:
    fit = fit_lifts(_reps(0.5, 220.0, [90.0], noise=0.05, fs=50.0, seed=5), body_mass_kg=80.0)
    assert fit.fast_fraction.width > 0.5
    assert fit.quality == "r_undetermined"
    assert "another load" in fit.message or "other loads" in fit.message


def test_poor_fit_when_the_curve_is_not_a_lift_of_this_model() -> None:
    t = np.arange(0.0, 1.5, 0.01)
    v = np.clip(t / 0.1, 0.0, 1.0) * 0.9  # a fast rise, then a long constant-speed cruise
    fit = fit_lifts([MeasuredLift(120.0, 70.0, t, v)], body_mass_kg=80.0)
    assert fit.quality == "poor_fit"
    assert "Poor fit" in fit.message


def test_a_rep_with_two_pushes_is_left_out_and_named() -> None:
    lifts = _reps(0.5, 200.0, [100.0, 140.0, 170.0], noise=0.01, seed=6)
    t = np.arange(0.0, 1.5, 0.01)
    two_pushes = MeasuredLift(140.0, 70.0, t, 0.8 * np.abs(np.sin(2 * np.pi * t / 1.5 * 2)))
    fit = fit_lifts([*lifts, two_pushes], body_mass_kg=80.0)
    assert fit.reps_used == 3
    assert [(e.index, e.load_kg) for e in fit.excluded] == [(3, 140.0)]
    assert "pushes" in fit.message
    assert fit.fast_fraction.contains(0.5)
    with pytest.raises(FitError, match="several pushes"):
        fit_lifts([two_pushes], body_mass_kg=80.0)


def test_minimum_one_rm_inverts_the_start_angle_1rm() -> None:
    machine = Machine(chair_mass_kg=20.0)
    m_min = float(minimum_one_rm_kg(180.0, 70.0, body_mass_kg=90.0, machine=machine))
    m_a, mu_t = 18.0, (72.0 + 20.0) / 18.0
    phi0 = (math.pi - math.radians(70.0)) / 2
    back = start_angle_one_rm_ratio(m_min / m_a, mu_t, math.pi / 6, phi0) * m_a
    assert float(back) == pytest.approx(180.0)


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"load_kg": -5.0}, "positive mass"),
        ({"knee_angle_deg": 200.0}, "knee angle"),
        ({"t_s": np.arange(5) * 0.01, "v_m_s": np.ones(5)}, "only 5 samples"),
        ({"v_m_s": np.full(50, np.nan)}, "non-finite"),
        ({"t_s": np.zeros(50)}, "do not increase"),
        ({"v_m_s": np.zeros(50)}, "not a lift"),
    ],
)
def test_bad_lifts_raise_a_fit_error(kwargs, words) -> None:
    base = {
        "load_kg": 100.0,
        "knee_angle_deg": 70.0,
        "t_s": np.arange(50) * 0.01,
        "v_m_s": np.sin(np.linspace(0, np.pi, 50)),
    }
    with pytest.raises(FitError, match=words):
        MeasuredLift(**{**base, **kwargs})


def test_no_lifts_or_a_bad_body_mass_raise_a_fit_error() -> None:
    with pytest.raises(FitError, match="no lifts"):
        fit_lifts([], body_mass_kg=80.0)
    lift = MeasuredLift(100.0, 70.0, np.arange(50) * 0.01, np.sin(np.linspace(0, np.pi, 50)))
    with pytest.raises(FitError, match="body mass"):
        fit_lifts([lift], body_mass_kg=5.0)


def test_long_run_factor_is_one_for_white_noise_and_large_for_correlated_noise() -> None:
    from engine.intervals import long_run_variance_factor

    rng = np.random.default_rng(0)
    white = [rng.standard_normal(200) for _ in range(10)]
    assert long_run_variance_factor(white) == pytest.approx(1.0, abs=0.3)
    rho = 0.8  # AR(1): the long-run factor is (1 + rho)/(1 - rho) = 9
    series = []
    for _ in range(10):
        x = np.zeros(200)
        for k in range(1, 200):
            x[k] = rho * x[k - 1] + rng.standard_normal()
        series.append(x)
    assert 6.0 < long_run_variance_factor(series) < 10.0


def test_cluster_robust_variance_matches_the_model_for_independent_noise() -> None:
    from engine.intervals import cluster_robust_thresholds, noise_model

    rng = np.random.default_rng(1)
    t = np.linspace(0.0, 1.0, 50)
    S = [np.stack([t, t**2], axis=1) for _ in range(12)]
    white = [0.01 * rng.standard_normal(50) for _ in range(12)]
    noise = noise_model(white, n_parameters=14)
    robust = cluster_robust_thresholds(S, white, noise)
    assert all(0.4 < ratio < 2.5 for ratio in robust.variance_ratios)
    assert min(robust.thresholds) >= noise.threshold
    two = cluster_robust_thresholds(S[:2], white[:2], noise_model(white[:2], n_parameters=4))
    assert two.n_clusters == 2 and two.variance_ratios == (1.0, 1.0)
