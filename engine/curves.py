"""The forward model's (time to peak, peak velocity) curves of a reference athlete.

The thesis' figures 14-15: for each fraction of fast fibres R, one simulated lift
per load, from 10 % to 95 % of the athlete's model 1RM M*, gives a curve in the
(time to peak [s], peak velocity [m/s]) plane. A higher R lies higher and to the
left at every load; a heavier load gives a slower, later peak (figure 5). The
team map draws an athlete's measured points over these curves, so a coach sees
where the team lies between a slow and a fast athlete of the same size.

All lifts are simulated in one batch (:func:`engine.simulate.simulate_batch`);
loads at or above the 1RM at the start angle fail and are left out of a curve.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from engine import domain
from engine.params import Machine
from engine.simulate import simulate_batch

#: Fractions of fast fibres R [-] of the thesis' figures 14-15: slow, mixed, fast.
FAST_FRACTIONS: tuple[float, ...] = (0.0, 0.5, 1.0)
#: Loads as fractions of M* [-]: 18 evenly spaced from 10 % to 95 %.
LOAD_FRACTIONS: tuple[float, ...] = tuple(float(x) for x in np.linspace(0.10, 0.95, 18))


@dataclass(frozen=True)
class PeakCurve:
    """The forward model's curve for one R over loads (failed lifts left out).

    Attributes
    ----------
    fast_fraction : float
        Fraction of fast fibres R [-].
    time_to_peak_s : tuple of float
        Time from the start of the lift to its peak velocity [s], one per load.
    peak_velocity_m_s : tuple of float
        Peak stack velocity [m/s], one per load.
    loads_kg : tuple of float
        The loads lifted [kg], increasing.
    """

    fast_fraction: float
    time_to_peak_s: tuple[float, ...]
    peak_velocity_m_s: tuple[float, ...]
    loads_kg: tuple[float, ...]


def peak_curves(
    body_mass_kg: float,
    one_rm_kg: float,
    *,
    knee_angle_deg: float = domain.KNEE_ANGLE_DEG,
    machine: Machine | None = None,
    fast_fractions: Sequence[float] = FAST_FRACTIONS,
    load_fractions: Sequence[float] = LOAD_FRACTIONS,
) -> tuple[PeakCurve, ...]:
    """Simulate the (time to peak, peak velocity) curve of each R (thesis figures 14-15).

    Parameters
    ----------
    body_mass_kg : float
        Body mass BM of the reference athlete [kg].
    one_rm_kg : float
        Model 1RM M* of the reference athlete [kg]; the loads are fractions of it.
    knee_angle_deg : float, optional
        Inner knee angle at the start θ₀ [deg]; 70 (the thesis' protocol).
    machine : Machine, optional
        Ramp angle [rad], chair mass [kg] and friction [N]; the MIT Z Center machine
        (π/6, no chair, no friction) by default.
    fast_fractions : sequence of float, optional
        The R [-] to draw, each in [0, 1]; :data:`FAST_FRACTIONS` by default.
    load_fractions : sequence of float, optional
        Loads as fractions of M* [-], increasing; :data:`LOAD_FRACTIONS` by default.

    Returns
    -------
    tuple of PeakCurve
        One per R, in the order of ``fast_fractions``; a load whose lift fails (at or
        above the 1RM at the start angle) is missing from every curve it fails in.

    Raises
    ------
    ModelError
        Inputs outside the model's domain (e.g. R outside [0, 1], non-positive masses).
    """
    machine = machine or Machine()
    r = np.repeat(np.asarray(fast_fractions, dtype=float), len(load_fractions))
    loads = np.tile(np.asarray(load_fractions, dtype=float) * one_rm_kg, len(fast_fractions))
    batch = simulate_batch(
        fast_fraction=r,
        one_rm_kg=one_rm_kg,
        load_kg=loads,
        knee_angle_deg=knee_angle_deg,
        body_mass_kg=body_mass_kg,
        ramp_angle_rad=machine.ramp_angle_rad,
        chair_mass_kg=machine.chair_mass_kg,
        friction_n=machine.friction_n,
    )
    ok = ~batch.failed & np.isfinite(batch.peak_velocity_m_s)
    out = []
    for value in fast_fractions:
        keep = (r == value) & ok
        out.append(
            PeakCurve(
                fast_fraction=float(value),
                time_to_peak_s=_floats(batch.time_to_peak_s[keep]),
                peak_velocity_m_s=_floats(batch.peak_velocity_m_s[keep]),
                loads_kg=_floats(loads[keep]),
            )
        )
    return tuple(out)


def _floats(values: NDArray[np.float64]) -> tuple[float, ...]:
    return tuple(float(x) for x in values)
