"""Zero-phase filtering and noise estimates (:mod:`scipy.signal`)."""

from __future__ import annotations

import numpy as np
from scipy import signal as sps

#: Samples filtered per call in :func:`lowpass`: bounds its memory beyond the output.
FILTER_CHUNK_SAMPLES = 1 << 16


def lowpass(x: np.ndarray, fs: float, cutoff_hz: float, order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth low-pass along axis 0.

    :func:`scipy.signal.sosfiltfilt` with odd padding, to the bit, run a chunk at a time
    with the filter's state carried over: the memory is the output alone (sosfiltfilt
    holds the padded input and both passes' outputs, three arrays of 14 MB an hour at
    500 Hz), and the output is in sample order, contiguous (sosfiltfilt's is a reversed
    view, which ``np.interp`` copies whole at every call).
    """
    sos = sps.butter(order, cutoff_hz, btype="low", fs=fs, output="sos")
    x = np.asarray(x)
    n = x.shape[0]
    edge = min(n - 1, 3 * (2 * len(sos) + 1) * 4)
    # the odd extension's two ends (sosfiltfilt's padding), each side of x
    left = 2 * x[0:1] - x[edge:0:-1]
    right = 2 * x[-1:] - x[-2 : -(edge + 2) : -1]
    zi = sps.sosfilt_zi(sos).reshape((len(sos), 2) + (1,) * (x.ndim - 1))
    out = np.empty((n + 2 * edge, *x.shape[1:]), dtype=np.result_type(sos, x, zi))
    state = zi * (left[0:1] if edge else x[0:1])
    position = 0
    pieces = [left] + [x[a : a + FILTER_CHUNK_SAMPLES] for a in range(0, n, FILTER_CHUNK_SAMPLES)]
    for piece in [*pieces, right]:
        if len(piece):
            out[position : position + len(piece)], state = sps.sosfilt(sos, piece, axis=0, zi=state)
            position += len(piece)
    state = zi * out[-1:]
    for stop in range(out.shape[0], 0, -FILTER_CHUNK_SAMPLES):
        start = max(0, stop - FILTER_CHUNK_SAMPLES)
        # sosfilt filters a copy of its input, so the chunk is overwritten only afterwards
        backward, state = sps.sosfilt(sos, out[start:stop][::-1], axis=0, zi=state)
        out[start:stop] = backward[::-1]
    return out[edge : edge + n]


def noise_level(acc: np.ndarray, fs: float, cutoff_hz: float) -> float:
    """Robust white-noise standard deviation [m/s²] per axis, from the band above ``cutoff_hz``.

    Axis by axis: the same numbers as on the whole (N, k) array, with a third of its
    temporaries (an hour at 500 Hz is 43 MB an array).
    """
    columns = acc.reshape(acc.shape[0], -1)
    mad = np.empty(columns.shape[1])
    for j in range(columns.shape[1]):
        # the band above the cutoff in the low-pass's own output, and the deviations in
        # place after it: one array at a time
        high = lowpass(columns[:, j], fs, cutoff_hz)
        np.subtract(columns[:, j], high, out=high)
        # the medians partition their own temporaries in place (no copies): a median
        # of absolute deviations does not depend on the order of the samples
        centre = np.median(high, overwrite_input=True)
        high -= centre
        mad[j] = np.median(np.abs(high, out=high), overwrite_input=True) * 1.4826
    kept = max(1.0 - 2.0 * cutoff_hz / fs, 0.05)
    return float(np.sqrt(np.mean(mad**2) / kept))
