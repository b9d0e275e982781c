"""The team map's model curves: the engine's reference curves, mapped to charts.

The thesis' figures 14-15 (:func:`engine.curves.peak_curves`) for the reference
athlete: the team's median (body mass, M*), so the curves sit where the team's
points are. The pages do not run the model themselves; they ask the engine and
cache the result per rounded reference.
"""

from __future__ import annotations

import functools
import math
import statistics
from collections.abc import Sequence

from app.charts import ModelCurve
from app.core import cpu
from engine import domain
from engine.curves import FAST_FRACTIONS, peak_curves
from engine.params import Machine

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
    fast_fractions: tuple[float, ...] = FAST_FRACTIONS,
) -> tuple[ModelCurve, ...]:
    """One :class:`ModelCurve` per R of ``fast_fractions`` (:data:`engine.curves.FAST_FRACTIONS`
    by default)."""
    machine = Machine(ramp_angle_rad=math.radians(ramp_angle_deg), chair_mass_kg=chair_mass_kg)
    found = peak_curves(
        body_mass_kg,
        one_rm_kg,
        knee_angle_deg=knee_angle_deg,
        machine=machine,
        fast_fractions=fast_fractions,
    )
    return tuple(
        ModelCurve(
            fast_fraction=c.fast_fraction,
            time_to_peak_s=c.time_to_peak_s,
            peak_velocity_m_s=c.peak_velocity_m_s,
            loads_kg=c.loads_kg,
        )
        for c in found
    )


@functools.lru_cache(maxsize=256)
def athlete_curves(
    body_mass_kg: float,
    one_rm_kg: float,
    knee_angle_deg: float,
    ramp_angle_deg: float,
    chair_mass_kg: float,
    fast_fraction: float,
) -> tuple[ModelCurve, ...]:
    """An athlete's own curves (their body mass, M*, machine and start angle) for R = 0, ½, 1
    and their fitted R, run in the CPU pool (:mod:`app.core.cpu`: the model never runs in the
    web process), kept per input."""
    fractions = tuple(sorted({*FAST_FRACTIONS, fast_fraction}))
    return cpu.run(
        "the model curves",
        curves,
        body_mass_kg,
        one_rm_kg,
        knee_angle_deg,
        ramp_angle_deg,
        chair_mass_kg,
        fractions,
    )
