"""Zero-velocity anchors of a set lifted without rests: the turnarounds of the stack.

Most people lift a leg press touch-and-go: the lowering turns straight into
the next push, with no rest at the bottom and no pause at the top, so
:mod:`engine.rests` finds nothing to anchor the velocity on. What every set
still has is its turnarounds: the stack stops for an instant at the bottom of
each rep and at the top of it. Where those instants are depends on the drift
itself, so they are found on a provisional velocity whose drift is removed
without anchors: the integrated velocity high-passed, zero-phase, well below
the set's cycle frequency. A drift that is constant or slowly varying (a
sensor offset, an error of the gravity estimate) passes into the provisional
velocity attenuated by the filter; the rep's own motion, whose mean over a
cycle is zero (the stack returns to where it started), passes almost
unchanged. The anchors are then single samples at the provisional velocity's
zero crossings between the excursions, and :func:`engine.rests.zero_velocity_update`
removes the drift between them as it does between rests.
"""

from __future__ import annotations

import numpy as np
from scipy import signal as sps

from engine.filters import lowpass

#: Cycle periods [s] a set is searched for: a fast touch-and-go rep takes about 1 s
#: down and up, a grinding one near failure with a slow lowering up to about 8 s.
CYCLE_PERIOD_RANGE_S = (0.8, 8.0)
#: High-pass corner of the provisional velocity, as a fraction of the cycle frequency.
#: A 2nd-order Butterworth run forwards and backwards passes the cycle's fundamental
#: with a gain of 1 / (1 + 0.4^4) = 0.97 and a ramp of drift with none.
HIGHPASS_CYCLE_FRACTION = 0.4
#: Bounds [Hz] of that corner.
HIGHPASS_RANGE_HZ = (0.05, 0.4)
#: An excursion of the provisional velocity counts once it passes this fraction of the
#: set's typical peak speed (or :data:`MIN_EXCURSION_M_S`): smaller wiggles are noise
#: or a pause, not a movement that turns.
EXCURSION_FRACTION = 0.08
#: Least excursion speed [m/s].
MIN_EXCURSION_M_S = 0.04
#: Two excursions of one sign are two movements when the velocity stays below the
#: threshold between them for this long [s] (a pause at the top, a stop in the lowering).
MIN_PAUSE_S = 0.15


def cycle_period_s(a_m_s2: np.ndarray, fs: float) -> float:
    """The set's dominant cycle period [s], from the autocorrelation of the acceleration.

    Parameters
    ----------
    a_m_s2 : numpy.ndarray
        Vertical acceleration [m/s²] on a uniform grid.
    fs : float
        Sampling rate [Hz].

    Returns
    -------
    float
        The lag of the highest autocorrelation peak within :data:`CYCLE_PERIOD_RANGE_S`;
        the longest period of that range when the recording is too short or shows none.
    """
    lo, hi = (round(p * fs) for p in CYCLE_PERIOD_RANGE_S)
    smooth = lowpass(a_m_s2 - a_m_s2.mean(), fs, min(5.0, 0.3 * fs))
    if smooth.size < 2 * lo:
        return CYCLE_PERIOD_RANGE_S[1]
    corr = sps.correlate(smooth, smooth, mode="full", method="fft")[smooth.size - 1 :]
    window = corr[lo : min(hi, smooth.size // 2) + 1]
    if window.size < 3:
        return CYCLE_PERIOD_RANGE_S[1]
    peaks, _ = sps.find_peaks(window)
    if peaks.size == 0:
        return CYCLE_PERIOD_RANGE_S[1]
    return float((lo + peaks[np.argmax(window[peaks])]) / fs)


def provisional_velocity(v_raw_m_s: np.ndarray, fs: float, period_s: float) -> np.ndarray:
    """The integrated velocity [m/s] with its drift high-passed away (zero phase).

    Parameters
    ----------
    v_raw_m_s : numpy.ndarray
        Velocity integrated from the acceleration, drift included [m/s].
    fs : float
        Sampling rate [Hz].
    period_s : float
        The set's cycle period [s] (:func:`cycle_period_s`).
    """
    corner = float(np.clip(HIGHPASS_CYCLE_FRACTION / period_s, *HIGHPASS_RANGE_HZ))
    sos = sps.butter(2, corner, btype="high", fs=fs, output="sos")
    centred = v_raw_m_s - np.linspace(v_raw_m_s[0], v_raw_m_s[-1], v_raw_m_s.size)
    return sps.sosfiltfilt(sos, centred, padlen=min(centred.size - 1, round(2 * period_s * fs)))


def turnaround_anchors(v_m_s: np.ndarray, fs: float) -> list[tuple[int, int]]:
    """Zero-velocity anchors at the turnarounds of a (provisional) velocity trace.

    The trace is cut into excursions, runs beyond ± the excursion threshold
    (:data:`EXCURSION_FRACTION` of the typical peak speed). Between two
    excursions the stack stopped once: where they have opposite signs, at the
    sample where the velocity crosses zero; where they have the same sign (a
    pause of at least :data:`MIN_PAUSE_S` between two pushes, or within a
    lowering), at the sample nearest zero.

    Returns
    -------
    list of (int, int)
        Half-open index ranges of one sample each, in time order, in the form
        :func:`engine.rests.zero_velocity_update` takes rests.
    """
    speed = np.abs(v_m_s)
    if speed.size < 3 or not np.any(speed > 0):
        return []
    typical = float(np.percentile(speed, 95))
    threshold = max(EXCURSION_FRACTION * typical, MIN_EXCURSION_M_S)
    state = np.where(v_m_s > threshold, 1, np.where(v_m_s < -threshold, -1, 0))
    moving = np.flatnonzero(state)
    if moving.size == 0:
        return []
    # each excursion: a run of one sign, broken only by sub-threshold samples that neither
    # change the sign nor last a pause
    change = np.flatnonzero(
        (np.diff(state[moving]) != 0) | (np.diff(moving) > round(MIN_PAUSE_S * fs))
    )
    ends = moving[change]  # last sample of an excursion
    starts = moving[change + 1]  # first sample of the next
    anchors = []
    for end, start in zip(ends, starts, strict=True):
        gap = v_m_s[end : start + 1]
        flips = np.flatnonzero(np.sign(gap[:-1]) != np.sign(gap[1:]))
        if state[end] != state[start] and flips.size:
            # the crossing's sample: of the two around the sign change, the one nearer zero
            k = int(flips[0])
            k += int(abs(gap[k + 1]) < abs(gap[k]))
        else:
            k = int(np.argmin(np.abs(gap)))
        anchors.append((int(end + k), int(end + k + 1)))
    return anchors
