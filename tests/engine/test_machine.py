"""The leg-press geometry behind engine.params.Machine (issue 13, item 7): one interface that
the simulators, the fit and the start-angle estimate share, and the fit's 1RM at the start
angle on a machine with friction."""

from __future__ import annotations

import math

import numpy as np
import pytest

from engine.fit import MeasuredLift, fit_lifts
from engine.fit_angles import lock_out_travel_m
from engine.fit_problem import minimum_one_rm_kg
from engine.params import (
    GRAVITY_M_S2,
    Athlete,
    Lift,
    Machine,
    knee_terms,
    nondimensionalise,
    torso_mass_kg,
)
from engine.simulate import one_rm_at_start_angle_kg, simulate_batch

RUBBING = Machine(ramp_angle_rad=0.7, chair_mass_kg=25.0, friction_n=120.0)


def test_mass_split_puts_a_fifth_of_the_body_at_the_knee_and_the_chair_at_the_hip() -> None:
    m_a, m_t = RUBBING.mass_split(80.0)
    assert (m_a, m_t) == pytest.approx((16.0, 64.0 + 25.0))
    athlete = Athlete(80.0, 200.0, 0.5, limb_mass_fraction=0.25)
    assert torso_mass_kg(athlete, RUBBING) == pytest.approx(60.0 + 25.0)


def test_knee_terms_are_the_non_dimensional_groups_of_a_lift() -> None:
    athlete = Athlete(80.0, 200.0, 0.5)
    p = nondimensionalise(athlete, RUBBING, Lift(120.0, 70.0))
    terms = RUBBING.knee_terms(body_mass_kg=80.0, load_kg=120.0, one_rm_kg=200.0)
    assert (terms.mu_torso, terms.mu_load, terms.mu_star) == pytest.approx((89 / 16, 7.5, 12.5))
    assert terms.mu_friction == pytest.approx(120.0 / (16.0 * GRAVITY_M_S2))
    assert (p.mu_torso, p.mu_load, p.mu_star, p.mu_friction) == pytest.approx(
        (terms.mu_torso, terms.mu_load, terms.mu_star, terms.mu_friction), rel=1e-15
    )
    assert terms.strength == pytest.approx(p.strength, rel=1e-15)
    # the batch form takes per-lift machines: the same numbers as the machine's own
    batch = knee_terms(
        body_mass_kg=np.array([80.0, 80.0]),
        load_kg=120.0,
        one_rm_kg=200.0,
        ramp_angle_rad=0.7,
        chair_mass_kg=np.array([25.0, 0.0]),
        friction_n=np.array([120.0, 0.0]),
    )
    assert batch.drive[0] == pytest.approx(terms.drive, rel=1e-15)
    assert batch.drive[1] < batch.drive[0]


def test_one_rm_at_start_and_the_smallest_m_star_that_starts_a_load_are_inverses() -> None:
    knees = np.array([0.0, 40.0, 70.0, 100.0])
    at_start = RUBBING.one_rm_at_start_kg(200.0, knees, body_mass_kg=80.0)
    back = minimum_one_rm_kg(at_start, knees, body_mass_kg=80.0, machine=RUBBING)
    np.testing.assert_allclose(back, 200.0, rtol=1e-12)
    # at the fully bent knee without friction the 1RM at the start is M* itself
    assert Machine().one_rm_at_start_kg(200.0, 0.0, body_mass_kg=80.0) == pytest.approx(200.0)


def test_the_batched_simulator_uses_the_machine_s_1rm_at_the_start_angle() -> None:
    limit = RUBBING.one_rm_at_start_kg(200.0, 70.0, body_mass_kg=80.0)
    batch = simulate_batch(
        fast_fraction=0.5,
        one_rm_kg=200.0,
        load_kg=[limit - 0.5, limit + 0.5],
        body_mass_kg=80.0,
        ramp_angle_rad=RUBBING.ramp_angle_rad,
        chair_mass_kg=RUBBING.chair_mass_kg,
        friction_n=RUBBING.friction_n,
        max_duration_s=8.0,
    )
    assert batch.failed.tolist() == [False, True]
    np.testing.assert_allclose(batch.one_rm_at_start_kg, limit, rtol=1e-12)
    assert one_rm_at_start_angle_kg(Athlete(80.0, 200.0, 0.5), RUBBING, 70.0) == pytest.approx(
        limit, rel=1e-12
    )


