"""Realistic phone recordings of leg-press sets, from the forward model.

:func:`synthesize_set` builds the stack's velocity over a whole set: a rest,
then per rep the concentric phase simulated by :func:`engine.simulate.simulate`
(the truth) up to the moment the stack leaves the feet, the stack's coast to
the top of its travel, an optional pause at the top, a smooth eccentric
lowering back to the start, the plates touching down (an impact that rings),
a rest, and so on. A phone lying on the top plate then samples the specific
force along its own, tilted axes, with gravity, a constant offset, white
noise, irregular sample times and dropped samples (:class:`PhoneArtifacts`).

Lock-out (MODEL.md, "What a real stack does near lock-out"): the model stops
the stack in the last 20-40 ms at 15-45 g; a real stack cannot be pulled down
by the feet. Each rep's velocity follows the model until the deceleration the
model asks for first exceeds the stack's limit (g for the vertical weight
stack the model describes), then the stack coasts, v = v_d − g (t − t_d),
until it stops. With :attr:`SetTiming.ease_off_probability` the athlete of a
set eases off instead (a smooth deceleration below g). :attr:`RepTruth.decoupled_s`
says where the model's curve ends; the truth's figures cover the whole phase.

The nuisances of issue 11 item 7 are switched on by fields of
:class:`SetTiming` (touch-and-go and mixed sets, partial reps, fatigue, start
angle variation) and :class:`PhoneArtifacts` (handling of the phone at the
start and end, with its gyroscope, Android batch delivery, a real rate off the
nominal one, 400-500 Hz, clipping at ±2 g); ``SetTiming.random`` and ``PhoneArtifacts.random(...,
nuisances=True)`` draw them. The defaults keep the plain set of before (from
rest, no handling, no batching, no clipping), with the coast.

:func:`write_recording` turns a :class:`SyntheticSet` into the bytes of any
export of :data:`engine.recordings.FORMATS`, with that app's quirks.

Everything random comes from one :class:`numpy.random.Generator`, so a seed
reproduces a set exactly::

    rng = np.random.default_rng(7)
    s = synthesize_set(Athlete(80, 200, 0.5), Machine(), Lift(120), n_reps=3, rng=rng)
    data = write_recording(s, "phyphox-csv")
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from engine import domain
from engine.errors import ModelError
from engine.formats.readers import STANDARD_GRAVITY
from engine.params import Athlete, Lift, Machine
from engine.simulate import (
    LiftMetrics,
    Trajectory,
    decoupling_time_s,
    simulate,
    stack_acceleration_m_s2,
)
from engine.synthetic_writers import write_recording

__all__ = [
    "SET_STYLES",
    "START_KINDS",
    "PhoneArtifacts",
    "RepTruth",
    "SetTiming",
    "SyntheticSet",
    "mean_propulsive_velocity",
    "stack_deceleration_limit_m_s2",
    "synthesize_set",
    "write_recording",
]

#: Gravity [m/s²] of the synthetic world (MODEL.md).
G_M_S2 = domain.GRAVITY_M_S2
#: Step [s] of the fine time grid on which the set's motion is built.
FINE_DT_S = 1e-3
#: How a rep starts: from a still stack, or at the turnaround of the lowering before it.
START_KINDS = ("rest", "touch_and_go")
#: How a set's reps follow each other (:attr:`SetTiming.style`).
SET_STYLES = ("rest", "touch_and_go", "mixed")
#: How a rep's concentric phase ends (:attr:`RepTruth.end_kind`).
END_KINDS = ("coast", "ease_off", "stall", "partial")
#: Fraction of the bottom-turnaround's braking spread over the lowering at most [-]: the
#: braking that meets the next push's start acceleration takes at most half the travel.
TOUCH_AND_GO_BRAKING_SHARE = 0.5
#: Sinusoids summed per axis in the phone's handling motion [-].
HANDLING_TERMS = 4
#: Frequencies [Hz] of the handling motion's sinusoids (a hand moving a phone).
HANDLING_HZ = (0.6, 3.0)
#: Amplitude range [m] of each handling sinusoid, horizontal and vertical. The vertical
#: excursion stays well under a rep's 0.3-0.6 m push: handling must not look like a rep.
HANDLING_HORIZONTAL_M = (0.01, 0.05)
HANDLING_VERTICAL_M = (0.005, 0.025)
#: Amplitude range [rad] of each handling rotation sinusoid, per axis (30-60° in total).
HANDLING_ROTATION_RAD = (0.1, 0.35)
#: Frequencies [Hz] of the handling rotation's sinusoids: a hand turns a phone at up to a
#: few rad/s.
HANDLING_ROTATION_HZ = (0.3, 1.5)


def stack_deceleration_limit_m_s2(machine: Machine) -> float:
    """The largest deceleration [m/s²] the feet can give the stack before it leaves them.

    MODEL.md: g for a vertical weight stack, g sin γ on a sled of ramp angle γ.
    The model's stack hangs on cables (its μ_w carries no sin γ; γ is the
    seat's ramp), so every :class:`~engine.params.Machine` is a vertical
    weight stack and the limit is g. A plate-loaded sled is not expressible
    by ``Machine`` today; :attr:`SetTiming.deceleration_limit_m_s2` overrides
    the limit (e.g. ``g * sin(γ)``).
    """
    del machine  # every Machine is a vertical stack (see above)
    return G_M_S2


@dataclass(frozen=True)
class PhoneArtifacts:
    """What the phone and its app add to the true motion.

    Attributes
    ----------
    sample_rate_hz : float
        Nominal sampling rate [Hz]: what the app says it records at.
    noise_m_s2 : float
        White-noise standard deviation per axis [m/s²].
    offset_m_s2 : float
        Magnitude of the constant sensor offset [m/s²] (random direction).
    tilt_deg : float
        Tilt of the phone from lying flat [deg] (random axis).
    face_down : bool or None
        Phone lying on its screen (its z axis points down); None: random.
    jitter_fraction : float
        Standard deviation of the timestamps' jitter, as a fraction of the
        period [-]; the sensor itself samples on a regular clock.
    drop_fraction : float
        Fraction of samples the phone drops [-].
    ringing_m_s2 : float
        Acceleration amplitude of the touchdown ringing [m/s²].
    ringing_hz : float
        Frequency of the touchdown ringing [Hz].
    ringing_decay_s : float
        Time constant of the ringing's decay [s].
    gravity_removal_error_m_s2 : float
        Error [m/s²] of an app's own gravity removal (without-g exports).
    actual_rate_hz : float or None
        The rate the sensor really samples at [Hz] (e.g. 98.7 when the app
        says 100); None: the nominal rate.
    batch_size : (int, int) or None
        Android-style batch delivery: the samples reach the app in bursts of
        ``lo``-``hi`` samples (drawn per burst), all stamped at the burst's
        delivery, ``batch_spacing_s`` apart, then a gap; the sensor's clock
        stays regular. None: every sample stamped on its own.
    batch_spacing_s : float
        Spacing [s] of the stamps within a burst (nearly equal, increasing).
    clip_g : float or None
        Full scale [g, 9.80665 m/s²] of the accelerometer: every axis saturates
        at ± this (2.0 for a ±2 g sensor; touchdowns and handling exceed it).
        None: no saturation.
    handling_s : (float, float) or None
        Duration range [s] of the handling of the phone: put down on the stack
        at the start (before the first rest) and picked up at the end (after
        the last rest), 1-3 s of large irregular motion and rotation each, with
        a vertical excursion of a few centimetres (no rep-like push). None: the
        recording starts and ends with the phone lying still.
    """

    sample_rate_hz: float = 100.0
    noise_m_s2: float = 0.05
    offset_m_s2: float = 0.05
    tilt_deg: float = 10.0
    face_down: bool | None = False
    jitter_fraction: float = 0.05
    drop_fraction: float = 0.0
    ringing_m_s2: float = 4.0
    ringing_hz: float = 25.0
    ringing_decay_s: float = 0.06
    gravity_removal_error_m_s2: float = 0.02
    actual_rate_hz: float | None = None
    batch_size: tuple[int, int] | None = None
    batch_spacing_s: float = 2e-5
    clip_g: float | None = None
    handling_s: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if self.batch_size is not None:
            lo, hi = self.batch_size
            if not 1 <= lo <= hi:
                raise ModelError(f"batch_size must be (lo, hi) with 1 <= lo <= hi, got {lo, hi}")
        if self.clip_g is not None and not self.clip_g > 1.0:
            raise ModelError(f"clip_g must exceed 1 g (the phone reads gravity), got {self.clip_g}")
        if self.handling_s is not None and not 0.0 < self.handling_s[0] <= self.handling_s[1]:
            raise ModelError(
                f"handling_s must be a range of positive durations, got {self.handling_s}"
            )

    @property
    def sensor_rate_hz(self) -> float:
        """The rate the sensor really samples at [Hz]."""
        return self.actual_rate_hz or self.sample_rate_hz

    @classmethod
    def random(
        cls,
        rng: np.random.Generator,
        sample_rate_hz: float | None = None,
        *,
        nuisances: bool = False,
    ) -> PhoneArtifacts:
        """Artifacts drawn over the ranges of issue 3 (noise 0.03-0.2 m/s², offsets <= 0.1 ...).

        With ``nuisances`` also those of issue 11 item 7 (after issue 3's draws,
        so a seed without them draws as before): rates 25-200 Hz or 400-500 Hz
        ("fastest"), jitter up to 0.3 periods, in 30 % of sets a real rate up
        to 1.5 % off the nominal, batch delivery in bursts of 2-10, clipping at
        ±2 g with touchdowns ringing at up to 2.5 g, and handling of the phone (1-3 s) in
        half of them.
        """
        rate = sample_rate_hz or float(rng.choice([50.0, 100.0, 200.0]))
        artifacts = cls(
            sample_rate_hz=rate,
            noise_m_s2=float(rng.uniform(0.03, 0.2)),
            offset_m_s2=float(rng.uniform(0.0, 0.1)),
            tilt_deg=float(rng.uniform(0.0, 30.0)),
            face_down=None,
            jitter_fraction=float(rng.uniform(0.0, 0.2)),
            drop_fraction=float(rng.uniform(0.0, 0.03)),
            ringing_m_s2=float(rng.uniform(1.0, 8.0)),
            ringing_hz=float(rng.uniform(12.0, 40.0)),
            ringing_decay_s=float(rng.uniform(0.03, 0.12)),
        )
        if not nuisances:
            return artifacts
        fastest = float(rng.uniform(400.0, 500.0))
        if sample_rate_hz is None:
            rate = float(rng.choice([25.0, 50.0, 100.0, 200.0, fastest]))
        off = rng.uniform() < 0.3
        rate_error = float(rng.uniform(-0.015, 0.015))
        batched = rng.uniform() < 0.3
        clipped = rng.uniform() < 0.3
        handled = rng.uniform() < 0.5
        return replace(
            artifacts,
            sample_rate_hz=rate,
            jitter_fraction=float(rng.uniform(0.0, 0.3)),
            actual_rate_hz=rate * (1.0 + rate_error) if off else None,
            batch_size=(2, 10) if batched else None,
            clip_g=2.0 if clipped else None,
            ringing_m_s2=float(rng.uniform(8.0, 25.0)) if clipped else artifacts.ringing_m_s2,
            handling_s=(1.0, 3.0) if handled else None,
        )


@dataclass(frozen=True)
class SetTiming:
    """Ranges [s] from which the set's phases are drawn (uniformly), and how its reps go.

    Attributes
    ----------
    first_rest_s, top_pause_s, eccentric_s, rest_s, last_rest_s : (float, float)
        Duration ranges [s] of the phases of a set from rest.
    top_pause_probability : float
        Probability of a pause at the top of a rep [-].
    knee_angle_jitter_deg : float
        Rep-to-rep variation of the start knee angle [deg]: each rep starts at
        θ₀ − j, θ₀ or θ₀ + j (three values, so that simulations are shared).
    style : {"rest", "touch_and_go", "mixed"}
        "rest": every rep from a still stack, a rest at the bottom between
        reps. "touch_and_go": the set starts held still at the top, the
        lowering before each rep turns straight into its push (no rest at
        the bottom, no touchdown). "mixed": the first rep from rest at the
        bottom, the others touch-and-go.
    touch_and_go_top_pause_s : (float, float)
        Top pause range [s] in touch-and-go and mixed sets (with
        ``top_pause_probability``), short by nature.
    ease_off_probability : float
        Probability per set that the athlete eases off before lock-out [-]:
        each rep then follows the model until, with a deceleration of at
        most a_e (drawn per set from ``ease_off_deceleration_m_s2``, below g,
        so the feet stay on the stack), the athlete can still bring the stack
        smoothly (C¹) to rest at the lock-out travel, and does; no coast.
        Fast reps ease off early (stopping 1.8 m/s at 5 m/s² takes ~0.3 m).
    ease_off_deceleration_m_s2 : (float, float)
        Range [m/s²] of the eased-off reps' largest deceleration (below g).
    partial_probability : float
        Probability per rep of a partial (failed or aborted) rep [-]: the
        push follows the model, then stops smoothly (C¹, deceleration at most
        a_p) so that the stack comes to rest at a fraction f of the model's
        travel, and is lowered back.
    partial_fraction : (float, float)
        Range of f, the partial rep's travel over the model's [-].
    partial_deceleration_m_s2 : (float, float)
        Range [m/s²] of a_p, the partial rep's largest deceleration.
    fatigue_fraction : float
        Fall of M* over the set [-]: rep k of n lifts with M*(1 − f k/(n − 1));
        issue 11 asks for up to 0.04.
    deceleration_limit_m_s2 : float or None
        The stack's deceleration limit at lock-out [m/s²]; None:
        :func:`stack_deceleration_limit_m_s2` of the machine (g).
    """

    first_rest_s: tuple[float, float] = (1.0, 2.5)
    top_pause_s: tuple[float, float] = (0.0, 1.0)
    top_pause_probability: float = 0.5
    eccentric_s: tuple[float, float] = (0.9, 2.0)
    rest_s: tuple[float, float] = (0.8, 2.5)
    last_rest_s: tuple[float, float] = (1.0, 2.0)
    knee_angle_jitter_deg: float = 4.0
    style: str = "rest"
    touch_and_go_top_pause_s: tuple[float, float] = (0.0, 0.3)
    ease_off_probability: float = 0.0
    ease_off_deceleration_m_s2: tuple[float, float] = (3.0, 8.0)
    partial_probability: float = 0.0
    partial_fraction: tuple[float, float] = (0.2, 0.6)
    partial_deceleration_m_s2: tuple[float, float] = (4.0, 9.0)
    fatigue_fraction: float = 0.0
    deceleration_limit_m_s2: float | None = None

    def __post_init__(self) -> None:
        if self.style not in SET_STYLES:
            raise ModelError(f"style must be one of {', '.join(SET_STYLES)}, got {self.style!r}")
        for name in ("top_pause_probability", "ease_off_probability", "partial_probability"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ModelError(f"{name} must lie in [0, 1], got {getattr(self, name)}")
        if not 0.0 <= self.fatigue_fraction < 0.5:
            raise ModelError(f"fatigue_fraction must lie in [0, 0.5), got {self.fatigue_fraction}")
        if not 0.0 < self.partial_fraction[0] <= self.partial_fraction[1] < 1.0:
            raise ModelError(f"partial_fraction must lie in (0, 1), got {self.partial_fraction}")
        if self.ease_off_deceleration_m_s2[0] <= 0.0:
            raise ModelError("ease_off_deceleration_m_s2 must be positive")
        if self.deceleration_limit_m_s2 is not None and not self.deceleration_limit_m_s2 > 0.0:
            raise ModelError("deceleration_limit_m_s2 must be positive")

    @classmethod
    def random(cls, rng: np.random.Generator) -> SetTiming:
        """A set as people lift it (issue 11 item 7): styles, ease-off, partial reps, fatigue.

        Style "rest" in 40 % of sets, "touch_and_go" and "mixed" in 30 % each;
        eases off in 30 % of sets; each rep partial with probability 0.08;
        fatigue 0-4 %; start angle ±4°.
        """
        style = str(rng.choice(SET_STYLES, p=[0.4, 0.3, 0.3]))
        return cls(
            style=style,
            ease_off_probability=0.3,
            partial_probability=0.08,
            fatigue_fraction=float(rng.uniform(0.0, 0.04)),
            knee_angle_jitter_deg=4.0,
        )


@dataclass(frozen=True)
class RepTruth:
    """The true concentric phase of one rep.

    The figures cover the whole phase (MODEL.md): from the start to where the
    stack's velocity returns to 0 after the coast (or the ease-off, or the
    stop of a partial rep). ``model_metrics`` are the simulator's own, over
    the model's lift to its lock-out.

    Attributes
    ----------
    start_s, end_s : float
        Start and end [s] in the set's time; the end is where the velocity
        returns to 0 after the coast.
    t_s, v_m_s : numpy.ndarray
        The stack's velocity [m/s] against time from the rep's start [s]: the
        model's curve up to ``decoupled_s``, then the coast (or ease-off, or stop).
    peak_velocity_m_s, time_to_peak_s : float
        Peak velocity [m/s] and its time [s]. The peak comes before the
        decoupling (the deceleration is 0 there), so these are the
        simulator's, except for a partial rep stopped before its peak.
    mean_velocity_m_s, duration_s, displacement_m : float
        Mean concentric velocity = travel / duration [m/s], duration [s] and
        travel [m] of the whole phase, coast included.
    mean_propulsive_velocity_m_s : float
        Mean velocity while the acceleration exceeds −g [m/s]: up to the
        decoupling for a coasting rep.
    knee_angle_deg : float
        Start knee angle of this rep [deg].
    decoupled_s : float
        Time [s] from the rep's start to the end of what the model describes:
        the decoupling at the stack's deceleration limit (the fit's window
        end), the start of an ease-off, or where a partial rep stops pushing;
        the rep's end for a stall.
    start_kind : {"rest", "touch_and_go"}
        How the rep started. A touch-and-go rep starts at the turnaround of
        the lowering, where the velocity is 0 without the stack being still;
        its concentric is still the model's curve from rest (the synthetic
        approximation: the lowering is shaped to meet the model's start
        acceleration, the stretch-shortening effect of a real turnaround is
        not modelled).
    partial : bool
        The push stopped short (a failed or aborted rep); such a rep is not the model's.
    end_kind : {"coast", "ease_off", "stall", "partial"}
        How the concentric phase ended (stall: the model's velocity returned
        to 0 without the deceleration limit being reached, no coast).
    one_rm_kg : float
        The athlete's M* for this rep [kg] (lower with fatigue).
    model_metrics : LiftMetrics or None
        The simulator's metrics of this rep's lift (to its lock-out).
    """

    start_s: float
    end_s: float
    t_s: np.ndarray = field(repr=False)
    v_m_s: np.ndarray = field(repr=False)
    peak_velocity_m_s: float
    time_to_peak_s: float
    mean_velocity_m_s: float
    mean_propulsive_velocity_m_s: float
    duration_s: float
    displacement_m: float
    knee_angle_deg: float
    decoupled_s: float = math.nan
    start_kind: str = "rest"
    partial: bool = False
    end_kind: str = "coast"
    one_rm_kg: float = math.nan
    model_metrics: LiftMetrics | None = None


@dataclass(frozen=True)
class SyntheticSet:
    """A synthetic set: the truth and what the phone recorded.

    Attributes
    ----------
    athlete, machine, lift : Athlete, Machine, Lift
        The forward model's inputs.
    reps : tuple of RepTruth
        The true concentric phases.
    truth_t_s, truth_v_m_s : numpy.ndarray
        The stack's true velocity [m/s] over the whole set, on a 1 ms grid [s].
    t_s : numpy.ndarray, shape (N,)
        The phone's timestamps [s] (jittered or batched, some samples dropped).
    acc_m_s2 : numpy.ndarray, shape (N, 3)
        The phone's specific force [m/s²] in its own axes, with gravity,
        offset and noise (and saturated at ``clip_g``).
    gravity_m_s2 : numpy.ndarray, shape (3,)
        The specific force of gravity (+g upwards) in the axes of the phone
        lying on the stack [m/s²] (with an app's removal error).
    artifacts : PhoneArtifacts
        The artifacts applied.
    sensor_t_s : numpy.ndarray or None, shape (N,)
        The sensor's true sample times [s] (its regular clock, drops missing).
    gravity_samples_m_s2 : numpy.ndarray or None, shape (N, 3)
        Gravity in the phone's axes per sample [m/s²] when the phone is
        handled (it rotates in the hand), as an app's own removal finds it
        (with the same error as ``gravity_m_s2``); None when it lies still
        throughout.
    handling_intervals_s : tuple of (float, float)
        The set-time intervals [s] in which the phone is in the hand.
    timing : SetTiming or None
        The timing the set was drawn with.
    gyro_rad_s : numpy.ndarray or None, shape (N, 3)
        The phone's gyroscope [rad/s] in its axes when it is handled (0 while
        it lies on the stack, noiseless); None when it lies still throughout.
        The writers that can write a gyroscope write it.
    """

    athlete: Athlete
    machine: Machine
    lift: Lift
    reps: tuple[RepTruth, ...]
    truth_t_s: NDArray[np.float64] = field(repr=False)
    truth_v_m_s: NDArray[np.float64] = field(repr=False)
    t_s: NDArray[np.float64] = field(repr=False)
    acc_m_s2: NDArray[np.float64] = field(repr=False)
    gravity_m_s2: NDArray[np.float64] = field(repr=False)
    artifacts: PhoneArtifacts
    sensor_t_s: NDArray[np.float64] | None = field(default=None, repr=False)
    gravity_samples_m_s2: NDArray[np.float64] | None = field(default=None, repr=False)
    handling_intervals_s: tuple[tuple[float, float], ...] = ()
    timing: SetTiming | None = None
    gyro_rad_s: NDArray[np.float64] | None = field(default=None, repr=False)

    @property
    def sample_rate_hz(self) -> float:
        """The nominal rate [Hz] (what the app says)."""
        return self.artifacts.sample_rate_hz

    @property
    def linear_acc_m_s2(self) -> np.ndarray:
        """What an app that removes gravity writes (its own removal is slightly off)."""
        if self.gravity_samples_m_s2 is None:
            return self.acc_m_s2 - self.gravity_m_s2
        return self.acc_m_s2 - self.gravity_samples_m_s2


def synthesize_set(
    athlete: Athlete,
    machine: Machine,
    lift: Lift,
    *,
    n_reps: int = 3,
    artifacts: PhoneArtifacts | None = None,
    timing: SetTiming | None = None,
    rng: np.random.Generator | None = None,
    sample_rate_hz: float | None = None,
    noise_m_s2: float | None = None,
    coupling: str = "thesis",
) -> SyntheticSet:
    """Simulate a set of ``n_reps`` reps and the phone's recording of it.

    Parameters
    ----------
    athlete, machine, lift : Athlete, Machine, Lift
        Forward-model inputs (:mod:`engine.params`); each rep starts within
        ``timing.knee_angle_jitter_deg`` of ``lift.knee_angle_deg``.
    n_reps : int
        Number of reps (>= 0; 0 gives a rest-only recording).
    artifacts : PhoneArtifacts, optional
        Phone artifacts; default :class:`PhoneArtifacts` ().
    timing : SetTiming, optional
        Ranges of the phases' durations and the set's style.
    rng : numpy.random.Generator, optional
        Source of randomness; ``np.random.default_rng(0)`` if omitted.
    sample_rate_hz, noise_m_s2 : float, optional
        Shortcuts that override the same fields of ``artifacts``.
    coupling : {"thesis", "work-consistent"}
        The truth's kinetics coupling (:mod:`engine.dynamics`); the fit assumes the
        thesis' (a misspecified truth for ``benchmarks/fit_verdict.py``).

    Returns
    -------
    SyntheticSet

    Raises
    ------
    ModelError
        For a negative number of reps.
    engine.errors.LiftFailedError
        When the load cannot be lifted from the start angle.
    """
    if n_reps < 0:
        raise ModelError(f"n_reps must be zero or positive, got {n_reps}")
    artifacts = artifacts or PhoneArtifacts()
    if sample_rate_hz is not None:
        artifacts = replace(artifacts, sample_rate_hz=float(sample_rate_hz))
    if noise_m_s2 is not None:
        artifacts = replace(artifacts, noise_m_s2=float(noise_m_s2))
    if not 5.0 <= artifacts.sensor_rate_hz <= 5000.0:
        raise ModelError(f"sample_rate_hz must lie in 5-5000 Hz, got {artifacts.sensor_rate_hz}")
    timing = timing or SetTiming()
    rng = rng if rng is not None else np.random.default_rng(0)
    limit = timing.deceleration_limit_m_s2 or stack_deceleration_limit_m_s2(machine)
    # per-set draws only when asked for, so that plain sets keep their random stream
    ease = None
    if timing.ease_off_probability > 0.0 and rng.uniform() < timing.ease_off_probability:
        ease = float(rng.uniform(*timing.ease_off_deceleration_m_s2))
    handling = (
        (rng.uniform(*artifacts.handling_s), rng.uniform(*artifacts.handling_s))
        if artifacts.handling_s
        else None
    )

    def draw_rep(k: int) -> tuple[float, float, Trajectory]:
        angle = _rep_angle(lift.knee_angle_deg, timing.knee_angle_jitter_deg, rng)
        fall = timing.fatigue_fraction * k / (n_reps - 1) if n_reps > 1 else 0.0
        one_rm = athlete.one_rm_kg * (1.0 - fall)
        rep_athlete = replace(athlete, one_rm_kg=one_rm) if fall else athlete
        lifted = Lift(lift.load_kg, angle)
        return angle, one_rm, _simulate_cached(rep_athlete, machine, lifted, coupling)

    def kind(k: int) -> str:
        if timing.style == "touch_and_go" or (timing.style == "mixed" and k > 0):
            return "touch_and_go"
        return "rest"

    pieces = [np.zeros(_steps(handling[0]))] if handling else []
    pieces.append(np.zeros(_steps(rng.uniform(*timing.first_rest_s))))
    reps = []
    drawn = draw_rep(0) if n_reps else None
    for k in range(n_reps):
        assert drawn is not None  # drawn before each rep
        angle, one_rm, trajectory = drawn
        partial = None
        if timing.partial_probability > 0.0 and rng.uniform() < timing.partial_probability:
            partial = (
                rng.uniform(*timing.partial_fraction),
                rng.uniform(*timing.partial_deceleration_m_s2),
            )
        curve = _concentric(trajectory, limit=limit, ease_m_s2=ease, partial=partial)
        if k == 0 and kind(0) == "touch_and_go":  # held at the top, lowered into the first push
            start_acc = float(stack_acceleration_m_s2(trajectory)[0])
            travel = curve.displacement_m
            pieces.append(_eccentric(travel, rng.uniform(*timing.eccentric_s), start_acc))
        start = sum(p.size for p in pieces) * FINE_DT_S
        reps.append(_truth(curve, trajectory, start, angle, kind(k), one_rm))
        pieces.append(
            np.interp(np.arange(0.0, curve.duration_s, FINE_DT_S), curve.t_s, curve.v_m_s)
        )
        pause = timing.top_pause_s if timing.style == "rest" else timing.touch_and_go_top_pause_s
        if rng.uniform() < timing.top_pause_probability:
            pieces.append(np.zeros(_steps(rng.uniform(*pause))))
        last = k == n_reps - 1
        if not last and kind(k + 1) == "touch_and_go":
            drawn = draw_rep(k + 1)
            next_acc = float(stack_acceleration_m_s2(drawn[2])[0])
            pieces.append(
                _eccentric(curve.displacement_m, rng.uniform(*timing.eccentric_s), next_acc)
            )
            continue
        pieces.append(_eccentric(curve.displacement_m, rng.uniform(*timing.eccentric_s)))
        rest = rng.uniform(*(timing.last_rest_s if last else timing.rest_s))
        pieces.append(_touchdown(artifacts, rest))
        if not last:
            drawn = draw_rep(k + 1)
    if n_reps == 0:
        pieces.append(np.zeros(_steps(rng.uniform(3.0, 6.0))))
    if handling:
        pieces.append(np.zeros(_steps(handling[1])))
    v = np.concatenate(pieces)
    t = np.arange(v.size, dtype=np.float64) * FINE_DT_S
    t_true, t_phone = _sample_times(t[-1], artifacts, rng)
    window = 1.0 / artifacts.sensor_rate_hz
    a_up = _interval_mean_acceleration(t, v, t_true, window)
    up = _phone_up_axis(artifacts, rng)
    gravity = G_M_S2 * up
    offset = _random_unit(rng) * artifacts.offset_m_s2
    noise = rng.normal(0.0, artifacts.noise_m_s2, size=(t_phone.size, 3))
    removal_error = _random_unit(rng) * artifacts.gravity_removal_error_m_s2
    intervals: tuple[tuple[float, float], ...] = ()
    gravity_samples = gyro = None
    if handling:
        intervals = ((0.0, handling[0]), (t[-1] - handling[1], t[-1]))
        specific, gravity_samples, gyro = _handled_phone(t_true, a_up, up, intervals, window, rng)
        acc = specific + offset + noise
        gravity_samples = gravity_samples + removal_error
    else:
        acc = np.outer(a_up, up) + gravity + offset + noise
    if artifacts.clip_g is not None:
        full_scale = artifacts.clip_g * STANDARD_GRAVITY
        acc = np.clip(acc, -full_scale, full_scale)
    return SyntheticSet(
        athlete=athlete,
        machine=machine,
        lift=lift,
        reps=tuple(reps),
        truth_t_s=t,
        truth_v_m_s=v,
        t_s=t_phone,
        acc_m_s2=acc,
        gravity_m_s2=gravity + removal_error,
        artifacts=artifacts,
        sensor_t_s=t_true,
        gravity_samples_m_s2=gravity_samples,
        handling_intervals_s=intervals,
        timing=timing,
        gyro_rad_s=gyro,
    )


def mean_propulsive_velocity(t_s: np.ndarray, v_m_s: np.ndarray) -> float:
    """Mean velocity [m/s] up to where the acceleration first falls below -g after the peak."""
    a = np.gradient(v_m_s, t_s)
    peak = int(np.argmax(v_m_s))
    below = np.flatnonzero(a[peak:] < -G_M_S2)
    end = peak + int(below[0]) if below.size else v_m_s.size - 1
    if end == 0:
        return 0.0
    return float(np.trapezoid(v_m_s[: end + 1], t_s[: end + 1]) / (t_s[end] - t_s[0]))


# --- the concentric phase --------------------------------------------------------------


@dataclass(frozen=True)
class _Concentric:
    """One rep's whole concentric phase: the model's curve, then its tail."""

    t_s: np.ndarray
    v_m_s: np.ndarray
    decoupled_s: float  # where the model's curve ends and the tail begins
    propulsive_end_s: float  # first time the acceleration is at or below -g
    displacement_m: float
    end_kind: str

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1])


def _concentric(
    trajectory: Trajectory,
    *,
    limit: float,
    ease_m_s2: float | None,
    partial: tuple[float, float] | None,
) -> _Concentric:
    """The model's curve up to where it stops being valid, then the stack's own motion.

    - coast (MODEL.md): from the decoupling at the deceleration limit,
      v = v_d − limit·τ until v = 0 (the stack rises v_d²/(2·limit) past the decoupling);
    - ease-off (deceleration at most ``ease_m_s2``, below the limit): the
      athlete lets the stack come to rest at the model's lock-out travel (the
      legs go no further) along the cubic Hermite stop from the model's
      (v, a) at the ease's start to (0, 0), starting at the latest node
      before the decoupling from which that stop decelerates at most
      ``ease_m_s2``; where none can, the stack coasts;
    - partial (fraction f, deceleration a_p): the same Hermite stop, to rest at
      f of the model's lock-out travel with a deceleration of at most a_p, or
      failing that at most the limit; where even that cannot be (a light load
      moving too fast to stop so soon: its stack would fly), the rep is not
      made partial.

    The Hermite stop is C¹: the acceleration is continuous where the model ends.
    """
    t, v, z = trajectory.t_s, trajectory.v_m_s, trajectory.z_m
    a = stack_acceleration_m_s2(trajectory)
    dt = float(t[1] - t[0])
    t_lim, v_lim = decoupling_time_s(trajectory, limit)
    kind = "coast" if t_lim < t[-1] else "stall"
    stop = None
    if partial is not None:
        z_stop = partial[0] * z[-1]
        stop = _gentle_stop(t, v, z, a, t_lim, partial[1], z_stop) or _gentle_stop(
            t, v, z, a, t_lim, limit, z_stop
        )
        kind = "partial" if stop is not None else kind
    if stop is None and ease_m_s2 is not None and kind == "coast":
        stop = _gentle_stop(t, v, z, a, t_lim, ease_m_s2, float(z[-1]))
        kind = "ease_off" if stop is not None else kind
    if stop is not None:
        i, duration = stop
        t_c, v_c = float(t[i]), float(v[i])
        tail_v, tail_a, rise = _hermite_stop(v_c, float(a[i]), duration, dt)
    elif kind == "coast":
        t_c, v_c = t_lim, v_lim
        duration = v_c / limit
        tau = _tail_grid(duration, dt)
        tail_v, tail_a = v_c - limit * tau, np.full(tau.size, -limit)
        rise = v_c**2 / (2.0 * limit)
    else:  # a stall: the model's own curve is the whole phase
        propulsive = np.flatnonzero(a <= -G_M_S2)
        end = float(t[propulsive[0]]) if propulsive.size else float(t[-1])
        return _Concentric(t, v, float(t[-1]), end, float(z[-1]), "stall")
    model = t < t_c
    tail_t = t_c + _tail_grid(duration, dt)
    tail_v[-1] = 0.0
    curve_t = np.concatenate((t[model], [t_c], tail_t[1:]))
    curve_v = np.concatenate((v[model], [v_c], tail_v[1:]))
    curve_a = np.concatenate((a[model], tail_a))
    # the propulsive phase ends where the acceleration first reaches -g: for a coast at g
    # the decoupling itself (the tail's first point; before it the model's is above -g)
    at_or_below = np.flatnonzero(curve_a <= -G_M_S2 * (1.0 - 1e-12))
    propulsive_end = float(curve_t[at_or_below[0]]) if at_or_below.size else float(curve_t[-1])
    displacement = float(np.interp(t_c, t, z)) + rise
    return _Concentric(curve_t, curve_v, t_c, propulsive_end, displacement, kind)


def _hermite_stop(
    v0: float, a0: float, duration_s: float, dt_s: float
) -> tuple[np.ndarray, np.ndarray, float]:
    """Velocity [m/s] and acceleration [m/s²] of the cubic Hermite from (v0, a0) to (0, 0).

    v(s) = (1 − s)² (v0 (1 + 2s) + D a0 s), s = τ/D, on :func:`_tail_grid`; its
    rise is D (v0/2 + D a0/12) [m].
    """
    s = _tail_grid(duration_s, dt_s) / duration_s
    v = (1 - s) ** 2 * (v0 * (1 + 2 * s) + duration_s * a0 * s)
    acc = (6 * s**2 - 6 * s) * v0 / duration_s + (3 * s**2 - 4 * s + 1) * a0
    return v, acc, duration_s * (v0 / 2.0 + duration_s * a0 / 12.0)


def _gentle_stop(
    t: np.ndarray,
    v: np.ndarray,
    z: np.ndarray,
    a: np.ndarray,
    t_lim: float,
    a_max: float,
    z_stop: float,
) -> tuple[int, float] | None:
    """The latest node before ``t_lim`` whose Hermite stop comes to rest at ``z_stop`` gently.

    For each node, the stop's duration D solves D (v/2 + D a/12) = z_stop − z;
    the node qualifies if D > 0, the velocity stays >= 0 (3 v + D a >= 0) and
    the deceleration stays at most ``a_max`` [m/s²]. Returns (node, D [s]) or None.
    """
    nodes = np.flatnonzero((t > 0.0) & (t < t_lim) & (v > 0.0) & (z < z_stop))
    v0, a0, rise = v[nodes], a[nodes], z_stop - z[nodes]
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = v0**2 / 4.0 + a0 * rise / 3.0
        root = (-v0 / 2.0 + np.sqrt(disc)) / (a0 / 6.0)
        duration = np.where(np.abs(a0) > 1e-9, root, 2.0 * rise / v0)
        ok = (disc >= 0.0) & (duration > 0.0) & (3.0 * v0 + duration * a0 >= 0.0)
        s = np.linspace(0.0, 1.0, 41)[None, :]
        dec = -(
            (6 * s**2 - 6 * s) * (v0 / duration)[:, None] + (3 * s**2 - 4 * s + 1) * a0[:, None]
        )
    ok &= np.nanmax(np.where(np.isfinite(dec), dec, np.inf), axis=1) <= a_max
    if not ok.any():
        return None
    k = int(np.flatnonzero(ok)[-1])
    return int(nodes[k]), float(duration[k])


def _tail_grid(duration_s: float, dt_s: float) -> np.ndarray:
    """0, dt, 2 dt, ... and the exact end ``duration_s`` [s]."""
    return np.append(np.arange(0.0, duration_s - 0.5 * dt_s, dt_s), duration_s)


def _truth(
    curve: _Concentric,
    trajectory: Trajectory,
    start_s: float,
    angle: float,
    start_kind: str,
    one_rm_kg: float,
) -> RepTruth:
    m = trajectory.metrics
    t, v = curve.t_s, curve.v_m_s
    if m.time_to_peak_s <= curve.decoupled_s:  # the model's peak, located by the solver
        peak, t_peak = m.peak_velocity_m_s, m.time_to_peak_s
    else:  # a partial rep stopped before its model peak
        i = int(np.argmax(v))
        peak, t_peak = float(v[i]), float(t[i])
    prop = t <= curve.propulsive_end_s
    t_prop = float(t[prop][-1])
    mpv = float(np.trapezoid(v[prop], t[prop]) / t_prop) if t_prop > 0 else 0.0
    return RepTruth(
        start_s=start_s,
        end_s=start_s + curve.duration_s,
        t_s=t,
        v_m_s=v,
        peak_velocity_m_s=peak,
        time_to_peak_s=t_peak,
        mean_velocity_m_s=curve.displacement_m / curve.duration_s,
        mean_propulsive_velocity_m_s=mpv,
        duration_s=curve.duration_s,
        displacement_m=curve.displacement_m,
        knee_angle_deg=angle,
        decoupled_s=curve.decoupled_s,
        start_kind=start_kind,
        partial=curve.end_kind == "partial",
        end_kind=curve.end_kind,
        one_rm_kg=one_rm_kg,
        model_metrics=m,
    )


# --- pieces of the motion --------------------------------------------------------------


def _steps(duration_s: float) -> int:
    return max(1, round(duration_s / FINE_DT_S))


def _rep_angle(angle: float, jitter: float, rng: np.random.Generator) -> float:
    # a few distinct angles, so that repeated simulations are cached
    return float(np.clip(angle + jitter * rng.choice([-1.0, 0.0, 1.0]), 0.0, 179.0))


@functools.lru_cache(maxsize=512)
def _simulate_cached(
    athlete: Athlete, machine: Machine, lift: Lift, coupling: str = "thesis"
) -> Trajectory:
    return simulate(athlete, machine, lift, coupling=coupling)


def _eccentric(displacement_m: float, duration_s: float, end_acc_m_s2: float = 0.0) -> np.ndarray:
    """Lowering the stack back by ``displacement_m``: a raised-cosine velocity dip.

    With ``end_acc_m_s2`` > 0 (touch-and-go) the lowering ends braking at that
    acceleration, the next push's start acceleration, so the velocity passes
    through 0 at the turnaround with a continuous acceleration and no still
    phase: the dip gains the braking term a D β h((s − 1 + β)/β), h(u) = u³ − u²
    (h(0) = h(1) = 0, h'(0) = 0, h'(1) = 1), over the last share β of the
    lowering, β small enough that the braking moves at most
    :data:`TOUCH_AND_GO_BRAKING_SHARE` of the travel; the dip's depth keeps the
    travel exact.
    """
    n = _steps(duration_s)
    duration = n * FINE_DT_S
    s = np.arange(n) / n
    if end_acc_m_s2 <= 0.0:
        return -displacement_m / duration * (1.0 - np.cos(2.0 * np.pi * s))
    # the braking term moves a β² D² / 12 of the travel
    beta = min(
        1.0,
        math.sqrt(12.0 * TOUCH_AND_GO_BRAKING_SHARE * displacement_m / end_acc_m_s2) / duration,
    )
    u = np.clip((s - 1.0 + beta) / beta, 0.0, 1.0)
    braking = end_acc_m_s2 * duration * beta * (u**3 - u**2)
    depth = displacement_m / duration - end_acc_m_s2 * duration * beta**2 / 12.0
    return -depth * (1.0 - np.cos(2.0 * np.pi * s)) + braking


def _touchdown(artifacts: PhoneArtifacts, rest_s: float) -> np.ndarray:
    """The plates meet: a velocity ringing (A/ω) sin(ωt) e^(-t/τ), starting and ending at 0."""
    t = np.arange(_steps(rest_s), dtype=np.float64) * FINE_DT_S
    omega = 2.0 * np.pi * artifacts.ringing_hz
    ring = (
        artifacts.ringing_m_s2 / omega * np.sin(omega * t) * np.exp(-t / artifacts.ringing_decay_s)
    )
    return ring


# --- the phone -------------------------------------------------------------------------


def _sample_times(
    duration_s: float, artifacts: PhoneArtifacts, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """True sample times (the sensor's clock is regular) and the timestamps written.

    Stamps are jittered, or with ``batch_size`` stamped per burst at its
    delivery: the burst's last sample time plus a latency (half-normal, the
    jitter's scale, at most 0.45 periods), its samples ``batch_spacing_s``
    apart. A batched phone's clock is shifted by the stamps' mean delay (an
    offset between a phone's clock and the set's cannot be known from the
    file), and samples stamped before 0 are not written. Dropped samples are
    missing from both.
    """
    period = 1.0 / artifacts.sensor_rate_hz
    true = np.arange(0.0, duration_s - period, period)
    if artifacts.batch_size is None:
        jitter = rng.normal(0.0, artifacts.jitter_fraction * period, size=true.size)
        jitter[0] = 0.0  # the phone's clock starts at the set's t = 0
        stamps = np.sort(true + np.clip(jitter, -0.45 * period, 0.45 * period))
    else:
        stamps = _batched_stamps(true, period, artifacts, rng)
    keep = rng.uniform(size=true.size) >= artifacts.drop_fraction
    keep[:5] = keep[-5:] = True
    keep &= stamps >= 0.0
    return true[keep], stamps[keep]


def _batched_stamps(
    true: NDArray[np.float64], period: float, artifacts: PhoneArtifacts, rng: np.random.Generator
) -> np.ndarray:
    assert artifacts.batch_size is not None  # called for a batching phone only
    lo, hi = artifacts.batch_size
    sizes = rng.integers(lo, hi + 1, size=true.size // lo + 1)
    ends = np.minimum(np.cumsum(sizes), true.size)
    ends = ends[: np.searchsorted(ends, true.size) + 1]
    burst = np.repeat(np.arange(ends.size), np.diff(ends, prepend=0))
    last = ends[burst] - 1  # each sample's burst's last sample
    latency = np.abs(rng.normal(0.0, artifacts.jitter_fraction * period, size=ends.size))
    latency = np.minimum(latency, 0.45 * period)
    spacing = min(artifacts.batch_spacing_s, 0.05 * period)
    stamps: NDArray[np.float64] = (
        true[last] + latency[burst] - spacing * (last - np.arange(true.size))
    )
    stamps = np.maximum.accumulate(stamps)
    return stamps - np.mean(stamps - true)


def _interval_mean_acceleration(
    t: NDArray[np.float64], v: NDArray[np.float64], t_sample: NDArray[np.float64], window_s: float
) -> NDArray[np.float64]:
    """The sensor's reading: mean acceleration over the sample interval (its own low-pass)."""
    before = np.interp(t_sample - 0.5 * window_s, t, v)
    after = np.interp(t_sample + 0.5 * window_s, t, v)
    return (after - before) / window_s


def _phone_up_axis(artifacts: PhoneArtifacts, rng: np.random.Generator) -> np.ndarray:
    """World 'up' in the phone's axes: flat on its back (+z) or screen (-z), tilted, turned."""
    face_down = bool(rng.uniform() < 0.5) if artifacts.face_down is None else artifacts.face_down
    tilt = math.radians(artifacts.tilt_deg)
    azimuth = rng.uniform(0.0, 2.0 * np.pi)
    up = np.array(
        [math.sin(tilt) * math.cos(azimuth), math.sin(tilt) * math.sin(azimuth), math.cos(tilt)]
    )
    return -up if face_down else up


def _random_unit(rng: np.random.Generator) -> np.ndarray:
    x = rng.normal(size=3)
    return x / np.linalg.norm(x)


def _lying_orientation(up: np.ndarray) -> Rotation:
    """The lying phone's orientation (phone -> world): a rotation taking its 'up' to ẑ.

    Rows e₁, e₂ = up × e₁, up, with e₁ ⟂ up: a proper rotation (det = e₁ · e₁ = 1);
    the phone's heading on the stack is immaterial.
    """
    helper = np.array([1.0, 0.0, 0.0]) if abs(up[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = helper - helper.dot(up) * up
    e1 /= np.linalg.norm(e1)
    return Rotation.from_matrix(np.vstack([e1, np.cross(up, e1), up]))


def _handled_phone(
    t_sample: np.ndarray,
    a_up: np.ndarray,
    up: np.ndarray,
    intervals: tuple[tuple[float, float], ...],
    window_s: float,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The specific force [m/s²] of a phone put down at the start and picked up at the end.

    In each handling interval the phone moves in the world by a sum of
    sinusoids and turns away from its lying pose by a rotation vector made the
    same way, both faded by w(s) = (1 − s)³ as it comes to rest on the stack
    (put down) or s³ as it leaves it (picked up), so that motion and rotation
    meet the lying phone smoothly. Returns the specific force in the phone's
    axes, f = Pᵀ (a_world + g ẑ) with P the phone's orientation, gravity in
    the phone's axes per sample, and the gyroscope's reading [rad/s] (the body
    angular rate, averaged over the sample interval like the accelerometer's;
    0 while the phone lies on the stack, which does not turn; noiseless).
    """
    lying = _lying_orientation(up)
    a_world = np.zeros((t_sample.size, 3))
    a_world[:, 2] = a_up
    turn = np.zeros((t_sample.size, 3))
    rate = np.zeros((t_sample.size, 3))
    for k, (t0, t1) in enumerate(intervals):
        amp = np.concatenate(
            [
                rng.uniform(*HANDLING_HORIZONTAL_M, size=(2, HANDLING_TERMS)),
                rng.uniform(*HANDLING_VERTICAL_M, size=(1, HANDLING_TERMS)),
            ]
        )
        hz = rng.uniform(*HANDLING_HZ, size=(3, HANDLING_TERMS))
        phase = rng.uniform(0.0, 2.0 * np.pi, size=(3, HANDLING_TERMS))
        rot_amp = rng.uniform(*HANDLING_ROTATION_RAD, size=(3, HANDLING_TERMS))
        rot_hz = rng.uniform(*HANDLING_ROTATION_HZ, size=(3, HANDLING_TERMS))
        rot_phase = rng.uniform(0.0, 2.0 * np.pi, size=(3, HANDLING_TERMS))
        put_down = k == 0
        inside = (t_sample > t0 - window_s) & (t_sample < t1 + window_s)
        ts = t_sample[inside]

        def velocity(
            tq: NDArray[np.float64],
            amp: NDArray[np.float64] = amp,
            hz: NDArray[np.float64] = hz,
            phase: NDArray[np.float64] = phase,
            t0: float = t0,
            t1: float = t1,
            put_down: bool = put_down,
        ) -> np.ndarray:
            s = np.clip((tq - t0) / (t1 - t0), 0.0, 1.0)[:, None]
            w, dw = ((1 - s) ** 3, -3 * (1 - s) ** 2) if put_down else (s**3, 3 * s**2)
            arg = 2 * np.pi * hz[None] * tq[:, None, None] + phase[None]
            sines: NDArray[np.float64] = (amp[None] * np.sin(arg)).sum(axis=2)
            rates: NDArray[np.float64] = (amp[None] * 2 * np.pi * hz[None] * np.cos(arg)).sum(
                axis=2
            )
            return dw / (t1 - t0) * sines + w * rates

        # the sensor's interval mean, as for the stack
        a_world[inside] += (
            velocity(ts + 0.5 * window_s) - velocity(ts - 0.5 * window_s)
        ) / window_s

        def rotation(
            tq: NDArray[np.float64],
            amp: NDArray[np.float64] = rot_amp,
            hz: NDArray[np.float64] = rot_hz,
            phase: NDArray[np.float64] = rot_phase,
            t0: float = t0,
            t1: float = t1,
            put_down: bool = put_down,
        ) -> np.ndarray:
            s = np.clip((tq - t0) / (t1 - t0), 0.0, 1.0)[:, None]
            w = (1 - s) ** 3 if put_down else s**3
            arg = 2 * np.pi * hz[None] * tq[:, None, None] + phase[None]
            turned: NDArray[np.float64] = (amp[None] * np.sin(arg)).sum(axis=2)
            return w * turned

        turn[inside] = rotation(ts)
        # the gyroscope's interval mean: the body rotation over the sample interval
        early = Rotation.from_rotvec(rotation(ts - 0.5 * window_s))
        late = Rotation.from_rotvec(rotation(ts + 0.5 * window_s))
        rate[inside] = (early.inv() * late).as_rotvec() / window_s
    orientation = lying * Rotation.from_rotvec(turn)  # phone -> world, per sample
    gravity = orientation.inv().apply(np.array([0.0, 0.0, G_M_S2]))
    specific = orientation.inv().apply(a_world) + gravity
    return specific, gravity, rate
