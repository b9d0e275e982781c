"""The forward model's (time to peak, peak velocity) curves for the team map.

The thesis' figures 14-15: for R = 0, 1/2 and 1, one lift per load from 10 %
to 95 % of the reference athlete's model 1RM M*, simulated in one batch. The
reference athlete is the team's median (body mass, M*), so the curves sit
where the team's points are; the result is cached per rounded reference.
"""

from __future__ import annotations

import functools
import math
import statistics
from collections.abc import Sequence

import numpy as np

from app.charts import ModelCurve
from engine import domain

FAST_FRACTIONS = (0.0, 0.5, 1.0)
LOAD_FRACTIONS = tuple(np.linspace(0.10, 0.95, 18))
DEFAULT_BODY_MASS_KG = 80.0
DEFAULT_ONE_RM_KG = 200.0


def reference(body_masses_kg: Sequence[float], one_rms_kg: Sequence[float]) -> tuple[float, float]:
    """The team's median body mass and M* [kg], rounded so the cache is reused."""
    bm = statistics.median(body_masses_kg) if body_masses_kg else DEFAULT_BODY_MASS_KG
    m = statistics.median(one_rms_kg) if one_rms_kg else DEFAULT_ONE_RM_KG
    return round(bm / 5) * 5.0, round(m / 10) * 10.0


@functools.lru_cache(maxsize=32)
def curves(
    body_mass_kg: float,
    one_rm_kg: float,
    knee_angle_deg: float = domain.KNEE_ANGLE_DEG,
    ramp_angle_deg: float = domain.RAMP_ANGLE_DEG,
    chair_mass_kg: float = 0.0,
) -> tuple[ModelCurve, ...]:
    """One :class:`ModelCurve` per R of :data:`FAST_FRACTIONS` (failed lifts dropped)."""
    from engine.simulate import simulate_batch

    r = np.repeat(FAST_FRACTIONS, len(LOAD_FRACTIONS))
    loads = np.tile(np.asarray(LOAD_FRACTIONS) * one_rm_kg, len(FAST_FRACTIONS))
    batch = simulate_batch(
        fast_fraction=r,
        one_rm_kg=one_rm_kg,
        load_kg=loads,
        knee_angle_deg=knee_angle_deg,
        body_mass_kg=body_mass_kg,
        ramp_angle_rad=math.radians(ramp_angle_deg),
        chair_mass_kg=chair_mass_kg,
    )
    out = []
    for value in FAST_FRACTIONS:
        keep = (r == value) & ~batch.failed & np.isfinite(batch.peak_velocity_m_s)
        out.append(
            ModelCurve(
                fast_fraction=value,
                time_to_peak_s=tuple(float(x) for x in batch.time_to_peak_s[keep]),
                peak_velocity_m_s=tuple(float(x) for x in batch.peak_velocity_m_s[keep]),
                loads_kg=tuple(float(x) for x in loads[keep]),
            )
        )
    return tuple(out)
