"""A second, independently written generator of phone recordings: a kinematic model.

:mod:`engine.synthetic` drives the thesis' muscle model; this module does not. Each
concentric phase is a parametrised velocity profile, so the signal pipeline is tested
against reps that no muscle model made (issue 11, item 7):

- **push**: from zero to the peak ``v_p`` (0.3-2.0 m/s) in the rise time ``t_p`` as
  ``v_p sin(pi t / (2 t_p))^p``; the shape exponent ``p`` >= 1 sets how abruptly it starts;
- **easing off**: after the peak the deceleration grows smoothly (smoothstep) to a level
  of 0.1-1 g and holds while the stack loses a fraction of its peak velocity;
- **coast**: the stack leaves the feet (the deceleration reaches g within
  :data:`DECOUPLE_S`) and decelerates at g to zero at the top (``MODEL.md``, lock-out
  paragraph: a real stack is not stopped at 15-45 g).

``t_p`` is solved so that the rep travels its drawn travel (0.25-0.6 m); where that would
need a rise time outside :data:`RISE_S`, the peak is moved instead. The lowering is its
own profile: a sine bump that lands on the stack pile at a small speed and stops within
:data:`LANDING_STOP_S` (a dead stop), or one that turns straight into the next push
(touch-and-go). Per rep, travel follows the start angle (+-4 deg, :data:`TRAVEL_PER_DEG_M`)
and the peak falls with fatigue (up to 4 % over the set).

The phone is its own model too: base orientation (face up or down, yaw, tilt), a slow
tilt change over the set, a rocking rotation during each rep about the phone's edge (so
the sensor also moves on a lever arm), handling (picked up / put
down: seconds of large, rotating, irregular motion), touchdown ringing of the plate,
per-axis gain (1-3 %) and offset errors, white and coloured (AR(1)) noise, optional
clipping at +-2 g, a true rate off the nominal one, Gaussian or uniform timestamp
jitter, Android-style batch delivery and dropped samples. The accelerometer sample ``k``
is the mean specific force over its sample interval ``[tau_k - T, tau_k]`` (exact: the
stack's velocity is a piecewise-linear table on a :data:`TRUTH_STEP_S` grid and the
difference of its values is the integral), gravity +g up, rotated into the phone's frame
by its orientation at the interval's middle; the gyroscope is the mean body rate over the
interval (the relative rotation between the interval's ends) plus bias and noise.

The returned :class:`KinematicSet` carries the attributes the writers of
:mod:`engine.synthetic_writers` read (``t_s``, ``acc_m_s2``, ``gravity_m_s2``,
``linear_acc_m_s2``, ``sample_rate_hz``, ``gyro_rad_s``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import integrate
from scipy import signal as sps
from scipy.spatial.transform import Rotation

from engine import domain

__all__ = [
    "NUISANCES",
    "RATE_BANDS",
    "SET_STYLES",
    "KinematicMotion",
    "KinematicPhone",
    "KinematicRep",
    "KinematicSet",
    "random_case",
    "synthesize_kinematic_set",
]

#: Gravity [m/s²] (MODEL.md), the model's.
G_M_S2 = domain.GRAVITY_M_S2
#: Step [s] of the stack's piecewise-linear velocity table (10 points per 500 Hz period).
TRUTH_STEP_S = 2e-4
#: Shortest and longest rise time [s] from the start of a push to its peak.
RISE_S = (0.2, 2.5)
#: Change of a rep's travel [m] per degree of start (knee) angle: d(2L cos phi)/d theta
#: = L sin(phi0) with MODEL.md's defaults L = 0.48 m and phi0 = (180 - 70)/2 = 55 deg.
TRAVEL_PER_DEG_M = (
    domain.LIMB_LENGTH_M * np.sin(np.radians((180.0 - domain.KNEE_ANGLE_DEG) / 2)) * np.pi / 180.0
)
#: Time [s] in which the deceleration rises to g when the stack leaves the feet.
DECOUPLE_S = 0.01
#: Step [s] of the central difference for the velocity of the sensor's lever arm.
LEVER_STEP_S = 1e-5
#: Time [s] in which a landing stack stops on the pile.
LANDING_STOP_S = 0.015
#: How a set is lifted: every rep from a dead stop, every rep touch-and-go (the set starts
#: with the stack held at the top), or the first rep from rest and the others touch-and-go.
SET_STYLES = ("rest", "touch_and_go", "mixed")
#: 1 g [m/s²] for the clipping range (ISO 80000-3).
STANDARD_GRAVITY = domain.STANDARD_GRAVITY_M_S2


@dataclass(frozen=True)
class KinematicMotion:
    """How the stack moves: the set's style, its reps and their variation.

    Attributes
    ----------
    style : str
        One of :data:`SET_STYLES`.
    n_reps : int
        Number of reps, partial ones included (>= 1).
    peak_velocity_m_s : float
        Peak velocity [m/s] of the first full rep (0.3-2.0); where the travel cannot give
        it a rise time within :data:`RISE_S`, the peak of a rise drawn near that bound.
    travel_m : float
        Travel [m] of a full rep at the nominal start angle (0.25-0.6).
    rise_shape : float
        Exponent ``p`` >= 1 of the push's ``sin^p`` rise [-].
    ease_off_fraction : float
        Fraction of the peak velocity lost before the coast at g [-] (0-1).
    ease_off_decel_g : float
        Deceleration [g] while the athlete eases off after the peak (0-1).
    ease_off_ramp_s : float
        Time [s] in which that deceleration builds up from 0 at the peak.
    fatigue : float
        Fractional fall of the peak from the first to the last rep [-] (<= 0.04).
    effort_jitter : float
        Standard deviation of each rep's peak around the fatigue line [-].
    start_angle_jitter_deg : float
        Half-width [deg] of the uniform per-rep start-angle variation.
    first_rest_s, rest_s, last_rest_s : tuple of float
        Ranges [s] of the rest before the first rep, between dead-stop reps, after the last.
    top_pause_s : tuple of float
        Range [s] of the pause at the top (touch-and-go sets: 0-0.3 s).
    top_pause_probability : float
        Probability of a pause at the top [-].
    eccentric_s : tuple of float
        Range [s] of a lowering's duration.
    landing_fraction : tuple of float
        Range of the lowering bump's phase at landing, ``c`` in ``sin(pi c t / T)`` [-]:
        below 1 the stack lands with speed, 1 lands it softly.
    bottom_m : tuple of float
        Range [m] of a touch-and-go turnaround's height above the pile.
    partial_reps : int
        Number of partial (failed) reps, placed at random (never the first).
    partial_fraction : tuple of float
        Range of a partial rep's travel as a fraction of a full one [-].
    handling : bool
        Whether the phone is put on the stack at the start and picked up at the end.
    handling_s : tuple of float
        Range [s] of each handling episode.
    """

    style: str = "rest"
    n_reps: int = 4
    peak_velocity_m_s: float = 0.9
    travel_m: float = 0.4
    rise_shape: float = 1.2
    ease_off_fraction: float = 0.4
    ease_off_decel_g: float = 0.4
    ease_off_ramp_s: float = 0.1
    fatigue: float = 0.02
    effort_jitter: float = 0.01
    start_angle_jitter_deg: float = 4.0
    first_rest_s: tuple[float, float] = (1.2, 2.5)
    rest_s: tuple[float, float] = (0.5, 3.0)
    last_rest_s: tuple[float, float] = (1.2, 2.5)
    top_pause_s: tuple[float, float] = (0.0, 0.8)
    top_pause_probability: float = 0.5
    eccentric_s: tuple[float, float] = (0.8, 1.8)
    landing_fraction: tuple[float, float] = (0.86, 0.97)
    bottom_m: tuple[float, float] = (0.005, 0.04)
    partial_reps: int = 0
    partial_fraction: tuple[float, float] = (0.2, 0.6)
    handling: bool = False
    handling_s: tuple[float, float] = (1.5, 4.0)

    def __post_init__(self) -> None:
        if self.style not in SET_STYLES:
            raise ValueError(f"style must be one of {SET_STYLES}, not {self.style!r}")
        if self.n_reps < 1 or not 0 <= self.partial_reps < self.n_reps:
            raise ValueError("need n_reps >= 1 and 0 <= partial_reps < n_reps")

    @classmethod
    def random(cls, rng: np.random.Generator, style: str | None = None) -> KinematicMotion:
        """A set drawn over the ranges of issue 11 (style at random unless given)."""
        style = style or str(rng.choice(SET_STYLES))
        tng = style != "rest"
        return cls(
            style=style,
            n_reps=int(rng.integers(3, 9) if tng else rng.integers(1, 7)),
            peak_velocity_m_s=float(rng.uniform(0.3, 2.0)),
            travel_m=float(rng.uniform(0.25, 0.6)),
            rise_shape=float(rng.uniform(1.0, 1.8)),
            ease_off_fraction=float(rng.uniform(0.2, 0.7)),
            ease_off_decel_g=float(rng.uniform(0.1, 1.0)),
            ease_off_ramp_s=float(rng.uniform(0.03, 0.25)),
            fatigue=float(rng.uniform(0.0, 0.04)),
            effort_jitter=float(rng.uniform(0.0, 0.015)),
            start_angle_jitter_deg=4.0,
            top_pause_s=(0.0, 0.3) if tng else (0.0, 1.0),
            top_pause_probability=float(rng.uniform(0.0, 1.0)),
        )


@dataclass(frozen=True)
class KinematicPhone:
    """What the phone, its mount and its app add to the stack's motion.

    Attributes
    ----------
    sample_rate_hz : float
        Nominal rate [Hz] (what the app claims).
    rate_error : float
        Relative error of the true rate [-] (-0.013: 98.7 Hz for "100 Hz").
    face_down : bool
        Phone lying on its screen.
    tilt_deg : float
        Tilt [deg] of the phone from lying flat, about a random horizontal axis.
    tilt_drift_deg : float
        Slow tilt change [deg] over the whole recording.
    rep_rotation_deg : float
        Largest rocking rotation [deg] during a rep (each rep draws up to this).
    rotation_residual : float
        Fraction of each rep's rocking left as a lasting change (the phone slid) [-].
    pivot_m : float
        Distance [m] from the sensor to the point the phone rocks about (its edge on the
        plate): rocking and tilt changes then also move the sensor (lever arm).
    gyro : bool
        Whether the export carries a gyroscope.
    gyro_bias_rad_s, gyro_noise_rad_s : float
        Gyroscope bias magnitude (random direction) and white noise per axis [rad/s].
    gain_error : float
        Largest per-axis gain error [-] (each axis draws within +-).
    offset_m_s2 : float
        Largest per-axis offset [m/s²] (each axis draws within +-).
    noise_density_ug : float
        White-noise density [µg/sqrt(Hz)]; the per-sample sigma grows with the rate.
    coloured_m_s2 : float
        Standard deviation [m/s²] of the AR(1) (coloured) noise per axis.
    coloured_tau_s : float
        Correlation time [s] of the coloured noise.
    ringing_m_s2, ringing_hz, ringing_decay_s : float
        Initial acceleration [m/s²], frequency [Hz] and decay time [s] of the plate's
        ringing after each landing.
    clip_g : float or None
        Accelerometer range [g] per axis (e.g. 2.0), None for no clipping.
    jitter : str
        Timestamp jitter kind, ``"gaussian"`` (sigma) or ``"uniform"`` (half-width).
    jitter_fraction : float
        Jitter as a fraction of the period [-] (up to 0.3).
    batch : int
        Largest Android-style batch (>= 2 delivers the samples in bursts stamped at
        delivery, :data:`BATCH_SPACING_S` apart); 0 or 1: no batching.
    batch_latency_s : float
        Largest delivery latency [s] of a batch after its last sample.
    drop_fraction : float
        Fraction of samples dropped [-] (single drops and short gaps).
    gravity_removal_error_m_s2 : float
        Error [m/s²] of the app's own gravity estimate (without-gravity exports).
    """

    sample_rate_hz: float = 100.0
    rate_error: float = 0.0
    face_down: bool = False
    tilt_deg: float = 8.0
    tilt_drift_deg: float = 0.0
    rep_rotation_deg: float = 0.0
    rotation_residual: float = 0.2
    pivot_m: float = 0.0
    gyro: bool = True
    gyro_bias_rad_s: float = 0.005
    gyro_noise_rad_s: float = 0.004
    gain_error: float = 0.02
    offset_m_s2: float = 0.08
    noise_density_ug: float = 300.0
    coloured_m_s2: float = 0.01
    coloured_tau_s: float = 2.0
    ringing_m_s2: float = 3.0
    ringing_hz: float = 22.0
    ringing_decay_s: float = 0.05
    clip_g: float | None = None
    jitter: str = "gaussian"
    jitter_fraction: float = 0.05
    batch: int = 0
    batch_latency_s: float = 0.004
    drop_fraction: float = 0.0
    gravity_removal_error_m_s2: float = 0.02

    @property
    def true_rate_hz(self) -> float:
        """The rate [Hz] the sensor really samples at."""
        return self.sample_rate_hz * (1.0 + self.rate_error)

    @classmethod
    def ideal(cls, sample_rate_hz: float = 100.0) -> KinematicPhone:
        """A perfect phone lying flat: no noise, offsets, gain, ringing, jitter or rotation."""
        return cls(
            sample_rate_hz=sample_rate_hz,
            tilt_deg=0.0,
            gyro_bias_rad_s=0.0,
            gyro_noise_rad_s=0.0,
            gain_error=0.0,
            offset_m_s2=0.0,
            noise_density_ug=0.0,
            coloured_m_s2=0.0,
            ringing_m_s2=0.0,
            jitter_fraction=0.0,
            gravity_removal_error_m_s2=0.0,
        )

    @classmethod
    def random(
        cls, rng: np.random.Generator, sample_rate_hz: float | None = None
    ) -> KinematicPhone:
        """Everyday artifacts at a rate drawn from :data:`RATE_BANDS` (unless given)."""
        if sample_rate_hz is None:
            band = RATE_BANDS[str(rng.choice(list(RATE_BANDS)))]
            sample_rate_hz = float(rng.choice(band))
        return cls(
            sample_rate_hz=sample_rate_hz,
            rate_error=float(rng.uniform(-0.003, 0.003)),
            face_down=bool(rng.random() < 0.3),
            tilt_deg=float(rng.uniform(0.0, 30.0)),
            tilt_drift_deg=float(rng.uniform(0.0, 3.0)),
            rep_rotation_deg=float(rng.uniform(0.0, 3.0)),
            rotation_residual=float(rng.uniform(0.0, 0.3)),
            pivot_m=float(rng.uniform(0.0, 0.08)),
            gyro=bool(rng.random() < 0.5),
            gyro_bias_rad_s=float(rng.uniform(0.0, 0.02)),
            gyro_noise_rad_s=float(rng.uniform(0.001, 0.01)),
            gain_error=float(rng.uniform(0.01, 0.03)),
            offset_m_s2=float(rng.uniform(0.02, 0.15)),
            noise_density_ug=float(rng.uniform(150.0, 1000.0)),
            coloured_m_s2=float(rng.uniform(0.0, 0.03)),
            coloured_tau_s=float(rng.uniform(0.5, 5.0)),
            ringing_m_s2=float(rng.uniform(0.5, 6.0)),
            ringing_hz=float(rng.uniform(12.0, 45.0)),
            ringing_decay_s=float(rng.uniform(0.02, 0.1)),
            jitter=str(rng.choice(["gaussian", "uniform"])),
            jitter_fraction=float(rng.uniform(0.0, 0.1)),
            gravity_removal_error_m_s2=float(rng.uniform(0.0, 0.04)),
        )


#: Nominal rates [Hz] by band, as the benchmark groups them.
RATE_BANDS: dict[str, tuple[float, ...]] = {
    "25-60 Hz": (25.0, 30.0, 50.0, 60.0),
    "100 Hz": (100.0,),
    "200 Hz": (200.0,),
    "400-500 Hz": (400.0, 416.0, 450.0, 500.0),
}
#: Spacing [s] of the stamps within a delivered batch ("nearly equal").
BATCH_SPACING_S = 5e-5


@dataclass(frozen=True)
class KinematicRep:
    """The truth of one concentric phase, in the recording's time.

    Attributes
    ----------
    start_s : float
        Upward zero crossing [s] of the stack's true velocity.
    end_s : float
        Where the velocity returns to 0 [s] after the coast.
    peak_velocity_m_s : float
        Largest velocity [m/s].
    time_to_peak_s : float
        Time [s] from ``start_s`` to the peak.
    mean_velocity_m_s : float
        Mean concentric velocity [m/s], travel / duration.
    displacement_m : float
        Travel [m].
    duration_s : float
        ``end_s - start_s`` [s].
    start_kind : str
        ``"rest"`` or ``"touch_and_go"``.
    partial : bool
        A push that stopped short of the travel and went back down.
    clipped : bool
        Whether a clipped accelerometer sample falls in the rep.
    rotation_deg : float
        Largest rocking rotation [deg] of the phone during the rep.
    """

    start_s: float
    end_s: float
    peak_velocity_m_s: float
    time_to_peak_s: float
    mean_velocity_m_s: float
    displacement_m: float
    duration_s: float
    start_kind: str
    partial: bool
    clipped: bool = False
    rotation_deg: float = 0.0


@dataclass(frozen=True, eq=False)
class KinematicSet:
    """A kinematic set: the truth and what the phone recorded.

    Attributes
    ----------
    motion, phone : KinematicMotion, KinematicPhone
        The knobs it was made with.
    reps : tuple of KinematicRep
        The true concentric phases, partial ones included.
    truth_t_s, truth_v_m_s : numpy.ndarray
        The stack's true velocity [m/s], piecewise linear on a :data:`TRUTH_STEP_S` grid,
        in the recording's time [s].
    t_s : numpy.ndarray, shape (N,)
        The export's timestamps [s] (jittered, batched, drops removed), from 0.
    acc_m_s2 : numpy.ndarray, shape (N, 3)
        Measured specific force [m/s²] in the phone's axes, with gravity.
    gravity_m_s2 : numpy.ndarray, shape (N, 3)
        The app's estimate of gravity (+g up) in the phone's axes [m/s²], per sample.
    gyro_rad_s : numpy.ndarray or None, shape (N, 3)
        Measured angular rate [rad/s] in the phone's axes; None without a gyroscope.
    sample_times_s : numpy.ndarray, shape (N,)
        When each sample's interval really ended [s], in the recording's time.
    orientation : scipy.spatial.transform.Rotation
        The phone's orientation (phone to world) at the middle of each sample's interval.
    """

    motion: KinematicMotion
    phone: KinematicPhone
    reps: tuple[KinematicRep, ...]
    truth_t_s: NDArray[np.float64] = field(repr=False)
    truth_v_m_s: NDArray[np.float64] = field(repr=False)
    t_s: NDArray[np.float64] = field(repr=False)
    acc_m_s2: NDArray[np.float64] = field(repr=False)
    gravity_m_s2: NDArray[np.float64] = field(repr=False)
    gyro_rad_s: NDArray[np.float64] | None = field(repr=False)
    sample_times_s: NDArray[np.float64] = field(repr=False)
    orientation: Rotation = field(repr=False)

    @property
    def sample_rate_hz(self) -> float:
        """The nominal rate [Hz] (the app's claim; the true one is ``phone.true_rate_hz``)."""
        return self.phone.sample_rate_hz

    @property
    def linear_acc_m_s2(self) -> np.ndarray:
        """What an app that removes gravity writes (with its own estimate of gravity)."""
        return self.acc_m_s2 - self.gravity_m_s2


# --- the stack's motion ---------------------------------------------------------------


@dataclass(frozen=True)
class _Plan:
    """One rep as drawn: how it starts, how far and how fast it goes."""

    start_kind: str
    partial: bool
    travel_m: float
    peak_m_s: float
    bottom_m: float


def _smoothstep(u: np.ndarray) -> np.ndarray:
    w: NDArray[np.float64] = np.clip(u, 0.0, 1.0)
    return w * w * (3 - 2 * w)


def _after_peak(peak: float, motion: KinematicMotion) -> np.ndarray:
    """Velocity [m/s] after the peak on the truth grid, to its first zero (included, 0).

    The deceleration grows smoothly to ``ease_off_decel_g`` g in ``ease_off_ramp_s``, holds
    until the stack has lost ``ease_off_fraction`` of its peak, then the feet let go: within
    :data:`DECOUPLE_S` it reaches g, and the stack coasts at g to zero.
    """
    decel = motion.ease_off_decel_g * G_M_S2
    lost = motion.ease_off_fraction * peak
    ramp = min(motion.ease_off_ramp_s, 2.0 * lost / decel)  # the ramp alone loses decel*ramp/2
    hold = (lost - decel * ramp / 2) / decel
    coast_v = peak - lost - (decel + G_M_S2) / 2 * DECOUPLE_S
    total = ramp + hold + DECOUPLE_S + max(coast_v, 0.0) / G_M_S2
    tau = np.arange(0, int(np.ceil(total / TRUTH_STEP_S)) + 3) * TRUTH_STEP_S
    a = decel * _smoothstep(tau / ramp) if ramp > 0 else np.full(tau.size, decel)
    a += (G_M_S2 - decel) * _smoothstep((tau - ramp - hold) / DECOUPLE_S)
    v = peak - np.concatenate(([0.0], np.cumsum((a[1:] + a[:-1]) / 2) * TRUTH_STEP_S))
    stop = int(np.argmax(v <= 0.0)) if np.any(v <= 0.0) else v.size - 1
    v = v[1 : stop + 1].copy()
    v[-1] = 0.0
    return v


def _rise_integral(shape: float) -> float:
    return float(integrate.quad(lambda u: np.sin(np.pi * u / 2) ** shape, 0.0, 1.0)[0])


def _rise_time(peak: float, travel: float, motion: KinematicMotion) -> float:
    """Rise time [s] for which a push to ``peak`` [m/s] travels ``travel`` [m] in all."""
    after = _after_peak(peak, motion)
    return (travel - float(after.sum()) * TRUTH_STEP_S) / (peak * _rise_integral(motion.rise_shape))


def _peak_for_rise(travel: float, rise_s: float, motion: KinematicMotion) -> float:
    """The peak [m/s] whose push travels ``travel`` [m] with a rise of ``rise_s`` [s]."""
    a, b = 0.05, 4.0  # the rise time falls as the peak grows
    for _ in range(50):
        mid = 0.5 * (a + b)
        a, b = (mid, b) if _rise_time(mid, travel, motion) > rise_s else (a, mid)
    return 0.5 * (a + b)


def _feasible_peak(
    peak: float, travel: float, motion: KinematicMotion, rng: np.random.Generator
) -> float:
    """``peak`` [m/s], or where its rise time would fall outside :data:`RISE_S` the peak of
    a rise drawn near the bound crossed (a fast rep needs travel to coast in)."""
    lo, hi = RISE_S
    rise = _rise_time(peak, travel, motion)
    if lo <= rise <= hi:
        return peak
    target = rng.uniform(lo, lo + 0.3) if rise < lo else rng.uniform(hi - 1.0, hi)
    return _peak_for_rise(travel, target, motion)


def _concentric(plan: _Plan, motion: KinematicMotion) -> tuple[np.ndarray, float]:
    """Velocity [m/s] of one push on the truth grid (after its start) and its peak [m/s].

    The rise time is solved for the planned travel; where it falls outside :data:`RISE_S`
    (a rep whose travel or effort varied too far from the set's) it is held at the bound
    and the peak moved.
    """
    peak = plan.peak_m_s
    rise = _rise_time(peak, plan.travel_m, motion)
    lo, hi = RISE_S
    if not lo <= rise <= hi:
        rise = min(max(rise, lo), hi)
        peak = _peak_for_rise(plan.travel_m, rise, motion)
    n_rise = max(2, round(rise / TRUTH_STEP_S))
    u = np.arange(1, n_rise + 1) / n_rise
    v = np.concatenate(
        [peak * np.sin(np.pi * u / 2) ** motion.rise_shape, _after_peak(peak, motion)]
    )
    return v, peak


def _lowering(drop_m: float, duration_s: float, landing: float, touch_and_go: bool) -> np.ndarray:
    """Velocity [m/s] of a lowering by ``drop_m`` over about ``duration_s``, after its start.

    Touch-and-go: a whole sine bump, so it turns with an upward acceleration into the
    next push. Dead stop: the bump cut at phase ``landing`` < 1, so the stack meets the
    pile with speed and stops within :data:`LANDING_STOP_S` (a raised cosine).
    """
    c = 1.0 if touch_and_go else landing
    stop_s = 0.0 if touch_and_go else LANDING_STOP_S
    n = max(2, round(duration_s / TRUTH_STEP_S))
    duration_s = n * TRUTH_STEP_S
    speed = drop_m / (
        duration_s * (1.0 - np.cos(np.pi * c)) / (np.pi * c) + np.sin(np.pi * c) * stop_s / 2
    )
    v: NDArray[np.float64] = -speed * np.sin(np.pi * c * np.arange(1, n + 1) / n)
    if stop_s:
        m = round(stop_s / TRUTH_STEP_S)
        v = np.concatenate([v, v[-1] * (1 + np.cos(np.pi * np.arange(1, m + 1) / m)) / 2])
    v[-1] = 0.0
    return v * (-drop_m / _travel(v))  # exact on the piecewise-linear table


def _travel(v: np.ndarray) -> float:
    """Travel [m] of a piece of the table that starts after a 0 (trapezoids are exact)."""
    return float((np.sum(v) - v[-1] / 2) * TRUTH_STEP_S)


def _plans(motion: KinematicMotion, rng: np.random.Generator) -> list[_Plan]:
    n = motion.n_reps
    kinds = {
        "rest": ["rest"] * n,
        "touch_and_go": ["touch_and_go"] * n,
        "mixed": ["rest"] + ["touch_and_go"] * (n - 1),
    }[motion.style]
    partial = np.zeros(n, dtype=bool)
    if motion.partial_reps:
        partial[rng.choice(np.arange(1, n), size=motion.partial_reps, replace=False)] = True
    # the set's peak, moved where its travel cannot give it a plausible rise time
    base = _feasible_peak(motion.peak_velocity_m_s, motion.travel_m, motion, rng)
    plans = []
    for i in range(n):
        fatigue = motion.fatigue * (i / (n - 1) if n > 1 else 0.0)
        peak = base * (1 - fatigue) * (1 + motion.effort_jitter * rng.normal())
        angle = rng.uniform(-1.0, 1.0) * motion.start_angle_jitter_deg
        travel = motion.travel_m + TRAVEL_PER_DEG_M * angle
        if partial[i]:
            travel *= rng.uniform(*motion.partial_fraction)
            peak *= rng.uniform(0.3, 0.7)
        bottom = rng.uniform(*motion.bottom_m) if kinds[i] == "touch_and_go" else 0.0
        plans.append(_Plan(kinds[i], bool(partial[i]), float(travel), float(peak), float(bottom)))
    return plans


@dataclass(frozen=True)
class _Stack:
    """The stack's velocity table and where its reps and landings are on it."""

    v: np.ndarray
    reps: list[tuple[int, int, _Plan]]
    landings_s: list[float]
    handling_s: tuple[float, float]


def _stack_motion(motion: KinematicMotion, rng: np.random.Generator) -> _Stack:
    """Concatenate rests, pushes, pauses and lowerings into one velocity table."""
    plans = _plans(motion, rng)
    pieces: list[np.ndarray] = [np.zeros(1)]
    n_done = 1
    reps: list[tuple[int, int, _Plan]] = []
    landings: list[float] = []

    def add(v: np.ndarray) -> None:
        nonlocal n_done
        pieces.append(v)
        n_done += v.size

    def rest(seconds: float) -> None:
        add(np.zeros(max(1, round(seconds / TRUTH_STEP_S))))

    handling = rng.uniform(*motion.handling_s, size=2) if motion.handling else np.zeros(2)
    rest(handling[0] + rng.uniform(*motion.first_rest_s))
    if plans[0].start_kind == "touch_and_go":  # held at the top: lower into the first rep
        add(_lowering(motion.travel_m, rng.uniform(*motion.eccentric_s), 1.0, True))
    for i, plan in enumerate(plans):
        start = n_done - 1
        v, peak = _concentric(plan, motion)
        add(v)
        reps.append((start, n_done - 1, replace(plan, peak_m_s=peak)))
        top = plan.bottom_m + _travel(v)
        if rng.random() < motion.top_pause_probability:
            rest(rng.uniform(*motion.top_pause_s))
        after = plans[i + 1] if i + 1 < len(plans) else None
        tng = after is not None and after.start_kind == "touch_and_go"
        bottom = after.bottom_m if tng and after is not None else 0.0
        landing = float(rng.uniform(*motion.landing_fraction))
        add(_lowering(top - bottom, rng.uniform(*motion.eccentric_s), landing, tng))
        if not tng:
            landings.append(n_done * TRUTH_STEP_S)
            last = after is None
            rest(rng.uniform(*(motion.last_rest_s if last else motion.rest_s)))
    rest(handling[1])
    v = np.concatenate(pieces)
    end_s = (v.size - 1) * TRUTH_STEP_S
    span = (float(handling[0]), float(end_s - handling[1])) if motion.handling else (0.0, end_s)
    return _Stack(v=v, reps=reps, landings_s=landings, handling_s=span)


# --- the phone --------------------------------------------------------------------------


def _random_horizontal(rng: np.random.Generator) -> np.ndarray:
    angle = rng.uniform(0.0, 2 * np.pi)
    return np.array([np.cos(angle), np.sin(angle), 0.0])


def _random_unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


@dataclass(frozen=True)
class _PhonePath:
    """The phone's own motion: a world-frame rotation vector and a handling velocity."""

    rotvec: Callable[[np.ndarray], np.ndarray]
    velocity: Callable[[np.ndarray], np.ndarray]
    base: Rotation
    rep_rotation_deg: list[float]


def _phone_path(
    stack: _Stack, motion: KinematicMotion, phone: KinematicPhone, rng: np.random.Generator
) -> _PhonePath:
    end_s = (stack.v.size - 1) * TRUTH_STEP_S
    base = Rotation.from_rotvec(np.radians(phone.tilt_deg) * _random_horizontal(rng))
    base = base * Rotation.from_euler("z", rng.uniform(0.0, 2 * np.pi))
    if phone.face_down:
        base = base * Rotation.from_euler("x", np.pi)
    drift_axis = _random_horizontal(rng) * np.radians(phone.tilt_drift_deg) / max(end_s, 1e-9)
    # rocking over each rep's push and lowering; part of it stays (the phone slid)
    rocks = []
    for start, stop, _ in stack.reps:
        t0, t1 = start * TRUTH_STEP_S, stop * TRUTH_STEP_S + 0.6
        angle = np.radians(rng.uniform(0.0, phone.rep_rotation_deg))
        rocks.append((t0, t1, angle * _random_horizontal(rng), phone.rotation_residual))
    h0, h1 = stack.handling_s
    hand = motion.handling
    grab = [_random_unit(rng) * np.radians(rng.uniform(30.0, 120.0)) for _ in range(2)]
    wobble = [rng.normal(scale=0.4, size=(4, 3)) for _ in range(2)]
    wobble_hz = [rng.uniform(0.5, 3.0, size=4) for _ in range(2)]
    shake = [rng.uniform(0.5, 3.0, size=(5, 3)) for _ in range(2)]  # [m/s²] per term
    shake_hz = [rng.uniform(0.5, 4.0, size=(5, 1)) for _ in range(2)]
    shake_phase = [rng.uniform(0.0, 2 * np.pi, size=(5, 3)) for _ in range(2)]

    def episodes(t: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, int]]:
        """(mask, u in [0, 1], episode) of the put-down at the start and the pick-up."""
        if not hand:
            return []
        first = t < h0
        last = t > h1
        return [
            (first, t[first] / max(h0, 1e-9), 0),
            (last, (t[last] - h1) / max(end_s - h1, 1e-9), 1),
        ]

    # the sensor sits off the pivot: mostly sideways in the plate's plane, a little above
    lever = _random_horizontal(rng) * phone.pivot_m + np.array([0.0, 0.0, 0.004])

    def rocking(t: np.ndarray) -> np.ndarray:
        r: NDArray[np.float64] = t[:, None] * drift_axis[None, :]
        for t0, t1, axis, keep in rocks:
            u = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
            r += (
                axis[None, :]
                * ((1 - keep) * np.sin(np.pi * u) ** 2 + keep * _smoothstep(u))[:, None]
            )
        return r

    def rotvec(t: np.ndarray) -> np.ndarray:
        r = rocking(t)
        for mask, u, k in episodes(t):
            toward = (1 - _smoothstep(u)) if k == 0 else _smoothstep(u)
            window = np.sin(np.pi * u) ** 2
            wob = np.sin(2 * np.pi * wobble_hz[k][None, :] * (u[:, None] * 3.0)) @ wobble[k]
            r[mask] += toward[:, None] * grab[k][None, :] + window[:, None] * wob
        return r

    def velocity(t: np.ndarray) -> np.ndarray:
        v = np.zeros((t.size, 3))
        for mask, u, k in episodes(t):
            tt = t[mask]
            window = np.sin(np.pi * u) ** 2
            # accelerations of a few m/s² at 0.5-4 Hz: velocity amplitude a / (2 pi f)
            waves = np.sin(
                2 * np.pi * shake_hz[k][:, :, None] * tt[None, None, :] + shake_phase[k][:, :, None]
            )
            amp = shake[k] / (2 * np.pi * shake_hz[k])
            v[mask] = window[:, None] * np.einsum("kc,kcn->nc", amp, waves)
        if phone.pivot_m > 0:  # the lever's velocity, d/dt of R(t) d0 (central difference)
            h = LEVER_STEP_S
            ahead = Rotation.from_rotvec(rocking(t + h)).apply(lever)
            behind = Rotation.from_rotvec(rocking(t - h)).apply(lever)
            v += (ahead - behind) / (2 * h)
        return v

    rep_deg = [float(np.degrees(np.linalg.norm(axis))) for _, _, axis, _ in rocks]
    return _PhonePath(rotvec=rotvec, velocity=velocity, base=base, rep_rotation_deg=rep_deg)


