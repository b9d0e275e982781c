"""Rests of the weight stack and the zero-velocity updates anchored on them.

Quiet stretches are found from the acceleration; each is kept as a rest only
if the velocity integrated to it is small both ways (a stack lowered at
steady speed is quiet too); between rests the velocity is brought back to
zero, first at dropped samples (which may hide a velocity change), the rest
as linear drift.
"""

from __future__ import annotations

import bisect
import itertools

import numpy as np
from scipy import ndimage

from engine.filters import lowpass, noise_level
from engine.signal_options import DEFAULT_OPTIONS, SignalOptions


def quiet_mask(
    acc: np.ndarray,
    fs: float,
    opts: SignalOptions = DEFAULT_OPTIONS,
    *,
    noise_m_s2: float | None = None,
) -> np.ndarray:
    """Samples where the stack is still: the low-passed acceleration hardly varies, and its
    magnitude is that of the still phone (a stack moving with changing speed varies or sits
    off that level; a phone that tilted since the last rest does not).

    ``noise_m_s2`` is :func:`engine.filters.noise_level` of ``acc`` above the analysis
    cutoff, where the caller has it (computed here otherwise).
    """
    smooth_hz = min(opts.rest_smooth_hz, 0.2 * fs)
    width = max(3, round(opts.rest_window_s * fs))
    # axis by axis, summing in axis order as the (N, k) reductions do: the same bits with
    # 1-D temporaries (an hour at 500 Hz is 43 MB an (N, 3) array)
    variance: np.ndarray | None = None
    magnitude_sq: np.ndarray | None = None
    for column in acc.reshape(acc.shape[0], -1).T:
        smooth = lowpass(column, fs, smooth_hz, order=2)
        mean = ndimage.uniform_filter1d(smooth, width, mode="nearest")
        # the squares and their window means in the filter's own output (the bits of
        # smooth**2 and of a new array: ndimage copies a line into its buffer first)
        np.multiply(smooth, smooth, out=smooth)
        mean_sq = ndimage.uniform_filter1d(smooth, width, mode="nearest", output=smooth)
        del smooth
        square = mean * mean
        mean_sq -= square
        var = np.clip(mean_sq, 0.0, None, out=mean_sq)
        variance = var if variance is None else np.add(variance, var, out=variance)
        del var, mean_sq
        magnitude_sq = (
            square if magnitude_sq is None else np.add(magnitude_sq, square, out=magnitude_sq)
        )
        del mean, square
    assert variance is not None and magnitude_sq is not None  # acc has a column
    spread: np.ndarray = np.sqrt(variance, out=variance)
    del variance
    cutoff = min(opts.cutoff_hz, opts.cutoff_fraction * fs)
    if noise_m_s2 is None:
        noise_m_s2 = noise_level(acc, fs, cutoff)
    sigma: float = noise_m_s2 * np.sqrt(2.0 * smooth_hz / fs * acc.shape[1])
    threshold = opts.rest_floor_m_s2 + 3.0 * sigma
    steady = spread < threshold
    del spread
    if not steady.any():
        return steady
    # the level's magnitude, not its direction: a phone tilted between two rests reads the
    # same |g| at both, a stack accelerating steadily does not
    magnitude: np.ndarray = np.sqrt(magnitude_sq, out=magnitude_sq)
    del magnitude_sq
    ends = _end_runs(steady)
    level = modal_level(magnitude[ends], threshold)
    if level < GRAVITY_FREE_LEVEL_M_S2 and acc.ndim == 2 and acc.shape[1] > 1:
        # gravity removed: the level is the offset alone, and a small acceleration adds to
        # it in quadrature (a steady lowering keeps its magnitude); no tilt changes an
        # offset, so the level's vector is the test
        ends &= np.abs(magnitude - level) < threshold
        del magnitude
        magnitude = _distance_from_level(acc, fs, smooth_hz, width, ends)
        level = 0.0
    magnitude -= level
    quiet: np.ndarray = steady & (
        np.abs(magnitude, out=magnitude) < opts.rest_level_factor * threshold
    )
    return quiet


#: Below this magnitude [m/s²] a still phone's level is an offset, not gravity (half g).
GRAVITY_FREE_LEVEL_M_S2 = 4.9


#: Steady samples sampled at most this many for the modal level (an hour at 500 Hz is 1.8 M).
MODAL_SAMPLES = 100_000


