"""The phone's sample clock: regular ticks under jittered or batched timestamps, and the grid.

Phones sample on a regular hardware clock (rarely on an irregular software timer) and
stamp each sample when it is delivered, late by a random delay. The accelerometer reports
the mean acceleration over each sample interval, so on the sensor's own ticks the running
sum of the samples times the period is the exact velocity; :func:`sample_grid` finds those
ticks under the stamps and returns the samples on them, dropped samples marked and filled.
Where no regular clock lies under the stamps, the stamps are the sample times and the
samples are rebinned onto a uniform grid so that the velocity at every stamp is kept.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import isotonic_regression

from engine.errors import RecordingError

__all__ = [
    "CLOCK_KINDS",
    "JITTERED_CORRELATION",
    "Clock",
    "SampleGrid",
    "find_clock",
    "interval_correlation",
    "rebin",
    "regular_times",
    "resample",
    "sample_grid",
    "stamp_jitter",
]

#: What :func:`find_clock` can find under the stamps: a regular clock stamped with jitter,
#: a regular clock delivered in bursts of nearly equal stamps, or no regular clock at all.
CLOCK_KINDS = ("regular", "batched", "bursts", "irregular")
#: ``"bursts"``: batches whose regular clock was not found (a drop inside a burst, delivery
#: delays that wander): each burst's samples are placed a period apart back from its last
#: stamp and taken as the sample times. Measured in ``benchmarks/signal_accuracy.py``
#: (batching classes of both generators at 25-100 Hz): within the goals, where the raw
#: stamps (up to ten samples on one time) were refused as too irregular.

#: Samples of the stretch on which the clock's period is searched first.
CLOCK_SEARCH_SAMPLES = 400
#: Trial periods of each stage of that search (:func:`_search_period`): steps of 2.5e-3 over
#: a quarter of the stretch, then of 1.25e-4 over all of it, which keeps a trial's drift over
#: the stamps it is tried on to a tenth of a period or less; the line fit then refines the
#: period before the fit widens.
PERIOD_TRIALS = 41
#: Half-width of the period search, relative to the guess [-]. The guess is the median
#: interval, which drops hardly move: a real rate off its nominal value is found anyway.
PERIOD_SEARCH_SPAN = 0.05
#: Factor by which the first fit widens at each step [-]: the period's error over the new
#: stamps stays a fraction of a period even for bursts a whole period late (a burst's
#: stamps share one error, so a fit over a few hundred stamps knows the period less well).
FIT_GROWTH = 1.5
#: Samples per block of the clock's tracking [-]. Each block gets its own straight line
#: (fitted with half the block before it), so a sensor clock that drifts (a random walk of
#: its rate, temperature) is followed over an hour: the line predicted from the block
#: before must stay within a fraction of a period over the next block. Blocks of 8192 lost
#: a drift of 0.05 % per hour at 500 Hz (0.3 periods off by a block's end); 4096 fix the
#: period to ~3e-6 under jitter of 0.3 periods and are few enough (440 for 1.8 M samples)
#: to keep the Python loop cheap.
CLOCK_BLOCK_SAMPLES = 4096
#: Samples over which the residual of a found clock is averaged to see whether the ticks
#: follow the stamps [-]: jitter averages out, a run of samples on the wrong ticks does not.
PERSISTENT_WINDOW = 16
#: Largest mean residual [periods] over :data:`PERSISTENT_WINDOW` samples of a clock that is
#: kept. With the right ticks it stays under 0.3 even for Gaussian jitter of 0.4 periods over
#: an hour (about 5 sigma of the window's mean); ticks that lose the stamps run a whole
#: period off for many samples.
PERSISTENT_LIMIT = 0.5
#: Weight of a dropped-sample run against the squared residual [periods²] in the period
#: search: a period a little short fits any stamps with a drop every few samples, so the
#: search prefers the period that needs fewest drops. Not more: a period 2 % long fits
#: stamps with 2 % of single drops at a cost of 1/12 (the drops absorbing its drift),
#: against the right period's jitter² plus this weight times the drops per sample.
DROP_PENALTY = 1.0
#: An interval shorter than this many periods joins two samples of one burst [-].
BURST_INTERVAL = 0.25
#: Largest typical interval within a burst, relative to the period [-]: a batch's stamps
#: are nearly equal (microseconds apart), where runs of samples between long gaps are a
#: whole period apart.
BURST_SPREAD = 0.05
#: Share of intervals within bursts from which the stamps are read as batched [-]. Jitter of
#: 0.3 periods gives about 3 % such intervals; bursts of 2 samples already give 50 %.
BATCHED_SHARE = 0.3
#: Samples over which the rough period is measured [-]; longer than a burst of batched
#: stamps.
ROUGH_SPAN = 64
#: Quantile of those spans taken [-] (see :func:`_rough_period`).
ROUGH_QUANTILE = 0.1
#: Largest spread [periods] of the stamps about a clock's ticks that are trusted. Measured
#: with ``benchmarks/clock_accuracy.py`` (4 recordings of 6 pushes per cell): up to 0.4
#: periods of Gaussian, uniform or exponential-delay jitter the velocity is as exact as on
#: the true ticks at every rate from 25 to 500 Hz; at 0.5 periods a fit at 25 Hz begins to
#: put runs of samples a tick off (peak errors 8-9 % at the 95th percentile, 2-3 % median,
#: which this bound does not all catch), at 50 Hz and above it stays within the goals.
MAX_CLOCK_JITTER = 0.45
#: Lowest clock rate [Hz] at which stamps with no clock found under them and jittered
#: (:func:`_jittered`) are integrated as given.
#: Measured with ``benchmarks/clock_accuracy.py``, such stamps (a regular clock under
#: Gaussian jitter of 0.75-1.5 periods, a software timer under jitter of 0.25-1 period) give
#: peak errors at the 95th percentile of 12-25 % at 25 Hz and 4-9 % at 50 Hz, 2.6-5.4 % at
#: 100 Hz and under 1.3 % at 200-500 Hz (medians under 1.1 % from 100 Hz).
MIN_JITTERED_RATE_HZ = 75.0
#: Largest straying from the best regular clock (:attr:`Clock.straying_periods`) of stamps
#: read as a regular clock hidden by jitter [periods]. In ``benchmarks/clock_accuracy.py``
#: a regular clock under sorted Gaussian or uniform jitter of 0.5-1 period strays 0.35-0.7
#: periods; a software timer (intervals of 0.5-1.5 periods) 0.9-9.
HIDDEN_CLOCK_STRAYING = 0.8
#: A recording's time span may hold at most this many times its samples' worth of ticks.
MAX_GRID_FACTOR = 4
#: Slowest sensor clock [Hz] taken for one: phone accelerometers run at 5 Hz and more
#: (``engine.recordings.MIN_RATE_HZ``); bursts found further apart are gaps, not a clock.
MIN_CLOCK_RATE_HZ = 5.0
#: Lag-1 correlation of the sample intervals below which the stamps are jittered [-]. Jitter
#: in the stamps of a regular clock moves each interval's end and the next one's start alike,
#: so neighbouring intervals correlate at -0.5 (about -0.3 once jitter nears half a period);
#: stamps that are the sample times themselves, however irregular, correlate near 0.
JITTERED_CORRELATION = -0.2
#: Least magnitude of the intervals' lag-1 correlation [-] of stamps that are not the sample
#: times (and at least 4 standard errors of it, 4/sqrt(N)): a software timer's independent
#: intervals correlate near 0 (-0.13 with 0.25 periods of jitter besides, which the
#: benchmark measured harmless); once stamps jittered by a period or more are sorted into
#: order, +0.3 to +0.4.
STAMPS_NOT_TIMES_CORRELATION = 0.2
#: Intervals longer than this many median intervals (dropped samples) are left out [-].
DROP_INTERVAL_FACTOR = 1.5

#: Why jittered stamps at a low rate with no clock found under them are not analysed.
TOO_JITTERED = (
    "the timestamps are too irregular to trust: the phone sampled at about {rate:.0f} Hz but "
    "stamped the samples with so much jitter that its regular clock cannot be found under "
    "them, and at so low a rate velocities from these stamps would be several percent off. "
    "Record again with the app's sensor rate set to a fixed value of 100 Hz or more (not "
    "'fastest'), the app in the foreground and the phone not busy with other apps"
)
#: Why a recording whose samples are mostly missing is not analysed.
MOSTLY_GAPS = (
    "the recording is mostly gaps ({missing:.0%} of its samples missing): record again, "
    "keeping the app in the foreground and the screen on"
)


@dataclass(frozen=True)
class Clock:
    """The sensor clock found under a recording's stamps.

    Attributes
    ----------
    kind : str
        One of :data:`CLOCK_KINDS`.
    period_s : float
        The clock's mean period [s] (the stamps' typical interval when irregular).
    ticks : numpy.ndarray of int or None
        Each sample's tick from 0, strictly increasing (missing ticks are dropped
        samples); None when irregular.
    times_s : numpy.ndarray
        Each sample's time [s] from the first: its tick's time on the clock's local
        straight line, or the stamp itself when irregular.
    jitter_periods : float
        Spread (standard deviation) of the stamps about the sample times [periods]: about
        the ticks, or estimated from the intervals when irregular.
    straying_periods : float
        Largest mean residual [periods] over :data:`PERSISTENT_WINDOW` samples of the best
        regular clock fitted through the stamps (found or not): how far the stamps stray
        from any regular clock.
    """

    kind: str
    period_s: float
    ticks: np.ndarray | None
    times_s: np.ndarray
    jitter_periods: float
    straying_periods: float = 0.0


@dataclass(frozen=True)
class SampleGrid:
    """Samples on a uniform grid, ready to be integrated (``cumsum(acc) / rate_hz``).

    Attributes
    ----------
    times : callable
        Makes the uniform grid [s] from 0, at ``rate_hz`` (:attr:`t_s`): where no sample is
        dropped it is a multiple of the period, made when a caller needs it, not held (14 MB
        an hour at 500 Hz) while the samples alone are worked on.
    acc_m_s2 : numpy.ndarray, shape (M,) or (M, k)
        The samples on it (every column carried alike, e.g. a gyroscope beside the
        acceleration [m/s²]); dropped samples filled by linear interpolation.
    missing : numpy.ndarray of bool, shape (M,)
        Grid points that hold no sample of their own (dropped, or inside a gap).
    rate_hz : float
        The grid's rate [Hz]: the clock's, or ``max_rate_hz`` when that is lower.
    clock : str
        What was found under the stamps, one of :data:`CLOCK_KINDS`.
    clock_rate_hz : float
        The sensor clock's rate [Hz] (the stamps' typical rate when irregular).
    jitter_periods : float
        Spread of the stamps about the sample times [periods] (see :class:`Clock`).
    """

    times: Callable[[], np.ndarray] = field(repr=False)
    acc_m_s2: np.ndarray
    missing: np.ndarray
    rate_hz: float
    clock: str
    clock_rate_hz: float
    jitter_periods: float

    @property
    def t_s(self) -> np.ndarray:
        """The uniform grid [s] from 0, shape (M,), at ``rate_hz``."""
        return self.times()


def sample_grid(t_s: np.ndarray, acc_m_s2: np.ndarray, max_rate_hz: float) -> SampleGrid:
    """The samples on a uniform grid: the sensor's ticks where its clock is found.

    - A regular clock under jittered stamps (``"regular"``) or under bursts of nearly
      equal stamps (``"batched"``, Android's batch delivery): the grid is the ticks
      (:func:`find_clock`), each sample on its own tick and each dropped sample a
      missing tick, filled by linear interpolation. Integrating on the ticks is exact
      for a sensor that averages over its interval, however jittered the stamps.
    - No regular clock (``"irregular"``): the stamps are taken as the sample times, each
      sample the mean over the time to its neighbours' midpoints, and the samples are
      rebinned onto the grid (:func:`rebin`) so that the running sum still gives the
      velocity integrated against the stamps, exact at every midpoint. With independent
      jitter that integral's error telescopes and does not accumulate.
    - Bursts whose clock is not found (``"bursts"``): each burst's samples a period apart
      back from its last stamp, taken as the sample times and rebinned as irregular ones.
    - A clock faster than ``max_rate_hz`` is rebinned onto a grid at ``max_rate_hz``.

    Refused only where the benchmark measured the velocity to miss the goals (jittered stamps
    with no clock under them below :data:`MIN_JITTERED_RATE_HZ`), see
    ``benchmarks/clock_accuracy.py`` (pushes of 0.5-1.5 m/s, the velocity error at each
    peak and over each push after a plain cumulative sum).

    Parameters
    ----------
    t_s : numpy.ndarray, shape (N,)
        The stamps [s], in sample order (non-decreasing; equal stamps of a burst kept).
    acc_m_s2 : numpy.ndarray, shape (N,) or (N, k)
        The samples [m/s²], and any columns to carry along (a gyroscope [rad/s]).
    max_rate_hz : float
        Highest grid rate [Hz].

    Returns
    -------
    SampleGrid

    Raises
    ------
    RecordingError
        When jittered stamps at a low rate hide the clock under them, when the recording is
        mostly gaps, or when its time runs backwards.
    """
    t = np.asarray(t_s, dtype=np.float64)
    acc = np.asarray(acc_m_s2, dtype=np.float64)
    values = acc.reshape(acc.shape[0], -1)
    if t.size < 3 or t[-1] <= t[0]:
        raise RecordingError("the recording has fewer than 3 distinct timestamps: record the set")
    back = np.flatnonzero(np.diff(t) < 0)
    if back.size:
        raise RecordingError(
            f"the time runs backwards (from {t[back[0]]:.6g} s to {t[back[0] + 1]:.6g} s): the "
            "file is not one continuous recording; export it again without editing it"
        )
    clock = find_clock(t)
    rate = 1.0 / clock.period_s
    if clock.kind == "irregular" and rate < MIN_JITTERED_RATE_HZ and _jittered(t, clock):
        raise RecordingError(TOO_JITTERED.format(rate=rate))
    fs = min(rate, max_rate_hz)
    span = clock.times_s[-1]
    # a "clock" slower than any phone's is a few bursts of samples far apart: mostly gaps
    if rate < MIN_CLOCK_RATE_HZ or span * fs > MAX_GRID_FACTOR * t.size + 1000:
        steps = np.diff(t)
        typical = 1.0 / float(np.median(steps[steps > 0]))  # the rate within the bursts
        expected = span * min(max(fs, typical), max_rate_hz)
        raise RecordingError(MOSTLY_GAPS.format(missing=max(0.0, 1.0 - t.size / expected)))
    kind, period_s, jitter = clock.kind, clock.period_s, clock.jitter_periods
    ticks, times = clock.ticks, clock.times_s
    del clock  # its times (14 MB an hour) go before the grid is made, where ticks are used
    if ticks is not None:
        del times
        grid, out, missing = _on_ticks(ticks, values, period_s, fs)
    else:
        grid, out, missing = _on_stamps(times, values, fs)
    return SampleGrid(
        times=grid,
        acc_m_s2=out.reshape((out.shape[0], *acc.shape[1:])),
        missing=missing,
        rate_hz=float(fs),
        clock=kind,
        clock_rate_hz=1.0 / period_s,
        jitter_periods=jitter,
    )


def _jittered(t_s: np.ndarray, clock: Clock) -> bool:
    """Whether stamps with no clock found are jittered, not the sample times themselves.

    Either they hug a regular clock too closely for a software timer's (a timer's times
    wander off any regular clock by a period or more, :data:`HIDDEN_CLOCK_STRAYING`) while
    too jittered for its ticks to be found, or their intervals are correlated
    (:data:`STAMPS_NOT_TIMES_CORRELATION`).
    """
    if clock.straying_periods <= HIDDEN_CLOCK_STRAYING:
        return True
    limit: float = max(STAMPS_NOT_TIMES_CORRELATION, 4.0 / np.sqrt(t_s.size))
    return abs(interval_correlation(t_s)) > limit


def _on_ticks(
    ticks: np.ndarray, values: np.ndarray, period_s: float, fs: float
) -> tuple[Callable[[], np.ndarray], np.ndarray, np.ndarray]:
    """The grid's times (a maker), the samples on their ticks, dropped ones filled (rebinned
    when ``fs`` is lower), and the missing ticks.

    Where no tick is dropped the samples are returned as they are (``values`` itself,
    when row-major), not copied.
    """
    n = int(ticks[-1]) + 1
    if n == ticks.size and fs * period_s > 1.0 - 1e-9 and values.flags.c_contiguous:
        # no tick dropped: the samples are the grid's as they are (no copy of 43 MB an hour
        # at 500 Hz; row-major as the filled copy would be, so every reduction sums alike)
        return _multiples(n, period_s), values, np.zeros(n, dtype=bool)
    missing = np.ones(n, dtype=bool)
    missing[ticks] = False
    full = np.empty((n, values.shape[1]))
    full[ticks] = values
    gaps = np.flatnonzero(missing)
    for c in range(values.shape[1]):  # only the dropped ticks are interpolated
        full[gaps, c] = np.interp(gaps, ticks, values[:, c])
    if fs * period_s > 1.0 - 1e-9:
        return _multiples(n, period_s), full, missing
    grid = np.arange(0.0, (n - 1) * period_s + 0.5 / fs, 1.0 / fs)
    edges = (np.arange(n + 1) - 0.5) * period_s
    cells = np.concatenate((grid - 0.5 / fs, [grid[-1] + 0.5 / fs]))
    out = rebin(edges, full, cells)
    held = rebin(edges, missing[:, None].astype(np.float64), cells)[:, 0]
    return _held(grid), out, held >= 0.5


def _multiples(n: int, period_s: float) -> Callable[[], np.ndarray]:
    """A maker of the ``n`` ticks' times [s], ``np.arange(n) * period_s``."""

    def times() -> np.ndarray:
        grid = np.arange(n, dtype=np.float64)  # the same values, with no int array
        grid *= period_s
        return grid

    return times


