"""The load–velocity profile: linear fit of mean velocity on load, 1RM at the MVT."""

from __future__ import annotations

import numpy as np
import pytest

from engine.errors import FitError
from engine.profile import LEG_PRESS_MVT_M_S, load_velocity_profile


def test_exact_line_recovers_slope_intercept_and_1rm() -> None:
    loads = np.array([100.0, 100.0, 140.0, 180.0])
    velocities = 1.2 - 0.005 * loads
    profile = load_velocity_profile(loads, velocities)
    assert profile.slope_m_s_per_kg == pytest.approx(-0.005)
    assert profile.intercept_m_s == pytest.approx(1.2)
    assert profile.r_squared == pytest.approx(1.0)
    # 1.2 - 0.005 * L = 0.21  ->  L = 198 kg; zero velocity at 240 kg
    assert profile.one_rm_kg == pytest.approx(198.0)
    assert profile.load_at_zero_velocity_kg == pytest.approx(240.0)
    assert (profile.n_points, profile.n_loads) == (4, 3)
    assert profile.velocity_at(198.0) == pytest.approx(LEG_PRESS_MVT_M_S)


def test_threshold_is_overridable_and_a_higher_threshold_gives_a_lower_1rm() -> None:
    loads, velocities = [80.0, 120.0, 160.0], [0.9, 0.7, 0.5]
    default = load_velocity_profile(loads, velocities)
    squat_like = load_velocity_profile(loads, velocities, minimal_velocity_threshold_m_s=0.3)
    assert squat_like.minimal_velocity_threshold_m_s == 0.3
    assert squat_like.one_rm_kg == pytest.approx(200.0)
    assert default.one_rm_kg == pytest.approx(218.0)


def test_least_squares_on_noisy_points_matches_numpy_polyfit() -> None:
    rng = np.random.default_rng(3)
    loads = np.repeat([90.0, 130.0, 160.0], 3)
    velocities = 1.1 - 0.004 * loads + rng.normal(0, 0.02, loads.size)
    profile = load_velocity_profile(loads, velocities)
    slope, intercept = np.polyfit(loads, velocities, 1)
    assert profile.slope_m_s_per_kg == pytest.approx(slope)
    assert profile.intercept_m_s == pytest.approx(intercept)
    assert 0.9 < profile.r_squared < 1.0


def test_to_dict_is_json_friendly_with_two_points() -> None:
    profile = load_velocity_profile([100.0, 150.0], [0.8, 0.5])
    as_dict = profile.to_dict()
    assert as_dict["r_squared"] is None  # undefined with two points
    assert as_dict["one_rm_kg"] == pytest.approx(198.3333, rel=1e-4)


@pytest.mark.parametrize(
    ("loads", "velocities", "words"),
    [
        ([100.0, 100.0], [0.8, 0.7], "two or more different loads"),
        ([100.0, 150.0], [0.5, 0.8], "does not fall"),
        ([100.0, 150.0], [0.8, np.nan], "non-finite"),
        ([100.0, -150.0], [0.8, 0.5], "positive"),
        ([100.0, 150.0, 200.0], [0.8, 0.5], "one velocity per load"),
    ],
)
def test_unusable_sets_raise_a_fit_error_naming_the_problem(loads, velocities, words) -> None:
    with pytest.raises(FitError, match=words):
        load_velocity_profile(loads, velocities)
