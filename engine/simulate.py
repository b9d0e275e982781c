"""Simulate leg-press lifts: one lift (reference solver) or many at once (batched).

:func:`simulate` integrates one lift with :func:`scipy.integrate.solve_ivp`
(Radau, analytic Jacobian, explicit tolerances) and locates the lift's end and
velocity peak with root-finding events. :func:`simulate_batch` integrates
thousands of lifts at once on a common time grid with a fixed-step,
vectorised splitting scheme (see :func:`simulate_batch`).

The lift (MODEL.md): start at φ = φ₀, φ̇ = 0, n̄ = 1, m̄ = 0 (maximal isometric
effort); end at the first of lock-out (φ = 0) or the stack velocity returning
to 0 after having been positive. A load at or above the 1RM at the start
angle cannot start: :class:`~engine.errors.LiftFailedError`.

Outputs: stack (= hip) velocity v = −2 sinφ φ̇ V, displacement
z = 2(cos φ − cos φ₀) L, force F̄ = n̄ − m̄, time t = t̄ T with T = √(L/g),
V = √(gL).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from engine.domain import KNEE_ANGLE_DEG, LIMB_LENGTH_M, MOMENT_ARM_RATIO, RAMP_ANGLE_RAD
from engine.dynamics import (
    BatchConstants,
    coupling_factor,
    jacobian,
    knee_acceleration,
    knee_acceleration_sc,
    rhs,
    split_step,
)
from engine.errors import LiftFailedError, ModelError, SolverError
from engine.fibres import kinetic_parameters
from engine.params import (
    GRAVITY_M_S2,
    LIMB_MASS_FRACTION,
    Athlete,
    FibreProperties,
    Lift,
    Machine,
    ModelParameters,
    knee_terms,
    nondimensionalise,
    start_angle_one_rm_ratio,
    start_angle_rad,
)

#: Default tolerances of the single-lift reference solver (Radau).
RTOL = 1e-8
ATOL = 1e-10
#: Default output step of :func:`simulate` [s].
OUTPUT_DT_S = 1e-3
#: Default integration/output step of :func:`simulate_batch` [s].
BATCH_DT_S = 2e-3
#: Default longest lift simulated [s]; lifts near the start-angle 1RM last longer.
MAX_DURATION_S = 30.0


# ----------------------------------------------------------------------------- results


@dataclass(frozen=True)
class LiftMetrics:
    """Summary of one lift's concentric phase.

    Attributes
    ----------
    peak_velocity_m_s : float
        Highest stack velocity [m/s].
    time_to_peak_s : float
        Time from the start of the lift to the peak velocity [s].
    duration_s : float
        Time from the start to the end of the lift (lock-out or stall) [s].
    mean_velocity_m_s : float
        Mean concentric velocity, displacement / duration [m/s].
    displacement_m : float
        Stack displacement at the end of the lift [m].
    """

    peak_velocity_m_s: float
    time_to_peak_s: float
    duration_s: float
    mean_velocity_m_s: float
    displacement_m: float


@dataclass(frozen=True)
class NondimensionalTrajectory:
    """One lift in the thesis' non-dimensional variables (t̄, v̄, z̄ in T, V, L).

    Arrays are sampled on a uniform grid of t̄ plus the exact end of the lift.
    ``peak_velocity``, ``time_to_peak``, ``duration``, ``displacement`` are
    located by the solver's events, not read off the grid.
    """

    t: NDArray[np.float64]
    v: NDArray[np.float64]
    z: NDArray[np.float64]
    force: NDArray[np.float64]
    phi_rad: NDArray[np.float64]
    peak_velocity: float
    time_to_peak: float
    duration: float
    displacement: float
    end_reason: str
    parameters: ModelParameters

    @property
    def mean_velocity(self) -> float:
        """Mean concentric velocity z̄_end / t̄_end [-]."""
        return self.displacement / self.duration


@dataclass(frozen=True)
class Trajectory:
    """One simulated lift in SI units.

    Attributes
    ----------
    t_s : ndarray
        Time since the start of the lift [s]; uniform step plus the exact end.
    v_m_s : ndarray
        Stack velocity along its path [m/s].
    z_m : ndarray
        Stack displacement from the start [m].
    force : ndarray
        Relative muscle force F̄ = F/F_o [-].
    phi_rad : ndarray
        Segment angle φ to the ramp axis [rad].
    end_reason : str
        ``"lockout"`` (φ reached 0) or ``"stall"`` (velocity back to 0).
    parameters : ModelParameters
        The non-dimensional groups that were integrated.
    time_scale_s, velocity_scale_m_s, length_scale_m : float
        T = √(L/g) [s], V = √(gL) [m/s], L [m].
    """

    t_s: NDArray[np.float64]
    v_m_s: NDArray[np.float64]
    z_m: NDArray[np.float64]
    force: NDArray[np.float64]
    phi_rad: NDArray[np.float64]
    metrics: LiftMetrics
    end_reason: str
    parameters: ModelParameters
    time_scale_s: float
    velocity_scale_m_s: float
    length_scale_m: float


# ----------------------------------------------------------------------------- strength


def one_rm_at_start_angle_kg(athlete: Athlete, machine: Machine, knee_angle_deg: float) -> float:
    """1RM at a start knee angle [kg]: M_a · μ_w,max(φ₀), φ₀ = (π − θ₀)/2
    (:meth:`~engine.params.Machine.one_rm_at_start_kg`).

    The heaviest stack whose initial acceleration from inner knee angle θ₀
    (``knee_angle_deg``) with a maximal isometric force is still extending.
    Larger than ``athlete.one_rm_kg`` (M*, defined at the fully bent knee)
    for θ₀ > 0.
    """
    Lift(load_kg=0.0, knee_angle_deg=knee_angle_deg)  # validates the angle
    return float(
        machine.one_rm_at_start_kg(
            athlete.one_rm_kg,
            knee_angle_deg,
            body_mass_kg=athlete.body_mass_kg,
            limb_mass_fraction=athlete.limb_mass_fraction,
        )
    )


def initial_acceleration(p: ModelParameters) -> float:
    """φ̈ at t = 0 (φ = φ₀, φ̇ = 0, F̄ = 1); the lift can start only if it is negative."""
    return float(
        knee_acceleration(
            p.phi0_rad, 0.0, 1.0, p.mu_torso, p.mu_load, p.gamma_rad, p.strength, p.mu_friction
        )
    )


# ----------------------------------------------------------------------------- one lift


def _stack_velocity(y: NDArray[np.float64]) -> NDArray[np.float64]:
    v: NDArray[np.float64] = -2.0 * np.sin(y[0]) * y[1]
    return v


def simulate_nondimensional(
    p: ModelParameters,
    *,
    coupling: str = "thesis",
    dt: float = 0.01,
    max_duration: float = 200.0,
    rtol: float = RTOL,
    atol: float = ATOL,
) -> NondimensionalTrajectory:
    """Integrate one lift in non-dimensional form (the thesis' figures 5, 6, 10, 11, 14, 15).

    Parameters
    ----------
    p : ModelParameters
        Non-dimensional groups, including the start angle φ₀.
    coupling : {"thesis", "work-consistent"}
        ṽ = −G φ̇ (thesis) or −2 G φ̇ (power-balanced), see :mod:`engine.dynamics`.
    dt : float
        Output step in t̄ [-].
    max_duration : float
        Longest lift integrated, in t̄ [-]; a lift not over by then raises
        :class:`~engine.errors.SolverError`.
    rtol, atol : float
        Tolerances of the Radau solver.

    Raises
    ------
    LiftFailedError
        The initial acceleration does not extend the knee (μ_w ≥ μ_w,max(φ₀)).
    SolverError
        The solver failed or the lift did not end within ``max_duration``.
    """
    coupling_factor(coupling)  # validates the name before any work
    if initial_acceleration(p) >= 0.0:
        limit = float(
            start_angle_one_rm_ratio(p.mu_star, p.mu_torso, p.gamma_rad, p.phi0_rad, p.mu_friction)
        )
        raise LiftFailedError(
            f"lift fails: the load ({p.mu_load:.3g} M_a) is at or above the 1RM at the start "
            f"angle ({limit:.3g} M_a); use a lighter load or a stronger athlete"
        )

    def lockout(t: float, y: NDArray[np.float64], *_: object) -> float:
        phi: float = y[0]
        return phi

    def stall(t: float, y: NDArray[np.float64], *_: object) -> float:
        minus_phidot: float = -y[1]
        return minus_phidot

    def peak(t: float, y: NDArray[np.float64], *_: object) -> float:
        d = rhs(t, y, p, coupling)
        minus_dv: float = -2.0 * (math.cos(y[0]) * y[1] ** 2 + math.sin(y[0]) * d[1])
        return minus_dv

    # solve_ivp reads an event's options off the function's attributes, which mypy does
    # not let a function have
    lockout.terminal, lockout.direction = True, -1  # type: ignore[attr-defined]
    stall.terminal, stall.direction = True, -1  # type: ignore[attr-defined]
    peak.terminal, peak.direction = False, -1  # type: ignore[attr-defined]

    y0 = np.array([p.phi0_rad, 0.0, 1.0, 0.0])
    # scipy-stubs: solve_ivp's jac takes (t, y) only, but scipy passes it the args too
    sol = solve_ivp(  # type: ignore[call-overload]
        rhs,
        (0.0, max_duration),
        y0,
        method="Radau",
        args=(p, coupling),
        jac=jacobian,
        rtol=rtol,
        atol=atol,
        events=(lockout, stall, peak),
        dense_output=True,
    )
    if sol.status == -1:
        raise SolverError(f"the lift's ODE solver failed: {sol.message}")
    if sol.status == 0:
        raise SolverError(
            f"the lift did not end within t̄ = {max_duration:g} (load too close to the "
            "1RM at the start angle); raise max_duration"
        )
    t_end = float(sol.t[-1])
    end_reason = "lockout" if sol.t_events[0].size else "stall"
    t = np.append(np.arange(0.0, t_end, dt), t_end)
    y = sol.sol(t)
    y[:, -1] = sol.y[:, -1]
    if end_reason == "lockout":
        y[0, -1] = 0.0
    v = _stack_velocity(y)
    peaks_t = sol.t_events[2]
    if peaks_t.size:
        peaks_v = _stack_velocity(np.asarray(sol.y_events[2]).T)
        best = int(np.argmax(peaks_v))
        t_peak, v_peak = float(peaks_t[best]), float(peaks_v[best])
    else:  # monotone until the end (cannot happen at lock-out, where v = 0)
        t_peak, v_peak = t_end, float(v[-1])
    z = 2.0 * (np.cos(y[0]) - math.cos(p.phi0_rad))
    return NondimensionalTrajectory(
        t=t,
        v=v,
        z=z,
        force=y[2] - y[3],
        phi_rad=y[0],
        peak_velocity=v_peak,
        time_to_peak=t_peak,
        duration=t_end,
        displacement=float(z[-1]),
        end_reason=end_reason,
        parameters=p,
    )


def simulate(
    athlete: Athlete,
    machine: Machine,
    lift: Lift,
    *,
    coupling: str = "thesis",
    dt_s: float = OUTPUT_DT_S,
    max_duration_s: float = MAX_DURATION_S,
    rtol: float = RTOL,
    atol: float = ATOL,
) -> Trajectory:
    """Simulate one lift (reference accuracy: Radau, rtol 1e-8 by default).

    Parameters
    ----------
    athlete, machine, lift : Athlete, Machine, Lift
        The model's inputs (SI units, see :mod:`engine.params`).
    coupling : {"thesis", "work-consistent"}
        Kinetics coupling, see :mod:`engine.dynamics`.
    dt_s : float
        Output step [s]; the arrays hold a uniform grid plus the exact end.
    max_duration_s : float
        Longest lift simulated [s].
    rtol, atol : float
        Solver tolerances (non-dimensional state).

    Raises
    ------
    LiftFailedError
        ``lift.load_kg`` is at or above :func:`one_rm_at_start_angle_kg`.
    SolverError
        The lift did not end within ``max_duration_s``.

    Examples
    --------
    >>> from engine import Athlete, Lift, Machine, simulate
    >>> lift = simulate(Athlete(body_mass_kg=80, one_rm_kg=200, fast_fraction=0.5),
    ...                 Machine(), Lift(load_kg=120))
    >>> round(lift.metrics.peak_velocity_m_s, 2), lift.end_reason
    (1.96, 'lockout')
    """
    p = nondimensionalise(athlete, machine, lift)
    if initial_acceleration(p) >= 0.0:
        limit = one_rm_at_start_angle_kg(athlete, machine, lift.knee_angle_deg)
        raise LiftFailedError(
            f"lift fails: the load of {lift.load_kg:.1f} kg is at or above the athlete's 1RM "
            f"of {limit:.1f} kg at a start knee angle of {lift.knee_angle_deg:g}° "
            f"(model 1RM M* = {athlete.one_rm_kg:.1f} kg); use a lighter load or a larger "
            "one_rm_kg"
        )
    L = athlete.limb_length_m
    T = math.sqrt(L / GRAVITY_M_S2)
    V = math.sqrt(GRAVITY_M_S2 * L)
    nd = simulate_nondimensional(
        p,
        coupling=coupling,
        dt=dt_s / T,
        max_duration=max_duration_s / T,
        rtol=rtol,
        atol=atol,
    )
    displacement = nd.displacement * L
    duration = nd.duration * T
    metrics = LiftMetrics(
        peak_velocity_m_s=nd.peak_velocity * V,
        time_to_peak_s=nd.time_to_peak * T,
        duration_s=duration,
        mean_velocity_m_s=displacement / duration,
        displacement_m=displacement,
    )
    return Trajectory(
        t_s=nd.t * T,
        v_m_s=nd.v * V,
        z_m=nd.z * L,
        force=nd.force,
        phi_rad=nd.phi_rad,
        metrics=metrics,
        end_reason=nd.end_reason,
        parameters=p,
        time_scale_s=T,
        velocity_scale_m_s=V,
        length_scale_m=L,
    )


# ----------------------------------------------------------------------------- decoupling


def stack_acceleration_m_s2(trajectory: Trajectory) -> NDArray[np.float64]:
    """The model's stack acceleration dv/dt [m/s²] at each node of ``trajectory``.

    From the knee equation, not by differencing: with v̄ = −2 sinφ φ̇,
    dv̄/dt̄ = −2 (cosφ φ̇² + sinφ φ̈), φ̈ from :func:`engine.dynamics.knee_acceleration`
    at the node's (φ, φ̇, F̄), and dv/dt = g · dv̄/dt̄ (V/T = g). φ̇ = −v̄/(2 sinφ)
    is undefined at φ = 0 (the lock-out node): there the value is the one-sided
    difference of the velocity.
    """
    p = trajectory.parameters
    phi = trajectory.phi_rad
    s, c = np.sin(phi), np.cos(phi)
    v_bar = trajectory.v_m_s / trajectory.velocity_scale_m_s
    ok = s > 1e-9
    phidot = np.where(ok, -v_bar / np.where(ok, 2.0 * s, 1.0), 0.0)
    phiddot = knee_acceleration(
        phi, phidot, trajectory.force, p.mu_torso, p.mu_load, p.gamma_rad, p.strength, p.mu_friction
    )
    a = -2.0 * (c * phidot**2 + s * phiddot) * GRAVITY_M_S2
    if not ok.all():
        fd = np.gradient(trajectory.v_m_s, trajectory.t_s)
        a = np.where(ok, a, fd)
    acceleration: NDArray[np.float64] = a
    return acceleration


def decoupling_time_s(
    trajectory: Trajectory, deceleration_limit_m_s2: float = GRAVITY_M_S2
) -> tuple[float, float]:
    """When the model first asks the stack for a deceleration above a limit [s].

    MODEL.md (lock-out): a real stack cannot be pulled down by the feet; once
    the deceleration the model asks for exceeds what gravity gives along the
    stack's path (g for a vertical weight stack, g sin γ on a sled) the stack
    leaves the feet and coasts. The model's curve is valid only up to that
    moment. The crossing is located between nodes on the cubic Hermite
    interpolant of the velocity through the nodes' values and their exact
    accelerations (:func:`stack_acceleration_m_s2`), so it does not depend on
    the output step.

    Parameters
    ----------
    trajectory : Trajectory
        A lift from :func:`simulate`.
    deceleration_limit_m_s2 : float
        The largest deceleration the stack can follow [m/s²], > 0.

    Returns
    -------
    (float, float)
        The decoupling time from the lift's start [s] and the stack velocity
        then [m/s]. A lift whose deceleration never exceeds the limit (a stall)
        gives its own end: ``trajectory.metrics.duration_s`` and the velocity there.

    Raises
    ------
    ModelError
        For a non-positive limit.
    """
    if not deceleration_limit_m_s2 > 0.0:
        raise ModelError(f"deceleration_limit_m_s2 must be positive, got {deceleration_limit_m_s2}")
    t, v = trajectory.t_s, trajectory.v_m_s
    a = stack_acceleration_m_s2(trajectory)
    over = np.flatnonzero(a < -deceleration_limit_m_s2)
    if over.size == 0:
        return float(t[-1]), float(v[-1])
    i = int(over[0])
    if i == 0:
        return 0.0, float(v[0])
    h = float(t[i] - t[i - 1])
    v0, v1, a0, a1 = float(v[i - 1]), float(v[i]), float(a[i - 1]), float(a[i])
    # p'(s)/h of the Hermite cubic, a quadratic in s ∈ [0, 1], equal to −limit at the root
    c2 = (6.0 * v0 - 6.0 * v1) / h + 3.0 * a0 + 3.0 * a1
    c1 = (-6.0 * v0 + 6.0 * v1) / h - 4.0 * a0 - 2.0 * a1
    c0 = a0 + deceleration_limit_m_s2
    roots = np.roots([c2, c1, c0]) if abs(c2) > 1e-12 else np.array([-c0 / c1])
    real = roots[np.abs(roots.imag) < 1e-9].real
    inside = real[(real >= -1e-9) & (real <= 1.0 + 1e-9)]
    linear = c0 / (a0 - a1)  # the crossing of the straight line between the nodes
    s = float(np.clip(inside.min(), 0.0, 1.0)) if inside.size else float(linear)
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    v_d = h00 * v0 + h10 * h * a0 + h01 * v1 + h11 * h * a1
    return float(t[i - 1] + s * h), float(v_d)


# ----------------------------------------------------------------------------- batch


@dataclass(frozen=True)
class BatchTrajectory:
    """Many simulated lifts on one common time grid (SI units).

    Attributes
    ----------
    t_s : ndarray, shape (n_t,)
        Common time grid t_k = k·dt_s [s], from 0 to the end of the longest lift.
    v_m_s, z_m : ndarray, shape (N, n_t)
        Stack velocity [m/s] and displacement [m] of each lift at t_s; NaN
        after the lift's end (and for failed lifts). These are the integrator's
        own nodes (no interpolation), accurate to the scheme's error (see
        :func:`simulate_batch`): at the default dt_s = 2 ms within 0.05 % of
        the peak velocity except in the last ~10 ms before lock-out, where the
        velocity falls to 0 within a few ms and the error is a time shift of a
        few hundredths of a ms (up to 0.6 % of the peak in velocity). Linear
        interpolation between nodes adds at most dt²/8 · max|d²v/dt²|, below
        1e-3 m/s away from that flank.
    peak_velocity_m_s, time_to_peak_s, duration_s, mean_velocity_m_s, displacement_m : ndarray (N,)
        Lift metrics (NaN for failed lifts); the peak is refined between
        nodes by a parabola through the three nodes around the largest
        sample, the end by interpolating the end condition between nodes.
    failed : ndarray of bool, shape (N,)
        The load is at or above the 1RM at the start angle (not integrated).
    finished : ndarray of bool, shape (N,)
        The lift ended (lock-out or stall) within ``max_duration_s``; an
        unfinished lift has NaN duration, displacement and mean velocity.
    one_rm_at_start_kg : ndarray (N,)
        1RM at each lift's start angle [kg].
    dt_s : float
        Grid step [s].
    """

    t_s: NDArray[np.float64]
    v_m_s: NDArray[np.float64]
    z_m: NDArray[np.float64]
    peak_velocity_m_s: NDArray[np.float64]
    time_to_peak_s: NDArray[np.float64]
    duration_s: NDArray[np.float64]
    mean_velocity_m_s: NDArray[np.float64]
    displacement_m: NDArray[np.float64]
    failed: NDArray[np.bool_]
    finished: NDArray[np.bool_]
    one_rm_at_start_kg: NDArray[np.float64]
    dt_s: float

    def __len__(self) -> int:
        return int(self.failed.size)

    def metrics(self, i: int) -> LiftMetrics:
        """The :class:`LiftMetrics` of lift ``i``."""
        return LiftMetrics(
            peak_velocity_m_s=float(self.peak_velocity_m_s[i]),
            time_to_peak_s=float(self.time_to_peak_s[i]),
            duration_s=float(self.duration_s[i]),
            mean_velocity_m_s=float(self.mean_velocity_m_s[i]),
            displacement_m=float(self.displacement_m[i]),
        )


def simulate_batch(
    *,
    fast_fraction: ArrayLike,
    one_rm_kg: ArrayLike,
    load_kg: ArrayLike,
    knee_angle_deg: ArrayLike = KNEE_ANGLE_DEG,
    body_mass_kg: ArrayLike,
    limb_length_m: ArrayLike = LIMB_LENGTH_M,
    moment_arm_ratio: ArrayLike = MOMENT_ARM_RATIO,
    ramp_angle_rad: ArrayLike = RAMP_ANGLE_RAD,
    chair_mass_kg: ArrayLike = 0.0,
    limb_mass_fraction: ArrayLike = LIMB_MASS_FRACTION,
    friction_n: ArrayLike = 0.0,
    tau_ratio: ArrayLike | None = None,
    coupling: str = "thesis",
    striation: str = "horizontal",
    fibres: FibreProperties | None = None,
    dt_s: float = BATCH_DT_S,
    max_duration_s: float = MAX_DURATION_S,
) -> BatchTrajectory:
    """Simulate N lifts at once on a common time grid (the fitter's forward model).

    All array-like inputs broadcast to N lifts (same meaning and units as
    :class:`~engine.params.Athlete`, :class:`~engine.params.Machine`,
    :class:`~engine.params.Lift`; ``friction_n`` is
    :attr:`~engine.params.Machine.friction_n` [N]); ``striation`` and ``fibres``
    (table 2's values by default) are shared by the whole batch, except that
    ``tau_ratio`` (τ₁/τ₂ [-], array-like), when given, replaces
    ``fibres.tau_ratio`` lift by lift (the sensitivity band varies it,
    :mod:`engine.sensitivity`).

    Method: a fixed step in time, dt_s, shared by all lifts (each lift's
    non-dimensional step is dt_s/T with its own T = √(L/g)); each step is a
    Strang splitting — the kinetics (linear in n̄, m̄ for a frozen φ̇) advanced
    exactly over dt/2, the mechanics (φ, φ̇) at frozen F̄ by the explicit midpoint
    rule over dt, then the kinetics again over dt/2. The exact kinetic sub-step removes
    the stiffness (τ̄₂ ≈ 0.006-0.012), so dt is limited by the mechanics'
    accuracy only; the scheme is second order (:func:`engine.dynamics.split_step`).
    At the default dt_s = 2 ms the peak velocity agrees with Radau (rtol 1e-9)
    to within 0.02 % and the time to peak to within 0.2 ms over issue 2's grid
    (1152 lifts, ``benchmarks/simulate_speed.py --full``; goals 0.2 % and
    1 ms); halving dt_s divides the errors by about four. Lifts that have
    ended are frozen and then dropped from the working set, so the cost is
    proportional to the total simulated time. Throughput: see the benchmark
    (about 10,000 lifts/s wall time on a shared 2-core machine for N ≳ 5,000;
    per-step overhead dominates for N ≲ 500).

    Grid: ``t_s[k] = k · dt_s`` from 0 until the longest lift ends. Samples
    are the integrator's nodes; after a lift's end they are NaN. The end time
    (``duration_s``) lies between the last finite node and the next one.

    Failed lifts (load at or above the start-angle 1RM) are flagged in
    ``failed`` rather than raised, with NaN trajectories and metrics.

    Raises
    ------
    ModelError
        Inputs outside the model's domain (e.g. R outside [0, 1], non-positive masses).

    Examples
    --------
    >>> import numpy as np
    >>> from engine import simulate_batch
    >>> batch = simulate_batch(fast_fraction=[[0.2], [0.8]], one_rm_kg=200,
    ...                        load_kg=[100, 150, 300], body_mass_kg=80)
    >>> batch.v_m_s.shape[0], batch.failed.tolist()
    (6, [False, False, True, False, False, True])
    >>> v_at = np.interp(0.25, batch.t_s, batch.v_m_s[0])  # velocity at a measured time
    """
    k = coupling_factor(coupling)
    fibres = fibres or FibreProperties()
    arrays = np.broadcast_arrays(
        *(
            np.asarray(a, dtype=float)
            for a in (
                fast_fraction,
                one_rm_kg,
                load_kg,
                knee_angle_deg,
                body_mass_kg,
                limb_length_m,
                moment_arm_ratio,
                ramp_angle_rad,
                chair_mass_kg,
                limb_mass_fraction,
                friction_n,
                fibres.tau_ratio if tau_ratio is None else tau_ratio,
            )
        )
    )
    R, m_star, m_w, theta0, bm, L, r_l, gam, m_c, f_a, f_n, rho = (
        np.ravel(a).copy() for a in arrays
    )
    _validate_batch(R, m_star, m_w, theta0, bm, L, r_l, gam, m_c, f_a, dt_s, max_duration_s)
    if not (np.all(f_n >= 0) and np.all(rho > 0)):
        raise ModelError(
            "simulate_batch: friction_n must be zero or positive and tau_ratio positive "
            "(check the inputs)"
        )

    terms = knee_terms(
        body_mass_kg=bm,
        load_kg=m_w,
        one_rm_kg=m_star,
        ramp_angle_rad=gam,
        chair_mass_kg=m_c,
        friction_n=f_n,
        limb_mass_fraction=f_a,
    )
    phi0 = start_angle_rad(theta0)
    G, _, tau2 = kinetic_parameters(
        R, limb_length_m=L, moment_arm_ratio=r_l, fibres=fibres, striation=striation
    )
    tau1 = rho * tau2
    T = np.sqrt(L / GRAVITY_M_S2)
    V = np.sqrt(GRAVITY_M_S2 * L)
    consts = BatchConstants(
        B=terms.drive,
        cg=np.cos(gam),
        S2=2.0 * terms.strength,
        mu4=terms.inertia,
        k_g=k * G,
        a=1.0 / tau1,
        b=1.0 / tau2,
        rho1=1.0 + tau1 / tau2,
        h=dt_s / T,
    )
    one_rm_start = terms.one_rm_at_start_ratio(phi0) * terms.limb_mass_kg
    acc0 = knee_acceleration_sc(np.sin(phi0), np.cos(phi0), 0.0, 1.0, consts)
    failed = acc0 >= 0.0
    return _integrate_batch(consts, phi0, V, L, failed, one_rm_start, dt_s, max_duration_s)


def _validate_batch(
    R: NDArray[np.float64],
    m_star: NDArray[np.float64],
    m_w: NDArray[np.float64],
    theta0: NDArray[np.float64],
    bm: NDArray[np.float64],
    L: NDArray[np.float64],
    r_l: NDArray[np.float64],
    gam: NDArray[np.float64],
    m_c: NDArray[np.float64],
    f_a: NDArray[np.float64],
    dt_s: float,
    max_duration_s: float,
) -> None:
    checks = [
        (np.all((R >= 0) & (R <= 1)), "fast_fraction must lie in [0, 1]"),
        (np.all(m_star > 0), "one_rm_kg must be positive"),
        (np.all(m_w >= 0), "load_kg must be zero or positive"),
        (np.all((theta0 >= 0) & (theta0 < 180)), "knee_angle_deg must lie in [0, 180)"),
        (np.all(bm > 0), "body_mass_kg must be positive"),
        (np.all((L >= 0.1) & (L <= 1.0)), "limb_length_m must lie in [0.1, 1.0] m"),
        (np.all((r_l > 0) & (r_l < 0.5)), "moment_arm_ratio must lie in (0, 0.5)"),
        (np.all((gam >= 0) & (gam <= math.pi / 2)), "ramp_angle_rad must lie in [0, π/2]"),
        (np.all(m_c >= 0), "chair_mass_kg must be zero or positive"),
        (np.all((f_a > 0) & (f_a < 1)), "limb_mass_fraction must lie in (0, 1)"),
        (0 < dt_s <= 0.02, "dt_s must lie in (0, 0.02] s"),
        (max_duration_s > 0, "max_duration_s must be positive"),
    ]
    for ok, message in checks:
        if not ok:
            raise ModelError(f"simulate_batch: {message} (check the inputs)")


def _integrate_batch(
    consts: BatchConstants,
    phi0: NDArray[np.float64],
    scale_v: NDArray[np.float64],
    scale_l: NDArray[np.float64],
    failed: NDArray[np.bool_],
    one_rm_start: NDArray[np.float64],
    dt_s: float,
    max_duration_s: float,
) -> BatchTrajectory:
    """Fixed-step integration of the non-failed lifts; ended lifts are frozen, then dropped.

    A frozen lift (step 0) is parked at φ = 1, φ̇ = −1, where no end condition holds, so
    that the step's end test needs no mask; its samples are NaN until it is dropped.
    """
    N = failed.size
    n_max = math.ceil(max_duration_s / dt_s) + 1
    duration, phi_end = np.full(N, np.nan), np.full(N, np.nan)
    finished = np.zeros(N, dtype=bool)

    idx = np.flatnonzero(~failed)
    k = consts.take(idx)
    phi = phi0[idx].copy()
    s, c = np.sin(phi), np.cos(phi)
    w = np.zeros(idx.size)
    n = np.ones(idx.size)
    m = np.zeros(idx.size)
    cos_phi0 = c.copy()
    v_scale, z_scale = -2.0 * scale_v[idx], 2.0 * scale_l[idx]  # v = −2 sinφ φ̇ V, z = 2(c − c₀)L
    frozen: list[NDArray[np.intp]] = []  # global indices of frozen, not yet dropped lifts
    n_frozen = 0

    capacity = min(n_max, 256)
    v_buf = np.full((capacity, N), np.nan)
    z_buf = np.full((capacity, N), np.nan)
    v_buf[0, idx] = 0.0
    z_buf[0, idx] = 0.0
    step = 0
    while idx.size and step < n_max - 1:
        step += 1
        phi_old, w_old = phi, w
        phi, s, c, w, n, m = split_step(phi, s, c, w, n, m, k)
        if step >= capacity:
            v_buf, z_buf = _grow(v_buf), _grow(z_buf)
            capacity = v_buf.shape[0]
        locked = phi <= 0.0
        ended = locked | (w >= 0.0)
        v_buf[step, idx] = s * w * v_scale
        z_buf[step, idx] = (c - cos_phi0) * z_scale
        if ended.any():
            e = np.flatnonzero(ended)
            # fraction of the step at which φ = 0 (lock-out) or φ̇ = 0 (stall)
            lock = locked[e]
            frac = np.where(
                lock,
                phi_old[e] / (phi_old[e] - phi[e]),
                w_old[e] / (w_old[e] - w[e]),
            )
            frac = np.clip(frac, 0.0, 1.0)
            gi = idx[e]
            duration[gi] = (step - 1 + frac) * dt_s
            phi_end[gi] = np.where(lock, 0.0, phi_old[e] + frac * (phi[e] - phi_old[e]))
            finished[gi] = True
            k.freeze(e)  # parked until the next compaction
            phi[e], s[e], c[e], w[e] = 1.0, math.sin(1.0), math.cos(1.0), -1.0
            frozen.append(gi)
            n_frozen += e.size
        if frozen:
            dead = np.concatenate(frozen) if len(frozen) > 1 else frozen[0]
            v_buf[step, dead] = np.nan
            z_buf[step, dead] = np.nan
        if n_frozen > max(64, idx.size // 8) or n_frozen == idx.size:
            keep = np.flatnonzero(k.h != 0.0)
            idx, k = idx[keep], k.take(keep)
            phi, s, c, w, n, m = phi[keep], s[keep], c[keep], w[keep], n[keep], m[keep]
            cos_phi0, v_scale, z_scale = cos_phi0[keep], v_scale[keep], z_scale[keep]
            frozen, n_frozen = [], 0

    n_t = step + 1
    # numpy's stubs: an integer array times a float is floating[Any]; numpy makes it float64
    t_s: NDArray[np.float64] = np.arange(n_t) * dt_s  # type: ignore[assignment]
    v = np.ascontiguousarray(v_buf[:n_t].T)
    z = np.ascontiguousarray(z_buf[:n_t].T)
    peak_v, t_peak = _peaks(v, t_s, duration, failed)
    displacement = 2.0 * (np.cos(phi_end) - np.cos(phi0)) * scale_l
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_v = displacement / duration
    return BatchTrajectory(
        t_s=t_s,
        v_m_s=v,
        z_m=z,
        peak_velocity_m_s=peak_v,
        time_to_peak_s=t_peak,
        duration_s=duration,
        mean_velocity_m_s=mean_v,
        displacement_m=displacement,
        failed=failed,
        finished=finished,
        one_rm_at_start_kg=one_rm_start,
        dt_s=dt_s,
    )


def _grow(buf: NDArray[np.float64]) -> NDArray[np.float64]:
    out = np.full((2 * buf.shape[0], buf.shape[1]), np.nan)
    out[: buf.shape[0]] = buf
    return out


def _peaks(
    v: NDArray[np.float64],
    t_s: NDArray[np.float64],
    duration: NDArray[np.float64],
    failed: NDArray[np.bool_],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Peak velocity and its time: the parabola through the largest node and its neighbours.

    The right neighbour of a peak on the last node before the end is the end
    itself (velocity 0 at lock-out or stall).
    """
    N, n_t = v.shape
    peak, t_peak = np.full(N, np.nan), np.full(N, np.nan)
    ok = np.flatnonzero(~failed)
    if ok.size == 0:
        return peak, t_peak
    rows = v[ok]
    kk = np.argmax(np.where(np.isnan(rows), -np.inf, rows), axis=1)
    r = np.arange(ok.size)
    k0 = np.maximum(kk - 1, 0)
    k2 = np.minimum(kk + 1, n_t - 1)
    x0, x1 = t_s[k0], t_s[kk]
    y0, y1 = rows[r, k0], rows[r, kk]
    y2 = rows[r, k2]
    x2 = t_s[k2]
    after_end = np.isnan(y2) | (k2 == kk)
    end = duration[ok]
    x2 = np.where(after_end & np.isfinite(end), end, x2)
    y2 = np.where(after_end, 0.0, y2)
    # vertex of the parabola through the three points (non-uniform spacing)
    d0, d2 = x0 - x1, x2 - x1
    g0, g2 = (y0 - y1) / np.where(d0 == 0, 1.0, d0), (y2 - y1) / np.where(d2 == 0, 1.0, d2)
    curv = (g2 - g0) / np.where(d2 - d0 == 0, 1.0, d2 - d0)  # second divided difference
    slope = g0 - curv * d0  # derivative at x1 of the interpolating parabola
    valid = (curv < 0) & (kk > 0) & (d2 > 0) & (d0 < 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        off = np.where(valid, -slope / (2.0 * curv), 0.0)
    off = np.clip(off, np.where(valid, d0, 0.0), np.where(valid, d2, 0.0))
    peak[ok] = y1 + slope * off + curv * off * off
    t_peak[ok] = x1 + off
    return peak, t_peak


__all__ = [
    "BatchTrajectory",
    "LiftMetrics",
    "NondimensionalTrajectory",
    "Trajectory",
    "decoupling_time_s",
    "one_rm_at_start_angle_kg",
    "simulate",
    "simulate_batch",
    "simulate_nondimensional",
    "stack_acceleration_m_s2",
    "start_angle_one_rm_ratio",
]
