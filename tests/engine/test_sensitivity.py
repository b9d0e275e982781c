"""The sensitivity band: the estimates at the ends of each constant's range, against full refits."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from engine.fit import MeasuredLift, fit_lifts
from engine.params import SENSITIVITY_RANGES, Machine, PlausibleRange
from engine.sensitivity import sensitivity_band
from engine.simulate import simulate_batch

BODY_MASS = 80.0
R_TRUE, M_TRUE = 0.5, 200.0


def _lifts(machine: Machine | None = None, moment_arm_ratio: float = 0.075) -> list[MeasuredLift]:
    """Noiseless model curves at 50/70/85 % M*, 2 reps each, 100 Hz, 70°."""
    machine = machine or Machine()
    loads = np.array([0.5, 0.7, 0.85]) * M_TRUE
    batch = simulate_batch(
        fast_fraction=R_TRUE,
        one_rm_kg=M_TRUE,
        load_kg=loads,
        body_mass_kg=BODY_MASS,
        moment_arm_ratio=moment_arm_ratio,
        chair_mass_kg=machine.chair_mass_kg,
        friction_n=machine.friction_n,
        dt_s=5e-4,
        max_duration_s=10.0,
    )
    lifts = []
    for i, load in enumerate(loads):
        v = np.nan_to_num(batch.v_m_s[i])
        for shift in (0.0, 0.013):
            t = np.arange(0.0, batch.duration_s[i] - shift, 0.01)
            lifts.append(
                MeasuredLift(float(load), 70.0, t, np.interp(t + shift, batch.t_s, v, right=0.0))
            )
    return lifts


@pytest.fixture(scope="module")
def fitted():
    return fit_lifts(_lifts(), body_mass_kg=BODY_MASS)


def _constant(band, name):
    return next(c for c in band.constants if c.name == name)


def test_the_fit_carries_the_band_and_its_json(fitted) -> None:
    band = fitted.sensitivity
    assert band is not None
    assert [c.name for c in band.constants] == [r.name for r in SENSITIVITY_RANGES]
    low, high = band.fast_fraction
    assert low <= fitted.fast_fraction.estimate <= high
    assert band.one_rm_kg[0] <= fitted.one_rm_kg.estimate <= band.one_rm_kg[1]
    out = fitted.to_dict(curves=False)
    band_json = json.loads(json.dumps(out["sensitivity"], allow_nan=False))
    assert band_json["constants"][0]["name"] == "tau_ratio"
    assert out["inputs"]["friction_n"] == 0.0


@pytest.mark.parametrize("factor", [0.9, 1.1])
def test_the_moment_arm_ends_agree_with_full_refits(fitted, factor: float) -> None:
    """r/L ± 10 % moves R by ∓0.15 (issue 12); the band's Gauss-Newton steps find where a
    full fit at that r/L goes."""
    end = _constant(fitted.sensitivity, "moment_arm_ratio")
    k = 0 if factor < 1 else 1
    assert end.values[k] == pytest.approx(0.075 * factor)
    refit = fit_lifts(_lifts(), body_mass_kg=BODY_MASS, moment_arm_ratio=0.075 * factor)
    assert abs(refit.fast_fraction.estimate - R_TRUE) > 0.08  # a real shift, not noise
    assert end.fast_fraction[k] == pytest.approx(refit.fast_fraction.estimate, abs=0.01)
    assert end.one_rm_kg[k] == pytest.approx(refit.one_rm_kg.estimate, rel=0.005)


def test_the_chair_mass_end_agrees_with_a_full_refit(fitted) -> None:
    end = _constant(fitted.sensitivity, "chair_mass_kg")
    assert end.values == (0.0, 20.0)  # ± 20 kg around the 0 entered, never negative
    assert end.fast_fraction[0] == pytest.approx(fitted.fast_fraction.estimate, abs=1e-9)
    refit = fit_lifts(_lifts(), body_mass_kg=BODY_MASS, machine=Machine(chair_mass_kg=20.0))
    assert end.one_rm_kg[1] == pytest.approx(refit.one_rm_kg.estimate, rel=0.003)
    assert end.fast_fraction[1] == pytest.approx(refit.fast_fraction.estimate, abs=0.01)


def test_a_range_of_one_value_leaves_the_estimate_where_it_is(fitted) -> None:
    nothing = PlausibleRange("friction_n", "friction", "N", 0.0, 0.0, around=True)
    band = sensitivity_band(fitted, ranges=(nothing,))
    assert band.fast_fraction == pytest.approx((fitted.fast_fraction.estimate,) * 2, abs=1e-9)
    assert band.one_rm_kg == pytest.approx((fitted.one_rm_kg.estimate,) * 2, rel=1e-9)


def test_combined_band_adds_each_constants_shifts_in_quadrature(fitted) -> None:
    band = fitted.sensitivity
    r_hat = fitted.fast_fraction.estimate
    down = [max(0.0, r_hat - min(c.fast_fraction)) for c in band.constants]
    up = [max(0.0, max(c.fast_fraction) - r_hat) for c in band.constants]
    assert band.fast_fraction[0] == pytest.approx(max(0.0, r_hat - math.hypot(*down)))
    assert band.fast_fraction[1] == pytest.approx(min(1.0, r_hat + math.hypot(*up)))


def test_a_measured_friction_is_fitted_and_an_unmodelled_one_takes_m_star_down() -> None:
    machine = Machine(friction_n=100.0)
    lifts = _lifts(machine)
    known = fit_lifts(lifts, body_mass_kg=BODY_MASS, machine=machine)
    assert known.fast_fraction.estimate == pytest.approx(R_TRUE, abs=0.01)
    assert known.one_rm_kg.estimate == pytest.approx(M_TRUE, rel=0.005)
    assert known.inputs.friction_n == 100.0
    unknown = fit_lifts(lifts, body_mass_kg=BODY_MASS)
    assert unknown.one_rm_kg.estimate < 0.97 * M_TRUE
    # the band at the machine's friction + 50 N points the same way
    assert _constant(unknown.sensitivity, "friction_n").one_rm_kg[1] > unknown.one_rm_kg.estimate