def _held(grid: np.ndarray) -> Callable[[], np.ndarray]:
    """A maker that gives ``grid`` itself (a grid made anyway, to rebin the samples on)."""
    return lambda: grid


def _on_stamps(
    times_s: np.ndarray, values: np.ndarray, fs: float
) -> tuple[Callable[[], np.ndarray], np.ndarray, np.ndarray]:
    """The samples rebinned from their stamps, each the mean up to its neighbours' midpoints."""
    grid = np.arange(0.0, times_s[-1] + 0.5 / fs, 1.0 / fs)
    grid = grid[grid <= times_s[-1]]
    cells = np.concatenate((grid - 0.5 / fs, [grid[-1] + 0.5 / fs]))
    mid = 0.5 * (times_s[1:] + times_s[:-1])
    edges = np.concatenate(
        (
            [min(cells[0], 2 * times_s[0] - mid[0])],
            mid,
            [max(cells[-1], 2 * times_s[-1] - mid[-1])],
        )
    )
    out = rebin(edges, values, cells)
    d = np.diff(times_s)
    typical = float(np.median(d[d > 0]))
    gap = np.flatnonzero(d > 2.0 * typical)  # an interval of two typical ones and more
    # grid points inside a gap, half a typical interval clear of the samples on either side
    first = np.searchsorted(grid, times_s[gap] + 0.5 * typical, side="right")
    stop = np.searchsorted(grid, times_s[gap + 1] - 0.5 * typical, side="left")
    change = np.zeros(grid.size + 1, dtype=np.int64)
    np.add.at(change, first, 1)
    np.add.at(change, np.maximum(stop, first), -1)
    return _held(grid), out, np.cumsum(change[:-1]) > 0


