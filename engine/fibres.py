"""Fibre "matrix" model: net unloaded shortening velocity v_max(R), G and τ̄ (thesis §3.1-3.2).

Every function accepts scalars or numpy arrays for the fast-twitch fraction R
and the body dimensions, and broadcasts.

References
----------
.. [1] Thesis, section 3.1, equations for G and τ̄₂, and table 2.
.. [2] Thesis, section 3.2, horizontal (figure 7) and vertical (figure 8)
   striation, figure 9.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from engine import domain
from engine.errors import ModelError
from engine.params import GRAVITY_M_S2, STRIATIONS, FibreProperties

#: Weight of the horizontal curve in the "random" arrangement (see :func:`v_max_m_s`).
RANDOM_HORIZONTAL_WEIGHT = 0.5

_DEFAULT_FIBRES = FibreProperties()


def _fraction(fast_fraction: ArrayLike) -> NDArray[np.float64]:
    R = np.asarray(fast_fraction, dtype=float)
    if not np.all((R >= 0.0) & (R <= 1.0)):
        raise ModelError("fast_fraction R must lie in [0, 1]")
    return R


def v_max_horizontal_m_s(
    fast_fraction: ArrayLike,
    muscle_length_m: ArrayLike = domain.LIMB_LENGTH_M,
    fibres: FibreProperties = _DEFAULT_FIBRES,
) -> NDArray[np.float64]:
    """Net unloaded shortening velocity, horizontal striation [m/s].

    v_max = L_m ((1 − R) v_s + R v_f)  (section 3.2, figure 7): bands of one
    fibre type across the contraction direction shorten in series, so their
    velocities add in proportion to their share of the length.

    Parameters
    ----------
    fast_fraction : array_like
        R [-], in [0, 1].
    muscle_length_m : array_like
        L_m [m]; MODEL.md takes the limb length L.
    fibres : FibreProperties
        v_s, v_f [fibre lengths/s] (table 2).
    """
    R = _fraction(fast_fraction)
    return np.asarray(muscle_length_m, dtype=float) * (
        (1.0 - R) * fibres.v_slow_per_s + R * fibres.v_fast_per_s
    )


def v_max_vertical_m_s(
    fast_fraction: ArrayLike,
    muscle_length_m: ArrayLike = domain.LIMB_LENGTH_M,
    fibres: FibreProperties = _DEFAULT_FIBRES,
) -> NDArray[np.float64]:
    """Net unloaded shortening velocity, vertical striation [m/s].

    Strands of one fibre type run along the contraction and are tied by weak
    springs; the velocity that minimises the strain at the end plate is a
    stiffness/area-weighted mean (section 3.2, figure 8). With
    w = (A_s/A_f)(k_f/k_s) R/(1 − R):

        v_max = L_m (w v_f + v_s)/(w + 1),

    written here as L_m (W_f v_f + W_s v_s) with W_f = (A_s/A_f)(k_f/k_s) R and
    W_s = 1 − R normalised, which is finite at R = 1. Equal to the horizontal
    case at R = 0 and R = 1; with table 2's values the two curves differ by
    well under 1 % in between (the thesis' figure 9 shows ~5 %; MODEL.md:
    report what the formulas give).
    """
    R = _fraction(fast_fraction)
    weight_fast = fibres.area_ratio_slow_fast * fibres.stiffness_ratio_fast_slow * R
    weight_slow = 1.0 - R
    mean = (weight_fast * fibres.v_fast_per_s + weight_slow * fibres.v_slow_per_s) / (
        weight_fast + weight_slow
    )
    return np.asarray(muscle_length_m, dtype=float) * mean


def v_max_m_s(
    fast_fraction: ArrayLike,
    muscle_length_m: ArrayLike = domain.LIMB_LENGTH_M,
    fibres: FibreProperties = _DEFAULT_FIBRES,
    striation: str = "horizontal",
) -> NDArray[np.float64]:
    """Net unloaded shortening velocity v_max(R) [m/s] for a fibre arrangement.

    ``"random"`` is the thesis' randomly dispersed arrangement, which "lies
    between" the two striated curves (figure 9 caption). We take the equal
    blend ``RANDOM_HORIZONTAL_WEIGHT · horizontal + (1 − weight) · vertical``
    with weight ½: it meets both curves at R = 0 and 1 and, since they differ
    by < 1 % with table 2's values, stays within 0.5 % of either.
    """
    if striation == "horizontal":
        return v_max_horizontal_m_s(fast_fraction, muscle_length_m, fibres)
    if striation == "vertical":
        return v_max_vertical_m_s(fast_fraction, muscle_length_m, fibres)
    if striation == "random":
        w = RANDOM_HORIZONTAL_WEIGHT
        return w * v_max_horizontal_m_s(fast_fraction, muscle_length_m, fibres) + (
            1.0 - w
        ) * v_max_vertical_m_s(fast_fraction, muscle_length_m, fibres)
    raise ModelError(f"striation must be one of {', '.join(STRIATIONS)}, got {striation!r}")


def geometric_factor(
    v_max: ArrayLike, limb_length_m: ArrayLike, moment_arm_ratio: ArrayLike
) -> NDArray[np.float64]:
    """G = (r/v_max)√(g/L) [-] (section 3.1): maps φ̇ to the relative shortening velocity."""
    L = np.asarray(limb_length_m, dtype=np.float64)
    r = np.asarray(moment_arm_ratio, dtype=np.float64) * L
    return r / np.asarray(v_max, dtype=np.float64) * np.sqrt(GRAVITY_M_S2 / L)


def detachment_time_s(
    v_max: ArrayLike, muscle_length_m: ArrayLike, fibres: FibreProperties = _DEFAULT_FIBRES
) -> NDArray[np.float64]:
    """τ₂ = N_sc l / v_max [s] with N_sc = L_m/l_sc sarcomeres in series (section 3.1)."""
    n_sarcomeres = np.asarray(muscle_length_m, dtype=np.float64) / fibres.sarcomere_length_m
    return n_sarcomeres * fibres.power_stroke_m / np.asarray(v_max, dtype=np.float64)


def kinetic_parameters(
    fast_fraction: ArrayLike,
    *,
    limb_length_m: ArrayLike = domain.LIMB_LENGTH_M,
    moment_arm_ratio: ArrayLike = domain.MOMENT_ARM_RATIO,
    fibres: FibreProperties = _DEFAULT_FIBRES,
    striation: str = "horizontal",
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """G, τ̄₁, τ̄₂ [-] from the fibre composition (section 3.1; MODEL.md, L_m = L).

    Returns
    -------
    G : ndarray
        (r/v_max)√(g/L).
    tau1 : ndarray
        τ̄₁ = (τ₁/τ₂) τ̄₂ (Wilkie: τ₁ ≈ 4 τ₂).
    tau2 : ndarray
        τ̄₂ = (L_m/l_sc) l / v_max · √(g/L).
    """
    L = np.asarray(limb_length_m, dtype=float)
    vmax = v_max_m_s(fast_fraction, L, fibres, striation)
    G = geometric_factor(vmax, L, moment_arm_ratio)
    tau2 = detachment_time_s(vmax, L, fibres) * np.sqrt(GRAVITY_M_S2 / L)
    return G, fibres.tau_ratio * tau2, tau2
