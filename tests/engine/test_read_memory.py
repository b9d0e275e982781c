"""Memory of a long recording's read and analysis (issue 11, item 7): the file is parsed a chunk
at a time into the columns a reader uses, and the analysis holds few full-length arrays at once.

The figures are Python's own allocation count (tracemalloc, which numpy reports to), so they do
not depend on the machine or the allocator; ``benchmarks/read_speed.py`` measures the hour's
peak RSS.
"""

from __future__ import annotations

import io
import tracemalloc

import numpy as np
import pytest
from scipy import signal as sps

from engine.filters import lowpass
from engine.formats import readers
from engine.formats.table import parse_table
from engine.recordings import read_recording
from engine.signal import analyze_bytes

N = 300_000  # 10 min at 500 Hz


def _phyphox(n: int = N) -> bytes:
    """A phone on the stack: gravity, sensor noise, a set of 8 reps every 3 min."""
    t = np.arange(n) / 500.0
    acc = np.random.default_rng(5).normal(0.0, 0.03, size=(n, 3))
    acc[:, 2] += 9.81
    phase = t % 180.0
    in_set = phase < 8 * 2.5
    acc[in_set, 2] += 2.0 * np.sin(2 * np.pi * phase[in_set] / 2.5)
    names = ["Time (s)", *(f"Acceleration {a} (m/s^2)" for a in "xyz")]
    names.append("Absolute acceleration (m/s^2)")
    out = io.StringIO()
    out.write(",".join(f'"{name}"' for name in names) + "\n")
    np.savetxt(
        out, np.column_stack([t, acc, np.linalg.norm(acc, axis=1)]), fmt="%.9E", delimiter=","
    )
    return out.getvalue().encode()


def _peak_bytes(call) -> tuple[object, int]:
    call()  # imports and caches first: only the call's own arrays are counted below
    tracemalloc.start()
    try:
        result = call()
        return result, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_a_reader_parses_only_its_columns_and_no_whole_table() -> None:
    data = _phyphox()
    table = parse_table(data)
    raw = readers.read_phyphox(table)
    assert raw.acc.shape == (N, 3) and raw.acc.flags.c_contiguous
    assert "_body" not in table.__dict__  # the five-column table was never built
    recording, peak = _peak_bytes(lambda: read_recording(data))
    assert recording.n_samples == N
    # time and three axes are 4 columns; the read's peak stays under 8 (a whole table of 5
    # and copies of 4 were 9, plus the temporaries of the checks)
    assert peak < 2.0 * N * 4 * 8, peak / (N * 32)


def test_an_analysis_holds_few_full_length_arrays() -> None:
    data = _phyphox()
    result, peak = _peak_bytes(lambda: analyze_bytes(data))
    assert len(result.reps) > 0
    # read and analysis together, in arrays of a float a sample: 9-10 now (the samples are 3)
    assert peak < 12 * N * 8, peak / (N * 8)


@pytest.mark.parametrize("shape", [(1,), (2,), (30,), (65_536,), (200_001,), (150_000, 3)])
@pytest.mark.parametrize("order", [2, 4])
def test_lowpass_is_sosfiltfilt_to_the_bit_in_sample_order(shape, order) -> None:
    x = np.random.default_rng(7).normal(size=shape)
    sos = sps.butter(order, 12.0, btype="low", fs=500.0, output="sos")
    padlen = min(shape[0] - 1, 3 * (2 * len(sos) + 1) * 4)
    expected = sps.sosfiltfilt(sos, x, axis=0, padlen=padlen)
    got = lowpass(x, 500.0, 12.0, order=order)
    assert got.shape == expected.shape
    assert np.array_equal(got.view(np.uint64), expected.view(np.uint64))
    # contiguous in sample order: np.interp does not copy it whole at every call
    assert got.flags.c_contiguous
