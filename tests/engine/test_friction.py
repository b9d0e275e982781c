"""A machine's measured friction in the dynamics: energy balance, start condition, batch."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid, solve_ivp

from engine.dynamics import (
    jacobian,
    mechanical_energy,
    muscle_power,
    relative_shortening_velocity,
    rhs,
    rhs_dimensional,
)
from engine.errors import LiftFailedError, ModelError
from engine.params import GRAVITY_M_S2, Athlete, Lift, Machine, nondimensionalise, thesis_parameters
from engine.simulate import one_rm_at_start_angle_kg, simulate, simulate_batch

ATHLETE = Athlete(body_mass_kg=80, one_rm_kg=200, fast_fraction=0.5)


def test_work_consistent_muscle_power_is_the_energy_gained_plus_the_heat_of_friction() -> None:
    """∫ F·v dt = ΔE + ∫ μ_f v̄ dt: friction turns muscle work into heat along the path."""
    p = dataclasses.replace(
        thesis_parameters(0.5, mu_load=3.0, mu_star=10.0, mu_torso=1.0, phi0_rad=1.2),
        mu_friction=0.8,
    )
    sol = solve_ivp(
        rhs,
        (0.0, 1.2),
        [p.phi0_rad, 0.0, 1.0, 0.0],
        args=(p, "work-consistent"),
        method="Radau",
        jac=jacobian,
        rtol=1e-10,
        atol=1e-12,
        t_eval=np.linspace(0.0, 1.2, 4001),
    )
    phi, phidot, n, m = sol.y
    assert phi.min() > 0.05
    gained = mechanical_energy(phi, phidot, p) - mechanical_energy(phi[0], 0.0, p)
    heat = cumulative_trapezoid(p.mu_friction * (-2.0 * np.sin(phi) * phidot), sol.t, initial=0)
    vt = relative_shortening_velocity(phidot, p.G, "work-consistent")
    delivered = cumulative_trapezoid(muscle_power(n - m, vt, p), sol.t, initial=0.0)
    assert heat[-1] > 0.1 * gained[-1]
    np.testing.assert_allclose(delivered, gained + heat, atol=1e-5 * gained[-1])


def test_friction_takes_its_own_weight_off_the_heaviest_load_that_starts() -> None:
    friction = 150.0
    plain = one_rm_at_start_angle_kg(ATHLETE, Machine(), 70.0)
    rubbing = one_rm_at_start_angle_kg(ATHLETE, Machine(friction_n=friction), 70.0)
    assert rubbing == pytest.approx(plain - friction / GRAVITY_M_S2, rel=1e-12)
    simulate(ATHLETE, Machine(friction_n=friction), Lift(rubbing - 0.5))
    with pytest.raises(LiftFailedError):
        simulate(ATHLETE, Machine(friction_n=friction), Lift(rubbing + 0.5))
    batch = simulate_batch(
        fast_fraction=0.5,
        one_rm_kg=200,
        load_kg=[rubbing - 0.5, rubbing + 0.5],
        body_mass_kg=80,
        friction_n=friction,
    )
    assert batch.failed.tolist() == [False, True]
    np.testing.assert_allclose(batch.one_rm_at_start_kg, rubbing, rtol=1e-12)


def test_friction_slows_the_lift_like_extra_load_without_its_inertia() -> None:
    load, friction = 120.0, 100.0
    plain = simulate(ATHLETE, Machine(), Lift(load)).metrics.peak_velocity_m_s
    rubbing = simulate(ATHLETE, Machine(friction_n=friction), Lift(load)).metrics
    heavier = simulate(ATHLETE, Machine(), Lift(load + friction / GRAVITY_M_S2)).metrics
    assert rubbing.peak_velocity_m_s < plain
    # the same resisting force, less mass to accelerate: a little faster than the heavier stack
    assert heavier.peak_velocity_m_s < rubbing.peak_velocity_m_s < 1.05 * heavier.peak_velocity_m_s


@pytest.mark.parametrize("friction", [0.0, 60.0, 200.0])
def test_batch_with_friction_agrees_with_radau(friction: float) -> None:
    machine = Machine(friction_n=friction)
    loads = [60.0, 120.0, 180.0]
    batch = simulate_batch(
        fast_fraction=0.5, one_rm_kg=200, load_kg=loads, body_mass_kg=80, friction_n=friction
    )
    for i, load in enumerate(loads):
        ref = simulate(ATHLETE, machine, Lift(load), rtol=1e-10, atol=1e-12).metrics
        assert batch.peak_velocity_m_s[i] == pytest.approx(ref.peak_velocity_m_s, rel=2e-3)
        assert batch.duration_s[i] == pytest.approx(ref.duration_s, abs=2e-3)


def test_no_friction_is_the_frictionless_batch_bit_for_bit() -> None:
    kwargs = dict(fast_fraction=[0.2, 0.8], one_rm_kg=200, load_kg=120, body_mass_kg=80)
    a = simulate_batch(**kwargs)
    b = simulate_batch(**kwargs, friction_n=0.0, tau_ratio=4.0)
    np.testing.assert_array_equal(a.v_m_s, b.v_m_s)


def test_dimensional_equations_with_friction_agree_with_the_nondimensional_ones() -> None:
    machine = Machine(ramp_angle_rad=0.4, chair_mass_kg=12, friction_n=90.0)
    lift = Lift(load_kg=100, knee_angle_deg=60)
    p = nondimensionalise(ATHLETE, machine, lift)
    assert p.mu_friction == pytest.approx(90.0 / (16.0 * GRAVITY_M_S2))
    y = np.array([0.9, -2.0, 0.7, 0.1])
    T = np.sqrt(ATHLETE.limb_length_m / GRAVITY_M_S2)
    dimensional = rhs_dimensional(0.0, y * [1, 1 / T, 1, 1], ATHLETE, machine, lift)
    nondimensional = rhs(0.0, y, p)
    np.testing.assert_allclose(dimensional[1] * T * T, nondimensional[1], rtol=1e-12)


def test_negative_friction_is_refused() -> None:
    with pytest.raises(ModelError, match="friction_n"):
        Machine(friction_n=-1.0)
    with pytest.raises(ModelError, match="friction_n"):
        simulate_batch(
            fast_fraction=0.5, one_rm_kg=200, load_kg=100, body_mass_kg=80, friction_n=-5
        )
