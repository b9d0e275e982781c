"""Equations of motion: Hill limit of the kinetics, exact kinetic step, Jacobian, power balance."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid, solve_ivp

from engine.dynamics import (
    BatchConstants,
    jacobian,
    kinetics_rates,
    kinetics_step,
    kinetics_step_batch,
    mechanical_energy,
    muscle_power,
    relative_shortening_velocity,
    rhs,
    steady_force,
    steady_state,
)
from engine.errors import ModelError
from engine.params import THESIS_SINGLE_FIBRE, thesis_parameters
from engine.simulate import initial_acceleration, start_angle_one_rm_ratio

TAU2 = 0.008
TAU1 = 4 * TAU2


def _kinetics_at_constant_velocity(vt: float, t_end: float):
    def f(t, x):
        return kinetics_rates(x[0], x[1], vt, TAU1, TAU2)

    return solve_ivp(f, (0, t_end), [1.0, 0.0], method="Radau", rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("vt", [0.0, 0.05, 0.2, 0.5, 0.9, 1.0, 1.5])
def test_kinetics_relax_to_the_steady_hill_relation(vt: float) -> None:
    """At constant ṽ the force relaxes to F̄ = (1 − ṽ)/(1 + (1 + ρ)ṽ), ρ = τ₁/τ₂."""
    sol = _kinetics_at_constant_velocity(vt, t_end=60 * TAU1)
    n, m = sol.y[:, -1]
    assert n - m == pytest.approx(float(steady_force(vt, 4.0)), abs=1e-8)
    n_star, m_star = steady_state(vt, 4.0)
    assert (n, m) == pytest.approx((float(n_star), float(m_star)), abs=1e-8)


def test_steady_force_is_hills_hyperbola() -> None:
    """(F̄ + a)(ṽ + a) = a(1 + a), a = 1/(1 + ρ): F̄(0) = 1, F̄(1) = 0, decreasing, convex."""
    vt = np.linspace(0.0, 1.0, 201)
    for rho in (2.0, 4.0, 6.0):
        a = 1.0 / (1.0 + rho)
        F = steady_force(vt, rho)
        np.testing.assert_allclose((F + a) * (vt + a), a * (1 + a), rtol=1e-12)
        assert F[0] == pytest.approx(1.0) and F[-1] == pytest.approx(0.0, abs=1e-15)
        assert np.all(np.diff(F) < 0) and np.all(np.diff(F, 2) > 0)


@pytest.mark.parametrize("vt", [0.0, 0.1, 0.6, 1.8, 3.0])  # real and complex eigenvalues
@pytest.mark.parametrize("h", [1e-4, 0.01, 0.05])
def test_exact_kinetic_step_matches_a_stiff_solver(vt: float, h: float) -> None:
    x0 = (0.7, 0.1)

    def f(t, x):
        return kinetics_rates(x[0], x[1], vt, TAU1, TAU2)

    ref = solve_ivp(f, (0, h), x0, method="Radau", rtol=1e-12, atol=1e-14).y[:, -1]
    n, m = kinetics_step(np.array(x0[0]), np.array(x0[1]), vt, TAU1, TAU2, h)
    assert (float(n), float(m)) == pytest.approx(tuple(ref), abs=1e-9)


def test_jacobian_matches_finite_differences() -> None:
    p = dataclasses.replace(THESIS_SINGLE_FIBRE, phi0_rad=1.0)
    y = np.array([0.9, -0.4, 0.8, 0.15])
    for coupling in ("thesis", "work-consistent"):
        J = jacobian(0.0, y, p, coupling)
        eps = 1e-7
        fd = np.column_stack(
            [
                (rhs(0, y + eps * e, p, coupling) - rhs(0, y - eps * e, p, coupling)) / (2 * eps)
                for e in np.eye(4)
            ]
        )
        np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-6)


def test_unknown_coupling_is_a_model_error() -> None:
    with pytest.raises(ModelError, match="coupling"):
        relative_shortening_velocity(1.0, 0.1, "double")


def _energy_budget(coupling: str):
    p = thesis_parameters(0.5, mu_load=3.0, mu_star=10.0, mu_torso=1.0, phi0_rad=1.2)
    sol = solve_ivp(
        rhs,
        (0.0, 1.2),
        [p.phi0_rad, 0.0, 1.0, 0.0],
        args=(p, coupling),
        method="Radau",
        jac=jacobian,
        rtol=1e-10,
        atol=1e-12,
        t_eval=np.linspace(0.0, 1.2, 4001),
    )
    phi, phidot, n, m = sol.y
    assert phi.min() > 0.05  # still extending, not yet locked out
    gained = mechanical_energy(phi, phidot, p) - mechanical_energy(phi[0], 0.0, p)
    vt = relative_shortening_velocity(phidot, p.G, coupling)
    delivered = cumulative_trapezoid(muscle_power(n - m, vt, p), sol.t, initial=0.0)
    return gained, delivered


def test_work_consistent_coupling_balances_power() -> None:
    """∫ F·v dt (muscle, with the kinetics' own velocity) equals the mechanical energy gained."""
    gained, delivered = _energy_budget("work-consistent")
    assert gained[-1] > 1.0
    np.testing.assert_allclose(delivered, gained, atol=1e-5 * gained[-1])


def test_thesis_coupling_delivers_half_the_mechanical_work() -> None:
    gained, delivered = _energy_budget("thesis")
    np.testing.assert_allclose(2 * delivered, gained, atol=1e-5 * gained[-1])


def test_initial_acceleration_vanishes_as_the_load_reaches_m_star_from_the_bent_knee() -> None:
    """At φ₀ = π/2 and F̄ = 1: φ̈(0) = −2(μ* − μ_w)/(1 + 4(μ_T + μ_w)) → 0 as M_w → M*."""
    p0 = THESIS_SINGLE_FIBRE
    accs = []
    for eps in (1e-1, 1e-2, 1e-3, 1e-4, 0.0):
        p = dataclasses.replace(p0, mu_load=p0.mu_star * (1 - eps))
        acc = initial_acceleration(p)
        expected = -2 * (p.mu_star - p.mu_load) / (1 + 4 * (p.mu_torso + p.mu_load))
        assert acc == pytest.approx(expected, abs=1e-12)
        accs.append(acc)
    assert accs[0] < accs[1] < accs[2] < accs[3] < 0.0
    assert accs[-1] == pytest.approx(0.0, abs=1e-12)


def test_initial_acceleration_vanishes_at_the_start_angle_one_rm() -> None:
    for phi0 in (0.6, math.radians(55), 1.3):
        p = dataclasses.replace(THESIS_SINGLE_FIBRE, phi0_rad=phi0)
        limit = float(start_angle_one_rm_ratio(p.mu_star, p.mu_torso, p.gamma_rad, phi0))
        assert limit > p.mu_star
        assert initial_acceleration(dataclasses.replace(p, mu_load=limit)) == pytest.approx(
            0.0, abs=1e-12
        )
        assert initial_acceleration(dataclasses.replace(p, mu_load=0.999 * limit)) < 0
        assert initial_acceleration(dataclasses.replace(p, mu_load=1.001 * limit)) > 0


def test_batched_kinetic_step_is_the_matrix_exponential() -> None:
    """The batched step's closed form (real and complex eigenvalues, and lifts frozen at
    h = 0) against scipy's expm of the kinetic matrix, lift by lift."""
    from scipy.linalg import expm

    rng = np.random.default_rng(1)
    size = 400
    n, m = rng.uniform(0.3, 1.0, size), rng.uniform(0.0, 0.3, size)
    vt = rng.uniform(-0.1, 3.0, size)  # both real and complex eigenvalues
    tau2 = rng.uniform(0.005, 0.013, size)
    tau1 = 4 * tau2
    for h_value in (1e-4, 5e-3, 0.02):
        h = np.full(size, h_value)
        h[:7] = 0.0
        k = BatchConstants(
            B=n, cg=n, S2=n, mu4=n, k_g=n, a=1 / tau1, b=1 / tau2, rho1=1 + tau1 / tau2, h=h
        )
        got = np.array(kinetics_step_batch(n, m, vt, k))
        np.testing.assert_allclose(got, kinetics_step(n, m, vt, tau1, tau2, h), rtol=1e-12)
        for i in range(0, size, 37):
            a, b = 1 / tau1[i], 1 / tau2[i]
            A = np.array([[-a - vt[i] * b, -a], [vt[i] * b, -b]])
            star = np.linalg.solve(A, [-a, 0.0])
            want = star + expm(h[i] * A) @ (np.array([n[i], m[i]]) - star)
            np.testing.assert_allclose(got[:, i], want, rtol=1e-11, atol=1e-13)
