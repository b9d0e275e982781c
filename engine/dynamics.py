"""Equations of motion: the knee equation and Descherevskii's kinetics (thesis §2.2).

Non-dimensional throughout (time T = √(L/g), velocity V = √(gL), masses in
units of M_a; dots are d/dt̄). The state is ``y = (φ, φ̇, n̄, m̄)``.

Knee equation (section 2.2.1, MODEL.md), with μ = μ_T + μ_w::

    (1 + 4μ sin²φ) φ̈ + 4μ sinφ cosφ φ̇² = B sinφ − cosγ cosφ − 2 F̄ S
    B = (1 + 2μ_T) sinγ + 2μ_w + 2μ_f,    S = μ* + (μ_T + ½) sinγ

Friction (not in the thesis or MODEL.md; issue 12): μ_f = F_fr/(M_a g) is a
machine's measured friction F_fr, a constant (Coulomb) force opposing the
stack's and sled's motion along their path. The hip moves by z_M = 2L cos φ, so
its generalised force on φ is F_fr · ∂z_M/∂φ · (−sign ż_M) = 2 F_fr L sin φ while
the stack rises (ż_M > 0), which non-dimensionalised is the 2μ_f sinφ in B: the
friction resists like 2μ_f of extra stack weight without its inertia (no μ_f in
the mass term). The model's lift only ever extends (it ends where the stack
stops), so the sign never changes; at the start, static friction of the same
size must be overcome, which the same B does in the start condition. μ_f = 0
(the default) is the thesis' equation.

Descherevskii kinetics, unsteady form (section 2.2.2)::

    dn̄/dt̄ = (1 − m̄ − n̄)/τ̄₁ − ṽ n̄/τ̄₂
    dm̄/dt̄ = ṽ n̄/τ̄₂ − m̄/τ̄₂,        F̄ = n̄ − m̄,   ṽ = −k G φ̇

with coupling factor k = 1 (``"thesis"``, the default, which reproduces the
thesis' figures) or k = 2 (``"work-consistent"``: the torque term does work
−2 F r dφ, so the muscle must shorten at −2 r φ' for its power F·v to equal
the knee power; see :func:`muscle_power` and :func:`mechanical_energy`).

Steady force-velocity relation
------------------------------
At a constant relative shortening velocity ṽ the kinetics are linear with
constant coefficients and relax to their fixed point. From dm̄/dt̄ = 0,
m̄ = ṽ n̄; from dn̄/dt̄ = 0 with ρ = τ̄₁/τ̄₂, 1 − n̄(1 + ṽ) − ρ ṽ n̄ = 0, so ::

    n̄ = 1/(1 + (1 + ρ) ṽ),   F̄ = n̄ − m̄ = (1 − ṽ)/(1 + (1 + ρ) ṽ).

With a = 1/(1 + ρ) this is Hill's hyperbola (F̄ + a)(ṽ + a) = a(1 + a):
F̄ = 1 isometric (ṽ = 0), F̄ = 0 at the unloaded velocity ṽ = 1 (v = v_max),
and Hill's constant a/F_o = b/v_max = 1/(1 + ρ) = 0.2 for Wilkie's ρ = 4
(Hill's classic value is about 0.25). :func:`steady_force` implements it.
The relaxation rates are the eigenvalues of the 2×2 kinetic matrix, of order
1/τ̄₂ ≈ 100-200: the system is stiff for explicit schemes, which is why
:func:`kinetics_step` advances the kinetics exactly for a frozen ṽ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from engine.errors import ModelError
from engine.params import GRAVITY_M_S2, Athlete, Lift, Machine, ModelParameters, torso_mass_kg

#: Coupling factor k in ṽ = −k G φ̇, by name.
COUPLINGS: dict[str, float] = {"thesis": 1.0, "work-consistent": 2.0}


def coupling_factor(coupling: str) -> float:
    """The factor k of ṽ = −k G φ̇ for a coupling name (``"thesis"`` or ``"work-consistent"``)."""
    try:
        return COUPLINGS[coupling]
    except KeyError:
        raise ModelError(
            f"coupling must be one of {', '.join(COUPLINGS)}, got {coupling!r}"
        ) from None


def relative_shortening_velocity(phidot: ArrayLike, G: ArrayLike, coupling: str = "thesis") -> Any:
    """ṽ = v/v_max = −k G φ̇ [-] (section 2.2.2; k from :func:`coupling_factor`)."""
    return -coupling_factor(coupling) * np.asarray(G) * np.asarray(phidot)


def knee_acceleration(
    phi: ArrayLike,
    phidot: ArrayLike,
    force: ArrayLike,
    mu_torso: ArrayLike,
    mu_load: ArrayLike,
    gamma_rad: ArrayLike,
    strength: ArrayLike,
    mu_friction: ArrayLike = 0.0,
) -> Any:
    """φ̈ from the knee equation (section 2.2.1, with the friction term above) [-];
    broadcasts over arrays.

    Parameters
    ----------
    phi, phidot : array_like
        φ [rad] and φ̇ [-].
    force : array_like
        F̄ = F/F_o [-].
    mu_torso, mu_load : array_like
        μ_T and μ_w [-].
    gamma_rad : array_like
        Ramp angle γ [rad].
    strength : array_like
        S = μ* + (μ_T + ½) sin γ [-] (:attr:`ModelParameters.strength`).
    mu_friction : array_like, optional
        μ_f = F_fr/(M_a g) [-], the machine's friction; 0 (none).
    """
    s, c = np.sin(phi), np.cos(phi)
    mu = np.add(mu_torso, mu_load)
    resist = 2.0 * np.asarray(mu_load) + 2.0 * np.asarray(mu_friction)
    drive = (
        ((1.0 + 2.0 * np.asarray(mu_torso)) * np.sin(gamma_rad) + resist) * s
        - np.cos(gamma_rad) * c
        - 2.0 * np.asarray(force) * np.asarray(strength)
    )
    return (drive - 4.0 * mu * s * c * np.square(phidot)) / (1.0 + 4.0 * mu * s * s)


def kinetics_rates(
    n: ArrayLike, m: ArrayLike, vt: ArrayLike, tau1: ArrayLike, tau2: ArrayLike
) -> tuple[Any, Any]:
    """(dn̄/dt̄, dm̄/dt̄) of Descherevskii's unsteady kinetics (section 2.2.2)."""
    n, m, vt = np.asarray(n), np.asarray(m), np.asarray(vt)
    attach = vt * n / tau2
    return (1.0 - m - n) / tau1 - attach, attach - m / tau2