def rebin(edges_s: np.ndarray, values: np.ndarray, cells_s: np.ndarray) -> np.ndarray:
    """Means over the ``cells_s`` edges of values held between ``edges_s`` (integral kept).

    Each value holds from its edge to the next (a sample's mean over its interval); the
    running integral is interpolated at the cells' edges, so the integral up to any cell
    edge, and with it the velocity, is that of the samples.

    Parameters
    ----------
    edges_s : numpy.ndarray, shape (N + 1,)
        Non-decreasing edges [s] of the samples' intervals.
    values : numpy.ndarray, shape (N, k)
        The samples' means over their intervals.
    cells_s : numpy.ndarray, shape (M + 1,)
        Increasing edges [s] of the cells, within ``edges_s``.

    Returns
    -------
    numpy.ndarray, shape (M, k)
    """
    widths = np.diff(edges_s)[:, None]
    running = np.vstack((np.zeros((1, values.shape[1])), np.cumsum(values * widths, axis=0)))
    at = np.column_stack(
        [np.interp(cells_s, edges_s, running[:, c]) for c in range(values.shape[1])]
    )
    return np.diff(at, axis=0) / np.diff(cells_s)[:, None]


# --- the clock ---------------------------------------------------------------------------


def find_clock(t_s: np.ndarray) -> Clock:
    """The regular sensor clock under the stamps, or why there is none (:class:`Clock`).

    1. Bursts: where a third of the intervals or more are far shorter than the typical
       period and nearly zero (:data:`BURST_SPREAD`), the stamps are delivery times of
       batches; each burst's stamps are moved back from its last (the freshest sample's)
       by whole periods of the bursts' ends. This is exact when a full FIFO loses its
       oldest samples; a drop inside a burst cannot be placed from the stamps.
    2. The period: the trial within +-5 % of the median interval on which the first
       stamps fit a strictly increasing run of ticks best (:func:`_nearest_ticks`; a
       periodogram of the stamps fails once jitter nears half a period); for batches, the
       period of the bursts' ends.
    3. The ticks: a straight line per block of :data:`CLOCK_BLOCK_SAMPLES`, each refitted
       from the one before, so the period's error never slips a tick and a drifting clock
       is followed.
    4. The check: the residual averaged over :data:`PERSISTENT_WINDOW` samples stays under
       :data:`PERSISTENT_LIMIT` periods (jitter averages out, wrong ticks do not), and its
       spread under :data:`MAX_CLOCK_JITTER`. Else the stamps are taken as the sample
       times, and their jitter is estimated from the intervals (:func:`stamp_jitter`),
       with how far they stray from the best regular clock (``straying_periods``).

    Parameters
    ----------
    t_s : numpy.ndarray, shape (N,)
        The stamps [s], in sample order.
    """
    # Memory: an hour at 500 Hz is 14 MB an array, and this function's arrays were the peak
    # of a whole analysis; each goes once used, and the steps work in place (same numbers)
    t = np.asarray(t_s, dtype=np.float64)
    if t[0] != 0.0:  # a recording's stamps start at 0 (engine.recordings): no copy of them
        t = t - t[0]
    d = np.diff(t)
    rough = _rough_period(t)
    short = d < BURST_INTERVAL * rough
    median_interval = float(np.median(d))
    stamps, guess = t, median_interval
    batched = bool(np.mean(short) >= BATCHED_SHARE)
    burst_ends = 0
    if batched:
        unbatched, period = _unbatch(t, rough)
        # a burst's stamps are nearly equal; runs of samples a tick apart between gaps are not
        batched = float(np.median(d[short])) < BURST_SPREAD * period
        burst_ends = int(np.count_nonzero(d >= BURST_INTERVAL * rough))
        if batched:
            stamps, guess = unbatched, period
        del unbatched
    del d, short
    if t.size >= 3 and guess > 0:
        ticks, fitted = _track(stamps, guess, search=not batched)
        period = _line(ticks, stamps)[0]
        residual = stamps - fitted
        residual /= period
        jitter = float(np.std(residual))
        # a burst's stamps share one delivery delay: average over as many bursts as stamps
        burst = t.size / (1 + burst_ends) if batched else 1
        window = min(round(PERSISTENT_WINDOW * burst), t.size)
        running = np.empty(residual.size + 1)
        running[0] = 0.0
        np.cumsum(residual, out=running[1:])
        del residual
        persistent = running[window:] - running[:-window]
        del running
        persistent /= window
        # the largest |x| with no copy for np.abs (a NaN kept, as np.max(np.abs(x)) keeps it)
        straying = float(np.maximum(persistent.max(), -persistent.min()))
        del persistent
        if straying <= PERSISTENT_LIMIT and jitter <= MAX_CLOCK_JITTER:
            ticks -= ticks[0]
            fitted -= fitted[0]
            return Clock(
                kind="batched" if batched else "regular",
                period_s=period,
                ticks=ticks,
                times_s=fitted,
                jitter_periods=jitter,
                straying_periods=straying,
            )
        del ticks, fitted
    else:
        straying = np.inf
    if batched:
        times = np.maximum.accumulate(stamps - stamps[0])  # a burst past the next one's start
        return Clock("bursts", guess, None, times, stamp_jitter(times), straying)
    return Clock("irregular", median_interval, None, t, stamp_jitter(t), straying)


