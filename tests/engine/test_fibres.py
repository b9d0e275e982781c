"""Fibre matrix: v_max(R) for the striation patterns, G and τ̄ (thesis §3.1-3.2)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from engine.errors import ModelError
from engine.fibres import (
    kinetic_parameters,
    v_max_horizontal_m_s,
    v_max_m_s,
    v_max_vertical_m_s,
)
from engine.params import FibreProperties

R = np.linspace(0.0, 1.0, 101)


def test_horizontal_is_linear_between_the_pure_fibre_velocities() -> None:
    v = v_max_horizontal_m_s(R, 0.5)
    assert v[0] == pytest.approx(0.5 * 1.66)
    assert v[-1] == pytest.approx(0.5 * 3.42)
    np.testing.assert_allclose(np.diff(v, 2), 0.0, atol=1e-12)


def test_vertical_follows_the_thesis_closed_form() -> None:
    """v = L (w v_f + v_s)/(w + 1), w = (A_s/A_f)(k_f/k_s) R/(1 − R) (section 3.2)."""
    fibres = FibreProperties(area_ratio_slow_fast=0.7, stiffness_ratio_fast_slow=1.3)
    r = R[1:-1]
    w = 0.7 * 1.3 * r / (1 - r)
    expected = 0.48 * (w * 3.42 + 1.66) / (w + 1)
    np.testing.assert_allclose(v_max_vertical_m_s(r, 0.48, fibres), expected, rtol=1e-12)


def test_vertical_equals_horizontal_when_fibres_have_equal_area_and_stiffness() -> None:
    fibres = FibreProperties(area_ratio_slow_fast=1.0, stiffness_ratio_fast_slow=1.0)
    np.testing.assert_allclose(
        v_max_vertical_m_s(R, 0.48, fibres), v_max_horizontal_m_s(R, 0.48, fibres), rtol=1e-12
    )


def test_table_2_striations_differ_by_under_one_percent_and_random_lies_between() -> None:
    h = v_max_m_s(R, striation="horizontal")
    v = v_max_m_s(R, striation="vertical")
    rnd = v_max_m_s(R, striation="random")
    gap = np.abs(h - v) / h
    assert 0.0 < gap.max() < 0.01
    assert np.all((rnd >= np.minimum(h, v) - 1e-15) & (rnd <= np.maximum(h, v) + 1e-15))
    assert np.all(np.diff(rnd) > 0)


def test_kinetic_parameters_scale_inversely_with_v_max() -> None:
    """G = (r/v_max)√(g/L), τ̄₂ = (L/l_sc) l/v_max √(g/L), τ̄₁ = 4 τ̄₂ (section 3.1)."""
    G, tau1, tau2 = kinetic_parameters(R, limb_length_m=0.48, moment_arm_ratio=0.075)
    vmax = v_max_m_s(R, 0.48)
    root = math.sqrt(9.81 / 0.48)
    np.testing.assert_allclose(G, 0.075 * 0.48 / vmax * root, rtol=1e-12)
    np.testing.assert_allclose(tau2, 0.48 / 2.5e-6 * 11e-9 / vmax * root, rtol=1e-12)
    np.testing.assert_allclose(tau1, 4 * tau2, rtol=1e-12)
    # the stiff time scale the brief quotes: τ̄₂ ≈ 0.008 for an even mix
    assert tau2[50] == pytest.approx(0.0078, abs=2e-4)
    assert np.all(np.diff(G) < 0) and np.all(np.diff(tau2) < 0)


def test_out_of_range_fraction_and_unknown_striation_raise() -> None:
    with pytest.raises(ModelError, match="fast_fraction"):
        v_max_m_s(1.5)
    with pytest.raises(ModelError, match="striation"):
        v_max_m_s(0.5, striation="diagonal")