def modal_level(values: np.ndarray, width: float) -> float:
    """The level most of ``values`` share within ``width``: the median of the densest
    window of that width (a half-sample-mode-like estimate at the noise's scale).

    The still phone's level is one value at every rest, within the noise. Slow grinding
    pushes at a steady 0.1-0.4 m/s² are steady for a second each and can outnumber the
    rests, but each sits at its own, changing level: the median over every steady sample
    is theirs (10.1 m/s² where the rests read 9.76), the densest level is the rests'.
    """
    step = max(1, values.size // MODAL_SAMPLES)
    ordered = np.sort(values[::step])
    ends = np.searchsorted(ordered, ordered + width, side="right")
    best = int(np.argmax(ends - np.arange(ordered.size)))
    return float(np.median(ordered[best : ends[best]]))


#: A quiet run at least this fraction of the longest one's length is one of the set's long
#: runs, where its real rests are: a slow push at a near-steady speed is quiet for 0.5-1 s,
#: and its acceleration of ~0.1 m/s² in a median over every quiet run biased gravity (and
#: the still phone's level) enough to turn rests into movements and steady pushes into rests.
LONG_RUN_FRACTION = 0.5


def longest_runs(runs: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """The runs at least :data:`LONG_RUN_FRACTION` of the longest one's length."""
    longest = max(b - a for a, b in runs)
    return [(a, b) for a, b in runs if b - a >= LONG_RUN_FRACTION * longest]


def _end_runs(steady: np.ndarray) -> np.ndarray:
    """The samples of the first and the last long steady run (:func:`longest_runs`): a set
    begins and ends with the stack still, on the pile or held at lock-out, and a phone
    handled before or after it is steady at other levels in between its moves."""
    long = longest_runs(quiet_runs(steady, 1))
    ends = np.zeros_like(steady)
    for a, b in {long[0], long[-1]}:
        ends[a:b] = True
    return ends


def _distance_from_level(
    acc: np.ndarray, fs: float, smooth_hz: float, width: int, steady: np.ndarray
) -> np.ndarray:
    """Distance [m/s²] of the smoothed, window-averaged acceleration from its median
    over the ``steady`` samples, as a vector."""
    distance_sq = np.zeros(acc.shape[0])
    for column in acc.T:
        mean = ndimage.uniform_filter1d(
            lowpass(column, fs, smooth_hz, order=2), width, mode="nearest"
        )
        mean -= np.median(mean[steady])
        distance_sq += mean * mean
    return np.sqrt(distance_sq)


def quiet_runs(mask: np.ndarray, min_length: int) -> list[tuple[int, int]]:
    """Half-open index ranges of True runs at least ``min_length`` long."""
    padded = np.concatenate(([False], mask, [False]))
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    starts, stops = edges[::2], edges[1::2]
    return [(int(a), int(b)) for a, b in zip(starts, stops, strict=True) if b - a >= min_length]


def still_tolerance(sigma: float, fs: float, opts: SignalOptions) -> float:
    """Velocity drift [m/s] that noise alone reaches over ``still_window_s`` (3 sigma)."""
    return opts.still_velocity_m_s + 3.0 * sigma * float(np.sqrt(opts.still_window_s / fs))


def trim_rests(
    v_raw: np.ndarray,
    runs: list[tuple[int, int]],
    tolerance: float,
    detrend_samples: int | None = None,
    *,
    still_from_ends: bool = True,
) -> list[tuple[int, int]]:
    """Cut from each quiet run the edges where the stack already moves.

    A heavy rep starts with so little acceleration that the first tenths of a
    second look quiet; integrating from the run's middle shows the velocity
    leaving zero. Each run keeps the stretch around its middle where the
    integrated velocity stays within ``tolerance`` [m/s] of the middle's. A run
    whose middle itself moves by more than twice that (a pause at the top running
    into a slow lowering, all quiet) is split around its middle and each side is
    trimmed alike. A run of at least ``detrend_samples`` (default: none), and one that
    opens or closes the recording (a set starts and ends at rest), is held to the
    straight line through its middle third rather than to its level
    (:func:`_drift_line`); a shorter one may be a steady push, whose slope is movement.
    With ``still_from_ends`` (a set held by rests: it starts and ends still), the line of a
    run that opens the recording is fitted from its first sample through its middle third
    (of one that closes it, from the middle third to its last), not over the middle third
    alone; a set read by its turnarounds may open mid-movement, where only the middle
    third is known to be still.
    """
    trimmed = []
    for start, stop in runs:
        length = stop - start
        core_lo, core_hi = (
            start + length // 3,
            max(start + 2 * length // 3, start + length // 3 + 1),
        )
        detrend = detrend_samples is not None and (
            length >= detrend_samples or start == 0 or stop == v_raw.size
        )
        core = v_raw[core_lo:core_hi]
        if detrend:
            # a long rest's still velocity is a line (its level's own gravity error): only a
            # bend in its middle is movement
            core = core - _drift_line(v_raw, core_lo, core_hi, core_lo, core_hi)
        if np.ptp(core) > 2.0 * tolerance and length >= 6:
            # the middle itself moves (a pause running into a slow lowering): try each side
            trimmed += trim_rests(
                v_raw,
                [(start, core_lo), (core_hi, stop)],
                tolerance,
                detrend_samples,
                still_from_ends=still_from_ends,
            )
            continue
        if detrend:
            # a run that opens the recording was still from its first sample (and one that
            # closes it to its last): its line is fitted from there through the middle third,
            # not over the middle third alone, steep by chance over a short run (0.5 s)
            opens, closes = still_from_ends and start == 0, still_from_ends and stop == v_raw.size
            fit = (start if opens else core_lo, stop if closes else core_hi)
            line = _drift_line(v_raw, start, stop, *fit)
            kept = _still_part(v_raw[start:stop] - line, start, core_lo, core_hi, tolerance)
        else:  # a short quiet stretch may be a steady push: its slope is movement
            deviation = v_raw[start:stop] - float(np.mean(v_raw[core_lo:core_hi]))
            kept = _still_part(deviation, start, core_lo, core_hi, tolerance)
        if kept[1] - kept[0] >= 2:
            trimmed.append(kept)
    return trimmed


def _still_part(
    deviation: np.ndarray, start: int, core_lo: int, core_hi: int, tolerance: float
) -> tuple[int, int]:
    """The run's stretch around its middle third ``core_lo:core_hi`` where the velocity's
    ``deviation`` [m/s] from its still level (the run from ``start``) stays within
    ``tolerance``, cut back to where it last crossed that level."""
    off = np.abs(deviation) > tolerance
    after = np.flatnonzero(off[core_hi - start :])
    before = np.flatnonzero(off[: core_lo - start])
    new_stop, new_start = start + deviation.size, start
    if after.size:  # back to where the velocity last crossed the rest's level
        exceed = core_hi - start + int(after[0])
        sign = np.sign(deviation[exceed])
        same = np.flatnonzero(np.sign(deviation[core_hi - start : exceed]) != sign)
        new_stop = core_hi + int(same[-1]) + 1 if same.size else core_hi
    if before.size:
        exceed = int(before[-1])
        sign = np.sign(deviation[exceed])
        same = np.flatnonzero(np.sign(deviation[exceed : core_lo - start]) != sign)
        new_start = start + exceed + int(same[0]) if same.size else core_lo
    return new_start, new_stop


def _drift_line(v_raw: np.ndarray, start: int, stop: int, core_lo: int, core_hi: int) -> np.ndarray:
    """The run's still velocity: the straight line through its middle third, over the run.

    A still stack's integrated velocity drifts in a straight line at the rate of the error
    of the gravity estimate where this rest's level differs from the set's (a sensor whose
    offset wanders, a tilt that changed); the stack leaving the rest bends away from it.
    """
    core = v_raw[core_lo:core_hi]
    if core.size < 3:
        return np.full(stop - start, float(np.mean(core)))
    x = np.arange(core_lo, core_hi) - (core_lo + core_hi - 1) / 2.0
    # elementwise sums, not np.dot: no BLAS threads spun up for each rest
    slope = float(np.sum(x * (core - core.mean())) / np.sum(x * x))
    return float(core.mean()) + slope * (np.arange(start, stop) - (core_lo + core_hi - 1) / 2.0)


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


#: Speed [m/s] above which a dropped sample may hide a stop (the lock-out, within one sample).
STOP_SPEED_M_S = 0.5
#: Least closing error [m/s] put down to a hidden stop rather than to drift.
HIDDEN_STOP_MIN_M_S = 0.1


def stop_potential(
    v_raw: np.ndarray, missing: np.ndarray, level: float, rise_samples: int = 25
) -> np.ndarray:
    """Velocity change [m/s] a dropped sample may hide because the stack may have stopped in it.

    At the lock-out the stack stops within a millisecond, at the end of a push;
    a sample dropped there hides the whole stop, up to the speed at the gap
    (measured from ``level``, the velocity of the rest the integration starts
    from). Only gaps at the end of a rise of at least :data:`STOP_SPEED_M_S`
    within ``rise_samples`` count.
    """
    potential = np.zeros(v_raw.size)
    for i in np.flatnonzero(missing[1:]) + 1:
        entering = v_raw[i - 1]  # the speed the stack enters the gap with
        speed = abs(entering - level)
        rise = abs(
            entering - v_raw[max(0, int(i) - rise_samples)]
        )  # either sign: the axis may be flipped
        if speed >= STOP_SPEED_M_S and rise >= STOP_SPEED_M_S:
            potential[i] = speed
    return potential


def confirm_rests(
    v_raw: np.ndarray,
    runs: list[tuple[int, int]],
    opts: SignalOptions = DEFAULT_OPTIONS,
    walk_m_s: float = 0.0,
    anchor_samples: int = 50,
    gaps: np.ndarray | None = None,
    missing: np.ndarray | None = None,
    rise_samples: int = 25,
) -> list[tuple[int, int]]:
    """Keep the quiet runs where the stack is at rest, not moving at constant speed.

    A quiet run is a rest when the velocity integrated to it is small compared
    with the motion on the way (``SignalOptions.rest_velocity_*``, plus the
    noise's random walk, ``walk_m_s`` [m/s] per sample step, growing with the
    square root of the samples), integrated both forwards from the last rest
    and backwards from the next quiet run of at least ``anchor_samples``.

    Dropped samples (``missing``) may hide velocity changes: what the
    acceleration around them allows (``gaps``, see :func:`gap_uncertainty`)
    is allowed on that way, and a way that only matches with a hidden stop
    (:func:`stop_potential`) leaves the decision to the other way. A run is a
    rest when neither way fails and one matches plainly or the run is long
    (lowering the stack is never still that long).
    """
    if not runs:
        return []
    gaps = gaps if gaps is not None else np.zeros(v_raw.size)
    missing = missing if missing is not None else np.zeros(v_raw.size, dtype=bool)
    hidden = np.concatenate(([0.0], np.cumsum(gaps)))
    long_runs = [r for r in runs if r[1] - r[0] >= anchor_samples]
    long_starts = [r[0] for r in long_runs]
    # runs come in time order: the next long run by bisection, not a scan per run
    in_order = all(a <= b for a, b in itertools.pairwise(long_starts))

    def next_long(stop: int) -> tuple[int, int] | None:
        if in_order:
            k = bisect.bisect_left(long_starts, stop)
            return long_runs[k] if k < len(long_runs) else None
        return next((r for r in long_runs if r[0] >= stop), None)

    def way(
        lo: int, hi: int, level: float, anchor_level: float, origin: float
    ) -> tuple[bool | None, float]:
        return _arrival(
            v_raw[lo:hi],
            missing[lo:hi],
            level,
            anchor_level,
            origin,
            opts,
            walk_m_s,
            hidden[hi] - hidden[lo],
            rise_samples,
        )

    def forward(start: int, rest: tuple[int, int], level: float) -> tuple[bool | None, float]:
        anchor = rest[1] - 1
        return way(anchor, start, level, v_raw[anchor], v_raw[anchor])

    if long_runs and runs[0][1] - runs[0][0] < anchor_samples:
        # a short quiet moment before the first long rest is often the phone lying
        # elsewhere before it was handled onto the stack: judged from it, the real first
        # rest failed across the handling. The set starts at its first long rest.
        runs = runs[runs.index(long_runs[0]) :]
    rests, fits = [runs[0]], [0.0]
    for start, stop in runs[1:]:
        level = float(np.mean(v_raw[start:stop]))
        ahead, fit = forward(start, rests[-1], level)
        later = next_long(stop)
        back = []
        if later is not None:
            nxt_level = float(np.mean(v_raw[later[0] : later[1]]))
            back = [way(stop, later[0], level, nxt_level, level)[0]]
        ways = [ahead, *back]
        plain = True in ways or stop - start >= anchor_samples  # long stretches are rests
        if plain and False not in ways:
            rests.append((start, stop))
            fits.append(fit)
        elif ahead is False and len(rests) >= 2 and False not in back:
            # two quiet runs that disagree cannot both be rests: the one that agrees better
            # with the rest before them is (a stack lowered at a steady speed is quiet too,
            # and after a fast rep the allowance on the way may let it pass as a rest)
            again, fit = forward(start, rests[-2], level)
            if again is True and fit < fits[-1]:
                rests[-1], fits[-1] = (start, stop), fit
    return rests


def _arrival(
    path: np.ndarray,
    path_missing: np.ndarray,
    level: float,
    anchor_level: float,
    origin_level: float,
    opts: SignalOptions,
    walk_m_s: float,
    slack_m_s: float,
    rise_samples: int,
) -> tuple[bool | None, float]:
    """Whether a run at velocity ``level`` is at rest, seen from an anchor at ``anchor_level``:
    True, False, or None when only a stop hidden in a dropped sample would explain it; and the
    velocity error over the error allowed [-]. ``origin_level`` is the velocity of the rest at
    the path's start in time."""
    reached = float(np.max(np.abs(path - anchor_level))) if path.size else 0.0
    allowed = opts.rest_velocity_abs_m_s + opts.rest_velocity_ratio * reached
    allowed += walk_m_s * np.sqrt(path.size) + slack_m_s
    error = abs(level - anchor_level)
    fit = error / allowed
    if error <= allowed:
        return True, fit
    potential = stop_potential(path, path_missing, origin_level, rise_samples)
    if potential.size and error <= allowed + float(np.max(potential)) * 1.2:
        return None, fit
    return False, fit


def zero_velocity_update(
    v_raw: np.ndarray,
    rests: list[tuple[int, int]],
    gaps: np.ndarray | None = None,
    missing: np.ndarray | None = None,
    rise_samples: int = 25,
) -> np.ndarray:
    """Velocity zero in rests; between two rests the velocity is brought back to zero.

    What dropped samples in between may hide (``gaps``) takes the closing
    error first, as steps at those samples; a closing error of the size and
    sign of a stop hidden in a dropped sample (:func:`stop_potential`) is a
    step there; what is left is drift, removed as a linear ramp.
    """
    gaps = gaps if gaps is not None else np.zeros(v_raw.size)
    missing = missing if missing is not None else np.zeros(v_raw.size, dtype=bool)
    v = np.zeros_like(v_raw)
    first_start = rests[0][0]
    v[:first_start] = v_raw[:first_start] - v_raw[first_start]
    for (_, stop), (start, _) in itertools.pairwise(rests):
        a, b = stop - 1, start
        closing = v_raw[b] - v_raw[a]
        bounds = np.concatenate(([0.0], np.cumsum(gaps[a + 1 : b + 1])))
        stepped = float(np.clip(closing, -bounds[-1], bounds[-1]))
        steps = stepped * bounds / bounds[-1] if bounds[-1] > 0 else np.zeros_like(bounds)
        left = closing - stepped
        potential = stop_potential(v_raw[a : b + 1], missing[a : b + 1], v_raw[a], rise_samples)
        g = int(np.argmax(potential)) if potential.size else 0
        moving = v_raw[a + g] - v_raw[a]
        if (
            abs(left) > HIDDEN_STOP_MIN_M_S
            and abs(left) <= 1.2 * potential[g]
            and left * moving > 0
        ):
            steps = steps + np.where(np.arange(b - a + 1) >= g, left, 0.0)
            left = 0.0
        ramp = np.linspace(0.0, 1.0, b - a + 1)
        v[a : b + 1] = v_raw[a : b + 1] - v_raw[a] - steps - ramp * left
    last = rests[-1][1] - 1
    v[last:] = v_raw[last:] - v_raw[last]
    for start, stop in rests:
        v[start:stop] = 0.0
    return v


#: Half-width [s] of the neighbourhood in which a rest must be the stack's highest or
#: lowest point: longer than a lowering or a push, shorter than a rep cycle and a rest.
STROKE_END_WINDOW_S = 1.5
#: How far [m] a rest may lie inside the stroke and still count as at its end (the
#: integrated position's error over the window, and a rest a few cm above the stops).
STROKE_END_TOLERANCE_M = 0.04


def off_stroke_ends(
    v_m_s: np.ndarray, fs: float, rests: list[tuple[int, int]]
) -> list[tuple[int, int]]:
    """The interior rests at which the stack is not at an end of its stroke.

    A weight stack rests on its stops at the bottom or is held locked out at
    the top: wherever it is still, it is at the lowest or the highest point of
    its neighbourhood. A quiet stretch in mid-stroke is a lowering at a steady
    speed (the acceleration is as quiet as at rest) that the velocity tests of
    :func:`confirm_rests` let through, typically in a touch-and-go set. Judged
    on the position integrated from the anchored velocity ``v_m_s``; the first
    and the last rest are never judged (they hold the set).
    """
    z = np.cumsum(v_m_s) / fs
    half = round(STROKE_END_WINDOW_S * fs)
    off = []
    for start, stop in rests[1:-1]:
        level = float(np.mean(z[start:stop]))
        around = z[max(0, start - half) : stop + half]
        at_top = level >= float(around.max()) - STROKE_END_TOLERANCE_M
        at_bottom = level <= float(around.min()) + STROKE_END_TOLERANCE_M
        if not (at_top or at_bottom):
            off.append((start, stop))
    return off
