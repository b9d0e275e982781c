"""Realistic phone recordings of leg-press sets, from the forward model.

:func:`synthesize_set` builds the stack's velocity over a whole set: a rest,
then per rep the concentric phase simulated by :func:`engine.simulate.simulate`
(the truth), an optional pause at the top, a smooth eccentric lowering back
to the start, the plates touching down (an impact that rings), a rest, and so
on. A phone lying on the top plate then samples the specific force along its
own, tilted axes, with gravity, a constant offset, white noise, irregular
sample times and dropped samples (:class:`PhoneArtifacts`).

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

from engine.errors import ModelError
from engine.params import Athlete, Lift, Machine
from engine.simulate import Trajectory, simulate
from engine.synthetic_writers import write_recording

__all__ = [
    "PhoneArtifacts",
    "RepTruth",
    "SetTiming",
    "SyntheticSet",
    "mean_propulsive_velocity",
    "synthesize_set",
    "write_recording",
]

#: Gravity [m/s²] of the synthetic world (MODEL.md).
G_M_S2 = 9.81
#: Step [s] of the fine time grid on which the set's motion is built.
FINE_DT_S = 1e-3


@dataclass(frozen=True)
class PhoneArtifacts:
    """What the phone and its app add to the true motion.

    Attributes
    ----------
    sample_rate_hz : float
        Nominal sampling rate [Hz].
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

    @classmethod
    def random(
        cls, rng: np.random.Generator, sample_rate_hz: float | None = None
    ) -> PhoneArtifacts:
        """Artifacts drawn over the ranges of issue 3 (noise 0.03-0.2 m/s², offsets <= 0.1 ...)."""
        rate = sample_rate_hz or float(rng.choice([50.0, 100.0, 200.0]))
        return cls(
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


@dataclass(frozen=True)
class SetTiming:
    """Ranges [s] from which the set's phases are drawn (uniformly)."""

    first_rest_s: tuple[float, float] = (1.0, 2.5)
    top_pause_s: tuple[float, float] = (0.0, 1.0)
    top_pause_probability: float = 0.5
    eccentric_s: tuple[float, float] = (0.9, 2.0)
    rest_s: tuple[float, float] = (0.8, 2.5)
    last_rest_s: tuple[float, float] = (1.0, 2.0)
    knee_angle_jitter_deg: float = 4.0


@dataclass(frozen=True)
class RepTruth:
    """The true concentric phase of one rep.

    Attributes
    ----------
    start_s, end_s : float
        Start and end [s] in the set's time.
    t_s, v_m_s : numpy.ndarray
        The simulated velocity [m/s] against time from the rep's start [s].
    peak_velocity_m_s, time_to_peak_s, mean_velocity_m_s, duration_s, displacement_m : float
        The simulator's metrics (:class:`engine.simulate.LiftMetrics`).
    mean_propulsive_velocity_m_s : float
        Mean velocity while the acceleration exceeds -g [m/s].
    knee_angle_deg : float
        Start knee angle of this rep [deg].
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
        The phone's timestamps [s] (jittered, some samples dropped).
    acc_m_s2 : numpy.ndarray, shape (N, 3)
        The phone's specific force [m/s²] in its own axes, with gravity, offset and noise.
    gravity_m_s2 : numpy.ndarray, shape (3,)
        The specific force of gravity (+g upwards) in the phone's axes [m/s²].
    artifacts : PhoneArtifacts
        The artifacts applied.
    """

    athlete: Athlete
    machine: Machine
    lift: Lift
    reps: tuple[RepTruth, ...]
    truth_t_s: np.ndarray = field(repr=False)
    truth_v_m_s: np.ndarray = field(repr=False)
    t_s: np.ndarray = field(repr=False)
    acc_m_s2: np.ndarray = field(repr=False)
    gravity_m_s2: np.ndarray = field(repr=False)
    artifacts: PhoneArtifacts

    @property
    def sample_rate_hz(self) -> float:
        return self.artifacts.sample_rate_hz

    @property
    def linear_acc_m_s2(self) -> np.ndarray:
        """What an app that removes gravity writes (its own removal is slightly off)."""
        return self.acc_m_s2 - self.gravity_m_s2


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
        Ranges of the phases' durations.
    rng : numpy.random.Generator, optional
        Source of randomness; ``np.random.default_rng(0)`` if omitted.
    sample_rate_hz, noise_m_s2 : float, optional
        Shortcuts that override the same fields of ``artifacts``.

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
    if not 5.0 <= artifacts.sample_rate_hz <= 5000.0:
        raise ModelError(f"sample_rate_hz must lie in 5-5000 Hz, got {artifacts.sample_rate_hz}")
    timing = timing or SetTiming()
    rng = rng if rng is not None else np.random.default_rng(0)
    pieces = [np.zeros(_steps(rng.uniform(*timing.first_rest_s)))]
    reps = []
    for k in range(n_reps):
        angle = _rep_angle(lift.knee_angle_deg, timing.knee_angle_jitter_deg, rng)
        trajectory = _simulate_cached(athlete, machine, Lift(lift.load_kg, angle))
        start = sum(p.size for p in pieces) * FINE_DT_S
        concentric = _on_fine_grid(trajectory)
        reps.append(_truth(trajectory, start, angle))
        pieces.append(concentric)
        if rng.uniform() < timing.top_pause_probability:
            pieces.append(np.zeros(_steps(rng.uniform(*timing.top_pause_s))))
        pieces.append(
            _eccentric(trajectory.metrics.displacement_m, rng.uniform(*timing.eccentric_s))
        )
        last = k == n_reps - 1
        rest = rng.uniform(*(timing.last_rest_s if last else timing.rest_s))
        pieces.append(_touchdown(artifacts, rest))
    if n_reps == 0:
        pieces.append(np.zeros(_steps(rng.uniform(3.0, 6.0))))
    v = np.concatenate(pieces)
    t = np.arange(v.size) * FINE_DT_S
    t_true, t_phone = _sample_times(t[-1], artifacts, rng)
    a_up = _interval_mean_acceleration(t, v, t_true, 1.0 / artifacts.sample_rate_hz)
    up = _phone_up_axis(artifacts, rng)
    gravity = G_M_S2 * up
    offset = _random_unit(rng) * artifacts.offset_m_s2
    noise = rng.normal(0.0, artifacts.noise_m_s2, size=(t_phone.size, 3))
    acc = np.outer(a_up, up) + gravity + offset + noise
    removal_error = _random_unit(rng) * artifacts.gravity_removal_error_m_s2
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


# --- pieces of the motion --------------------------------------------------------------


def _steps(duration_s: float) -> int:
    return max(1, round(duration_s / FINE_DT_S))


def _rep_angle(angle: float, jitter: float, rng: np.random.Generator) -> float:
    # a few distinct angles, so that repeated simulations are cached
    return float(np.clip(angle + jitter * rng.choice([-1.0, 0.0, 1.0]), 0.0, 179.0))


@functools.lru_cache(maxsize=512)
def _simulate_cached(athlete: Athlete, machine: Machine, lift: Lift) -> Trajectory:
    return simulate(athlete, machine, lift)


def _on_fine_grid(trajectory: Trajectory) -> np.ndarray:
    duration = trajectory.metrics.duration_s
    grid = np.arange(0.0, duration, FINE_DT_S)
    return np.interp(grid, trajectory.t_s, trajectory.v_m_s)


def _truth(trajectory: Trajectory, start_s: float, angle: float) -> RepTruth:
    m = trajectory.metrics
    return RepTruth(
        start_s=start_s,
        end_s=start_s + m.duration_s,
        t_s=trajectory.t_s,
        v_m_s=trajectory.v_m_s,
        peak_velocity_m_s=m.peak_velocity_m_s,
        time_to_peak_s=m.time_to_peak_s,
        mean_velocity_m_s=m.mean_velocity_m_s,
        mean_propulsive_velocity_m_s=mean_propulsive_velocity(trajectory.t_s, trajectory.v_m_s),
        duration_s=m.duration_s,
        displacement_m=m.displacement_m,
        knee_angle_deg=angle,
    )


def _eccentric(displacement_m: float, duration_s: float) -> np.ndarray:
    """Lowering the stack back by ``displacement_m``: a raised-cosine velocity dip."""
    t = np.arange(_steps(duration_s)) * FINE_DT_S
    return -displacement_m / duration_s * (1.0 - np.cos(2.0 * np.pi * t / duration_s))


def _touchdown(artifacts: PhoneArtifacts, rest_s: float) -> np.ndarray:
    """The plates meet: a velocity ringing (A/ω) sin(ωt) e^(-t/τ), starting and ending at 0."""
    t = np.arange(_steps(rest_s)) * FINE_DT_S
    omega = 2.0 * np.pi * artifacts.ringing_hz
    ring = (
        artifacts.ringing_m_s2 / omega * np.sin(omega * t) * np.exp(-t / artifacts.ringing_decay_s)
    )
    return ring


# --- the phone -------------------------------------------------------------------------


def _sample_times(
    duration_s: float, artifacts: PhoneArtifacts, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """True sample times (the sensor's clock is regular) and the jittered timestamps written.

    Dropped samples are missing from both.
    """
    period = 1.0 / artifacts.sample_rate_hz
    true = np.arange(0.0, duration_s - period, period)
    jitter = rng.normal(0.0, artifacts.jitter_fraction * period, size=true.size)
    jitter[0] = 0.0  # the phone's clock starts at the set's t = 0
    stamps = np.sort(true + np.clip(jitter, -0.45 * period, 0.45 * period))
    keep = rng.uniform(size=true.size) >= artifacts.drop_fraction
    keep[:5] = keep[-5:] = True
    return true[keep], stamps[keep]


def _interval_mean_acceleration(
    t: np.ndarray, v: np.ndarray, t_sample: np.ndarray, window_s: float
) -> np.ndarray:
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