def steady_force(vt: ArrayLike, tau_ratio: ArrayLike = 4.0) -> Any:
    """Steady Hill-type force F̄(ṽ) = (1 − ṽ)/(1 + (1 + ρ)ṽ) [-], ρ = τ₁/τ₂ (derived above)."""
    vt = np.asarray(vt, dtype=float)
    return (1.0 - vt) / (1.0 + (1.0 + np.asarray(tau_ratio)) * vt)


def steady_state(vt: ArrayLike, tau_ratio: ArrayLike = 4.0) -> tuple[Any, Any]:
    """Fixed point (n̄*, m̄*) of the kinetics at constant ṽ: n̄* = 1/(1 + (1+ρ)ṽ), m̄* = ṽ n̄*."""
    vt = np.asarray(vt, dtype=float)
    n = 1.0 / (1.0 + (1.0 + np.asarray(tau_ratio)) * vt)
    return n, vt * n


def kinetics_step(
    n: NDArray[np.float64],
    m: NDArray[np.float64],
    vt: NDArray[np.float64] | float,
    tau1: NDArray[np.float64] | float,
    tau2: NDArray[np.float64] | float,
    h: NDArray[np.float64] | float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Advance the kinetics exactly over a step h at frozen ṽ (batched).

    With x = (n̄, m̄) the kinetics read ẋ = A x + b with
    A = [[−1/τ̄₁ − ṽ/τ̄₂, −1/τ̄₁], [ṽ/τ̄₂, −1/τ̄₂]], b = (1/τ̄₁, 0), so
    x(h) = x* + exp(hA)(x − x*) with the fixed point x* of :func:`steady_state`.
    exp(hA) follows from Cayley-Hamilton: with s = tr A/2 and δ² = s² − det A,
    exp(hA) = e^{hs} [C I + S (A − s I)], C = cosh(hδ), S = sinh(hδ)/δ (their
    trigonometric forms when δ² < 0, i.e. complex eigenvalues).
    """
    a = 1.0 / tau1
    b = 1.0 / tau2
    c = vt * b
    a11 = -a - c
    a22 = -b
    s = 0.5 * (a11 + a22)
    det = a11 * a22 + a * c
    q = s * s - det
    r = np.sqrt(np.abs(q))
    hr = h * r
    real = q >= 0.0
    C = np.where(real, np.cosh(hr), np.cos(hr))
    with np.errstate(invalid="ignore", divide="ignore"):
        S = np.where(real, np.sinh(hr), np.sin(hr)) / r
    S = np.where(hr > 1e-12, S, h)
    e = np.exp(h * s)
    n_star = a / (a * (1.0 + vt) + c)
    m_star = vt * n_star
    dn = n - n_star
    dm = m - m_star
    # exp(hA) (dn, dm) with A - sI = [[a11 - s, -a], [c, a22 - s]]
    n_new = n_star + e * (C * dn + S * ((a11 - s) * dn - a * dm))
    m_new = m_star + e * (C * dm + S * (c * dn + (a22 - s) * dm))
    return n_new, m_new


def rhs(
    t: float, y: NDArray[np.float64], p: ModelParameters, coupling: str = "thesis"
) -> NDArray[np.float64]:
    """Right-hand side dy/dt̄ of the non-dimensional system, y = (φ, φ̇, n̄, m̄).

    Works on a state of shape (4,) or (4, N) (then the fields of ``p`` may be
    arrays of length N). Suitable for :func:`scipy.integrate.solve_ivp`.
    """
    phi, phidot, n, m = y
    vt = -coupling_factor(coupling) * p.G * phidot
    dn, dm = kinetics_rates(n, m, vt, p.tau1, p.tau2)
    acc = knee_acceleration(
        phi, phidot, n - m, p.mu_torso, p.mu_load, p.gamma_rad, p.strength, p.mu_friction
    )
    return np.array([phidot, acc, dn, dm])


def jacobian(
    t: float, y: NDArray[np.float64], p: ModelParameters, coupling: str = "thesis"
) -> NDArray[np.float64]:
    """Analytic Jacobian ∂(dy/dt̄)/∂y of :func:`rhs` for one state y (4,) (for Radau/BDF)."""
    phi, phidot, n, m = y
    k = coupling_factor(coupling)
    mu = p.mu_torso + p.mu_load
    sg, cg = math.sin(p.gamma_rad), math.cos(p.gamma_rad)
    B = (1.0 + 2.0 * p.mu_torso) * sg + 2.0 * p.mu_load + 2.0 * p.mu_friction
    S = p.strength
    s, c = math.sin(phi), math.cos(phi)
    mass = 1.0 + 4.0 * mu * s * s
    num = B * s - cg * c - 2.0 * (n - m) * S - 4.0 * mu * s * c * phidot**2
    dnum_dphi = B * c + cg * s - 4.0 * mu * (c * c - s * s) * phidot**2
    dmass_dphi = 8.0 * mu * s * c
    vt = -k * p.G * phidot
    J = np.zeros((4, 4))
    J[0, 1] = 1.0
    J[1, 0] = (dnum_dphi * mass - num * dmass_dphi) / mass**2
    J[1, 1] = -8.0 * mu * s * c * phidot / mass
    J[1, 2] = -2.0 * S / mass
    J[1, 3] = 2.0 * S / mass
    J[2, 1] = k * p.G * n / p.tau2
    J[2, 2] = -1.0 / p.tau1 - vt / p.tau2
    J[2, 3] = -1.0 / p.tau1
    J[3, 1] = -k * p.G * n / p.tau2
    J[3, 2] = vt / p.tau2
    J[3, 3] = -1.0 / p.tau2
    return J


def mechanical_energy(phi: ArrayLike, phidot: ArrayLike, p: ModelParameters) -> Any:
    """Kinetic plus potential energy of limbs, torso/chair and stack, in units of M_a g L.

    Knee (mass 1) at (sin φ, cos φ), hip and stack at z_M = 2 cos φ moving with
    ż_M = −2 sin φ φ̇; gravity along x cos γ + z sin γ for limbs and torso, and
    straight down the cables for the stack (no sin γ). The Lagrange equation
    of this energy with the generalised force −2 F r reproduces the knee
    equation exactly (MODEL.md).
    """
    phi, phidot = np.asarray(phi), np.asarray(phidot)
    s, c = np.sin(phi), np.cos(phi)
    mu = p.mu_torso + p.mu_load
    kinetic = 0.5 * phidot**2 * (1.0 + 4.0 * mu * s * s)
    sg, cg = math.sin(p.gamma_rad), math.cos(p.gamma_rad)
    potential = s * cg + c * sg + 2.0 * c * (p.mu_torso * sg + p.mu_load)
    return kinetic + potential


def muscle_power(force: ArrayLike, vt: ArrayLike, p: ModelParameters) -> Any:
    """Power the muscle delivers, F·v = F̄ F_o ṽ v_max, in units of M_a g √(gL).

    Since F_o = g M_a (L/r) S and v_max = r √(g/L)/G, this is F̄ S ṽ / G. With the
    work-consistent coupling it equals the rate of change of
    :func:`mechanical_energy`; with the thesis' coupling it is half of it.
    """
    return np.asarray(force) * p.strength * np.asarray(vt) / p.G


def rhs_dimensional(
    t_s: float,
    y: NDArray[np.float64],
    athlete: Athlete,
    machine: Machine,
    lift: Lift,
    coupling: str = "thesis",
) -> NDArray[np.float64]:
    """Right-hand side in SI units, y = (φ [rad], dφ/dt [rad/s], n̄, m̄), t in s.

    An independent, dimensional statement of the same model (used to check the
    non-dimensionalisation)::

        (M_a + 4(M_T + M_w) sin²φ) L φ'' + 4(M_T + M_w) L sinφ cosφ φ'²
            = ((M_a + 2M_T) sinγ + 2M_w) g sinφ + 2 F_fr sinφ − M_a g cosγ cosφ − 2 F r/L
        F = F_o (n̄ − m̄),  F_o = (g/(r/L)) (M* + (M_T + M_a/2) sinγ)
        dn̄/dt = (1 − m̄ − n̄)/τ₁ − (v/v_max) n̄/τ₂,  dm̄/dt = (v/v_max) n̄/τ₂ − m̄/τ₂
        v = −k r φ',  τ₂ = (L/l_sc) l / v_max,  τ₁ = (τ₁/τ₂) τ₂
    """
    from engine.fibres import detachment_time_s, v_max_m_s

    phi, dphi, n, m = y
    g = GRAVITY_M_S2
    L = athlete.limb_length_m
    r = athlete.moment_arm_m
    m_a = athlete.limb_mass_kg
    m_t = torso_mass_kg(athlete, machine)
    m_w = lift.load_kg
    gam = machine.ramp_angle_rad
    vmax = float(v_max_m_s(athlete.fast_fraction, L, athlete.fibres, athlete.striation))
    tau2 = float(detachment_time_s(vmax, L, athlete.fibres))
    tau1 = athlete.fibres.tau_ratio * tau2
    f_o = g / athlete.moment_arm_ratio * (athlete.one_rm_kg + (m_t + m_a / 2) * math.sin(gam))
    force = f_o * (n - m)
    s, c = math.sin(phi), math.cos(phi)
    rhs_knee = (
        ((m_a + 2 * m_t) * math.sin(gam) + 2 * m_w) * g * s
        + 2 * machine.friction_n * s
        - m_a * g * math.cos(gam) * c
        - 2 * force * r / L
        - 4 * (m_t + m_w) * L * s * c * dphi**2
    )
    ddphi = rhs_knee / ((m_a + 4 * (m_t + m_w) * s * s) * L)
    vt = -coupling_factor(coupling) * r * dphi / vmax
    dn = (1 - m - n) / tau1 - vt * n / tau2
    dm = vt * n / tau2 - m / tau2
    return np.array([dphi, ddphi, dn, dm])


# ----------------------------------------------------------------------------- batched stepping
#
# The batched integrator (engine.simulate.simulate_batch) runs a few hundred small
# element-wise numpy kernels per step on at most a few thousand lifts, so the cost of a
# step is mostly the number of kernel calls (about half a microsecond each), not their
# arithmetic. The step below therefore takes sin φ, cos φ and the kinetic matrix
# exponential in closed form (one call each) and works on constants prepared once per
# batch; a power series of the same functions cost 5-10 calls per term.


@dataclass
class BatchConstants:
    """Per-lift constants of the batched step (non-dimensional), one array each.

    Attributes
    ----------
    B : (1 + 2μ_T) sinγ + 2μ_w + 2μ_f;  cg : cos γ;  S2 : 2S;  mu4 : 4(μ_T + μ_w)
    k_g : k G (coupling factor times G);  a : 1/τ̄₁;  b : 1/τ̄₂;  rho1 : 1 + τ̄₁/τ̄₂
    h : step in t̄ (0 freezes a lift; :meth:`freeze`)

    The kinetic step's derived constants (−k G, ½(b − a), −½(a + b), h/2) are
    prepared on construction.
    """

    B: NDArray[np.float64]
    cg: NDArray[np.float64]
    S2: NDArray[np.float64]
    mu4: NDArray[np.float64]
    k_g: NDArray[np.float64]
    a: NDArray[np.float64]
    b: NDArray[np.float64]
    rho1: NDArray[np.float64]
    h: NDArray[np.float64]

    def __post_init__(self) -> None:
        self.neg_k_g = -self.k_g
        self.half_b_minus_a = 0.5 * (self.b - self.a)
        self.neg_half_a_plus_b = -0.5 * (self.a + self.b)
        self.half_h = 0.5 * self.h

    def take(self, idx: NDArray[np.intp]) -> BatchConstants:
        """The constants of a subset of lifts."""
        return BatchConstants(**{k: getattr(self, k)[idx] for k in self.__dataclass_fields__})

    def freeze(self, idx: NDArray[np.intp]) -> None:
        """Stop lifts ``idx`` (step 0: their state no longer changes)."""
        self.h[idx] = 0.0
        self.half_h[idx] = 0.0


def knee_acceleration_sc(
    s: NDArray[np.float64],
    c: NDArray[np.float64],
    w: NDArray[np.float64] | float,
    force: NDArray[np.float64] | float,
    k: BatchConstants,
) -> NDArray[np.float64]:
    """φ̈ of the knee equation from sin φ, cos φ (batched; see :func:`knee_acceleration`)."""
    return (k.B * s - k.cg * c - k.S2 * force - k.mu4 * (s * c) * (w * w)) / (1.0 + k.mu4 * (s * s))


def _knee_acceleration_2f(
    s: NDArray[np.float64],
    c: NDArray[np.float64],
    w: NDArray[np.float64],
    two_f_s: NDArray[np.float64],
    k: BatchConstants,
) -> NDArray[np.float64]:
    """:func:`knee_acceleration_sc` with 2F̄S given (shared by the step's two stages)."""
    num = k.B * s
    num -= k.cg * c
    num -= two_f_s
    num -= k.mu4 * (s * c) * (w * w)
    den = k.mu4 * (s * s)
    den += 1.0
    num /= den
    return num


def kinetics_step_batch(
    n: NDArray[np.float64], m: NDArray[np.float64], vt: NDArray[np.float64], k: BatchConstants
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`kinetics_step` over each lift's step ``k.h`` at frozen ṽ, on prepared constants.

    With d = (a₁₁ − a₂₂)/2 = ½(1/τ̄₂ − 1/τ̄₁ − ṽ/τ̄₂) and q = d² − ṽ/(τ̄₁τ̄₂) (the
    discriminant δ² of :func:`kinetics_step`), exp(hA) = e^{hs}[C I + S (A − s I)] with
    C = cosh(h√q), S = sinh(h√q)/√q, or cos(h√−q), sin(h√−q)/√−q when q < 0
    (complex eigenvalues); the hyperbolic and the circular forms are evaluated only
    where some lift needs them.
    """
    a, h = k.a, k.h
    cc = vt * k.b
    half_cc = 0.5 * cc
    d = k.half_b_minus_a - half_cc
    q = d * d
    q -= a * cc
    r = np.sqrt(np.abs(q))
    hr = h * r
    real = q >= 0.0
    if real.all():
        C, X = np.cosh(hr), np.sinh(hr)
    elif not real.any():
        C, X = np.cos(hr), np.sin(hr)
    else:
        C = np.where(real, np.cosh(hr), np.cos(hr))
        X = np.where(real, np.sinh(hr), np.sin(hr))
    S = np.divide(X, r, out=h.copy(), where=r != 0.0)  # sinh(hr)/r → h as r → 0
    e = np.exp(h * (k.neg_half_a_plus_b - half_cc))
    C *= e
    S *= e
    n_star = 1.0 / (1.0 + k.rho1 * vt)
    m_star = vt * n_star
    dn = n - n_star
    dm = m - m_star
    n_new = n_star + C * dn + S * (d * dn - a * dm)
    m_new = m_star + C * dm + S * (cc * dn - d * dm)
    return n_new, m_new


def split_step(
    phi: NDArray[np.float64],
    s: NDArray[np.float64],
    c: NDArray[np.float64],
    w: NDArray[np.float64],
    n: NDArray[np.float64],
    m: NDArray[np.float64],
    k: BatchConstants,
) -> tuple[
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
]:
    """One batched step of the split scheme (state φ, sin φ, cos φ, φ̇, n̄, m̄).

    A Strang splitting: kinetics over h/2 exactly at frozen φ̇ · mechanics
    (φ, φ̇) over h at frozen F̄ by the explicit midpoint rule · kinetics over
    h/2 again; second order, with no stiffness limit since the stiff part is
    solved exactly. The closing half-step of one step and the opening
    half-step of the next use the same φ̇, so they are taken together as one
    exact step of h: here (n̄, m̄) enter and leave half a step ahead of
    (φ, φ̇). Starting from the isometric state n̄ = 1, m̄ = 0 at φ̇ = 0, which
    is the kinetics' fixed point, the opening half-step is the identity.

    Why the midpoint rule and not RK4 for the mechanics: the scheme is second
    order either way, and measured against Radau (rtol 1e-9) the midpoint
    rule's error partly cancels the splitting error (frozen F̄ over the step):
    at dt = 2 ms the peak-velocity error is 3x and the end-time error 10x
    smaller than with RK4, at half the cost (``benchmarks/simulate_speed.py``).
    """
    h = k.h
    two_f_s = k.S2 * (n - m)
    a1 = _knee_acceleration_2f(s, c, w, two_f_s, k)
    w2 = k.half_h * a1
    w2 += w
    phi_mid = k.half_h * w
    phi_mid += phi  # φ + h/2 φ̇
    a2 = _knee_acceleration_2f(np.sin(phi_mid), np.cos(phi_mid), w2, two_f_s, k)
    phi = phi + h * w2
    w = w + h * a2
    n, m = kinetics_step_batch(n, m, k.neg_k_g * w, k)
    return phi, np.sin(phi), np.cos(phi), w, n, m
