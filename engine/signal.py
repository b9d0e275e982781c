"""From a phone's acceleration samples to the weight stack's concentric velocity, rep by rep.

The phone lies on the top plate of the weight stack, which moves vertically
on its guide rods, so the stack's velocity is the integral of the phone's
acceleration along the vertical. The steps of :func:`analyze`:

1. the sensor's regular clock under the jittered or batched timestamps, with
   the dropped samples as missing ticks, and a uniform grid on it
   (:func:`engine.clock.sample_grid`, which refuses only what its benchmark
   measured to be wrong);
2. quiet stretches from the rolling spread and the magnitude of the
   low-passed signal (:func:`engine.rests.quiet_mask`);
3. the vertical: with a gyroscope, the specific force along the world's
   vertical (:func:`engine.orientation.vertical_specific_force`), so a phone
   that turns is still right; without one, the mean specific force in the
   quiet stretches (any fixed tilt, whether or not the app removed gravity;
   the mean also carries the sensor offset along the vertical, which is
   removed with it; without gravity the motion's principal axis), and a tilt
   during a rep is named (flag "rotation");
4. integration of the interval-mean accelerations to velocity (exact for a
   sensor that averages over its sample interval; no low-pass, which would
   blunt the sharp end of the push);
5. zero-velocity updates: a quiet stretch is a rest only if the velocity
   integrated to it is small forwards and backwards and the stack stands at
   an end of its stroke there (a stack lowered at a steady speed is quiet
   too), velocity is zero in rests, and between rests the closing error goes
   first to dropped samples, the rest as linear drift (:mod:`engine.rests`);
   the gravity estimate is then redone from the rests. A set lifted without
   rests between its reps (touch-and-go, continuous) is anchored on its
   turnarounds instead (:mod:`engine.turnarounds`);
6. concentric phases are the upward excursions whose peak, displacement and
   duration pass thresholds (this ignores the eccentric lowering, the pauses
   and the touchdown ringing), at most one per excursion, so that they never
   overlap; each starts and ends where the velocity crosses a threshold,
   extrapolated to zero along the velocity's slope;
7. segments a leg press cannot make (longer than its stroke, outside the
   rests that anchor the velocity, the phone being handled before or after
   the set) are set aside, and the message says so; each rep says how it
   started and carries its quality (:mod:`engine.rep_quality`).

Per rep it reports the quantities of the thesis (section 4, figures 5-6 and
10-15: peak velocity and time to peak; MODEL.md "Outputs"), plus mean
concentric and mean propulsive velocity (the part of the concentric phase
with acceleration above -g, Sanchez-Medina et al. 2010). Tuning lives in
:class:`engine.signal_options.SignalOptions`.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy import signal as sps

from engine import domain
from engine.clock import regular_times, sample_grid
from engine.errors import RecordingError
from engine.filters import lowpass, noise_level
from engine.memory import map_large_arrays
from engine.orientation import tilt_source, vertical_specific_force
from engine.recordings import Recording, read_recording
from engine.rep_quality import assess, clipped_times
from engine.rests import (
    confirm_rests,
    gap_uncertainty,
    longest_runs,
    off_stroke_ends,
    quiet_mask,
    quiet_runs,
    still_tolerance,
    trim_rests,
    zero_velocity_update,
)
from engine.signal_options import DEFAULT_OPTIONS, SignalOptions
from engine.turnarounds import (
    cycle_period_s,
    provisional_velocity,
    turnaround_anchors,
)

# an hour's analysis frees and makes full-length arrays by the dozen (engine.memory)
map_large_arrays()

__all__ = [
    "DEFAULT_OPTIONS",
    "NEVER_FITTED",
    "REP_FLAGS",
    "START_KINDS",
    "Analysis",
    "Rep",
    "SignalOptions",
    "analyze",
    "analyze_bytes",
    "find_segments",
    "implausible",
    "integrate_samples",
    "regular_times",
    "segment_reps",
    "sort_segments",
    "vertical_acceleration",
]

#: Gravity [m/s²] used for the propulsive phase (MODEL.md; engine.domain).
G_M_S2 = domain.GRAVITY_M_S2


@dataclass(frozen=True)
class Rep:
    """One concentric phase.

    Attributes
    ----------
    start_s, end_s : float
        Start and end [s] in the recording's time.
    peak_velocity_m_s : float
        Largest stack velocity [m/s].
    time_to_peak_s : float
        Time [s] from the rep's start to the peak velocity.
    mean_velocity_m_s : float
        Mean concentric velocity [m/s] (displacement / duration).
    mean_propulsive_velocity_m_s : float
        Mean velocity [m/s] while the acceleration exceeds -g.
    duration_s : float
        Duration [s] of the concentric phase.
    displacement_m : float
        Upward travel [m] of the stack.
    t_s : numpy.ndarray
        Time [s] from the rep's start.
    v_m_s : numpy.ndarray
        Stack velocity [m/s] at ``t_s``.
    start_kind : str
        How the rep started: ``"rest"`` (the stack still before it) or
        ``"touch_and_go"`` (it turned straight from the lowering).
    flags : tuple of str
        Quality findings, keys of :data:`REP_FLAGS`; empty for a sound rep.
    confidence : float
        How far its figures can be trusted, 0-1: how well its start and end are
        anchored, the drift over it, its consistency with the set's other reps.
    """

    start_s: float
    end_s: float
    peak_velocity_m_s: float
    time_to_peak_s: float
    mean_velocity_m_s: float
    mean_propulsive_velocity_m_s: float
    duration_s: float
    displacement_m: float
    t_s: np.ndarray = field(repr=False)
    v_m_s: np.ndarray = field(repr=False)
    start_kind: str = "rest"
    flags: tuple[str, ...] = ()
    confidence: float = 1.0

    @property
    def fittable(self) -> bool:
        """Whether the model can describe this rep at all: it starts from rest (the model's
        initial state, MODEL.md "Equations of motion") and is a whole rep, not a partial one."""
        return self.start_kind == "rest" and not NEVER_FITTED.intersection(self.flags)

    @property
    def fitted_by_default(self) -> bool:
        """Fitted unless a coach decides otherwise: fittable and with no quality flag."""
        return self.fittable and not self.flags


#: What each rep flag means, as a coach reads it.
REP_FLAGS: dict[str, str] = {
    "partial": "a partial or failed rep: it travelled far less than the set's other reps",
    "clipped": "the accelerometer hit its range limit during this rep",
    "drift": "the velocity drifts over this rep more than a rep's figures allow",
    "unanchored": "its start or end is not anchored by a moment of zero velocity",
    "inconsistent": "its travel or duration differs from the set's other reps",
    "rotation": "the phone rotated during this rep and the export carries no gyroscope",
}
#: Flags that keep a rep out of every fit, whatever a coach decides.
NEVER_FITTED: frozenset[str] = frozenset({"partial"})
#: How each ``Rep.start_kind`` reads.
START_KINDS: dict[str, str] = {
    "rest": "from rest",
    "touch_and_go": "touch-and-go",
}


@dataclass(frozen=True)
class Analysis:
    """Reps found in a recording.

    Attributes
    ----------
    format : str
        The recording's format.
    sample_rate_hz : float
        The recording's median sampling rate [Hz].
    reps : tuple of Rep
        Concentric phases in time order.
    message : str or None
        Why no rep was found, or what to check; None when all went well.
    t_s, v_m_s : numpy.ndarray
        The whole velocity trace [s], [m/s] on the analysis grid.
    rests : tuple of (float, float)
        The rests [s] used as zero-velocity anchors.
    vertical : numpy.ndarray
        Unit vector of the vertical in the phone's axes.
    """

    format: str
    sample_rate_hz: float
    reps: tuple[Rep, ...]
    message: str | None
    t_s: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    v_m_s: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    rests: tuple[tuple[float, float], ...] = ()
    vertical: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)


#: Why a recording without a rest yields no reps.
NO_REST = (
    "no moment of rest found: keep the stack still for a second before the first rep "
    "and between reps"
)
#: A quiet run is a rest of a set read by its turnarounds when its velocity's median speed
#: stays below this [m/s].
STILL_M_S = 0.05
#: Rounds of dropping rests found in mid-stroke (:func:`engine.rests.off_stroke_ends`).
MAX_REST_REVISIONS = 3
#: Shortest recording analysed [s].
MIN_DURATION_S = 1.0


def analyze_bytes(
    data: bytes,
    *,
    filename: str | None = None,
    format: str | None = None,
    units: str | None = None,
    **options: float | bool,
) -> Analysis:
    """Read an export (see :func:`engine.recordings.read_recording`) and :func:`analyze` it.

    The recording read is the analysis' own: its stamps go once its samples are on the
    clock's grid (14 MB an hour at 500 Hz).
    """
    # handed over, not kept here: the callee holds the only reference
    return _analyze(read_recording(data, filename=filename, format=format, units=units), options)


def analyze(recording: Recording, **options: float | bool) -> Analysis:
    """Find the concentric phases of a recording and measure each.

    Parameters
    ----------
    recording : Recording
        From :func:`engine.recordings.read_recording`.
    **options
        Overrides of :class:`SignalOptions` fields.

    Returns
    -------
    Analysis
        With zero reps and a ``message`` when the recording holds only rest.

    Raises
    ------
    RecordingError
        When the recording is too short to analyse, or an option is unknown.
    """
    return _analyze(recording, options)


def _analyze(recording: Recording, options: dict[str, float | bool]) -> Analysis:
    """:func:`analyze`. Where the caller keeps no reference to ``recording``
    (:func:`analyze_bytes`), its stamps (and, with a gyroscope, its samples off the grid) go
    as soon as the grid is made: an hour's peak is made of full-length arrays."""
    opts = _options(options)
    if recording.duration_s < MIN_DURATION_S:
        raise RecordingError(
            f"the recording lasts {recording.duration_s:.2f} s, too short to hold a rep: "
            "start recording before the first rep and stop after the last"
        )
    fmt, rate_hz, with_gravity = (
        recording.format,
        recording.sample_rate_hz,
        recording.includes_gravity,
    )
    gyro_given = recording.gyro_rad_s is not None
    values = (
        np.hstack([recording.acc_m_s2, recording.gyro_rad_s])
        if recording.gyro_rad_s is not None  # gyro_given, spelled out for mypy
        else None
    )
    times, acc, missing, fs = _clock_grid(recording, opts, values)
    del values
    clipped = clipped_times(recording.t_s, recording.acc_m_s2)
    del recording  # see above: the stamps are not needed again
    acc, gyro = (acc[:, :3], acc[:, 3:]) if gyro_given else (acc, None)
    # the noise above the cutoff, computed once: the rests and the anchoring both use it
    noise = noise_level(acc, fs, min(opts.cutoff_hz, opts.cutoff_fraction * fs))
    quiet = quiet_mask(acc, fs, opts, noise_m_s2=noise)
    runs = quiet_runs(quiet, round(opts.min_rest_s * fs))
    t = times()  # the grid's times, made once the samples alone have been worked on
    if sum(b - a for a, b in runs) > 0.97 * t.size:  # counted, not listed
        return _without_reps(
            fmt,
            rate_hz,
            t,
            f"no movement found: the recording holds only rest "
            f"({t[-1]:.1f} s); record while the set is performed",
        )
    world = gyro is not None and acc.shape[1] == 3 and with_gravity
    # with a gyroscope, the specific force along the world's vertical: one axis that the
    # phone's turning does not move (engine.orientation)
    along = (
        vertical_specific_force(
            t, acc, gyro, quiet=quiet if quiet.any() else None
        ).vertical_specific_force_m_s2[:, None]
        if world and gyro is not None  # world holds a gyroscope: spelled out for mypy
        else acc
    )
    # what the steps after the anchoring need of the samples, taken now, so that the samples
    # go once anchored (43 MB an hour at 500 Hz): whether gravity tells which way is up, and
    # what a tilt without gyroscope is measured on
    up_unknown = not with_gravity or np.linalg.norm(acc.mean(0)) < 4.9
    tilts = not world and acc.shape[1] == 3 and with_gravity
    source = tilt_source(acc, quiet, fs) if tilts else None
    del acc, gyro
    hidden = _clip_allowance(t, clipped, fs)
    fit = (
        _rest_fit(
            t,
            along,
            fs,
            quiet,
            runs,
            missing,
            opts,
            scale_one_axis=not world,
            noise_m_s2=None if world else noise,  # the world's vertical has its own
            hidden_m_s=hidden,
        )
        if runs
        else None
    )
    anchored = None
    if fit is None:
        anchored = _turnaround_velocity(
            t, along, fs, missing, runs, opts, scale_one_axis=not world, hidden_m_s=hidden
        )
    del along  # the samples go before the anchoring's own arrays are made
    if fit is not None:
        anchored = _anchored_on([fit], t, fs, missing, opts)
        del fit
    if anchored is None:
        return _without_reps(fmt, rate_hz, t, NO_REST)
    t_v, v, a_up, vertical, rests = (
        anchored.t_s,
        anchored.v_m_s,
        anchored.a_m_s2,
        anchored.vertical,
        anchored.rests,
    )
    if up_unknown:
        sign = _upward_sign(v, a_up, rests, fs)
        v, a_up, vertical = sign * v, sign * a_up, sign * vertical
        anchored = replace(anchored, v_m_s=v, v_raw_m_s=sign * anchored.v_raw_m_s)
    reps, aside = sort_segments(t_v, v, a_up, anchored.anchors, opts)
    turned = None
    if source is not None:
        tilt = source.tilt(vertical)
        turned = [tilt.max_between(*np.searchsorted(t, (r.start_s, r.end_s))) for r in reps]
    reps = assess(reps, t_v, v, anchored.v_raw_m_s, anchored.anchors, clipped, turned)
    reps, handled = _without_handling(reps, rests, t_v, set_by_rests=not anchored.turnarounds)
    aside += [(rep, "handling") for rep in handled]
    if anchored.turnarounds and reps and _irregular(reps):
        travels = [rep.displacement_m for rep in reps]
        return _without_reps(
            fmt,
            rate_hz,
            t,
            f"this does not look like a leg-press set: without a moment of rest, its "
            f"{len(reps)} upward movement(s) travel {_span(travels)} m, "
            "not one stroke rep after rep as a machine's do. Upload the recording of the "
            "set, made with the phone lying on the weight stack's top plate",
        )
    message = _set_aside_message(reps, aside, opts)
    if not reps and not aside:
        message = (
            "movement found but no lift: no upward push reached "
            f"{opts.min_peak_velocity_m_s} m/s over {opts.min_displacement_m * 100:.0f} cm"
        )
    return Analysis(
        format=fmt,
        sample_rate_hz=rate_hz,
        reps=tuple(reps),
        message=message,
        t_s=t_v,
        v_m_s=v,
        rests=tuple((float(t_v[a]), float(t_v[b - 1])) for a, b in rests),
        vertical=vertical,
    )


