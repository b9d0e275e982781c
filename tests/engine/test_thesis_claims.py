"""The six claims of the thesis the engine must reproduce (MODEL.md), all from φ₀ = π/2."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from engine.fibres import v_max_horizontal_m_s, v_max_vertical_m_s
from engine.params import THESIS_SINGLE_FIBRE, FibreProperties, thesis_parameters
from engine.simulate import simulate_nondimensional

LOAD_RATIOS = (0.2, 0.4, 0.6, 0.8, 0.95)


def _single_fibre(ratio: float, **kw):
    p = THESIS_SINGLE_FIBRE
    return simulate_nondimensional(dataclasses.replace(p, mu_load=ratio * p.mu_star), **kw)


def test_claim_1_figure_5_heavier_relative_loads_peak_later_and_lower() -> None:
    runs = [_single_fibre(r) for r in LOAD_RATIOS]
    t_peak = [run.time_to_peak for run in runs]
    v_peak = [run.peak_velocity for run in runs]
    assert np.all(np.diff(t_peak) > 0)
    assert np.all(np.diff(v_peak) < 0)


@pytest.mark.parametrize("ratio", [0.2, 0.8])
def test_claim_2_figure_6_early_displacement_grows_as_t_squared(ratio: float) -> None:
    run = _single_fibre(ratio, dt=1e-3)
    early = (run.t > 0) & (run.t <= 0.05)
    slopes = np.diff(np.log(run.z[early])) / np.diff(np.log(run.t[early]))
    assert slopes[0] == pytest.approx(2.0, abs=0.01)
    # and the slope is that of a quadratic approached from a smooth start
    assert np.all(np.abs(slopes - 2.0) < 0.1)


@pytest.mark.parametrize(
    "fibres",
    [
        FibreProperties(),
        FibreProperties(area_ratio_slow_fast=0.5, stiffness_ratio_fast_slow=0.7),
        FibreProperties(area_ratio_slow_fast=2.0, v_fast_per_s=5.0),
    ],
)
def test_claim_3_figure_9_vertical_and_horizontal_meet_at_pure_compositions(fibres) -> None:
    ends = np.array([0.0, 1.0])
    np.testing.assert_allclose(
        v_max_vertical_m_s(ends, 0.48, fibres),
        v_max_horizontal_m_s(ends, 0.48, fibres),
        rtol=1e-12,
    )
    middle = np.array([0.25, 0.5, 0.75])
    assert np.all(
        np.abs(
            v_max_vertical_m_s(middle, 0.48, fibres) - v_max_horizontal_m_s(middle, 0.48, fibres)
        )
        > 1e-6
    )


def test_claim_4_figure_10_more_fast_twitch_peaks_sooner_and_higher() -> None:
    runs = [
        simulate_nondimensional(thesis_parameters(R, mu_load=9.9, mu_star=10.0, mu_torso=5.0))
        for R in (0.0, 0.25, 0.5, 0.75, 1.0)
    ]
    assert np.all(np.diff([r.time_to_peak for r in runs]) < 0)
    assert np.all(np.diff([r.peak_velocity for r in runs]) > 0)


def _time_to_peak(R: float, ratio: float) -> float:
    p = thesis_parameters(R, mu_load=10.0 * ratio, mu_star=10.0, mu_torso=1.0)
    return simulate_nondimensional(p, rtol=1e-7, atol=1e-9).time_to_peak


def test_claim_5_figure_11_time_to_peak_diverges_at_m_star_and_is_larger_for_smaller_R() -> None:
    ratios = (0.2, 0.5, 0.8, 0.95)
    t = {R: [_time_to_peak(R, x) for x in ratios] for R in (0.0, 0.5, 1.0)}
    for R in t:
        assert np.all(np.diff(t[R]) > 0)
    assert all(a > b > c for a, b, c in zip(t[0.0], t[0.5], t[1.0], strict=True))
    # divergence: each decade closer to M* adds more time than the last
    near = [_time_to_peak(0.5, 1 - eps) for eps in (1e-1, 1e-2, 1e-3, 1e-4)]
    steps = np.diff(near)
    assert np.all(steps > 0) and np.all(np.diff(steps) > 0)
    assert near[-1] > 5 * near[0]


def test_claim_6_figures_14_15_higher_R_curves_lie_higher_and_to_the_left() -> None:
    loads = np.linspace(0.25, 5.75, 6)
    curves = {}
    for R in (0.0, 0.5, 1.0):
        runs = [
            simulate_nondimensional(
                thesis_parameters(R, mu_load=mw, mu_star=10.0, mu_torso=1.0), rtol=1e-7, atol=1e-9
            )
            for mw in loads
        ]
        curves[R] = (
            np.array([r.time_to_peak for r in runs]),
            np.array([r.peak_velocity for r in runs]),
        )
    for low, high in ((0.0, 0.5), (0.5, 1.0)):
        (t_lo, v_lo), (t_hi, v_hi) = curves[low], curves[high]
        assert np.all(t_hi < t_lo) and np.all(v_hi > v_lo)  # each load: left and up
        # as curves: at the same time to peak the higher-R curve is faster
        inside = (t_hi >= t_lo.min()) & (t_hi <= t_lo.max())
        assert inside.sum() >= 3
        assert np.all(v_hi[inside] > np.interp(t_hi[inside], t_lo, v_lo))