def _ringing(t: np.ndarray, landings_s: list[float], phone: KinematicPhone) -> np.ndarray:
    """Vertical velocity [m/s] of the plate's ringing: starts and ends at 0, initial
    acceleration ``ringing_m_s2`` (a damped sine of the velocity, so no net velocity)."""
    out = np.zeros_like(t)
    if phone.ringing_m_s2 <= 0:
        return out
    omega = 2 * np.pi * phone.ringing_hz
    for t_l in landings_s:
        dt = t - t_l
        on = (dt > 0) & (dt < 10 * phone.ringing_decay_s)
        out[on] += (
            phone.ringing_m_s2
            / omega
            * np.exp(-dt[on] / phone.ringing_decay_s)
            * np.sin(omega * dt[on])
        )
    return out


def _sample_times(duration_s: float, phone: KinematicPhone, rng: np.random.Generator) -> np.ndarray:
    """When each sample's interval ends [s] on the true clock, drops removed."""
    period = 1.0 / phone.true_rate_hz
    first = period * rng.uniform(1.0, 2.0)
    tau = first + period * np.arange(int((duration_s - first) / period))
    if phone.drop_fraction > 0:
        # half single drops, half gaps of 2-6 samples
        keep = rng.random(tau.size) >= phone.drop_fraction / 2
        n_gaps = rng.binomial(tau.size, phone.drop_fraction / 2 / 4)
        for start in rng.integers(1, tau.size - 8, size=n_gaps):
            keep[start : start + rng.integers(2, 7)] = False
        keep[0] = True
        tau = tau[keep]
    return tau