def _without_reps(fmt: str, rate_hz: float, t: np.ndarray, message: str) -> Analysis:
    """An analysis that found no reps, saying why; its velocity is zero on the grid ``t``."""
    # np.zeros: pages the system hands out zeroed, no memory until written (14 MB an hour)
    return Analysis(fmt, rate_hz, (), message, t, np.zeros(t.shape))


#: A set read by its turnarounds alone (no rest) is a set only if at most this fraction of
#: its upward movements is partial or inconsistent in travel: a machine's stroke is fixed,
#: a person jumping or walking with the phone moves by every amount.
MAX_IRREGULAR_FRACTION = 0.5


def _irregular(reps: list[Rep]) -> bool:
    """Whether reps found without a rest fail to make a set: a single movement (a set
    without rests repeats its stroke), or too many partial or inconsistent ones."""
    odd = sum(bool({"partial", "inconsistent"} & set(rep.flags)) for rep in reps)
    return len(reps) < 2 or odd > MAX_IRREGULAR_FRACTION * len(reps)


#: How each reason of :func:`implausible` reads in a message, given the segments and options.
SET_ASIDE_REASONS: dict[str, Callable[[list[Rep], SignalOptions], str]] = {
    "travel": lambda aside, opts: (
        f"travelled {_span([rep.displacement_m for rep in aside])} m upwards, further than a "
        f"leg press's stroke of at most {opts.max_displacement_m:.2f} m"
    ),
    "unanchored": lambda aside, opts: (
        f"came over {opts.max_unanchored_s:.0f} s before the first or after the last moment "
        "of rest, where no rest anchors their velocity"
    ),
    "handling": lambda aside, opts: (
        "were movements before the first or after the last moment of rest: the phone "
        "being put down or picked up, not a rep"
    ),
}


