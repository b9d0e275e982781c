"""From a phone's acceleration samples to the weight stack's concentric velocity, rep by rep.

The phone lies on the top plate of the weight stack, which moves vertically
on its guide rods, so the stack's velocity is the integral of the phone's
acceleration along the vertical. The steps:

1. resample onto a uniform time grid (irregular timestamps, dropped samples);
2. find the quiet stretches (the stack at rest between reps, or held at the
   top) from the rolling spread of the low-passed signal;
3. the vertical from the mean specific force in the quiet stretches (any
   orientation, tilt, whether or not the app removed gravity); the mean also
   carries the sensor offset along the vertical, which is removed with it.
   When the app removed gravity the motion's principal axis is the vertical;
4. low-pass the vertical acceleration (zero-phase Butterworth,
   :func:`scipy.signal.sosfiltfilt`, cut-off suited to the rate) and
   integrate it to velocity;
5. zero-velocity updates: a quiet stretch is kept as a rest only if the
   velocity integrated up to it is small (a stack moving at constant speed is
   quiet too), velocity is zero in rests and the drift between two rests is
   removed as a linear ramp;
6. concentric phases are the upward excursions whose peak, displacement and
   duration pass thresholds (this ignores the eccentric lowering, the pauses
   and the touchdown ringing); each starts and ends where the velocity
   crosses a threshold, extrapolated to zero along the velocity's slope.

Per rep it reports the quantities of the thesis (section 4, figures 5-6 and
10-15: peak velocity and time to peak; MODEL.md "Outputs"), plus mean
concentric and mean propulsive velocity (the part of the concentric phase
with acceleration above -g, Sanchez-Medina et al. 2010).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field, replace

import numpy as np
from scipy import ndimage
from scipy import signal as sps

from engine.errors import RecordingError
from engine.recordings import Recording, read_recording

#: Gravity [m/s²] used for the propulsive phase (MODEL.md).
G_M_S2 = 9.81


@dataclass(frozen=True)
class SignalOptions:
    """Tuning of :func:`analyze` (defaults chosen with ``benchmarks/signal_accuracy.py``).

    Attributes
    ----------
    max_rate_hz : float
        Resampling rate cap [Hz]; faster recordings are resampled to this.
    cutoff_hz : float
        Low-pass cut-off of the vertical acceleration [Hz], capped at
        ``cutoff_fraction`` of the rate.
    cutoff_fraction : float
        Largest cut-off as a fraction of the sampling rate.
    rest_smooth_hz : float
        Low-pass cut-off [Hz] of the signal whose spread finds quiet stretches.
    rest_window_s : float
        Window [s] of the rolling spread.
    rest_floor_m_s2 : float
        Least spread threshold [m/s²]; the noise adds to it.
    rest_level_factor : float
        A quiet sample's rolling mean lies within this many spread thresholds
        of the still phone's level.
    still_velocity_m_s, still_window_s : float
        Inside a rest the integrated velocity stays within ``still_velocity_m_s``
        plus the noise's 3-sigma drift over ``still_window_s`` [s] (see :func:`trim_rests`).
    anchor_rest_s : float
        Shortest quiet stretch [s] from which a rest before it is checked backwards.
    min_rest_s : float
        Shortest quiet stretch [s] taken as a possible rest.
    rest_velocity_ratio, rest_velocity_abs_m_s : float
        A quiet stretch is a rest if the velocity integrated up to it is at most
        ``rest_velocity_abs_m_s + rest_velocity_ratio * max |v|`` of the motion before.
    min_peak_velocity_m_s, min_displacement_m, min_duration_s : float
        Smallest concentric phase counted as a rep.
    onset_fraction : float
        Rep boundaries are found where v crosses this fraction of the rep's peak.
    """

    max_rate_hz: float = 500.0
    cutoff_hz: float = 12.0
    cutoff_fraction: float = 0.3
    rest_smooth_hz: float = 4.0
    rest_window_s: float = 0.2
    rest_floor_m_s2: float = 0.05
    rest_level_factor: float = 1.5
    still_velocity_m_s: float = 0.01
    still_window_s: float = 0.5
    anchor_rest_s: float = 0.6
    min_rest_s: float = 0.15
    rest_velocity_ratio: float = 0.2
    rest_velocity_abs_m_s: float = 0.04
    min_peak_velocity_m_s: float = 0.08
    min_displacement_m: float = 0.04
    min_duration_s: float = 0.15
    onset_fraction: float = 0.1


DEFAULT_OPTIONS = SignalOptions()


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


#: Shortest recording analysed [s].
MIN_DURATION_S = 1.0


def analyze_bytes(
    data: bytes,
    *,
    filename: str | None = None,
    format: str | None = None,
    units: str | None = None,
    **options: float,
) -> Analysis:
    """Read an export (see :func:`engine.recordings.read_recording`) and :func:`analyze` it."""
    return analyze(read_recording(data, filename=filename, format=format, units=units), **options)


def analyze(recording: Recording, **options: float) -> Analysis:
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
    opts = _options(options)
    if recording.duration_s < MIN_DURATION_S:
        raise RecordingError(
            f"the recording lasts {recording.duration_s:.2f} s, too short to hold a rep: "
            "start recording before the first rep and stop after the last"
        )
    t_regular, period, ticks = regular_times(recording.t_s)
    # on a regular clock the grid is the samples themselves: no interpolation of the sharp end
    fs = min(1.0 / period, opts.max_rate_hz)
    on_clock = ticks is not None and fs == 1.0 / period
    n_grid = int(ticks[-1]) + 1 if on_clock else None
    t, acc = resample(t_regular, recording.acc_m_s2, fs, n_grid)
    missing = np.ones(t.size, dtype=bool)
    if on_clock:
        missing[ticks] = False
    else:
        missing[:] = False
    quiet = quiet_mask(acc, fs, opts)
    runs = _runs(quiet, round(opts.min_rest_s * fs))
    empty = Analysis(recording.format, recording.sample_rate_hz, (), None, t, np.zeros_like(t))
    if not runs:
        return replace(
            empty,
            message="no moment of rest found: keep the stack still for a "
            "second before the first rep and between reps",
        )
    quiet_samples = np.concatenate([np.arange(a, b) for a, b in runs])
    if len(quiet_samples) > 0.97 * t.size:
        return replace(
            empty,
            message=f"no movement found: the recording holds only rest "
            f"({t[-1]:.1f} s); record while the set is performed",
        )
    vertical, a_up = vertical_acceleration(acc, quiet_samples, ~quiet)
    sigma = noise_level(acc, fs, min(opts.cutoff_hz, opts.cutoff_fraction * fs))
    tolerance = _still_tolerance(sigma, fs, opts)
    walk = 3.0 * sigma / fs  # 3-sigma velocity step of the noise per sample
    anchor = round(opts.anchor_rest_s * fs)
    v_raw, t_v = integrate_samples(a_up, t, fs)
    gaps = gap_uncertainty(a_up, missing, fs)
    rests = confirm_rests(v_raw, trim_rests(v_raw, runs, tolerance), opts, walk, anchor, gaps)
    # again with gravity and offset from the confirmed rests only
    rest_samples = np.concatenate([np.arange(a, b) for a, b in rests])
    vertical, a_up = vertical_acceleration(acc, rest_samples, ~quiet, robust=False)
    v_raw, t_v = integrate_samples(a_up, t, fs)
    gaps = gap_uncertainty(a_up, missing, fs)
    rests = confirm_rests(v_raw, trim_rests(v_raw, runs, tolerance), opts, walk, anchor, gaps)
    a_up = lowpass(a_up, fs, min(opts.cutoff_hz, opts.cutoff_fraction * fs))
    v = zero_velocity_update(v_raw, rests, gaps)
    if not recording.includes_gravity or np.linalg.norm(acc[quiet_samples].mean(0)) < 4.9:
        sign = _upward_sign(v, rests)
        v, a_up, vertical = sign * v, sign * a_up, sign * vertical
    reps = segment_reps(t_v, v, np.interp(t_v, t, a_up), rests, opts)
    message = None
    if not reps:
        message = (
            "movement found but no lift: no upward push reached "
            f"{opts.min_peak_velocity_m_s} m/s over {opts.min_displacement_m * 100:.0f} cm"
        )
    return Analysis(
        format=recording.format,
        sample_rate_hz=recording.sample_rate_hz,
        reps=tuple(reps),
        message=message,
        t_s=t_v,
        v_m_s=v,
        rests=tuple((float(t_v[a]), float(t_v[b - 1])) for a, b in rests),
        vertical=vertical,
    )


def _options(options: dict[str, float]) -> SignalOptions:
    unknown = set(options) - set(SignalOptions.__dataclass_fields__)
    if unknown:
        raise RecordingError(f"unknown analysis option(s): {', '.join(sorted(unknown))}")
    return replace(DEFAULT_OPTIONS, **options)


# --- steps -----------------------------------------------------------------------------


def regular_times(t_s: np.ndarray) -> tuple[np.ndarray, float, np.ndarray | None]:
    """Timestamps of a regular sensor clock, fitted through jittered ones (gaps kept).

    Phones sample on a regular hardware clock but stamp the samples when they
    are delivered; integrating against jittered stamps mis-weights the
    samples. Each sample gets an index on the clock (dropped samples leave
    gaps) and the times a straight-line fit through them. When the stamps do
    not sit on one regular clock (residuals over 0.3 periods), they are kept.

    Returns
    -------
    t_s : numpy.ndarray
        The times [s], from 0.
    period_s : float
        The clock's period [s] (the median interval when the stamps are kept).
    clock_index : numpy.ndarray of int or None
        Each sample's tick on the clock from 0 (missing ticks are dropped
        samples); None when the stamps are kept.
    """
    median = float(np.median(np.diff(t_s)))
    if t_s.size < 3:
        return t_s, median, None
    period = _coherent_period(t_s[:CLOCK_SEARCH_SAMPLES], median)
    n = min(CLOCK_SEARCH_SAMPLES, t_s.size)
    # the clock's phase: the mean phasor's angle (the first stamp is jittered like the others)
    phasor = np.mean(np.exp(2j * np.pi * (t_s[:n] - t_s[0]) / period))
    start = float(t_s[0] + period * np.angle(phasor) / (2 * np.pi))
    while True:  # widen the fit step by step, so that the period's error never slips a tick
        k = _increasing(np.round((t_s[:n] - start) / period))
        period, start = np.polyfit(k, t_s[:n], 1)
        if n == t_s.size:
            break
        n = min(2 * n, t_s.size)
    fitted = start + period * k
    residual = t_s - fitted
    if np.std(residual) > 0.3 * period or np.max(np.abs(residual)) > 0.6 * period:
        return t_s, median, None
    return fitted - fitted[0], float(period), (k - k[0]).astype(np.int64)


#: Samples used to find the clock's period by phase coherence.
CLOCK_SEARCH_SAMPLES = 400


def _coherent_period(t_s: np.ndarray, guess: float) -> float:
    """The period within 5 % of ``guess`` on which the stamps' phases line up best.

    On the right period every stamp sits near a tick whatever the drops, so
    the mean phasor exp(2 pi i t / p) is longest (a periodogram of the stamps).
    """
    trial = guess * (1.0 + np.linspace(-0.05, 0.05, 1001))
    phase = np.exp(2j * np.pi * (t_s - t_s[0])[None, :] / trial[:, None])
    return float(trial[int(np.argmax(np.abs(phase.mean(axis=1))))])


def _increasing(k: np.ndarray) -> np.ndarray:
    """Ticks made strictly increasing (two stamps jittered towards each other share a tick)."""
    steps = np.arange(k.size)
    return np.maximum.accumulate(k - steps) + steps


def resample(
    t_s: np.ndarray, acc: np.ndarray, fs: float, n: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Linear interpolation onto a uniform grid at ``fs`` [Hz] (fills dropped samples).

    ``n`` fixes the number of grid points (the clock's ticks, see :func:`regular_times`).
    """
    if n is not None:
        grid = np.arange(n) / fs
    else:
        grid = np.arange(0.0, t_s[-1] + 0.5 / fs, 1.0 / fs)
        grid = grid[grid <= t_s[-1]]
    out = np.column_stack([np.interp(grid, t_s, acc[:, k]) for k in range(acc.shape[1])])
    return grid, out


