"""Zero-phase filtering and noise estimates (:mod:`scipy.signal`)."""

from __future__ import annotations

import numpy as np
from scipy import signal as sps


def lowpass(x: np.ndarray, fs: float, cutoff_hz: float, order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth low-pass along axis 0."""
    sos = sps.butter(order, cutoff_hz, btype="low", fs=fs, output="sos")
    padlen = min(x.shape[0] - 1, 3 * (2 * len(sos) + 1) * 4)
    return sps.sosfiltfilt(sos, x, axis=0, padlen=padlen)


def noise_level(acc: np.ndarray, fs: float, cutoff_hz: float) -> float:
    """Robust white-noise standard deviation [m/s²] per axis, from the band above ``cutoff_hz``.

    Axis by axis: the same numbers as on the whole (N, k) array, with a third of its
    temporaries (an hour at 500 Hz is 43 MB an array).
    """
    columns = acc.reshape(acc.shape[0], -1)
    mad = np.empty(columns.shape[1])
    for j in range(columns.shape[1]):
        high = columns[:, j] - lowpass(columns[:, j], fs, cutoff_hz)
        # the medians partition their own temporaries in place (no copies): a median
        # of absolute deviations does not depend on the order of the samples
        centre = np.median(high, overwrite_input=True)
        mad[j] = np.median(np.abs(high - centre), overwrite_input=True) * 1.4826
    kept = max(1.0 - 2.0 * cutoff_hz / fs, 0.05)
    return float(np.sqrt(np.mean(mad**2) / kept))