def _without_handling(
    reps: list[Rep], rests: list[tuple[int, int]], t_s: np.ndarray, *, set_by_rests: bool = False
) -> tuple[list[Rep], list[Rep]]:
    """The reps, and the movements that are the phone being handled, outside the rests that
    hold the set (before the first, after the last): the partial ones, and, where rests hold
    the set (``set_by_rests``: two or more, not a set read by its turnarounds), those that
    did not start from rest. There only the phone moves; a rep that stops short inside the
    set ends in a rest like any other, and a set's first rep starts from stillness (a rep
    after the last rest too: it follows that rest), where the phone carried onto the stack
    or off it moves just before its "push"."""
    if not rests:
        return reps, []
    first, last = float(t_s[rests[0][0]]), float(t_s[rests[-1][1] - 1])
    by_rests = set_by_rests and len(rests) >= 2

    def handled_phone(rep: Rep) -> bool:
        outside = rep.end_s <= first or rep.start_s >= last
        return outside and ("partial" in rep.flags or (by_rests and rep.start_kind != "rest"))

    handled = [r for r in reps if handled_phone(r)]
    return [r for r in reps if r not in handled], handled


def _span(values: list[float]) -> str:
    low, high = f"{min(values):.2f}", f"{max(values):.2f}"
    return low if low == high else f"{low}-{high}"


def _set_aside_message(
    reps: list[Rep], aside: list[tuple[Rep, str]], opts: SignalOptions
) -> str | None:
    """What a coach should know about the segments that are not reps (None: there are none)."""
    if not aside:
        return None
    why = "; ".join(
        f"{len(these)} {describe(these, opts)}"
        for reason, describe in SET_ASIDE_REASONS.items()
        if (these := [rep for rep, why in aside if why == reason])
    )
    if not reps:
        return (
            f"this does not look like a leg-press set: none of its {len(aside)} upward "
            f"movement(s) is one a leg press makes ({why}). Upload the recording of the set, "
            "made with the phone lying on the weight stack's top plate and the stack still "
            "for a second before the first rep and after the last"
        )
    return (
        f"{len(reps)} rep(s) kept, {len(aside)} upward movement(s) set aside ({why}): check "
        "that the phone lay still on the top plate for the whole set"
    )


def _clock_grid(
    recording: Recording, opts: SignalOptions, values: np.ndarray | None = None
) -> tuple[Callable[[], np.ndarray], np.ndarray, np.ndarray, float]:
    """A maker of the uniform grid [s], the acceleration (or ``values``, e.g. acceleration
    and gyroscope side by side) on it, dropped-sample mask, rate [Hz]
    (:func:`engine.clock.sample_grid`)."""
    samples = recording.acc_m_s2 if values is None else values
    grid = sample_grid(recording.t_s, samples, opts.max_rate_hz)
    acc = grid.acc_m_s2 if grid.acc_m_s2.ndim == 2 else grid.acc_m_s2[:, None]
    return grid.times, acc, grid.missing, grid.rate_hz


@dataclass(frozen=True)
class _Anchored:
    """What the anchoring steps give: the velocity trace and what anchors it.

    ``t_s`` [s] are the velocity's times, ``v_m_s`` the anchored velocity and
    ``v_raw_m_s`` the velocity as integrated [m/s] (their difference is the drift
    removed), ``a_m_s2`` the filtered vertical acceleration [m/s²] at those times,
    ``vertical`` the unit vertical in the phone's axes; ``rests`` and ``anchors``
    index ranges: the rests, and every zero-velocity anchor (rests or turnarounds);
    ``turnarounds`` whether the turnarounds anchor it (a set without rests between reps).
    """

    t_s: np.ndarray
    v_m_s: np.ndarray
    v_raw_m_s: np.ndarray
    a_m_s2: np.ndarray
    vertical: np.ndarray
    rests: list[tuple[int, int]]
    anchors: list[tuple[int, int]]
    turnarounds: bool = False