def lowpass(x: np.ndarray, fs: float, cutoff_hz: float, order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth low-pass along axis 0."""
    sos = sps.butter(order, cutoff_hz, btype="low", fs=fs, output="sos")
    padlen = min(x.shape[0] - 1, 3 * (2 * len(sos) + 1) * 4)
    return sps.sosfiltfilt(sos, x, axis=0, padlen=padlen)


def noise_level(acc: np.ndarray, fs: float, cutoff_hz: float) -> float:
    """Robust white-noise standard deviation [m/s²] per axis, from the band above ``cutoff_hz``."""
    high = acc - lowpass(acc, fs, cutoff_hz)
    mad = np.median(np.abs(high - np.median(high, axis=0)), axis=0) * 1.4826
    kept = max(1.0 - 2.0 * cutoff_hz / fs, 0.05)
    return float(np.sqrt(np.mean(mad**2) / kept))


def quiet_mask(acc: np.ndarray, fs: float, opts: SignalOptions = DEFAULT_OPTIONS) -> np.ndarray:
    """Samples where the stack is still: the low-passed acceleration hardly varies around the
    level of the still phone (a stack moving with changing speed varies or sits off that level)."""
    smooth_hz = min(opts.rest_smooth_hz, 0.2 * fs)
    smooth = lowpass(acc, fs, smooth_hz, order=2)
    width = max(3, round(opts.rest_window_s * fs))
    mean = ndimage.uniform_filter1d(smooth, width, axis=0, mode="nearest")
    mean_sq = ndimage.uniform_filter1d(smooth**2, width, axis=0, mode="nearest")
    spread = np.sqrt(np.clip(mean_sq - mean**2, 0.0, None).sum(axis=1))
    cutoff = min(opts.cutoff_hz, opts.cutoff_fraction * fs)
    sigma = noise_level(acc, fs, cutoff) * np.sqrt(2.0 * smooth_hz / fs * acc.shape[1])
    threshold = opts.rest_floor_m_s2 + 3.0 * sigma
    steady = spread < threshold
    if not steady.any():
        return steady
    level = np.median(mean[steady], axis=0)
    return steady & (np.linalg.norm(mean - level, axis=1) < opts.rest_level_factor * threshold)


def _runs(mask: np.ndarray, min_length: int) -> list[tuple[int, int]]:
    """Half-open index ranges of True runs at least ``min_length`` long."""
    padded = np.concatenate(([False], mask, [False]))
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    starts, stops = edges[::2], edges[1::2]
    return [(int(a), int(b)) for a, b in zip(starts, stops, strict=True) if b - a >= min_length]


def vertical_acceleration(
    acc: np.ndarray, quiet: np.ndarray, moving: np.ndarray, *, robust: bool = True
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
    a stack moving at near-constant speed).
    """
    rest = np.median(acc[quiet], axis=0) if robust else acc[quiet].mean(axis=0)
    magnitude = float(np.linalg.norm(rest))
    if magnitude > 4.9:
        vertical = rest / magnitude
        if acc.shape[1] == 1:
            # one axis sees g cos(tilt) at rest: undo the tilt's cos, taking local g as G_M_S2
            return vertical, (acc @ vertical - magnitude) * max(G_M_S2 / magnitude, 1.0)
        return vertical, acc @ vertical - magnitude
    centred = acc - rest
    if acc.shape[1] == 1:
        return np.ones(1), centred[:, 0]
    motion = centred[moving] if moving.sum() >= 3 else centred
    _, _, vt = np.linalg.svd(motion, full_matrices=False)
    vertical = vt[0]
    return vertical, centred @ vertical


def integrate_samples(a: np.ndarray, t: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """Velocity [m/s] from acceleration samples, and its times [s].

    A phone's accelerometer reports the mean acceleration over each sample
    interval (its own low-pass), so the running sum times the period is the
    exact velocity change up to the end of each interval, half a period after
    the sample time. No low-pass is applied: noise above a few Hz hardly moves
    the velocity, and a filter would blunt the sharp end of the push.
    """
    dt = 1.0 / fs
    return np.cumsum(a) * dt, t + 0.5 * dt


def _still_tolerance(sigma: float, fs: float, opts: SignalOptions) -> float:
    """Velocity drift [m/s] that noise alone reaches over ``still_window_s`` (3 sigma)."""
    return opts.still_velocity_m_s + 3.0 * sigma * np.sqrt(opts.still_window_s / fs)


def trim_rests(
    v_raw: np.ndarray, runs: list[tuple[int, int]], tolerance: float
) -> list[tuple[int, int]]:
    """Cut from each quiet run the edges where the stack already moves.

    A heavy rep starts with so little acceleration that the first tenths of a
    second look quiet; integrating from the run's middle shows the velocity
    leaving zero. Each run keeps the stretch around its middle where the
    integrated velocity stays within ``tolerance`` [m/s] of the middle's.
    """
    trimmed = []
    for start, stop in runs:
        length = stop - start
        core_lo, core_hi = (
            start + length // 3,
            max(start + 2 * length // 3, start + length // 3 + 1),
        )
        level = float(np.mean(v_raw[core_lo:core_hi]))
        off = np.abs(v_raw[start:stop] - level) > tolerance
        after = np.flatnonzero(off[core_hi - start :])
        before = np.flatnonzero(off[: core_lo - start])
        deviation = v_raw - level
        new_stop, new_start = stop, start
        if after.size:  # back to where the velocity last crossed the rest's level
            exceed = core_hi + int(after[0])
            sign = np.sign(deviation[exceed])
            same = np.flatnonzero(np.sign(deviation[core_hi:exceed]) != sign)
            new_stop = core_hi + int(same[-1]) + 1 if same.size else core_hi
        if before.size:
            exceed = start + int(before[-1])
            sign = np.sign(deviation[exceed])
            same = np.flatnonzero(np.sign(deviation[exceed:core_lo]) != sign)
            new_start = exceed + int(same[0]) if same.size else core_lo
        if new_stop - new_start >= 2:
            trimmed.append((new_start, new_stop))
    return trimmed


def gap_uncertainty(a: np.ndarray, missing: np.ndarray, fs: float) -> np.ndarray:
    """How far [m/s] each dropped sample's interpolated acceleration may move the velocity.

    Interpolating across a dropped sample is exact where the acceleration
    changes smoothly and can miss most of a velocity change where it jumps
    (the sharp end of a push, the touchdown). Each dropped sample's bound is
    one period times the largest step between its present neighbours, doubled.
    """
    bound = np.zeros(a.size)
    idx = np.flatnonzero(missing)
    present = np.flatnonzero(~missing)
    if idx.size == 0 or present.size < 4:
        return bound
    after = np.searchsorted(present, idx).clip(2, present.size - 2)
    p2, p1, n1, n2 = (a[present[after + shift]] for shift in (-2, -1, 0, 1))
    steps = np.max(np.abs([p1 - n1, p2 - p1, n2 - n1]), axis=0)
    bound[idx] = 2.0 * steps / fs
    return bound


def confirm_rests(
    v_raw: np.ndarray,
    runs: list[tuple[int, int]],
    opts: SignalOptions = DEFAULT_OPTIONS,
    walk_m_s: float = 0.0,
    anchor_samples: int = 50,
    gaps: np.ndarray | None = None,
) -> list[tuple[int, int]]:
    """Keep the quiet runs where the stack is at rest, not moving at constant speed.

    A quiet run is a rest when the velocity integrated to it is small compared
    with the motion on the way (``SignalOptions.rest_velocity_*``, plus the
    noise's random walk, ``walk_m_s`` [m/s] per sample step, growing with the
    square root of the samples), integrated both forwards from the last rest
    and backwards from the next quiet run of at least ``anchor_samples``. A
    dropped sample at the sharp end of a push can make a moment of steady
    lowering look still one way, hardly both ways; and what dropped samples on
    a way may hide (``gaps``, see :func:`gap_uncertainty`) is allowed on it,
    which leaves the decision to the other way.
    """
    if not runs:
        return []
    hidden = np.concatenate(([0.0], np.cumsum(gaps if gaps is not None else np.zeros(v_raw.size))))
    long_runs = [r for r in runs if r[1] - r[0] >= anchor_samples]
    rests = [runs[0]]
    for start, stop in runs[1:]:
        level = float(np.mean(v_raw[start:stop]))
        anchor = rests[-1][1] - 1
        slack = hidden[start] - hidden[anchor]
        forward = _arrival(v_raw[anchor:start], level, v_raw[anchor], opts, walk_m_s, slack)
        later = [r for r in long_runs if r[0] >= stop]
        backward = True
        if later:
            nxt = later[0]
            nxt_level = float(np.mean(v_raw[nxt[0] : nxt[1]]))
            slack = hidden[nxt[0]] - hidden[stop]
            backward = _arrival(v_raw[stop : nxt[0]], level, nxt_level, opts, walk_m_s, slack)
        if forward and backward:
            rests.append((start, stop))
    return rests


def _arrival(
    path: np.ndarray,
    level: float,
    anchor_level: float,
    opts: SignalOptions,
    walk_m_s: float,
    slack_m_s: float,
) -> bool:
    """Whether a run at velocity ``level`` is at rest, seen from an anchor at ``anchor_level``."""
    reached = float(np.max(np.abs(path - anchor_level))) if path.size else 0.0
    allowed = opts.rest_velocity_abs_m_s + opts.rest_velocity_ratio * reached
    allowed += walk_m_s * np.sqrt(path.size) + slack_m_s
    return abs(level - anchor_level) <= allowed


def zero_velocity_update(
    v_raw: np.ndarray, rests: list[tuple[int, int]], gaps: np.ndarray | None = None
) -> np.ndarray:
    """Velocity zero in rests; between two rests the velocity is brought back to zero.

    What dropped samples in between may hide (``gaps``) takes the closing
    error first, as steps at those samples; the rest is drift, removed as a
    linear ramp.
    """
    gaps = gaps if gaps is not None else np.zeros(v_raw.size)
    v = np.zeros_like(v_raw)
    first_start = rests[0][0]
    v[:first_start] = v_raw[:first_start] - v_raw[first_start]
    for (_, stop), (start, _) in itertools.pairwise(rests):
        a, b = stop - 1, start
        closing = v_raw[b] - v_raw[a]
        bounds = np.concatenate(([0.0], np.cumsum(gaps[a + 1 : b + 1])))
        stepped = float(np.clip(closing, -bounds[-1], bounds[-1]))
        steps = stepped * bounds / bounds[-1] if bounds[-1] > 0 else np.zeros_like(bounds)
        ramp = np.linspace(0.0, 1.0, b - a + 1)
        v[a : b + 1] = v_raw[a : b + 1] - v_raw[a] - steps - ramp * (closing - stepped)
    last = rests[-1][1] - 1
    v[last:] = v_raw[last:] - v_raw[last]
    for start, stop in rests:
        v[start:stop] = 0.0
    return v


def _upward_sign(v: np.ndarray, rests: list[tuple[int, int]]) -> float:
    """A set starts from rest with the stack down, so the first big excursion is upward."""
    big = np.flatnonzero(np.abs(v) > 0.5 * np.max(np.abs(v))) if np.any(v) else []
    if len(big) == 0:
        return 1.0
    return 1.0 if v[big[0]] > 0 else -1.0


# --- reps ------------------------------------------------------------------------------


def segment_reps(
    t: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    rests: list[tuple[int, int]],
    opts: SignalOptions = DEFAULT_OPTIONS,
) -> list[Rep]:
    """Concentric phases of the velocity trace, one :class:`Rep` each."""
    height = opts.min_peak_velocity_m_s
    peaks, _ = sps.find_peaks(v, height=height, prominence=height)
    taken = np.zeros(v.size, dtype=bool)
    intervals: dict[tuple[int, int], int] = {}
    for peak in peaks[np.argsort(-v[peaks])]:  # highest first: it sets the rep's boundaries
        if taken[peak]:
            continue
        threshold = opts.onset_fraction * v[peak]
        lo = peak
        while lo > 0 and v[lo - 1] >= threshold and not taken[lo - 1]:
            lo -= 1
        hi = peak
        while hi < v.size - 1 and v[hi + 1] >= threshold and not taken[hi + 1]:
            hi += 1
        taken[lo : hi + 1] = True
        intervals[(lo, hi)] = peak
    reps = []
    for (lo, hi), peak in sorted(intervals.items()):
        rep = _measure(t, v, a, lo, hi, peak, opts)
        if (
            rep is not None
            and rep.displacement_m >= opts.min_displacement_m
            and rep.duration_s >= opts.min_duration_s
        ):
            reps.append(rep)
    return reps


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
    inside = (t > start) & (t < end)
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


def _crossing_time(t: np.ndarray, v: np.ndarray, i: int, *, rising: bool) -> float:
    """Where a rep starts or ends: the secant through sample ``i`` (the first or last above
    the onset threshold) and its neighbour below it, extrapolated to v = 0, but not beyond
    the nearest sample at or below zero (a rest, or the turn to lowering)."""
    j = i - 1 if rising else i + 1
    if j < 0 or j >= v.size:
        return float(t[i])
    slope = (v[i] - v[j]) / (t[i] - t[j])
    if rising:
        below = np.flatnonzero(v[: i + 1] <= 0.0)
        bound = t[below[-1]] if below.size else t[0]
        return float(max(t[i] - v[i] / slope, bound)) if slope > 0 else float(t[i])
    below = np.flatnonzero(v[i:] <= 0.0)
    bound = t[i + below[0]] if below.size else t[-1]
    return float(min(t[i] - v[i] / slope, bound)) if slope < 0 else float(t[i])


def _refined_peak_time(t: np.ndarray, v: np.ndarray, i: int, dt: float) -> float:
    """Peak time refined by a parabola through the three samples around the maximum."""
    if i <= 0 or i >= v.size - 1:
        return float(t[i])
    y0, y1, y2 = v[i - 1], v[i], v[i + 1]
    denom = y0 - 2 * y1 + y2
    shift = 0.5 * (y0 - y2) / denom if denom < 0 else 0.0
    return float(t[i] + np.clip(shift, -0.5, 0.5) * dt)