def _stamps(tau: np.ndarray, phone: KinematicPhone, rng: np.random.Generator) -> np.ndarray:
    """The timestamps the app writes for samples that really ended at ``tau`` [s]."""
    period = 1.0 / phone.true_rate_hz
    if phone.batch >= 2:
        # bursts: each batch stamped at its delivery, a little after its last sample
        sizes = rng.integers(2, phone.batch + 1, size=tau.size)
        edges = np.cumsum(sizes)
        edges = edges[edges < tau.size]
        batch_of = np.searchsorted(edges, np.arange(tau.size), side="right")
        last = np.append(edges, tau.size) - 1
        delivery = tau[last] + rng.uniform(0.0, phone.batch_latency_s, size=last.size)
        within = np.arange(tau.size) - np.concatenate(([0], edges))[batch_of]
        stamps = delivery[batch_of] + within * BATCH_SPACING_S
        return np.maximum.accumulate(stamps)
    width = phone.jitter_fraction * period
    if phone.jitter == "uniform":
        noise = rng.uniform(-width, width, size=tau.size)
    else:
        noise = rng.normal(scale=width, size=tau.size) if width > 0 else np.zeros(tau.size)
    return np.sort(tau + noise)  # an app stamps in delivery order: stamps never run back


def _interval_mean(table: np.ndarray, t1: np.ndarray, period: float) -> np.ndarray:
    """Mean acceleration [m/s²] over ``[t1 - period, t1]`` of a velocity table [m/s]: the
    difference of its piecewise-linear values, so exactly the integral over the interval."""
    grid = np.arange(table.size) * TRUTH_STEP_S
    v1: NDArray[np.float64] = np.interp(t1, grid, table, right=0.0)
    v0: NDArray[np.float64] = np.interp(t1 - period, grid, table, left=0.0, right=0.0)
    return (v1 - v0) / period