@dataclass(frozen=True)
class _RestFit:
    """What the rests give before the velocity is anchored on them: the unit vertical, the
    acceleration along it [m/s²], its integral [m/s], what each sample may hide of the
    velocity [m/s] (:func:`gap_uncertainty`), and the confirmed rests (index ranges)."""

    vertical: np.ndarray
    a_up: np.ndarray
    v_raw: np.ndarray
    gaps: np.ndarray
    rests: list[tuple[int, int]]


def _rest_fit(
    t: np.ndarray,
    acc: np.ndarray,
    fs: float,
    quiet: np.ndarray,
    runs: list[tuple[int, int]],
    missing: np.ndarray,
    opts: SignalOptions,
    *,
    scale_one_axis: bool = True,
    noise_m_s2: float | None = None,
    hidden_m_s: tuple[np.ndarray, float] | None = None,
) -> _RestFit | None:
    """The rests and the vertical they give (:class:`_RestFit`), or None when no quiet
    stretch proves to be a rest; :func:`_anchored_on` anchors the velocity on them. The
    samples ``acc`` are needed here only, so that the caller lets them go before the
    anchoring's own arrays are made (43 MB an hour at 500 Hz).

    Gravity and offset come first from the long quiet stretches (median), then again
    from the confirmed rests only (mean), kept where it confirms at least as many rests.
    ``noise_m_s2``: :func:`noise_level` of ``acc`` where the caller has it.
    ``hidden_m_s``: what each sample may hide of the velocity besides dropped samples
    (:func:`_clip_allowance`).
    """
    cutoff = min(opts.cutoff_hz, opts.cutoff_fraction * fs)
    sigma = noise_level(acc, fs, cutoff) if noise_m_s2 is None else noise_m_s2
    tolerance = still_tolerance(sigma, fs, opts)
    walk = 3.0 * sigma / fs  # 3-sigma velocity step of the noise per sample
    anchor = round(opts.anchor_rest_s * fs)
    rise = round(0.4 * fs)  # the last 0.4 s of a push, where a hidden lock-out would end it
    samples = _mask(longest_runs(runs), t.size)
    robust = True
    moving = ~quiet
    a_up = v_raw = gaps = None
    first: tuple[np.ndarray, int] | None = None  # round one's gravity samples, rests found
    for round_ in range(3):
        del a_up, v_raw, gaps  # the first round's arrays go before the second's are made
        vertical, a_up = vertical_acceleration(
            acc, samples, moving, robust=robust, scale_one_axis=scale_one_axis
        )
        v_raw = _velocity(a_up, fs)
        gaps = _with_hidden(gap_uncertainty(a_up, missing, fs), hidden_m_s)
        trimmed = trim_rests(v_raw, runs, tolerance, round(DETREND_REST_S * fs))
        rests = confirm_rests(v_raw, trimmed, opts, walk, anchor, gaps, missing, rise)
        if not opts.anchor_between_reps:
            rests = sorted({trimmed[0], trimmed[-1]}) if trimmed else []
        if round_ == 2 or (first is not None and len(rests) >= first[1]):
            break
        if first is not None:
            # gravity from the long rests alone anchors fewer rests than the first estimate
            # did (a sensor offset that wanders between the rests): round one again, rather
            # than hold its arrays through round two
            samples, robust, moving = first[0], True, ~quiet
            continue
        if len(rests) < 2:
            return None  # one rest anchors nothing: the set is read by its turnarounds
        first = (samples, len(rests))
        samples = _mask(_gravity_rests(rests, fs), t.size)
        robust = False
        # the motion's axis (without gravity) from the set alone: the phone handled before
        # the first rest or after the last moves along every axis, and a short rest beyond
        # the set's long ones is the phone put down elsewhere
        ends = _set_rests(rests, fs)
        moving = ~quiet
        moving[: ends[0][0]] = False
        moving[ends[-1][1] :] = False
    assert a_up is not None and v_raw is not None and gaps is not None  # each round sets them
    return _RestFit(vertical, a_up, v_raw, gaps, rests)


def _anchored_on(
    fits: list[_RestFit], t: np.ndarray, fs: float, missing: np.ndarray, opts: SignalOptions
) -> _Anchored:
    """Velocity anchored on the rests of the fit in ``fits`` (a list of one, emptied here:
    its arrays are this function's to let go), and on the turnarounds of the long stretches
    between them (:func:`_without_bent_drift`)."""
    fit = fits.pop()
    vertical, a_up, v_raw, gaps, rests = fit.vertical, fit.a_up, fit.v_raw, fit.gaps, fit.rests
    del fit
    cutoff = min(opts.cutoff_hz, opts.cutoff_fraction * fs)
    rise = round(0.4 * fs)  # the last 0.4 s of a push, where a hidden lock-out would end it
    v = zero_velocity_update(v_raw, rests, gaps, missing, rise)
    for _ in range(MAX_REST_REVISIONS):
        # a quiet stretch in mid-stroke is a steady lowering: drop the worst, anchor again
        off = off_stroke_ends(v, fs, rests)
        if not off:
            break
        rests = [r for r in rests if r not in off]
        del v  # before its successor is made
        v = zero_velocity_update(v_raw, rests, gaps, missing, rise)
    anchors = sorted(rests + _without_bent_drift(v, v_raw, a_up, fs, rests))
    del gaps  # not needed again: 14 MB an hour less at the filter's peak below
    a_filtered = _at_interval_ends(lowpass(a_up, fs, cutoff))
    del a_up
    # the velocity's times last, once the filter's arrays are gone (integrate_samples' times)
    t_v = t + 0.5 * (1.0 / fs)
    return _Anchored(t_v, v, v_raw, a_filtered, vertical, rests, anchors)


#: A rest at least this long [s] holds the stack truly still. A shorter one (a top pause
#: between touch-and-go reps) often takes in the first, slow tenths of a second of the
#: lowering: 0.2 m/s² of it in a 0.3 s pause biases gravity enough to drift 0.05 m/s
#: per second.
GRAVITY_REST_S = 0.5


#: A quiet run at least this long [s] is a rest whose own drift line is the test of where
#: the stack leaves it (:func:`engine.rests.trim_rests`): a sensor offset that wanders
#: (0.02-0.03 m/s² over seconds) tilts a long rest's velocity past the tolerance and cut
#: it short; quiet stretches of steady pushes last up to about a second.
DETREND_REST_S = 1.5


def _mask(runs: list[tuple[int, int]], n: int) -> np.ndarray:
    """Boolean mask of ``n`` samples, True inside the half-open ``runs`` (a byte a sample,
    where an index array of the same samples takes eight)."""
    mask = np.zeros(n, dtype=bool)
    for a, b in runs:
        mask[a:b] = True
    return mask