def test_the_lock_out_travel_is_the_simulated_displacement_to_full_extension() -> None:
    knees = np.array([50.0, 70.0, 90.0])
    batch = simulate_batch(
        fast_fraction=0.5, one_rm_kg=250.0, load_kg=60.0, knee_angle_deg=knees, body_mass_kg=80.0
    )
    np.testing.assert_allclose(batch.displacement_m, Machine.lock_out_travel_m(knees, 0.48))
    np.testing.assert_allclose(lock_out_travel_m(knees, 0.48), batch.displacement_m)
    assert Machine.start_angle_rad(70.0) == pytest.approx(math.radians(55.0))


def _lifts(machine: Machine) -> list[MeasuredLift]:
    """Model curves of 2 reps at 3 loads from 70° on ``machine``, sampled at 100 Hz with
    0.01 m/s of noise."""
    rng = np.random.default_rng(3)
    loads = np.array([100.0, 140.0, 170.0])
    batch = simulate_batch(
        fast_fraction=0.6,
        one_rm_kg=200.0,
        load_kg=loads,
        body_mass_kg=80.0,
        ramp_angle_rad=machine.ramp_angle_rad,
        chair_mass_kg=machine.chair_mass_kg,
        friction_n=machine.friction_n,
        dt_s=5e-4,
        max_duration_s=5.0,
    )
    lifts = []
    for i, load in enumerate(loads):
        for shift in (-0.01, 0.02):
            t = np.arange(0.0, batch.duration_s[i] - shift, 0.01)
            v = np.interp(t + shift, batch.t_s, np.nan_to_num(batch.v_m_s[i]), left=0.0, right=0.0)
            v = v + 0.01 * rng.standard_normal(t.size)
            lifts.append(MeasuredLift(float(load), 70.0, t, v))
    return lifts


def test_the_fit_s_1rm_at_the_start_angle_takes_the_machine_s_friction_off() -> None:
    """Before, the fit mapped M* to the 1RM at the start angle without the machine's
    friction: 150 N reported F/g = 15 kg too heavy a load as liftable."""
    machine = Machine(friction_n=150.0)
    fit = fit_lifts(_lifts(machine), body_mass_kg=80.0, machine=machine, start_angles="as_given")
    m_star = fit.one_rm_kg
    athlete = Athlete(80.0, m_star.estimate, fit.fast_fraction.estimate)
    expected = one_rm_at_start_angle_kg(athlete, machine, 70.0)
    frictionless = one_rm_at_start_angle_kg(athlete, Machine(), 70.0)
    assert fit.one_rm_at_start_angle_kg.estimate == pytest.approx(expected, rel=1e-12)
    assert frictionless - expected == pytest.approx(150.0 / GRAVITY_M_S2, rel=1e-9)
    low = machine.one_rm_at_start_kg(m_star.ci95_low, 70.0, body_mass_kg=80.0)
    high = machine.one_rm_at_start_kg(m_star.ci95_high, 70.0, body_mass_kg=80.0)
    assert fit.one_rm_at_start_angle_kg.ci95_low == pytest.approx(low, rel=1e-12)
    assert fit.one_rm_at_start_angle_kg.ci95_high == pytest.approx(high, rel=1e-12)
    assert m_star.ci95_low < m_star.estimate < m_star.ci95_high
    assert m_star.contains(200.0)


def test_the_lock_out_travel_s_inverse_and_slope() -> None:
    for knee in (30.0, 70.0, 110.0):
        travel = float(Machine.lock_out_travel_m(knee, 0.48))
        assert Machine.lock_out_knee_angle_deg(travel, 0.48) == pytest.approx(knee, abs=1e-9)
        h = 1e-4
        slope = (Machine.lock_out_travel_m(knee + h, 0.48) - travel) / h
        assert Machine.lock_out_travel_slope_m_per_deg(knee, 0.48) == pytest.approx(
            float(slope), rel=1e-4
        )
    assert math.isnan(Machine.lock_out_knee_angle_deg(2.0, 0.48))  # longer than 2L