def synthesize_kinematic_set(
    motion: KinematicMotion | None = None,
    phone: KinematicPhone | None = None,
    *,
    rng: np.random.Generator | None = None,
) -> KinematicSet:
    """Make a set with the kinematic model and the phone's recording of it.

    Parameters
    ----------
    motion : KinematicMotion, optional
        The stack's motion; default :class:`KinematicMotion` ().
    phone : KinematicPhone, optional
        The phone's artifacts; default :class:`KinematicPhone` ().
    rng : numpy.random.Generator, optional
        The one source of randomness; ``np.random.default_rng(0)`` if omitted.

    Returns
    -------
    KinematicSet
    """
    motion = motion or KinematicMotion()
    phone = phone or KinematicPhone()
    rng = rng if rng is not None else np.random.default_rng(0)
    stack = _stack_motion(motion, rng)
    path = _phone_path(stack, motion, phone, rng)
    duration_s = (stack.v.size - 1) * TRUTH_STEP_S
    period = 1.0 / phone.true_rate_hz
    tau = _sample_times(duration_s, phone, rng)
    n = tau.size

    def phone_velocity(t: np.ndarray) -> np.ndarray:  # the phone's motion beyond the stack's
        v = path.velocity(t)
        v[:, 2] += _ringing(t, stack.landings_s, phone)
        return v

    acc_world = (phone_velocity(tau) - phone_velocity(tau - period)) / period
    acc_world[:, 2] += _interval_mean(stack.v, tau, period) + G_M_S2
    mid = Rotation.from_rotvec(path.rotvec(tau - period / 2)) * path.base
    specific = mid.inv().apply(acc_world)
    gravity_true = mid.inv().apply(np.array([0.0, 0.0, G_M_S2]))

    gain = 1.0 + rng.uniform(-1.0, 1.0, size=3) * phone.gain_error
    offset = rng.uniform(-1.0, 1.0, size=3) * phone.offset_m_s2
    sigma = phone.noise_density_ug * 1e-6 * STANDARD_GRAVITY * np.sqrt(phone.sample_rate_hz / 2)
    white = rng.normal(scale=sigma, size=(n, 3)) if sigma > 0 else np.zeros((n, 3))
    coloured = np.zeros((n, 3))
    if phone.coloured_m_s2 > 0:
        alpha = np.exp(-period / phone.coloured_tau_s)
        drive = rng.normal(scale=phone.coloured_m_s2 * np.sqrt(1 - alpha**2), size=(n, 3))
        coloured = sps.lfilter([1.0], [1.0, -alpha], drive, axis=0)
    acc = specific * gain + offset + white + coloured
    clipped = np.zeros(n, dtype=bool)
    if phone.clip_g is not None:
        limit = phone.clip_g * STANDARD_GRAVITY
        clipped = np.any(np.abs(acc) >= limit, axis=1)
        acc = np.clip(acc, -limit, limit)
    removal = _random_unit(rng) * phone.gravity_removal_error_m_s2
    gravity = gravity_true * gain + offset + removal

    gyro = None
    if phone.gyro:
        before = Rotation.from_rotvec(path.rotvec(tau - period)) * path.base
        after = Rotation.from_rotvec(path.rotvec(tau)) * path.base
        rate = (before.inv() * after).as_rotvec() / period
        bias = _random_unit(rng) * phone.gyro_bias_rad_s
        gyro = rate + bias + rng.normal(scale=phone.gyro_noise_rad_s, size=(n, 3))

    stamps = _stamps(tau, phone, rng)
    # the recording's time: stamps from their first, true times shifted by the mean lag
    shift = stamps[0] - float(np.mean(stamps - tau))
    truth_t = np.arange(stack.v.size) * TRUTH_STEP_S - shift
    reps = tuple(
        _rep_truth(stack.v, start, stop, plan, truth_t, tau - shift, clipped, deg)
        for (start, stop, plan), deg in zip(stack.reps, path.rep_rotation_deg, strict=True)
    )
    return KinematicSet(
        motion=motion,
        phone=phone,
        reps=reps,
        truth_t_s=truth_t,
        truth_v_m_s=stack.v,
        t_s=stamps - stamps[0],
        acc_m_s2=acc,
        gravity_m_s2=gravity,
        gyro_rad_s=gyro,
        sample_times_s=tau - shift,
        orientation=mid,
    )