def _long_rests(rests: list[tuple[int, int]], fs: float) -> list[int]:
    """Indices of the rests at least :data:`GRAVITY_REST_S` long."""
    return [i for i, (a, b) in enumerate(rests) if b - a >= GRAVITY_REST_S * fs]


def _set_rests(rests: list[tuple[int, int]], fs: float) -> list[tuple[int, int]]:
    """The rests from the set's first to its last long one where there are two, else all:
    a short rest before or after them is the phone lying elsewhere, before it was put on
    the stack or after it was picked up (its handling is no rep)."""
    long = _long_rests(rests, fs)
    return rests[long[0] : long[-1] + 1] if len(long) >= 2 else rests


def _gravity_rests(rests: list[tuple[int, int]], fs: float) -> list[tuple[int, int]]:
    """The rests that measure gravity and the offset: the long ones where there are any,
    else all."""
    return [rests[i] for i in _long_rests(rests, fs)] or rests


#: How much of the acceleration beyond the rail a clipped sample may hide [g]: touchdown
#: ringing of 4-15 m/s² on a +-2 g range, a push's peak just past it.
CLIP_HIDDEN_G = 1.0


def _clip_allowance(t: np.ndarray, clipped_s: np.ndarray, fs: float) -> tuple[np.ndarray, float]:
    """What grid samples may hide of the velocity because the accelerometer sat at its
    range limit there: the clipped samples (indices into ``t``) and :data:`CLIP_HIDDEN_G`
    over one period [m/s] at each, zero elsewhere. The zero-velocity update puts a closing
    error there first, as it does at dropped samples, not as a ramp over the pushes."""
    at = np.unique(np.clip(np.searchsorted(t, clipped_s), 0, t.size - 1))
    return at, CLIP_HIDDEN_G * G_M_S2 / fs


def _with_hidden(gaps: np.ndarray, hidden: tuple[np.ndarray, float] | None) -> np.ndarray:
    """``gaps`` [m/s] with what the clipped samples may hide added there, in place (only at
    those samples: zeros elsewhere stay pages never written, 14 MB an hour)."""
    if hidden is not None:
        at, amount = hidden
        gaps[at] += amount
    return gaps


#: Two rests further apart than this [s] leave a stretch of touch-and-go reps over which a
#: straight line may no longer be the drift (a tilt that drifts, an offset that changes
#: with the sensor's temperature).
LONG_SPAN_S = 6.0


#: Turnarounds per term of the smooth drift fitted through a long stretch's turnarounds,
#: and the most terms: two turnarounds a rep, so a term per two reps, a cubic's worth over
#: the 8 reps of a long touch-and-go set. Each turnaround's own velocity is known to a few
#: cm/s only (the provisional velocity's residue, the sample nearest zero in a top pause),
#: so a fit through many of them is the drift, not a line from each to the next: pinned at
#: every turnaround (measured on 1120 kinematic recordings, seeds 2026/7/11/31), the set's
#: small pauses made 8 more spurious segments and 0.7 % fewer recordings counted exactly.
TURNS_PER_TERM, MAX_DRIFT_TERMS = 4, 4
#: A turnaround further from the fitted drift than this many median absolute deviations
#: of the others is left out of the second fit.
OUTLIER_MADS = 3.0
#: Least spread [m/s] of the turnarounds' velocities about the fit that counts as one.
MIN_SPREAD_M_S = 1e-3


