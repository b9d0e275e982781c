"""The verdict sees a misfit: a model error shared by every rep, not the reps' own noise."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from engine.fit import MeasuredLift, fit_lifts
from engine.fit_verdict import SHARED_MISFIT_LIMIT, goodness_of_fit
from engine.simulate import simulate_batch

BODY_MASS = 80.0


def _lifts(coupling: str, seed: int, noise_m_s: float = 0.01) -> list[MeasuredLift]:
    """3 loads (50/70/85 % of M* = 200 kg), 2 reps each, 100 Hz, 70°, R = 0.5; each rep
    with its own smooth random error (a random walk, as an integrated phone signal has)."""
    rng = np.random.default_rng(seed)
    loads = np.array([100.0, 140.0, 170.0])
    batch = simulate_batch(
        fast_fraction=0.5,
        one_rm_kg=200.0,
        load_kg=loads,
        body_mass_kg=BODY_MASS,
        coupling=coupling,
        dt_s=5e-4,
        max_duration_s=10.0,
    )
    lifts = []
    for i, load in enumerate(loads):
        v = np.nan_to_num(batch.v_m_s[i])
        for _ in range(2):
            shift = rng.uniform(0.0, 0.02)
            t = np.arange(0.0, batch.duration_s[i] - shift, 0.01)
            walk = np.cumsum(rng.normal(0.0, 1.0, t.size))
            walk -= np.linspace(walk[0], walk[-1], t.size)  # anchored at both ends
            error = noise_m_s * walk / max(np.std(walk), 1e-12)
            samples = np.interp(t + shift, batch.t_s, v, right=0.0) + error
            lifts.append(MeasuredLift(float(load), 70.0, t, samples))
    return lifts


@pytest.mark.parametrize("seed", [1, 2])
def test_the_work_consistent_coupling_in_the_truth_is_a_poor_fit(seed: int) -> None:
    """Issue 12: the old verdict (residual RMS above 12 % of the peak) called this good."""
    fit = fit_lifts(_lifts("work-consistent", seed), body_mass_kg=BODY_MASS)
    assert fit.goodness.shared_misfit > SHARED_MISFIT_LIMIT
    assert fit.quality == "poor_fit"
    assert "does not describe these lifts" in fit.message
    assert fit.to_dict(curves=False)["goodness_of_fit"]["shared_misfit"] > SHARED_MISFIT_LIMIT


@pytest.mark.parametrize("seed", [1, 2])
def test_a_sound_fit_with_the_same_noise_is_not_flagged(seed: int) -> None:
    fit = fit_lifts(_lifts("thesis", seed), body_mass_kg=BODY_MASS)
    assert fit.goodness.shared_misfit < SHARED_MISFIT_LIMIT / 2
    assert fit.quality != "poor_fit"


def _reps(residuals: np.ndarray, peak: float = 1.0) -> list[SimpleNamespace]:
    t = np.linspace(0.0, 1.0, residuals.shape[1])
    model = peak * np.sin(np.pi * t / 2)
    return [
        SimpleNamespace(t_s=t, v_m_s=model + e, model_v_m_s=model, fitted_until_s=1.0)
        for e in residuals
    ]


def test_coherence_counts_how_many_reps_share_one_error_curve() -> None:
    shape = 0.01 * np.sin(2 * np.pi * np.linspace(0, 1, 50))
    same = goodness_of_fit(_reps(np.tile(shape, (5, 1))), 0.01)
    assert same.coherence == pytest.approx(5.0, rel=1e-6)
    assert same.shared_misfit == pytest.approx(0.01 / np.sqrt(2), rel=0.05)
    rng = np.random.default_rng(3)
    independent = [
        goodness_of_fit(_reps(0.01 * rng.normal(size=(5, 50))), 0.01).coherence for _ in range(200)
    ]
    assert np.mean(independent) == pytest.approx(1.0, abs=0.1)


def test_fewer_than_three_reps_are_not_judged_for_a_shared_misfit() -> None:
    two = goodness_of_fit(_reps(np.full((2, 20), 0.05)), 0.05)
    assert np.isnan(two.shared_misfit) and not two.misfit