def stamp_jitter(t_s: np.ndarray) -> float:
    """Spread of stamps about their sample times [periods], from the intervals alone.

    Jitter e in the stamps makes neighbouring intervals share it with opposite signs, so
    their covariance is -var(e); the irregular intervals of a software timer add none.
    Intervals holding drops (over :data:`DROP_INTERVAL_FACTOR` typical ones) are left out.
    """
    d = np.diff(t_s)
    if d.size < 3:
        return 0.0
    median = float(np.median(d))
    x = d - np.mean(d[d < DROP_INTERVAL_FACTOR * median])
    pairs = (d[1:] < DROP_INTERVAL_FACTOR * median) & (d[:-1] < DROP_INTERVAL_FACTOR * median)
    covariance = float(np.mean((x[1:] * x[:-1])[pairs])) if pairs.any() else 0.0
    return float(np.sqrt(max(-covariance, 0.0)) / median) if median > 0 else np.inf


def _rough_period(t: np.ndarray) -> float:
    """A low quantile (:data:`ROUGH_QUANTILE`) over spans of :data:`ROUGH_SPAN` samples of
    their mean interval [s]: bursts move it by at most a burst over a span, and gaps, which
    only lengthen spans, not at all unless nearly every span holds one."""
    if t.size <= 2 * ROUGH_SPAN:
        return float((t[-1] - t[0]) / (t.size - 1))
    spans = t[ROUGH_SPAN::ROUGH_SPAN] - t[:-ROUGH_SPAN:ROUGH_SPAN]
    return float(np.quantile(spans, ROUGH_QUANTILE) / ROUGH_SPAN)