def _without_bent_drift(
    v: np.ndarray, v_raw: np.ndarray, a_up: np.ndarray, fs: float, rests: list[tuple[int, int]]
) -> list[tuple[int, int]]:
    """Remove in place from the rest-anchored velocity ``v`` [m/s] the bent drift of each
    stretch between rests longer than :data:`LONG_SPAN_S`; return the turnarounds used.

    Between two rests the zero-velocity update removes the drift as a straight line; over a
    long stretch of touch-and-go reps a tilt or a sensor offset that wanders bends it. The
    stack stops at every turnaround (:mod:`engine.turnarounds`, found on the stretch's own
    provisional velocity), so the velocity left there is the drift's bend, and a smooth
    curve through those values, zero at both rests (:func:`_drift_through`), is taken away.
    Every long stretch is corrected so, not only one whose line misses its turnarounds by a
    median 3 cm/s as before: the sharp stops at the top, where any velocity crosses zero
    within a few samples, kept that median low while a few reps were 10-13 % off.
    """
    used = []
    for (_, stop), (start, _) in itertools.pairwise(rests):
        if (start - stop) / fs <= LONG_SPAN_S:
            continue
        span_v, span_a = v_raw[stop:start], a_up[stop:start]
        provisional = provisional_velocity(span_v, fs, cycle_period_s(span_a, fs))
        found = [(stop + a, stop + b) for a, b in turnaround_anchors(provisional, fs)]
        if len(found) < TURNS_PER_TERM:
            continue
        at = np.array([a for a, _ in found])
        terms = min(MAX_DRIFT_TERMS, len(found) // TURNS_PER_TERM)
        v[stop:start] -= _drift_through(v[at], at, stop - 1, start, terms)(np.arange(stop, start))
        used += found
    return used


def _drift_through(
    values: np.ndarray, at: np.ndarray, lo: int, hi: int, terms: int
) -> Callable[[np.ndarray], np.ndarray]:
    """The drift [m/s] through ``values`` at the sample indices ``at``: x(1 - x) times a
    polynomial of ``terms`` terms in x = (i - lo) / (hi - lo), zero at the rests ``lo`` and
    ``hi``; least squares (a linear solve: no iteration that could fail to converge), then
    once more without the values further than :data:`OUTLIER_MADS` from the first fit.
    Between a rest and the turnaround nearest it the drift is the line from zero to the
    curve's value there: the polynomial holds only over the span its turnarounds cover (a
    stretch of quiet minutes around a short set, its rests unconfirmed, took a cubic fitted
    to the set's 20 s out to 1-150 m/s over the quiet ones)."""

    def drift(i: np.ndarray, coef: np.ndarray) -> np.ndarray:
        x = (i - lo) / (hi - lo)
        out: np.ndarray = x * (1.0 - x) * np.polynomial.polynomial.polyval(x, coef)
        return out

    def basis(i: np.ndarray) -> np.ndarray:
        x = (i - lo) / (hi - lo)
        return (x * (1.0 - x))[:, None] * x[:, None] ** np.arange(terms)

    coef = np.linalg.lstsq(basis(at), values, rcond=None)[0]
    residual = np.abs(values - drift(at, coef))
    keep = residual <= OUTLIER_MADS * max(float(np.median(residual)), MIN_SPREAD_M_S)
    if terms <= keep.sum() < at.size:
        coef = np.linalg.lstsq(basis(at[keep]), values[keep], rcond=None)[0]
    first, last = int(at.min()), int(at.max())
    ends = drift(np.array([first, last]), coef)

    def measured(i: np.ndarray) -> np.ndarray:
        # beyond the outer turnarounds nothing measures the drift: a straight line to zero at
        # the rest (the zero-velocity update's own model), not the polynomial's extrapolation
        out = drift(np.clip(i, first, last), coef)
        before, after = i < first, i > last
        out[before] = ends[0] * (i[before] - lo) / (first - lo)
        out[after] = ends[1] * (hi - i[after]) / (hi - last)
        return out

    return measured


def _turnaround_velocity(
    t: np.ndarray,
    acc: np.ndarray,
    fs: float,
    missing: np.ndarray,
    runs: list[tuple[int, int]],
    opts: SignalOptions,
    *,
    scale_one_axis: bool = True,
    hidden_m_s: tuple[np.ndarray, float] | None = None,
) -> _Anchored | None:
    """Velocity of a set lifted without rests between its reps, anchored on its turnarounds
    (:mod:`engine.turnarounds`); None when it shows fewer than two.

    Without quiet runs the vertical and gravity come from the mean specific force of the
    whole recording: the stack ends where it started, so its mean acceleration is zero.
    A quiet run (``runs``) in which the turnaround-anchored velocity is still is a rest
    after all: it anchors too, in place of the turnarounds inside it.
    """
    # gravity from the quiet runs where there are any (a recording that stops mid-set has
    # a mean acceleration that is not zero), else from the whole recording
    quiet = _mask(runs, t.size) if runs else np.ones(t.size, dtype=bool)
    vertical, a_up = vertical_acceleration(
        acc, quiet, np.ones(t.size, bool), robust=bool(runs), scale_one_axis=scale_one_axis
    )
    v_raw, t_v = integrate_samples(a_up, t, fs)
    period = cycle_period_s(a_up, fs)
    anchors = turnaround_anchors(provisional_velocity(v_raw, fs, period), fs)
    if len(anchors) < 2:
        return None
    gaps = _with_hidden(gap_uncertainty(a_up, missing, fs), hidden_m_s)
    rise = round(0.4 * fs)
    cutoff = min(opts.cutoff_hz, opts.cutoff_fraction * fs)
    v = zero_velocity_update(v_raw, anchors, gaps, missing, rise)
    rests = [(a, b) for a, b in runs if float(np.median(np.abs(v[a:b]))) < STILL_M_S]
    if rests:
        # a heavy rep's first tenths of a second are quiet too: each rest ends where the
        # anchored velocity leaves it (engine.rests.trim_rests), not where the quiet run does
        tolerance = still_tolerance(noise_level(a_up, fs, cutoff), fs, opts)
        rests = trim_rests(v, rests, tolerance, round(DETREND_REST_S * fs), still_from_ends=False)
    if rests:
        outside = [(a, b) for a, b in anchors if not any(lo <= a < hi for lo, hi in rests)]
        anchors = sorted(rests + outside)
        v = zero_velocity_update(v_raw, anchors, gaps, missing, rise)
    a_filtered = _at_interval_ends(lowpass(a_up, fs, cutoff))
    return _Anchored(t_v, v, v_raw, a_filtered, vertical, rests, anchors, turnarounds=True)


def _options(options: dict[str, float | bool]) -> SignalOptions:
    unknown = set(options) - set(SignalOptions.__dataclass_fields__)
    if unknown:
        raise RecordingError(f"unknown analysis option(s): {', '.join(sorted(unknown))}")
    # each value's type is the caller's to get right (an option's type is not checked)
    changes: dict[str, Any] = options
    return replace(DEFAULT_OPTIONS, **changes)


# --- steps -----------------------------------------------------------------------------


def vertical_acceleration(
    acc: np.ndarray,
    quiet: np.ndarray,
    moving: np.ndarray,
    *,
    robust: bool = True,
    scale_one_axis: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Unit vertical and the acceleration along it [m/s²], gravity and offset removed.

    At rest an accelerometer reads the specific force, +g upwards, plus its
    offset; its mean over the quiet samples gives the vertical of a phone at
    any tilt, and subtracting its magnitude removes gravity and the offset
    along the vertical. Without gravity the mean is the offset alone, and the
    vertical is the principal axis of the motion (sign fixed later). A single
    axis reads g cos(tilt) at rest, so its readings are scaled by g over that
    (an offset along it then errs the scale by offset/g). With
    ``robust`` the median stands in for the mean (some quiet samples may be
    a stack moving at near-constant speed). ``scale_one_axis=False`` takes a single
    axis as it is: the world's vertical from :mod:`engine.orientation`, which no tilt
    shortens.
    """
    if robust:
        # axis by axis, each median partitioning its own copy: no (N, k) copy of the samples
        rest = np.array([np.median(axis[quiet], overwrite_input=True) for axis in acc.T])
    else:
        rest = acc[quiet].mean(axis=0)
    magnitude = float(np.linalg.norm(rest))
    if magnitude > 4.9:
        vertical = rest / magnitude
        if acc.shape[1] == 1 and scale_one_axis:
            # one axis sees g cos(tilt) at rest: undo the tilt's cos, taking local g as G_M_S2
            return vertical, (_along(acc, vertical) - magnitude) * max(G_M_S2 / magnitude, 1.0)
        return vertical, _along(acc, vertical) - magnitude
    centred = acc - rest
    if acc.shape[1] == 1:
        return np.ones(1), centred[:, 0]
    motion = centred[moving] if moving.sum() >= 3 else centred
    _, _, vt = np.linalg.svd(motion, full_matrices=False)
    vertical = vt[0]
    return vertical, _along(centred, vertical)


def _along(acc: np.ndarray, unit: np.ndarray) -> np.ndarray:
    """``acc @ unit`` column by column: no BLAS threads, no (N, 3) temporary."""
    out: np.ndarray = acc[:, 0] * unit[0]
    for k in range(1, acc.shape[1]):
        out += acc[:, k] * unit[k]
    return out


def _at_interval_ends(a: np.ndarray) -> np.ndarray:
    """Samples on a uniform grid moved half a period on, to the velocity's times
    (:func:`integrate_samples`): each the mean of two neighbours, the last held; in place
    (what ``np.interp`` gives there, without its 14 MB an hour)."""
    a[:-1] += a[1:]
    a[:-1] *= 0.5
    return a


def integrate_samples(a: np.ndarray, t: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """Velocity [m/s] from acceleration samples, and its times [s].

    A phone's accelerometer reports the mean acceleration over each sample
    interval (its own low-pass), so the running sum times the period is the
    exact velocity change up to the end of each interval, half a period after
    the sample time. No low-pass is applied: noise above a few Hz hardly moves
    the velocity, and a filter would blunt the sharp end of the push.
    """
    dt = 1.0 / fs
    return _velocity(a, fs), t + 0.5 * dt


def _velocity(a: np.ndarray, fs: float) -> np.ndarray:
    """The running sum of ``a`` times the period (:func:`integrate_samples`), scaled in
    place."""
    v = np.cumsum(a)
    v *= 1.0 / fs
    return v


#: Half-width of the band around -g [fraction of g] in which a coasting stack's
#: acceleration lies, and how many more samples one sign must put there than the other.
COAST_BAND, COAST_MAJORITY = 0.1, 2.0
#: Fewest samples in that band that tell the sign.
MIN_COAST_SAMPLES = 3
#: A dwell at -g this long [s] is a coast beyond doubt: it outweighs the set's end. A
#: landing on the pile passes through the band for a sample or two each way, so a few
#: samples of dwell may be the landing of a set read upside down.
SURE_COAST_S = 0.05
#: The set's last movement counts once the speed passes this fraction of its top speed: a
#: controlled lowering may be a fifth of the push's peak speed.
LAST_MOVEMENT_FRACTION = 0.1


def _upward_sign(v: np.ndarray, a: np.ndarray, rests: list[tuple[int, int]], fs: float) -> float:
    """Which way is up where gravity does not say (an export with gravity removed).

    A weight stack is never pulled down faster than it falls, and after each push it
    coasts at -g (MODEL.md, lock-out): the sign that puts the acceleration's dwell at -g,
    not at +g, is up. And a stack cannot stay up without the athlete, so every set ends
    by lowering it onto its pile: the last movement before the last rest is downward (a
    set may start at the top, held there for a touch-and-go first rep, so its first
    movement says nothing). Where the two disagree, a dwell of :data:`SURE_COAST_S` or
    more decides; a shorter one may be a landing.
    """
    coast, dwell = _coast_sign(a)
    last = _last_movement_sign(v, _set_rests(rests, fs))
    if coast and (not last or last == coast or dwell >= SURE_COAST_S * fs):
        return coast
    return last or 1.0


def _coast_sign(a: np.ndarray) -> tuple[float, int]:
    """The sign that puts the acceleration's dwell at -g (0 where it does not tell), and
    how many samples dwell there."""
    band = COAST_BAND * G_M_S2
    down = int(np.count_nonzero(np.abs(a + G_M_S2) < band))
    up = int(np.count_nonzero(np.abs(a - G_M_S2) < band))
    if max(down, up) >= MIN_COAST_SAMPLES and max(down, up) > COAST_MAJORITY * min(down, up):
        return (1.0 if down > up else -1.0), max(down, up)
    return 0.0, 0


def _last_movement_sign(v: np.ndarray, rests: list[tuple[int, int]]) -> float:
    """The sign that makes the last movement before the last rest a lowering (0 where
    there is no movement)."""
    within = v[: rests[-1][0]] if rests and rests[-1][0] > 0 else v
    if not within.size or not np.any(within):
        return 0.0
    moving = np.flatnonzero(np.abs(within) > LAST_MOVEMENT_FRACTION * np.max(np.abs(within)))
    return -1.0 if within[moving[-1]] > 0 else 1.0


# --- reps ------------------------------------------------------------------------------


def segment_reps(
    t: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    rests: list[tuple[int, int]],
    opts: SignalOptions = DEFAULT_OPTIONS,
) -> list[Rep]:
    """Concentric phases of the velocity trace, one :class:`Rep` each, in time order.

    The segments of :func:`find_segments` that a leg press can make
    (:func:`implausible`, with the ``rests`` as index ranges into ``t``).
    """
    return sort_segments(t, v, a, rests, opts)[0]


def sort_segments(
    t: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    rests: list[tuple[int, int]],
    opts: SignalOptions = DEFAULT_OPTIONS,
) -> tuple[list[Rep], list[tuple[Rep, str]]]:
    """The reps, and the segments set aside with why (see :func:`implausible`)."""
    rests_s = [(float(t[start]), float(t[stop - 1])) for start, stop in rests]
    reps, aside = [], []
    for rep in find_segments(t, v, a, opts):
        why = implausible(rep, rests_s, opts)
        if why is None:
            reps.append(rep)
        else:
            aside.append((rep, why))
    return reps, aside


def find_segments(
    t: np.ndarray, v: np.ndarray, a: np.ndarray, opts: SignalOptions = DEFAULT_OPTIONS
) -> list[Rep]:
    """Every upward excursion that passes the rep thresholds, measured as a :class:`Rep`.

    A concentric phase starts and ends with the stack still or moving down:
    between two reps the stack is lowered (v < 0) or rests (v = 0 after the
    zero-velocity update). So each upward excursion (a run of v > 0) gives at
    most one rep, around its highest peak; smaller peaks in the same
    excursion are part of that movement, not reps of their own (the rep is
    measured where the velocity stays above ``onset_fraction`` of the
    highest peak, so a slower second push after a near-stop is left out of
    its travel). The rep's
    boundaries stay inside the excursion (:func:`_crossing_time`), so the
    segments of one recording never overlap: each ends at or before the next
    one starts. Not checked here: whether a leg press could have made them
    (:func:`implausible`).
    """
    edges = np.diff((v > 0).astype(np.int8), prepend=0, append=0)
    # each excursion's first and last index: the onset searches stay inside (linear time)
    run_first, run_last = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    del edges
    reps = []
    for peak, first, last in _excursion_peaks(v, run_first, run_last, opts.min_peak_velocity_m_s):
        threshold = opts.onset_fraction * v[peak]
        below = np.flatnonzero(v[first:peak] < threshold)
        lo = first + int(below[-1]) + 1 if below.size else first
        above = np.flatnonzero(v[peak : last + 1] < threshold)
        hi = peak + int(above[0]) - 1 if above.size else last
        rep = _measure(t, v, a, lo, hi, peak, opts)
        if (
            rep is not None
            and rep.displacement_m >= opts.min_displacement_m
            and rep.duration_s >= opts.min_duration_s
        ):
            reps.append(rep)
    return reps


def _excursion_peaks(
    v: np.ndarray, run_first: np.ndarray, run_last: np.ndarray, height: float
) -> list[tuple[int, int, int]]:
    """Each upward excursion's highest peak, where it reaches ``height`` [m/s], with the
    excursion's first and last index: (peak, first, last), in time order.

    The peaks of ``scipy.signal.find_peaks(v, height=height, prominence=height)``, the
    highest of each excursion: bounded by v <= 0 on both sides, an excursion's highest
    peak is at least its own height prominent, so only an excursion at either end of the
    trace needs the prominence test. The maximum of each excursion (``reduceat``) is linear
    in the samples; find_peaks' prominences were not (each peak's search runs to the next
    higher sample: 0.9-1.3 s CPU over an hour whose velocity wavers above ``height`` for
    minutes, against 0.04 s where it does not).
    """
    if run_first.size == 0:
        return []
    tops = np.maximum.reduceat(v, run_first)  # each run up to the next one's start: v <= 0
    found = []
    for run in np.flatnonzero(tops >= height).tolist():
        first, last = int(run_first[run]), int(run_last[run])
        if first == 0 or last == v.size - 1:  # at an end of the trace: find_peaks' own test
            lo, hi = max(first - 1, 0), min(last + 2, v.size)
            peaks, _ = sps.find_peaks(v[lo:hi], height=height, prominence=height)
            if peaks.size:
                found.append((lo + int(peaks[np.argmax(v[lo:hi][peaks])]), first, last))
            continue
        top = first + int(np.argmax(v[first : last + 1]))
        flat = top + int(np.argmin(v[top : last + 2] == v[top])) - 1  # a plateau's last sample
        found.append(((top + flat) // 2, first, last))  # its middle, as find_peaks takes it
    return found


def implausible(
    rep: Rep, rests_s: list[tuple[float, float]], opts: SignalOptions = DEFAULT_OPTIONS
) -> str | None:
    """Why a leg press cannot have made this segment: "travel", "unanchored", or None.

    - "travel": the stack travels with the hip, 2L(1 - cos φ₀) from the start
      angle φ₀ to full extension (MODEL.md, figure 4), and no machine travels
      further than about 0.8 m; a longer upward travel
      (``SignalOptions.max_displacement_m``, :data:`engine.signal_options.MAX_STROKE_M`)
      is some other movement (a jump, the phone carried about) or drift.
    - "unanchored": a set starts and ends with the stack at rest, so every
      rep lies between two rests whose zero velocity anchors it (section 5
      of :func:`analyze`). Beyond the first or the last rest the velocity is
      integrated without a second anchor and its drift is unknown; a rep
      that starts as the stack leaves the last rest has ended within
      ``SignalOptions.max_unanchored_s`` (:data:`engine.signal_options.MAX_UNANCHORED_S`),
      anything later rides on drift no rest can correct (the phone moving
      about after the set, or a recording without rests).

    Parameters
    ----------
    rep : Rep
        A segment from :func:`find_segments`.
    rests_s : list of (float, float)
        The rests' start and end [s], in time order.
    opts : SignalOptions
        The limits.
    """
    if rep.displacement_m > opts.max_displacement_m:
        return "travel"
    if not rests_s:
        return "unanchored"
    first, last = rests_s[0][0], rests_s[-1][1]
    if rep.start_s < first - opts.max_unanchored_s or rep.end_s > last + opts.max_unanchored_s:
        return "unanchored"
    return None


def _measure(
    t: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    lo: int,
    hi: int,
    peak: int,
    opts: SignalOptions,
) -> Rep | None:
    dt = t[1] - t[0]
    start = _crossing_time(t, v, lo, rising=True)
    end = _crossing_time(t, v, hi, rising=False)
    if lo == 0 or hi == v.size - 1:
        return None  # the recording starts or stops mid-rep
    inside = slice(np.searchsorted(t, start, "right"), np.searchsorted(t, end, "left"))
    t_rel = np.concatenate(([0.0], t[inside] - start, [end - start]))
    v_rep = np.concatenate(([0.0], v[inside], [0.0]))
    t_peak = _refined_peak_time(t, v, peak, dt)
    displacement = float(np.trapezoid(v_rep, t_rel))
    duration = float(end - start)
    a_rep = np.interp(t_rel + start, t, a)
    after_peak = (t_rel > t_peak - start) & (a_rep < -G_M_S2)
    prop_end = t_rel[np.argmax(after_peak)] if after_peak.any() else duration
    prop = t_rel <= prop_end
    mpv = float(np.trapezoid(v_rep[prop], t_rel[prop]) / prop_end) if prop_end > 0 else 0.0
    return Rep(
        start_s=float(start),
        end_s=float(end),
        peak_velocity_m_s=float(np.max(v_rep)),
        time_to_peak_s=float(t_peak - start),
        mean_velocity_m_s=displacement / duration,
        mean_propulsive_velocity_m_s=mpv,
        duration_s=duration,
        displacement_m=displacement,
        t_s=t_rel,
        v_m_s=v_rep,
    )


#: A last velocity step this many times the one before it is a stop within one sample.
SHARP_STOP = 3.0


def _crossing_time(t: np.ndarray, v: np.ndarray, i: int, *, rising: bool) -> float:
    """Where a rep starts or ends: the secant through sample ``i`` (the first or last above
    the onset threshold) and its neighbour below it, extrapolated to v = 0, but not beyond
    the nearest sample at or below zero (a rest, or the turn to lowering)."""
    j = i - 1 if rising else i + 1
    if j < 0 or j >= v.size:
        return float(t[i])
    slope = (v[i] - v[j]) / (t[i] - t[j])
    if rising:
        k = _nearest_at_or_below_zero(v, i, -1)
        bound = t[k] if k is not None else t[0]
        return float(max(t[i] - v[i] / slope, bound)) if slope > 0 else float(t[i])
    k = _nearest_at_or_below_zero(v, i, +1)
    bound = t[k] if k is not None else t[-1]
    if slope >= 0:
        return float(t[i])
    shift = -v[i] / slope
    before = v[i] - v[i - 1] if i > 0 else 0.0
    if v[i] - v[j] > SHARP_STOP * abs(before):
        # a stop within one sample (lock-out): it lies anywhere in the interval, the secant
        # would put it at the interval's end; half the secant's reach is unbiased
        shift *= 0.5
    return float(min(t[i] + shift, bound))


def _nearest_at_or_below_zero(v: np.ndarray, i: int, direction: int) -> int | None:
    """The nearest index from ``i`` (inclusive) in ``direction`` (-1 or +1) where v <= 0,
    searched in growing windows so that a long recording costs no more per rep."""
    width = 64
    while True:
        lo, hi = (max(0, i + 1 - width), i + 1) if direction < 0 else (i, min(v.size, i + width))
        hits = np.flatnonzero(v[lo:hi] <= 0.0)
        if hits.size:
            return lo + int(hits[-1] if direction < 0 else hits[0])
        if (direction < 0 and lo == 0) or (direction > 0 and hi == v.size):
            return None
        width *= 4


def _refined_peak_time(t: np.ndarray, v: np.ndarray, i: int, dt: float) -> float:
    """Peak time refined by a parabola through the three samples around the maximum."""
    if i <= 0 or i >= v.size - 1:
        return float(t[i])
    y0, y1, y2 = v[i - 1], v[i], v[i + 1]
    denom = y0 - 2 * y1 + y2
    shift = 0.5 * (y0 - y2) / denom if denom < 0 else 0.0
    return float(t[i] + np.clip(shift, -0.5, 0.5) * dt)
