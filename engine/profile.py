"""The load–velocity profile: the 1RM estimate coaches use today.

A linear regression of each set's mean concentric velocity against its load,
extrapolated to a *minimal velocity threshold* (MVT), the mean velocity of a
lift at the 1RM. It stands beside the model fit (:mod:`engine.fit`) so that a
coach can compare the two on the same lifts.

References
----------
.. [1] Conceição F, Fernandes J, Lewis M, González-Badillo JJ, Jiménez-Reyes P.
   Movement velocity as a measure of exercise intensity in three lower limb
   exercises. J Sports Sci 34(12):1099–1106, 2016. Leg press 1RM reached at a
   mean propulsive velocity of 0.21 ± 0.06 m/s (peak 0.63 ± 0.15 m/s).
.. [2] Jidovtseff B, Harris NK, Crielaard JM, Cronin JB. Using the load-velocity
   relationship for 1RM prediction. J Strength Cond Res 25(1):267–270, 2011.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

from engine.errors import FitError

#: Default minimal velocity threshold of the leg press [m/s]: the mean velocity
#: at 1RM reported by Conceição et al. 2016 [1]_.
LEG_PRESS_MVT_M_S = 0.21


@dataclass(frozen=True)
class LoadVelocityProfile:
    """A linear load–velocity profile and the 1RM it predicts.

    Attributes
    ----------
    slope_m_s_per_kg : float
        Change of mean concentric velocity per kg of load [m/s/kg] (negative).
    intercept_m_s : float
        Velocity extrapolated to zero load [m/s].
    r_squared : float
        Coefficient of determination of the regression [-]; nan with two points.
    n_points : int
        Number of (load, velocity) pairs used (each rep is one pair).
    n_loads : int
        Number of distinct loads.
    minimal_velocity_threshold_m_s : float
        The velocity taken as the 1RM's [m/s].
    one_rm_kg : float
        Load at which the line reaches the threshold: the estimated 1RM [kg].
    load_at_zero_velocity_kg : float
        Load at which the line reaches zero velocity (L0) [kg].
    """

    slope_m_s_per_kg: float
    intercept_m_s: float
    r_squared: float
    n_points: int
    n_loads: int
    minimal_velocity_threshold_m_s: float
    one_rm_kg: float
    load_at_zero_velocity_kg: float

    def velocity_at(self, load_kg: float | np.ndarray) -> float | np.ndarray:
        """Mean concentric velocity the profile predicts at ``load_kg`` [m/s]."""
        return self.intercept_m_s + self.slope_m_s_per_kg * np.asarray(load_kg)

    def to_dict(self) -> dict[str, float | int | None]:
        """JSON-friendly form (nan becomes None)."""
        return {
            name: (None if isinstance(value, float) and not np.isfinite(value) else value)
            for name, value in self.__dict__.items()
        }


def load_velocity_profile(
    loads_kg: Sequence[float] | np.ndarray,
    mean_velocities_m_s: Sequence[float] | np.ndarray,
    *,
    minimal_velocity_threshold_m_s: float = LEG_PRESS_MVT_M_S,
) -> LoadVelocityProfile:
    """Fit the linear load–velocity profile and extrapolate the 1RM.

    Parameters
    ----------
    loads_kg : array_like
        Load of each rep [kg]; several reps at one load are allowed.
    mean_velocities_m_s : array_like
        Mean concentric velocity of each rep [m/s].
    minimal_velocity_threshold_m_s : float, optional
        Mean velocity at the 1RM [m/s]; the leg-press default is
        :data:`LEG_PRESS_MVT_M_S` (0.21 m/s, Conceição et al. 2016).

    Returns
    -------
    LoadVelocityProfile

    Raises
    ------
    FitError
        Fewer than two distinct loads, non-finite or non-positive values, or a
        velocity that does not fall as the load grows.
    """
    loads = np.asarray(loads_kg, dtype=float).ravel()
    velocities = np.asarray(mean_velocities_m_s, dtype=float).ravel()
    if loads.shape != velocities.shape:
        raise FitError(
            f"the load-velocity profile needs one velocity per load, got {loads.size} loads "
            f"and {velocities.size} velocities"
        )
    if not (np.all(np.isfinite(loads)) and np.all(np.isfinite(velocities))):
        raise FitError("the load-velocity profile got a missing (non-finite) load or velocity")
    if np.any(loads <= 0) or np.any(velocities <= 0):
        raise FitError("the load-velocity profile needs positive loads and velocities")
    if not minimal_velocity_threshold_m_s > 0:
        raise FitError("the minimal velocity threshold must be positive (m/s)")
    n_loads = int(np.unique(loads).size)
    if n_loads < 2:
        raise FitError(
            "a load-velocity profile needs sets at two or more different loads; "
            "record another set at a clearly different load"
        )
    regression = stats.linregress(loads, velocities)
    slope = float(regression.slope)
    intercept = float(regression.intercept)
    if not slope < 0:
        raise FitError(
            "the mean velocity does not fall as the load grows in these sets, so no 1RM can be "
            "extrapolated; check the loads entered and that each rep was a maximal effort"
        )
    r_squared = float(regression.rvalue**2) if loads.size > 2 else float("nan")
    return LoadVelocityProfile(
        slope_m_s_per_kg=slope,
        intercept_m_s=intercept,
        r_squared=r_squared,
        n_points=int(loads.size),
        n_loads=n_loads,
        minimal_velocity_threshold_m_s=float(minimal_velocity_threshold_m_s),
        one_rm_kg=(minimal_velocity_threshold_m_s - intercept) / slope,
        load_at_zero_velocity_kg=-intercept / slope,
    )
