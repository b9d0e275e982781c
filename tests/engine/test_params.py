"""Parameter dataclasses: MODEL.md's defaults, validation, non-dimensional groups."""

from __future__ import annotations

import dataclasses
import math

import pytest

from engine.errors import ModelError
from engine.params import (
    GRAVITY_M_S2,
    Athlete,
    FibreProperties,
    Lift,
    Machine,
    nondimensionalise,
    torso_mass_kg,
)


def test_defaults_are_model_md_values() -> None:
    fibres = FibreProperties()
    assert (fibres.v_slow_per_s, fibres.v_fast_per_s) == (1.66, 3.42)
    assert fibres.area_ratio_slow_fast == pytest.approx(7.85 / 8.01)
    assert (fibres.sarcomere_length_m, fibres.power_stroke_m) == (2.5e-6, 11e-9)
    athlete = Athlete(body_mass_kg=80, one_rm_kg=200, fast_fraction=0.5)
    assert (athlete.limb_length_m, athlete.moment_arm_ratio) == (0.48, 0.075)
    assert athlete.limb_mass_kg == pytest.approx(16.0)
    assert Machine().ramp_angle_rad == pytest.approx(math.pi / 6)
    assert Lift(100).start_angle_rad == pytest.approx(math.radians(55))


def test_parameters_are_frozen() -> None:
    athlete = Athlete(80, 200, 0.5)
    with pytest.raises(dataclasses.FrozenInstanceError):
        athlete.body_mass_kg = 90  # type: ignore[misc]


@pytest.mark.parametrize(
    ("build", "words"),
    [
        (lambda: Athlete(-80, 200, 0.5), "body_mass_kg"),
        (lambda: Athlete(80, 0, 0.5), "one_rm_kg"),
        (lambda: Athlete(80, 200, 1.2), "fast_fraction"),
        (lambda: Athlete(80, 200, float("nan")), "finite"),
        (lambda: Athlete(80, 200, 0.5, limb_length_m=4.8), "limb_length_m"),
        (lambda: Athlete(80, 200, 0.5, striation="diagonal"), "striation"),
        (lambda: Machine(ramp_angle_rad=2.0), "ramp_angle_rad"),
        (lambda: Machine(chair_mass_kg=-1), "chair_mass_kg"),
        (lambda: Lift(-5), "load_kg"),
        (lambda: Lift(100, knee_angle_deg=180), "knee_angle_deg"),
        (lambda: FibreProperties(tau_ratio=0), "tau_ratio"),
    ],
)
def test_invalid_parameters_raise_model_error_naming_the_field(build, words) -> None:
    with pytest.raises(ModelError, match=words):
        build()


def test_nondimensional_groups_follow_the_lumped_masses() -> None:
    athlete = Athlete(body_mass_kg=75, one_rm_kg=180, fast_fraction=0.3)
    machine = Machine(chair_mass_kg=15)
    p = nondimensionalise(athlete, machine, Lift(load_kg=90, knee_angle_deg=0))
    assert p.mu_torso == pytest.approx((0.8 * 75 + 15) / 15)
    assert p.mu_load == pytest.approx(6.0)
    assert p.mu_star == pytest.approx(12.0)
    assert p.phi0_rad == pytest.approx(math.pi / 2)


def test_strength_reproduces_the_thesis_max_force_relation() -> None:
    """F_o (r/L)/g − (M_T + M_a/2) sin γ = M* (section 2.2.2)."""
    athlete = Athlete(body_mass_kg=70, one_rm_kg=150, fast_fraction=0.6)
    machine = Machine(chair_mass_kg=10)
    p = nondimensionalise(athlete, machine, Lift(80))
    m_a = athlete.limb_mass_kg
    f_o = GRAVITY_M_S2 * m_a * p.strength / athlete.moment_arm_ratio
    m_t = torso_mass_kg(athlete, machine)
    recovered = f_o * athlete.moment_arm_ratio / GRAVITY_M_S2 - (m_t + m_a / 2) * math.sin(
        machine.ramp_angle_rad
    )
    assert recovered == pytest.approx(150.0)