def _rep_truth(
    v: np.ndarray,
    start: int,
    stop: int,
    plan: _Plan,
    truth_t: np.ndarray,
    sample_t: np.ndarray,
    clipped: np.ndarray,
    rotation_deg: float,
) -> KinematicRep:
    piece = v[start : stop + 1]
    peak = int(np.argmax(piece))
    travel = float(np.sum(piece[1:] + piece[:-1]) * TRUTH_STEP_S / 2)  # exact: linear table
    duration = (stop - start) * TRUTH_STEP_S
    t0, t1 = float(truth_t[start]), float(truth_t[stop])
    inside = (sample_t > t0) & (sample_t <= t1 + 0.1)
    return KinematicRep(
        start_s=t0,
        end_s=t1,
        peak_velocity_m_s=float(piece[peak]),
        time_to_peak_s=peak * TRUTH_STEP_S,
        mean_velocity_m_s=travel / duration,
        displacement_m=travel,
        duration_s=duration,
        start_kind=plan.start_kind,
        partial=plan.partial,
        clipped=bool(np.any(clipped[inside])),
        rotation_deg=rotation_deg,
    )


# --- nuisance classes -------------------------------------------------------------------


def _case(
    motion: dict[str, object] | None = None,
    phone: dict[str, Callable[[np.random.Generator], object]] | None = None,
    style: str = "rest",
) -> Callable[[np.random.Generator], tuple[KinematicMotion, KinematicPhone]]:
    def draw(rng: np.random.Generator) -> tuple[KinematicMotion, KinematicPhone]:
        m = KinematicMotion.random(rng, style=style)
        p = KinematicPhone.random(rng)
        # the fields a nuisance class sets are data, so their types are not known here
        motion_fields: dict[str, Any] = {
            k: (f(rng) if callable(f) else f) for k, f in (motion or {}).items()
        }
        phone_fields: dict[str, Any] = {k: f(rng) for k, f in (phone or {}).items()}
        m = replace(m, **motion_fields)
        p = replace(p, **phone_fields)
        return m, p

    return draw


