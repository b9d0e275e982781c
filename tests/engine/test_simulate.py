"""Simulators: dimensional vs non-dimensional, batch vs Radau, lift failure, metrics."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from engine.dynamics import rhs_dimensional
from engine.errors import LiftFailedError, ModelError
from engine.params import Athlete, Lift, Machine
from engine.simulate import one_rm_at_start_angle_kg, simulate, simulate_batch

ATHLETE = Athlete(body_mass_kg=80, one_rm_kg=200, fast_fraction=0.5)
MACHINE = Machine()


def test_dimensional_equations_agree_with_the_nondimensional_simulation() -> None:
    athlete = Athlete(body_mass_kg=64, one_rm_kg=150, fast_fraction=0.3, limb_length_m=0.43)
    machine = Machine(ramp_angle_rad=0.4, chair_mass_kg=12)
    lift = Lift(load_kg=100, knee_angle_deg=60)
    traj = simulate(athlete, machine, lift, rtol=1e-10, atol=1e-12)
    t = traj.t_s[:-1]
    sol = solve_ivp(
        rhs_dimensional,
        (0, t[-1]),
        [lift.start_angle_rad, 0.0, 1.0, 0.0],
        args=(athlete, machine, lift),
        method="Radau",
        rtol=1e-10,
        atol=1e-12,
        t_eval=t,
    )
    phi, dphi = sol.y[0], sol.y[1]
    v = -2 * athlete.limb_length_m * np.sin(phi) * dphi
    z = 2 * athlete.limb_length_m * (np.cos(phi) - np.cos(lift.start_angle_rad))
    peak = traj.metrics.peak_velocity_m_s
    np.testing.assert_allclose(traj.v_m_s[:-1], v, atol=1e-6 * peak)
    np.testing.assert_allclose(traj.z_m[:-1], z, atol=1e-7)
    np.testing.assert_allclose(traj.force[:-1], sol.y[2] - sol.y[3], atol=1e-6)


def test_metrics_are_consistent_with_the_trajectory() -> None:
    traj = simulate(ATHLETE, MACHINE, Lift(load_kg=150))
    m = traj.metrics
    assert traj.end_reason == "lockout"
    assert traj.t_s[-1] == pytest.approx(m.duration_s)
    assert m.displacement_m == pytest.approx(2 * 0.48 * (1 - math.cos(math.radians(55))))
    assert m.mean_velocity_m_s == pytest.approx(m.displacement_m / m.duration_s)
    assert m.peak_velocity_m_s == pytest.approx(traj.v_m_s.max(), rel=1e-4)
    assert abs(traj.t_s[np.argmax(traj.v_m_s)] - m.time_to_peak_s) < 1e-3
    assert 0 < m.time_to_peak_s < m.duration_s
    assert np.all(np.diff(traj.t_s) > 0) and np.all(traj.v_m_s[1:-1] > 0)
    # the mean concentric velocity is the time average of the trajectory's velocity
    assert np.trapezoid(traj.v_m_s, traj.t_s) / m.duration_s == pytest.approx(
        m.mean_velocity_m_s, rel=1e-4
    )


def test_heavier_loads_lift_slower() -> None:
    light, heavy = (simulate(ATHLETE, MACHINE, Lift(w)).metrics for w in (80, 220))
    assert heavy.peak_velocity_m_s < light.peak_velocity_m_s
    assert heavy.time_to_peak_s > light.time_to_peak_s


def test_load_at_the_start_angle_one_rm_fails_with_both_masses_in_the_message() -> None:
    limit = one_rm_at_start_angle_kg(ATHLETE, MACHINE, 70.0)
    assert limit > ATHLETE.one_rm_kg
    with pytest.raises(LiftFailedError) as info:
        simulate(ATHLETE, MACHINE, Lift(load_kg=limit + 0.5))
    assert f"{limit + 0.5:.1f} kg" in str(info.value)
    assert f"{limit:.1f} kg" in str(info.value)
    # just below the limit the knee does extend
    assert simulate(ATHLETE, MACHINE, Lift(load_kg=0.98 * limit)).end_reason == "lockout"


def test_unknown_coupling_raises_and_work_consistent_coupling_is_slower() -> None:
    with pytest.raises(ModelError, match="coupling"):
        simulate(ATHLETE, MACHINE, Lift(100), coupling="magic")
    thesis = simulate(ATHLETE, MACHINE, Lift(100)).metrics
    work = simulate(ATHLETE, MACHINE, Lift(100), coupling="work-consistent").metrics
    # twice the shortening velocity for the same knee speed: more force lost to Hill's law
    assert work.peak_velocity_m_s < thesis.peak_velocity_m_s


def test_batch_broadcasts_and_flags_failed_lifts() -> None:
    limit = one_rm_at_start_angle_kg(ATHLETE, MACHINE, 70.0)
    loads = np.array([60.0, 120.0, limit * 1.01, 180.0])
    batch = simulate_batch(fast_fraction=0.5, one_rm_kg=200, load_kg=loads, body_mass_kg=80)
    assert len(batch) == 4 and batch.v_m_s.shape == (4, batch.t_s.size)
    assert batch.failed.tolist() == [False, False, True, False]
    assert batch.finished.tolist() == [True, True, False, True]
    assert np.all(np.isnan(batch.v_m_s[2])) and np.isnan(batch.peak_velocity_m_s[2])
    assert batch.one_rm_at_start_kg[0] == pytest.approx(limit)
    np.testing.assert_allclose(np.diff(batch.t_s), batch.dt_s)
    for i in (0, 1, 3):
        live = ~np.isnan(batch.v_m_s[i])
        # samples are valid from t = 0 up to the lift's end, NaN afterwards
        assert live[0] and np.all(live[: live.sum()]) and not np.any(live[live.sum() :])
        assert batch.t_s[live][-1] <= batch.duration_s[i] < batch.t_s[live][-1] + batch.dt_s


def test_batch_rejects_invalid_inputs() -> None:
    with pytest.raises(ModelError, match="fast_fraction"):
        simulate_batch(fast_fraction=[0.2, 1.3], one_rm_kg=200, load_kg=100, body_mass_kg=80)
    with pytest.raises(ValueError, match="broadcast"):
        simulate_batch(fast_fraction=[0.2, 0.3], one_rm_kg=200, load_kg=[1, 2, 3], body_mass_kg=80)


def test_batch_agrees_with_radau_over_a_grid() -> None:
    """Issue 2: within 0.2 % of peak velocity and 1 ms of time to peak (Radau, rtol 1e-9).

    A modest grid (the full one is in ``benchmarks/simulate_speed.py``); the
    velocity on the batch grid itself must also match, since the fitter
    interpolates it at measured times.
    """
    cases = list(itertools.product([0.0, 0.5, 1.0], [0.2, 0.6, 0.95], [50.0, 120.0], [0.40, 0.55]))
    R, frac, bm, L = (np.array(c) for c in zip(*cases, strict=True))
    m_star = 2.5 * bm
    batch = simulate_batch(
        fast_fraction=R, one_rm_kg=m_star, load_kg=frac * m_star, body_mass_kg=bm, limb_length_m=L
    )
    assert not batch.failed.any() and batch.finished.all()
    for i in range(len(cases)):
        athlete = Athlete(bm[i], m_star[i], R[i], limb_length_m=L[i])
        ref = simulate(athlete, MACHINE, Lift(frac[i] * m_star[i]), rtol=1e-9, atol=1e-12)
        peak = ref.metrics.peak_velocity_m_s
        assert batch.peak_velocity_m_s[i] == pytest.approx(peak, rel=2e-3), cases[i]
        assert abs(batch.time_to_peak_s[i] - ref.metrics.time_to_peak_s) < 1e-3, cases[i]
        assert batch.duration_s[i] == pytest.approx(ref.metrics.duration_s, abs=1e-3)
        assert batch.displacement_m[i] == pytest.approx(ref.metrics.displacement_m, rel=1e-3)
        # on the grid: 0.2 % of the peak, or a 0.1 ms time shift on the steep
        # flank before lock-out, where v falls to 0 within a few ms
        live = ~np.isnan(batch.v_m_s[i])
        t = batch.t_s[live]
        on_grid = np.interp(t, ref.t_s, ref.v_m_s)
        slope = np.abs(np.gradient(ref.v_m_s, ref.t_s))
        allowed = 2e-3 * peak + 1e-4 * np.interp(t, ref.t_s, slope)
        assert np.all(np.abs(batch.v_m_s[i, live] - on_grid) <= allowed), cases[i]


def test_batch_wires_every_input_like_the_single_lift_simulator() -> None:
    """Machine, start angle, moment arm, limb-mass share and coupling reach the batch."""
    rows = [
        # R, M*, load, knee, BM, L, r/L, ramp, chair, limb share, coupling
        (0.2, 180.0, 120.0, 55.0, 70.0, 0.45, 0.06, 0.3, 25.0, 0.20, "thesis"),
        (0.9, 250.0, 200.0, 90.0, 95.0, 0.52, 0.09, 0.7, 0.0, 0.18, "thesis"),
        (0.6, 150.0, 60.0, 70.0, 60.0, 0.42, 0.075, 0.0, 10.0, 0.22, "work-consistent"),
    ]
    for R, m_star, load, knee, bm, L, r_l, ramp, chair, share, coupling in rows:
        batch = simulate_batch(
            fast_fraction=R,
            one_rm_kg=m_star,
            load_kg=load,
            knee_angle_deg=knee,
            body_mass_kg=bm,
            limb_length_m=L,
            moment_arm_ratio=r_l,
            ramp_angle_rad=ramp,
            chair_mass_kg=chair,
            limb_mass_fraction=share,
            coupling=coupling,
        )
        athlete = Athlete(bm, m_star, R, L, r_l, limb_mass_fraction=share)
        machine = Machine(ramp_angle_rad=ramp, chair_mass_kg=chair)
        lift = Lift(load, knee)
        ref = simulate(athlete, machine, lift, coupling=coupling).metrics
        assert batch.peak_velocity_m_s[0] == pytest.approx(ref.peak_velocity_m_s, rel=2e-3)
        assert batch.time_to_peak_s[0] == pytest.approx(ref.time_to_peak_s, abs=1e-3)
        assert batch.displacement_m[0] == pytest.approx(ref.displacement_m, rel=1e-3)
        assert batch.one_rm_at_start_kg[0] == pytest.approx(
            one_rm_at_start_angle_kg(athlete, machine, knee)
        )


def test_unfinished_lifts_are_flagged_with_their_peak_so_far() -> None:
    batch = simulate_batch(
        fast_fraction=0.5, one_rm_kg=200, load_kg=[80, 150], body_mass_kg=80, max_duration_s=0.2
    )
    assert not batch.finished.any() and not batch.failed.any()
    assert np.all(np.isnan(batch.duration_s))
    assert np.all(batch.peak_velocity_m_s > 0)
    assert batch.t_s[-1] == pytest.approx(0.2, abs=batch.dt_s)


def test_docstring_examples_run() -> None:
    import doctest
    import importlib

    for name in ("engine.simulate", "engine.fibres", "engine.params"):
        assert doctest.testmod(importlib.import_module(name)).failed == 0, name
