"""The reference curves of thesis figures 14-15, against the forward model lift by lift."""

from __future__ import annotations

import math

import numpy as np
import pytest

from engine.curves import FAST_FRACTIONS, LOAD_FRACTIONS, peak_curves
from engine.errors import ModelError
from engine.params import Athlete, Machine
from engine.simulate import one_rm_at_start_angle_kg, simulate_batch


def test_a_point_is_the_forward_model_of_that_load_and_r():
    machine = Machine(ramp_angle_rad=math.radians(40.0), chair_mass_kg=15.0, friction_n=20.0)
    curves = peak_curves(72.0, 180.0, knee_angle_deg=80.0, machine=machine)
    mid = curves[FAST_FRACTIONS.index(0.5)]
    k = 7
    lift = simulate_batch(
        fast_fraction=0.5,
        one_rm_kg=180.0,
        load_kg=LOAD_FRACTIONS[k] * 180.0,
        knee_angle_deg=80.0,
        body_mass_kg=72.0,
        ramp_angle_rad=math.radians(40.0),
        chair_mass_kg=15.0,
        friction_n=20.0,
    )
    assert mid.fast_fraction == 0.5
    assert mid.loads_kg[k] == pytest.approx(LOAD_FRACTIONS[k] * 180.0)
    assert mid.time_to_peak_s[k] == pytest.approx(float(lift.time_to_peak_s[0]), rel=1e-12)
    assert mid.peak_velocity_m_s[k] == pytest.approx(float(lift.peak_velocity_m_s[0]), rel=1e-12)


def test_higher_r_lies_higher_and_to_the_left_at_every_load():
    slow, mid, fast = peak_curves(80.0, 200.0)
    assert [c.fast_fraction for c in (slow, mid, fast)] == [0.0, 0.5, 1.0]
    assert slow.loads_kg == mid.loads_kg == fast.loads_kg  # no load failed
    assert len(slow.loads_kg) == len(LOAD_FRACTIONS)
    for lo, hi in ((slow, mid), (mid, fast)):
        assert np.all(np.asarray(hi.peak_velocity_m_s) > np.asarray(lo.peak_velocity_m_s))
        assert np.all(np.asarray(hi.time_to_peak_s) < np.asarray(lo.time_to_peak_s))
    # heavier loads: slower peak, later peak (thesis figure 5)
    assert np.all(np.diff(slow.peak_velocity_m_s) < 0)
    assert np.all(np.diff(slow.time_to_peak_s) > 0)


def test_a_load_at_or_above_the_start_angle_1rm_is_left_out():
    # M* 200 kg gives a 1RM of about 257 kg at 70°: 240 kg is lifted, 280 kg fails
    at_start = one_rm_at_start_angle_kg(
        Athlete(body_mass_kg=80.0, one_rm_kg=200.0, fast_fraction=0.5), Machine(), 70.0
    )
    assert 240.0 < at_start < 280.0
    (curve,) = peak_curves(80.0, 200.0, fast_fractions=[0.5], load_fractions=[0.5, 1.2, 1.4])
    assert curve.loads_kg == (100.0, 240.0)
    assert len(curve.time_to_peak_s) == len(curve.peak_velocity_m_s) == 2


def test_inputs_outside_the_model_are_refused():
    with pytest.raises(ModelError):
        peak_curves(80.0, 200.0, fast_fractions=[1.5])