def _unbatch(t: np.ndarray, rough_s: float) -> tuple[np.ndarray, float]:
    """Stamps of batches moved back by whole periods from each burst's last one, and the
    period [s] between the bursts' last stamps.

    A burst is delivered after its last sample was taken, so the last stamp is the
    freshest; the samples before it were taken a period apart. A drop inside a burst
    shifts its earlier samples by a tick, which costs the velocity nothing.
    """
    ends = np.concatenate((np.flatnonzero(np.diff(t) >= BURST_INTERVAL * rough_s), [t.size - 1]))
    burst = np.searchsorted(ends, np.arange(t.size))
    last = ends[burst]
    # the period between burst ends over many bursts (drops hardly move the median)
    span = min(32, ends.size - 1)
    if span >= 1:
        period = float(np.median((t[ends[span:]] - t[ends[:-span]]) / (ends[span:] - ends[:-span])))
    else:
        period = rough_s
    return t[last] - (last - np.arange(t.size)) * period, period


def _line(k: np.ndarray, t: np.ndarray) -> tuple[float, float]:
    """Least-squares straight line t = start + period * k: (period, start) [s]."""
    # elementwise sums, not np.dot: BLAS threads cost milliseconds per call on a busy machine
    k_mean, t_mean = float(np.mean(k)), float(np.mean(t))
    dk = k - k_mean
    # the products in place: two full-length temporaries at a time, not three
    products = t - t_mean
    products *= dk
    covariance = float(np.sum(products))
    np.multiply(dk, dk, out=products)
    period = float(covariance / np.sum(products))
    return period, t_mean - period * k_mean


