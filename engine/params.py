"""Parameters of the leg-press model: athlete, machine, fibre properties and lift.

All quantities are SI (kg, m, s, rad) unless a name says otherwise (``_deg``,
``_per_s``). Defaults are those of ``shared/design/MODEL.md``, which follows the
thesis (sections 2.2 and 3, tables 1 and 2).

The dimensional dataclasses (:class:`Athlete`, :class:`Machine`, :class:`Lift`,
:class:`FibreProperties`) map onto the thesis' non-dimensional groups in
:class:`ModelParameters` through :func:`nondimensionalise`; the thesis' own
non-dimensional runs (figures 5, 6, 10, 11, 14, 15) are given directly as
:class:`ModelParameters` constants at the bottom of this module.

References
----------
.. [1] Thesis, section 2.2.1, table 1 (kinematics) and figure 4 (geometry).
.. [2] Thesis, section 3.1, table 2 (fibre "matrix" model parameters).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

# The model's constants and defaults live in engine.domain, for the engine and the app alike;
# g and the limb mass fraction are also imported from here by the engine's modules.
from engine.domain import GRAVITY_M_S2 as GRAVITY_M_S2
from engine.domain import KNEE_ANGLE_DEG, LIMB_LENGTH_M, MOMENT_ARM_RATIO, RAMP_ANGLE_RAD
from engine.domain import LIMB_MASS_FRACTION as LIMB_MASS_FRACTION
from engine.errors import ModelError

#: Fibre arrangements understood by :func:`engine.fibres.v_max_m_s`.
STRIATIONS = ("horizontal", "vertical", "random")
Striation = Literal["horizontal", "vertical", "random"]


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise ModelError(message)


def _finite(name: str, value: float) -> None:
    _require(
        isinstance(value, int | float) and math.isfinite(value),
        f"{name} must be a finite number, got {value!r}",
    )


@dataclass(frozen=True)
class FibreProperties:
    """Properties of slow- and fast-twitch fibres and of their sarcomeres (table 2).

    Parameters
    ----------
    v_slow_per_s : float
        Unloaded shortening velocity of slow-twitch fibres, v_s [fibre lengths/s];
        1.66 (table 2, ref. [17] of the thesis).
    v_fast_per_s : float
        Unloaded shortening velocity of fast-twitch fibres, v_f [fibre lengths/s];
        3.42 (table 2).
    sarcomere_length_m : float
        Sarcomere length l_sc [m]; 2.5e-6 (table 2, ref. [13]).
    power_stroke_m : float
        Length of one myosin power stroke l [m]; 11e-9 (table 2, ref. [18]).
    area_ratio_slow_fast : float
        Fibre cross-section ratio A_s/A_f [-]; 7.85/8.01 (table 2).
    stiffness_ratio_fast_slow : float
        Fibre stiffness ratio k_f/k_s [-]; 1 (thesis assumption, section 3.2).
    tau_ratio : float
        Kinetic time-scale ratio τ₁/τ₂ [-]; 4 (Wilkie, thesis section 3.1).
    """

    v_slow_per_s: float = 1.66
    v_fast_per_s: float = 3.42
    sarcomere_length_m: float = 2.5e-6
    power_stroke_m: float = 11e-9
    area_ratio_slow_fast: float = 7.85 / 8.01
    stiffness_ratio_fast_slow: float = 1.0
    tau_ratio: float = 4.0

    def __post_init__(self) -> None:
        for name in (
            "v_slow_per_s",
            "v_fast_per_s",
            "sarcomere_length_m",
            "power_stroke_m",
            "area_ratio_slow_fast",
            "stiffness_ratio_fast_slow",
            "tau_ratio",
        ):
            value = getattr(self, name)
            _finite(name, value)
            _require(value > 0, f"{name} must be positive, got {value!r}")


@dataclass(frozen=True)
class Athlete:
    """The athlete: body, strength and fibre composition.

    Parameters
    ----------
    body_mass_kg : float
        Body mass BM [kg], entered by the coach.
    one_rm_kg : float
        Model 1RM M* [kg]: the heaviest stack the athlete could start to lift
        from the fully bent knee (φ = π/2), the thesis' strength parameter
        (section 2.2.2). From the protocol's start angle the athlete can start
        heavier loads, see :func:`engine.simulate.one_rm_at_start_angle_kg`.
    fast_fraction : float
        Fast-twitch fibre fraction R [-], in [0, 1] (section 3.2).
    limb_length_m : float
        Limb segment length L (thigh = shank) [m]; 0.48 (table 1). Also the
        muscle length L_m used for v_max (MODEL.md).
    moment_arm_ratio : float
        Knee moment arm over limb length r/L [-]; 0.075 (table 1, range 0.05-0.12).
    limb_mass_fraction : float
        Mass of both lower limbs, lumped at the knee, as a fraction of BM [-];
        0.20 (table 1). The rest of BM sits at the hip with the chair.
    striation : {"horizontal", "vertical", "random"}
        Fibre arrangement for v_max(R) (section 3.2); "horizontal" (default, the
        thesis' approximation for a random arrangement).
    fibres : FibreProperties
        Fibre and sarcomere properties (table 2).
    """

    body_mass_kg: float
    one_rm_kg: float
    fast_fraction: float
    limb_length_m: float = LIMB_LENGTH_M
    moment_arm_ratio: float = MOMENT_ARM_RATIO
    limb_mass_fraction: float = LIMB_MASS_FRACTION
    striation: Striation = "horizontal"
    fibres: FibreProperties = field(default_factory=FibreProperties)

    def __post_init__(self) -> None:
        for name in (
            "body_mass_kg",
            "one_rm_kg",
            "fast_fraction",
            "limb_length_m",
            "moment_arm_ratio",
            "limb_mass_fraction",
        ):
            _finite(name, getattr(self, name))
        _require(
            self.body_mass_kg > 0, f"body_mass_kg must be positive, got {self.body_mass_kg} kg"
        )
        _require(
            self.one_rm_kg > 0,
            f"one_rm_kg (model 1RM M*) must be positive, got {self.one_rm_kg} kg",
        )
        _require(
            0.0 <= self.fast_fraction <= 1.0,
            f"fast_fraction R must lie in [0, 1], got {self.fast_fraction}",
        )
        _require(
            0.1 <= self.limb_length_m <= 1.0,
            f"limb_length_m must be a thigh/shank length in [0.1, 1.0] m, "
            f"got {self.limb_length_m} m",
        )
        _require(
            0.0 < self.moment_arm_ratio < 0.5,
            f"moment_arm_ratio r/L must lie in (0, 0.5) (typically 0.05-0.12), "
            f"got {self.moment_arm_ratio}",
        )
        _require(
            0.0 < self.limb_mass_fraction < 1.0,
            f"limb_mass_fraction must lie in (0, 1), got {self.limb_mass_fraction}",
        )
        _require(
            self.striation in STRIATIONS,
            f"striation must be one of {', '.join(STRIATIONS)}, got {self.striation!r}",
        )
        _require(
            isinstance(self.fibres, FibreProperties),
            "fibres must be a FibreProperties instance",
        )

    @property
    def limb_mass_kg(self) -> float:
        """Mass of the lower limbs lumped at the knee, M_a [kg]."""
        return self.limb_mass_fraction * self.body_mass_kg

    @property
    def moment_arm_m(self) -> float:
        """Knee moment arm r [m]."""
        return self.moment_arm_ratio * self.limb_length_m


@dataclass(frozen=True)
class Machine:
    """The leg-press machine, and the one place its geometry is computed.

    The methods are the machine's side of the model (MODEL.md): how the body's mass
    splits between the knee and the hip (:meth:`mass_split`), the segment angle φ₀ of a
    start knee angle (:meth:`start_angle_rad`), the knee equation's constants of a lift
    (:meth:`knee_terms`), the 1RM at a start angle (:meth:`one_rm_at_start_kg`) and its
    inverse (:meth:`minimum_one_rm_kg`), and the stack's travel to lock-out
    (:meth:`lock_out_travel_m`, its inverse and slope). The simulators, the fit and the
    start-angle estimate all use them; array arguments broadcast.

    Parameters
    ----------
    ramp_angle_rad : float
        Ramp angle from the horizontal γ [rad], in [0, π/2]; π/6 (MIT Z Center
        machine, table 1).
    chair_mass_kg : float
        Moving mass of the chair/sled M_c [kg], added to the torso at the hip;
        0 by default (machine profile).
    friction_n : float
        Measured friction F_fr [N] of the machine's moving parts (sled rails, the
        stack's guide rods and pulleys): a constant (Coulomb) force opposing the
        stack's motion along its path, ≥ 0; 0 by default (not modelled). In the
        knee equation it is μ_f = F_fr/(M_a g) (:mod:`engine.dynamics`).
    """

    ramp_angle_rad: float = RAMP_ANGLE_RAD
    chair_mass_kg: float = 0.0
    friction_n: float = 0.0

    def __post_init__(self) -> None:
        _finite("ramp_angle_rad", self.ramp_angle_rad)
        _finite("chair_mass_kg", self.chair_mass_kg)
        _finite("friction_n", self.friction_n)
        _require(
            0.0 <= self.ramp_angle_rad <= math.pi / 2,
            f"ramp_angle_rad must lie in [0, π/2] (0 to 90°), got {self.ramp_angle_rad} rad",
        )
        _require(
            self.chair_mass_kg >= 0.0,
            f"chair_mass_kg must be zero or positive, got {self.chair_mass_kg} kg",
        )
        _require(
            self.friction_n >= 0.0,
            f"friction_n must be zero or positive, got {self.friction_n} N",
        )

    def mass_split(
        self, body_mass_kg: ArrayLike, limb_mass_fraction: ArrayLike = LIMB_MASS_FRACTION
    ) -> tuple[Any, Any]:
        """(M_a, M_T) [kg]: the limbs' mass at the knee, f_a BM, and the torso's plus the
        chair's at the hip, (1 − f_a) BM + M_c (MODEL.md, "Symbols")."""
        return _mass_split(body_mass_kg, self.chair_mass_kg, limb_mass_fraction)

    @staticmethod
    def start_angle_rad(knee_angle_deg: ArrayLike) -> Any:
        """Segment angle φ₀ [rad] of an inner knee angle θ₀ [deg]: (π − θ₀)/2 (MODEL.md,
        "Symbols"; thesis figure 4)."""
        return start_angle_rad(knee_angle_deg)

    def knee_terms(
        self,
        *,
        body_mass_kg: ArrayLike,
        load_kg: ArrayLike,
        one_rm_kg: ArrayLike,
        limb_mass_fraction: ArrayLike = LIMB_MASS_FRACTION,
    ) -> KneeTerms:
        """The knee equation's constants (:class:`KneeTerms`) of a lift on this machine."""
        return knee_terms(
            body_mass_kg=body_mass_kg,
            load_kg=load_kg,
            one_rm_kg=one_rm_kg,
            ramp_angle_rad=self.ramp_angle_rad,
            chair_mass_kg=self.chair_mass_kg,
            friction_n=self.friction_n,
            limb_mass_fraction=limb_mass_fraction,
        )

    def one_rm_at_start_kg(
        self,
        one_rm_kg: ArrayLike,
        knee_angle_deg: ArrayLike,
        *,
        body_mass_kg: ArrayLike,
        limb_mass_fraction: ArrayLike = LIMB_MASS_FRACTION,
    ) -> Any:
        """1RM at a start knee angle [kg]: M_a μ_w,max(φ₀), the heaviest stack that starts to
        rise from θ₀ [deg] at a maximal isometric force (MODEL.md, "Strength"), the machine's
        friction taken off (:meth:`KneeTerms.one_rm_at_start_ratio`)."""
        terms = self.knee_terms(
            body_mass_kg=body_mass_kg,
            load_kg=0.0,
            one_rm_kg=one_rm_kg,
            limb_mass_fraction=limb_mass_fraction,
        )
        return terms.one_rm_at_start_ratio(start_angle_rad(knee_angle_deg)) * terms.limb_mass_kg

    def minimum_one_rm_kg(
        self,
        load_kg: ArrayLike,
        knee_angle_deg: ArrayLike,
        *,
        body_mass_kg: ArrayLike,
        limb_mass_fraction: ArrayLike = LIMB_MASS_FRACTION,
    ) -> Any:
        """Smallest M* [kg] that starts ``load_kg`` from ``knee_angle_deg`` [deg]: the inverse
        of :meth:`one_rm_at_start_kg`,
        μ* = (μ_w + μ_f) sin φ₀ − (μ_T + ½) sin γ − (cos γ cos φ₀ − (1 + 2μ_T) sin γ sin φ₀)/2."""
        m_a, m_t = self.mass_split(body_mass_kg, limb_mass_fraction)
        mu_t = m_t / m_a
        phi0 = start_angle_rad(knee_angle_deg)
        sg, cg = math.sin(self.ramp_angle_rad), math.cos(self.ramp_angle_rad)
        sp, cp = np.sin(phi0), np.cos(phi0)
        mu_w = (np.asarray(load_kg, float) + self.friction_n / GRAVITY_M_S2) / m_a  # μ_w + μ_f
        mu_star = mu_w * sp - (mu_t + 0.5) * sg - 0.5 * (cg * cp - (1.0 + 2.0 * mu_t) * sg * sp)
        return mu_star * m_a

    @staticmethod
    def lock_out_travel_m(knee_angle_deg: ArrayLike, limb_length_m: ArrayLike) -> Any:
        """The stack's travel [m] from the start angle θ₀ [deg] to full extension (φ = 0):
        2L(1 − cos φ₀) (MODEL.md, "Outputs": z̄ = 2(cos φ − cos φ₀))."""
        return 2.0 * np.asarray(limb_length_m) * (1.0 - np.cos(start_angle_rad(knee_angle_deg)))

    @staticmethod
    def lock_out_knee_angle_deg(travel_m: float, limb_length_m: float) -> float:
        """The start knee angle θ₀ [deg] whose travel to lock-out is ``travel_m`` [m], the
        inverse of :meth:`lock_out_travel_m` (cos φ₀ = 1 − D/(2L)); NaN where none is."""
        cos_phi = 1.0 - travel_m / (2.0 * limb_length_m)
        if not -1.0 < cos_phi < 1.0:
            return math.nan
        return math.degrees(math.pi - 2.0 * math.acos(cos_phi))

    @staticmethod
    def lock_out_travel_slope_m_per_deg(knee_angle_deg: float, limb_length_m: float) -> float:
        """dD/dθ₀ [m/deg] of :meth:`lock_out_travel_m`: −L sin φ₀ · π/180 (dφ₀ = −dθ₀/2)."""
        return -limb_length_m * math.sin(start_angle_rad(knee_angle_deg)) * math.pi / 180.0


@dataclass(frozen=True)
class Lift:
    """One lift.

    Parameters
    ----------
    load_kg : float
        Mass of the weight stack lifted M_w [kg], ≥ 0.
    knee_angle_deg : float
        Inner knee angle at the start θ₀ [deg], in [0, 180); 70 (thesis protocol,
        figure 12). θ₀ = 0 is the fully bent knee of the thesis' runs (φ₀ = π/2).
    """

    load_kg: float
    knee_angle_deg: float = KNEE_ANGLE_DEG

    def __post_init__(self) -> None:
        _finite("load_kg", self.load_kg)
        _finite("knee_angle_deg", self.knee_angle_deg)
        _require(self.load_kg >= 0.0, f"load_kg must be zero or positive, got {self.load_kg} kg")
        _require(
            0.0 <= self.knee_angle_deg < 180.0,
            f"knee_angle_deg (inner knee angle at the start) must lie in [0, 180), "
            f"got {self.knee_angle_deg}°",
        )

    @property
    def start_angle_rad(self) -> float:
        """Start angle of each leg segment to the ramp axis φ₀ = (π − θ₀)/2 [rad]."""
        phi0: float = start_angle_rad(self.knee_angle_deg)  # a number's angle is a number
        return phi0


def start_angle_rad(knee_angle_deg: ArrayLike) -> Any:
    """Segment angle φ₀ [rad] for an inner knee angle θ₀ [deg]: φ₀ = (π − θ₀)/2 (figure 4);
    a float for a number, an array for an array."""
    if isinstance(knee_angle_deg, int | float):
        return (math.pi - math.radians(knee_angle_deg)) / 2.0
    return (math.pi - np.radians(np.asarray(knee_angle_deg, float))) / 2.0


@dataclass(frozen=True)
class ModelParameters:
    """The non-dimensional groups the equations of motion depend on (section 2.2).

    Masses are in units of the limb mass M_a (μ_X = M_X/M_a), time in
    T = √(L/g), velocity in V = √(gL).

    Parameters
    ----------
    mu_torso : float
        μ_T = M_T/M_a, torso plus chair at the hip [-].
    mu_load : float
        μ_w = M_w/M_a, weight stack [-].
    mu_star : float
        μ* = M*/M_a, strength [-].
    gamma_rad : float
        Ramp angle γ [rad].
    G : float
        Geometric factor mapping φ̇ to the relative shortening velocity,
        G = (r/v_max)√(g/L) [-] (section 3.1).
    tau1 : float
        τ̄₁ = τ₁√(g/L), attachment → force-generation time scale [-].
    tau2 : float
        τ̄₂ = τ₂√(g/L), detachment time scale [-].
    phi0_rad : float
        Start angle φ₀ [rad], in (0, π/2].
    mu_friction : float
        μ_f = F_fr/(M_a g), the machine's friction in units of the limb weight [-], ≥ 0;
        0 in the thesis' runs.
    """

    mu_torso: float
    mu_load: float
    mu_star: float
    gamma_rad: float
    G: float
    tau1: float
    tau2: float
    phi0_rad: float = math.pi / 2
    mu_friction: float = 0.0

    def __post_init__(self) -> None:
        for name in ("mu_torso", "mu_load", "mu_star", "gamma_rad", "G", "tau1", "tau2"):
            _finite(name, getattr(self, name))
        _finite("phi0_rad", self.phi0_rad)
        _finite("mu_friction", self.mu_friction)
        _require(self.mu_friction >= 0, f"mu_friction must be ≥ 0, got {self.mu_friction}")
        _require(self.mu_torso >= 0, f"mu_torso must be ≥ 0, got {self.mu_torso}")
        _require(self.mu_load >= 0, f"mu_load must be ≥ 0, got {self.mu_load}")
        _require(self.mu_star > 0, f"mu_star must be positive, got {self.mu_star}")
        for name in ("G", "tau1", "tau2"):
            _require(getattr(self, name) > 0, f"{name} must be positive")
        _require(
            0.0 < self.phi0_rad <= math.pi / 2,
            f"phi0_rad must lie in (0, π/2], got {self.phi0_rad}",
        )

    @property
    def strength(self) -> float:
        """S = μ* + (μ_T + ½) sin γ, so that F_o = g M_a (L/r) S (section 2.2.2)."""
        return self.mu_star + (self.mu_torso + 0.5) * math.sin(self.gamma_rad)


def torso_mass_kg(athlete: Athlete, machine: Machine) -> float:
    """Torso plus chair mass at the hip M_T = (1 − f_a) BM + M_c [kg] (MODEL.md)."""
    return float(machine.mass_split(athlete.body_mass_kg, athlete.limb_mass_fraction)[1])


def _mass_split(
    body_mass_kg: ArrayLike, chair_mass_kg: ArrayLike, limb_mass_fraction: ArrayLike
) -> tuple[Any, Any]:
    """(M_a, M_T) = (f_a BM, (1 − f_a) BM + M_c) [kg] (:meth:`Machine.mass_split`)."""
    # ArrayLike admits strings, which have no arithmetic; these are numbers or arrays
    return (
        limb_mass_fraction * body_mass_kg,  # type: ignore[operator]
        (1.0 - limb_mass_fraction) * body_mass_kg + chair_mass_kg,  # type: ignore[operator]
    )


@dataclass(frozen=True)
class KneeTerms:
    """The knee equation's constants of one lift, or of many (arrays broadcast).

    Masses are in units of the limb mass M_a (MODEL.md, "Symbols": μ_X = M_X/M_a). With
    them the knee equation (MODEL.md, "Equations of motion", and the machine's friction,
    :mod:`engine.dynamics`) reads

        (1 + I sin²φ) φ̈ + I sinφ cosφ φ̇² = B sinφ − cos γ cosφ − 2 F̄ S,

    I = :attr:`inertia`, B = :attr:`drive`, S = :attr:`strength`.

    Attributes
    ----------
    limb_mass_kg : float or ndarray
        M_a [kg].
    mu_torso, mu_load, mu_star, mu_friction : float or ndarray
        μ_T (torso and chair at the hip), μ_w (stack), μ* (strength, M*/M_a) and the
        machine's friction μ_f = F_fr/(M_a g) [-].
    gamma_rad : float or ndarray
        Ramp angle γ [rad].
    """

    limb_mass_kg: Any
    mu_torso: Any
    mu_load: Any
    mu_star: Any
    mu_friction: Any
    gamma_rad: Any

    @property
    def strength(self) -> Any:
        """S = μ* + (μ_T + ½) sin γ [-], so that F_o = g M_a (L/r) S (MODEL.md, "Strength")."""
        return self.mu_star + (self.mu_torso + 0.5) * np.sin(self.gamma_rad)

    @property
    def drive(self) -> Any:
        """B = (1 + 2μ_T) sin γ + 2μ_w + 2μ_f [-], the coefficient of sin φ."""
        sg = np.sin(self.gamma_rad)
        return (1.0 + 2.0 * self.mu_torso) * sg + 2.0 * self.mu_load + 2.0 * self.mu_friction

    @property
    def inertia(self) -> Any:
        """I = 4(μ_T + μ_w) [-]: the hip's and the stack's inertia on φ."""
        return 4.0 * (self.mu_torso + self.mu_load)

    def one_rm_at_start_ratio(self, phi0_rad: ArrayLike) -> Any:
        """μ_w,max(φ₀) [-] (:func:`start_angle_one_rm_ratio`) of these constants' athlete."""
        return start_angle_one_rm_ratio(
            self.mu_star, self.mu_torso, self.gamma_rad, phi0_rad, self.mu_friction
        )


def knee_terms(
    *,
    body_mass_kg: ArrayLike,
    load_kg: ArrayLike,
    one_rm_kg: ArrayLike,
    ramp_angle_rad: ArrayLike,
    chair_mass_kg: ArrayLike,
    friction_n: ArrayLike,
    limb_mass_fraction: ArrayLike = LIMB_MASS_FRACTION,
) -> KneeTerms:
    """The knee equation's constants of lifts given by arrays (:meth:`Machine.knee_terms`,
    for batches whose machine varies from lift to lift): μ_T = M_T/M_a, μ_w = M_w/M_a,
    μ* = M*/M_a, μ_f = F_fr/(M_a g)."""
    m_a, m_t = _mass_split(body_mass_kg, chair_mass_kg, limb_mass_fraction)
    return KneeTerms(
        limb_mass_kg=m_a,
        mu_torso=m_t / m_a,
        mu_load=load_kg / m_a,
        mu_star=one_rm_kg / m_a,
        mu_friction=friction_n / (m_a * GRAVITY_M_S2),
        gamma_rad=ramp_angle_rad,
    )


def start_angle_one_rm_ratio(
    mu_star: ArrayLike,
    mu_torso: ArrayLike,
    gamma_rad: ArrayLike,
    phi0_rad: ArrayLike,
    mu_friction: ArrayLike = 0.0,
) -> Any:
    """μ_w,max(φ₀): largest μ_w whose initial acceleration at φ₀ with F̄ = 1 extends the knee.

    μ_w,max = [2S + cosγ cosφ₀ − (1 + 2μ_T) sinγ sinφ₀] / (2 sinφ₀) − μ_f,
    S = μ* + (μ_T + ½) sinγ (MODEL.md, "Strength"); equals μ* at φ₀ = π/2 without
    friction. A machine's friction μ_f = F_fr/(M_a g) (:mod:`engine.dynamics`) takes
    its own size off the heaviest load that can start.
    """
    sg, cg = np.sin(gamma_rad), np.cos(gamma_rad)
    sp, cp = np.sin(phi0_rad), np.cos(phi0_rad)
    strength = np.asarray(mu_star) + (np.asarray(mu_torso) + 0.5) * sg
    ratio = (2.0 * strength + cg * cp - (1.0 + 2.0 * np.asarray(mu_torso)) * sg * sp) / (2.0 * sp)
    return ratio - np.asarray(mu_friction)


def nondimensionalise(athlete: Athlete, machine: Machine, lift: Lift) -> ModelParameters:
    """Non-dimensional model parameters of one lift.

    G and τ̄ come from v_max(R) (:mod:`engine.fibres`, section 3.1); the mass
    ratios from table 1's lumped masses.
    """
    from engine.fibres import kinetic_parameters  # fibres imports this module

    G, tau1, tau2 = kinetic_parameters(
        athlete.fast_fraction,
        limb_length_m=athlete.limb_length_m,
        moment_arm_ratio=athlete.moment_arm_ratio,
        fibres=athlete.fibres,
        striation=athlete.striation,
    )
    terms = machine.knee_terms(
        body_mass_kg=athlete.body_mass_kg,
        load_kg=lift.load_kg,
        one_rm_kg=athlete.one_rm_kg,
        limb_mass_fraction=athlete.limb_mass_fraction,
    )
    return ModelParameters(
        mu_torso=float(terms.mu_torso),
        mu_load=float(terms.mu_load),
        mu_star=float(terms.mu_star),
        gamma_rad=machine.ramp_angle_rad,
        G=float(G),
        tau1=float(tau1),
        tau2=float(tau2),
        phi0_rad=lift.start_angle_rad,
        mu_friction=float(terms.mu_friction),
    )


@dataclass(frozen=True)
class PlausibleRange:
    """A model or machine constant the fit takes as known, and how far it may plausibly be off.

    Parameters
    ----------
    name : str
        Which constant (``"tau_ratio"``, ``"moment_arm_ratio"``, ``"chair_mass_kg"``,
        ``"friction_n"``, ``"knee_angle_shift_deg"``).
    label : str
        What a coach reads.
    unit : str
        Unit of the ends ("" for a ratio).
    low, high : float
        The range: absolute ends when ``relative`` is False and ``around`` is False;
        with ``around`` True, offsets added to the value the fit used (then clipped
        at ``floor``); with ``relative`` True, factors on it.
    around, relative : bool
        How ``low`` and ``high`` apply (see above).
    floor : float
        Smallest value the constant can take.
    """

    name: str
    label: str
    unit: str
    low: float
    high: float
    around: bool = False
    relative: bool = False
    floor: float = 0.0

    def ends(self, nominal: float) -> tuple[float, float]:
        """The two ends of the range for a fit that used ``nominal``."""
        if self.relative:
            low, high = nominal * self.low, nominal * self.high
        elif self.around:
            low, high = nominal + self.low, nominal + self.high
        else:
            low, high = self.low, self.high
        return max(low, self.floor), max(high, self.floor)


#: τ₁/τ₂: Wilkie's 4 is MODEL.md's value (thesis §3.1), but the thesis' own figure 5
#: uses 6, and Hill's classic a/F_o ≈ 0.25 corresponds to 3 (F̄ = (1 − ṽ)/(1 + (1+ρ)ṽ),
#: :mod:`engine.dynamics`). Issue 12: 6 or 3 shift R by ∓0.28 and leave the residuals as
#: good as before.
SENSITIVITY_TAU_RATIO = (3.0, 6.0)
#: Knee moment-arm ratio r/L as factors on the value used: ±10 % (the thesis' table 1
#: gives 0.075 within 0.05-0.12 across people; ±10 % moves R by ∓0.15, issue 12).
SENSITIVITY_MOMENT_ARM_FACTORS = (0.9, 1.1)
#: Chair/sled mass [kg] offsets around the value entered for the machine: a sled's
#: moving mass is rarely weighed (issue 12: an unmodelled 40 kg chair takes 5 % off M*).
SENSITIVITY_CHAIR_MASS_KG = (-20.0, 20.0)
#: Friction [N] offsets around the machine's measured friction (issue 12: 100 N of
#: unmodelled friction takes 5 % off M*; guide rods and pulleys give tens of N).
SENSITIVITY_FRICTION_N = (-50.0, 50.0)
#: Start knee angle offsets [deg] for every rep at once: a seat or foot position a notch
#: off what the coach entered (issue 12: 5° moves M* by ±6.5 %).
SENSITIVITY_KNEE_ANGLE_DEG = (-5.0, 5.0)

#: The constants of the sensitivity band (:mod:`engine.sensitivity`) and their ranges.
SENSITIVITY_RANGES: tuple[PlausibleRange, ...] = (
    PlausibleRange("tau_ratio", "kinetic time-scale ratio τ1/τ2", "", *SENSITIVITY_TAU_RATIO),
    PlausibleRange(
        "moment_arm_ratio",
        "knee moment-arm ratio r/L",
        "",
        *SENSITIVITY_MOMENT_ARM_FACTORS,
        relative=True,
    ),
    PlausibleRange(
        "chair_mass_kg", "chair/sled mass", "kg", *SENSITIVITY_CHAIR_MASS_KG, around=True
    ),
    PlausibleRange("friction_n", "machine friction", "N", *SENSITIVITY_FRICTION_N, around=True),
    PlausibleRange(
        "knee_angle_shift_deg",
        "start knee angle",
        "°",
        *SENSITIVITY_KNEE_ANGLE_DEG,
        around=True,
        floor=-180.0,
    ),
)


def _thesis_run(mu_torso: float, mu_load: float, mu_star: float, **kw: float) -> ModelParameters:
    return ModelParameters(
        mu_torso=mu_torso,
        mu_load=mu_load,
        mu_star=mu_star,
        gamma_rad=RAMP_ANGLE_RAD,
        **kw,
    )


#: The thesis' single-fibre-type run of figures 5 and 6 (section 2.2.2):
#: τ̄₂ = 0.04, τ̄₁ = 6 τ̄₂, G = 0.17, μ* = 15, φ₀ = π/2. The thesis gives
#: neither μ_T nor γ for it: μ_T = 5 (figure 10's value, per MODEL.md) and
#: γ = π/6 (the MIT machine). μ_w is a placeholder; vary it with
#: ``dataclasses.replace``.
THESIS_SINGLE_FIBRE = _thesis_run(5.0, 7.5, 15.0, G=0.17, tau1=0.24, tau2=0.04)


def thesis_parameters(
    fast_fraction: float,
    *,
    mu_load: float,
    mu_star: float,
    mu_torso: float,
    moment_arm_ratio: float = MOMENT_ARM_RATIO,
    limb_length_m: float = LIMB_LENGTH_M,
    gamma_rad: float = RAMP_ANGLE_RAD,
    phi0_rad: float = math.pi / 2,
    fibres: FibreProperties | None = None,
    striation: Striation = "horizontal",
) -> ModelParameters:
    """Non-dimensional parameters of the thesis' two-fibre-type runs (section 3.3).

    The thesis states figures 10, 11, 14 and 15 by mass ratios (μ_w, μ*, μ_T)
    and r/L only; G and τ̄ follow from R through the fibre matrix with table
    2's values and L = 0.48 m (table 1). Like the thesis' runs they start
    from the fully bent knee, φ₀ = π/2; γ = π/6 (MIT machine) is our choice
    where the thesis is silent.
    """
    from engine.fibres import kinetic_parameters  # fibres imports this module

    G, tau1, tau2 = kinetic_parameters(
        fast_fraction,
        limb_length_m=limb_length_m,
        moment_arm_ratio=moment_arm_ratio,
        fibres=fibres or FibreProperties(),
        striation=striation,
    )
    return ModelParameters(
        mu_torso=mu_torso,
        mu_load=mu_load,
        mu_star=mu_star,
        gamma_rad=gamma_rad,
        G=float(G),
        tau1=float(tau1),
        tau2=float(tau2),
        phi0_rad=phi0_rad,
    )