#: Named nuisance classes: each draws everyday artifacts (:meth:`KinematicPhone.random`,
#: :meth:`KinematicMotion.random`) with one nuisance turned up.
NUISANCES: dict[str, Callable[[np.random.Generator], tuple[KinematicMotion, KinematicPhone]]] = {
    "plain": _case(),
    "touch_and_go": _case(style="touch_and_go"),
    "mixed": _case(style="mixed"),
    "partial": _case(
        motion={"partial_reps": 1, "n_reps": lambda r: int(r.integers(3, 7))},
        style="rest",
    ),
    "handling": _case(motion={"handling": True}),
    "rotation": _case(
        phone={
            "rep_rotation_deg": lambda r: float(r.uniform(10.0, 30.0)),
            "tilt_drift_deg": lambda r: float(r.uniform(2.0, 10.0)),
        }
    ),
    "clipping": _case(
        motion={"landing_fraction": (0.75, 0.85)},
        phone={"clip_g": lambda r: 2.0, "ringing_m_s2": lambda r: float(r.uniform(4.0, 10.0))},
    ),
    "jitter": _case(phone={"jitter_fraction": lambda r: float(r.uniform(0.1, 0.3))}),
    "batching": _case(phone={"batch": lambda r: int(r.integers(3, 11))}),
    "rate_off": _case(
        phone={"rate_error": lambda r: float(r.choice([-1, 1]) * r.uniform(0.005, 0.02))}
    ),
    "drops": _case(phone={"drop_fraction": lambda r: float(r.uniform(0.005, 0.03))}),
    "fastest": _case(
        phone={
            "sample_rate_hz": lambda r: float(r.choice(RATE_BANDS["400-500 Hz"])),
            "rate_error": lambda r: float(r.uniform(-0.03, 0.03)),
        }
    ),
    "variation": _case(motion={"fatigue": 0.04, "start_angle_jitter_deg": 4.0, "n_reps": 6}),
    "everything": lambda rng: _everything(rng),
}