def _nearest_ticks(
    t_s: np.ndarray, index: np.ndarray, start_s: float, period_s: float
) -> np.ndarray:
    """The strictly increasing ticks nearest the stamps [s] of a clock (least squares).

    Ticks rise by at least one per sample, so ``k - index`` (the samples dropped so far)
    never decreases. Rounding each stamp alone breaks that where two stamps jittered towards
    each other share a tick; making the later one's tick the next, as a running maximum does,
    shifts every following sample by a tick up to the next dropped sample whenever the earlier
    stamp was the one pushed past half a period. The isotonic regression of the dropped count
    pools such a stamp with its neighbours instead, and their rounded mean keeps all but that
    one on their ticks.
    """
    dropped = isotonic_regression((t_s - start_s) / period_s - index).x
    ticks: np.ndarray = (np.round(dropped) + index).astype(np.int64)
    return ticks


def _search_period(t: np.ndarray, guess_s: float) -> tuple[float, float]:
    """(period, start) [s] of the trial period whose ticks fit the stamps ``t`` best.

    Coarse to fine: :data:`PERIOD_TRIALS` trials over +-:data:`PERIOD_SEARCH_SPAN` on the
    first quarter of the stamps (a trial's error then drifts at most a tenth of a period
    over them), then as many around the best on all of them.
    """
    step = 2 * PERIOD_SEARCH_SPAN / (PERIOD_TRIALS - 1)
    coarse = guess_s * (1.0 + np.linspace(-PERIOD_SEARCH_SPAN, PERIOD_SEARCH_SPAN, PERIOD_TRIALS))
    best = _best_trial(t[: max(t.size // 4, 3)], coarse)
    fine = best * (1.0 + np.linspace(-step, step, PERIOD_TRIALS))
    return _line(_trial_ticks(t, _best_trial(t, fine))[1], t)


def _best_trial(t: np.ndarray, trials: np.ndarray) -> float:
    return float(trials[int(np.argmin([_trial_ticks(t, p)[0] for p in trials]))])


def _trial_ticks(t: np.ndarray, period_s: float) -> tuple[float, np.ndarray]:
    """(cost, ticks) of the stamps ``t`` on a trial period [s]: the mean squared residual
    [periods²] plus :data:`DROP_PENALTY` per run of drops and sample."""
    index = np.arange(t.size)
    y = (t - t[0]) / period_s - index
    pooled = isotonic_regression(y).x
    # the clock's phase from the pooled means (precise where single stamps are not)
    phase = np.angle(np.mean(np.exp(2j * np.pi * pooled))) / (2 * np.pi)
    dropped = np.round(pooled - phase)
    runs = np.count_nonzero(np.diff(dropped))
    cost = float(np.mean((y - phase - dropped) ** 2)) + DROP_PENALTY * runs / t.size
    return cost, index + dropped


def _track(t: np.ndarray, guess_s: float, *, search: bool) -> tuple[np.ndarray, np.ndarray]:
    """Ticks of the samples and their times [s] on the clock's local lines.

    Without ``search`` the guess is taken as the period (the bursts' last stamps give it to
    ~1e-4 over the whole recording, better than a search over the first few hundred
    stamps, each burst a whole period late or not).

    Each stretch's ticks come from an isotonic fit reaching :data:`TICK_MARGIN` samples
    beyond it on both sides: near the end of its data an isotonic fit follows the last
    stamps' jitter (a false drop), inside it does not.
    """
    n = t.size
    stop = min(n, CLOCK_SEARCH_SAMPLES)
    if search:
        period, start = _search_period(t[:stop], guess_s)
    else:
        period, start = _line(_trial_ticks(t[:stop], guess_s)[1], t[:stop])
    first = min(n, CLOCK_BLOCK_SAMPLES)
    while True:  # widen the first fit step by step, so that the period's error never slips a tick
        ticks = _ticks_within(t, 0, stop, start, period)
        period, start = _line(ticks, t[:stop])
        if stop == first:
            break
        stop = min(round(FIT_GROWTH * stop), first)
    ticks = np.empty(n, np.int64)  # the rest set block by block below, each before it is read
    ticks[:stop] = _ticks_within(t, 0, stop, start, period)
    period, start = _line(ticks[:stop], t[:stop])
    fitted = np.empty(n)
    fitted[:stop] = start + period * ticks[:stop]
    a = stop
    while a < n:
        b = n if n - a < 1.5 * CLOCK_BLOCK_SAMPLES else a + CLOCK_BLOCK_SAMPLES
        overlap = max(0, a - CLOCK_BLOCK_SAMPLES // 2)
        lo, hi = max(0, a - TICK_MARGIN), min(n, b + TICK_MARGIN)
        index = np.arange(lo, hi)
        k: np.ndarray | None = None
        for _ in range(2):  # predicted from the block before, then refitted with this one
            found = _nearest_ticks(t[lo:hi], index, start, period)
            # continue the count of the ticks already set: a line a little off must not slip
            # the whole block by a tick (the next fit would carry the slip on)
            found = found[a - lo : b - lo] + int(np.median(ticks[lo:a] - found[: a - lo]))
            found = np.maximum(found, ticks[a - 1] + 1 + np.arange(b - a))
            if k is not None and np.array_equal(found, k):
                break  # the refitted line keeps the ticks: it is their fit already
            k = found
            period, start = _line(np.concatenate((ticks[overlap:a], k)), t[overlap:b])
        assert k is not None  # the loop's first pass sets it
        ticks[a:b] = k
        fitted[a:b] = start + period * k
        a = b
    return ticks, fitted


#: Samples beyond a stretch that its ticks' isotonic fit reaches on each side [-].
TICK_MARGIN = 256


def _ticks_within(t: np.ndarray, a: int, b: int, start_s: float, period_s: float) -> np.ndarray:
    """The ticks of samples ``a:b`` on a clock, fitted with :data:`TICK_MARGIN` around them."""
    lo, hi = max(0, a - TICK_MARGIN), min(t.size, b + TICK_MARGIN)
    return _nearest_ticks(t[lo:hi], np.arange(lo, hi), start_s, period_s)[a - lo : b - lo]


# --- the interfaces engine.signal used before sample_grid -------------------------------


def regular_times(t_s: np.ndarray) -> tuple[np.ndarray, float, np.ndarray | None]:
    """Times of the regular sensor clock under the stamps (gaps kept), see :func:`find_clock`.

    Returns
    -------
    t_s : numpy.ndarray
        The times [s] on the clock from 0, or the stamps as given when irregular.
    period_s : float
        The clock's period [s] (the stamps' typical interval when irregular).
    clock_index : numpy.ndarray of int or None
        Each sample's tick on the clock from 0 (missing ticks are dropped samples); None
        when no regular clock lies under the stamps.
    """
    if t_s.size < 3:
        return t_s, float(np.median(np.diff(t_s))), None
    clock = find_clock(t_s)
    if clock.ticks is None:
        return t_s, clock.period_s, None
    return clock.times_s, clock.period_s, clock.ticks


def interval_correlation(t_s: np.ndarray) -> float:
    """Lag-1 correlation [-] of the sample intervals (about the median, drops left out).

    Near -0.5 for a regular clock stamped with jitter, near 0 for irregular sampling
    stamped at the sample times (see :data:`JITTERED_CORRELATION`).
    """
    d = np.diff(t_s)
    if d.size < 3:
        return 0.0
    median = float(np.median(d))
    x = d - median
    pairs = (d[1:] < DROP_INTERVAL_FACTOR * median) & (d[:-1] < DROP_INTERVAL_FACTOR * median)
    spread = float(np.sum((x[:-1] ** 2)[pairs]))
    return float(np.sum((x[1:] * x[:-1])[pairs]) / spread) if spread > 0 else 0.0


def resample(
    t_s: np.ndarray, acc: np.ndarray, fs: float, n: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Linear interpolation onto a uniform grid at ``fs`` [Hz] (fills dropped samples).

    ``n`` fixes the number of grid points (the clock's ticks, see :func:`regular_times`).
    :func:`sample_grid` rebins instead, which keeps the velocity.
    """
    if n is not None:
        grid = np.arange(n) / fs
    else:
        grid = np.arange(0.0, t_s[-1] + 0.5 / fs, 1.0 / fs)
        grid = grid[grid <= t_s[-1]]
    out = np.column_stack([np.interp(grid, t_s, acc[:, k]) for k in range(acc.shape[1])])
    return grid, out