def _everything(rng: np.random.Generator) -> tuple[KinematicMotion, KinematicPhone]:
    """All nuisances at once, each present with a probability, over a random style."""
    m = KinematicMotion.random(rng)
    p = KinematicPhone.random(rng)
    chance = rng.random(8)
    m = replace(
        m,
        partial_reps=int(chance[0] < 0.3 and m.n_reps > 2),
        handling=bool(chance[1] < 0.5),
        fatigue=float(rng.uniform(0.0, 0.04)),
    )
    p = replace(
        p,
        rep_rotation_deg=float(rng.uniform(0.0, 30.0)) if chance[2] < 0.5 else p.rep_rotation_deg,
        clip_g=2.0 if chance[3] < 0.3 else None,
        jitter_fraction=float(rng.uniform(0.0, 0.3)),
        batch=int(rng.integers(3, 11)) if chance[4] < 0.3 else 0,
        rate_error=float(rng.uniform(-0.015, 0.015)) if chance[5] < 0.3 else p.rate_error,
        drop_fraction=float(rng.uniform(0.0, 0.02)) if chance[6] < 0.5 else 0.0,
        sample_rate_hz=float(rng.choice(RATE_BANDS["400-500 Hz"]))
        if chance[7] < 0.2
        else p.sample_rate_hz,
    )
    return m, p


def random_case(rng: np.random.Generator, nuisance: str | None = None) -> tuple[str, KinematicSet]:
    """A set of one nuisance class (drawn at random unless named) and its name."""
    name = nuisance or str(rng.choice(list(NUISANCES)))
    motion, phone = NUISANCES[name](rng)
    return name, synthesize_kinematic_set(motion, phone, rng=rng)
