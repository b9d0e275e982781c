"""The table parser: numbers parsed in C for every dialect, strings only where a field is text."""

from __future__ import annotations

import csv
import io

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from engine.errors import RecordingError
from engine.formats.table import CHUNK_BYTES, MAX_SAMPLES, parse_table
from engine.recordings import read_recording


def _reference(text: str, separator: str, decimal: str) -> np.ndarray:
    """The body's numbers as the csv module and float() read them, line by line."""
    lines = [line for line in text.splitlines() if line.strip()][1:]
    rows = []
    for row in csv.reader(io.StringIO("\n".join(lines)), delimiter=separator):
        while row and row[-1].strip() == "":
            row = row[:-1]
        rows.append([float(f.strip().replace(decimal, ".")) for f in row])
    return np.array(rows)


def _text(separator: str, decimal: str, *, newline: str = "\n", trailing: str = "") -> str:
    rng = np.random.default_rng(3)
    lines = [separator.join(["t", "ax", "ay", "az"]) + trailing]
    for i in range(200):
        values = [i * 0.002, *rng.normal(0, 3, 3)]
        cells = [f"{v:.9E}" if i % 2 else f"{v:.6f}" for v in values]
        lines.append(separator.join(c.replace(".", decimal) for c in cells) + trailing)
    return newline.join(lines) + newline


@pytest.mark.parametrize(
    "separator,decimal", [(",", "."), ("\t", "."), (";", "."), ("\t", ","), (";", ",")]
)
@pytest.mark.parametrize("newline", ["\n", "\r\n"])
@pytest.mark.parametrize("trailing", ["", "SEP"])
def test_numbers_parsed_in_c_match_the_csv_module(separator, decimal, newline, trailing):
    text = _text(separator, decimal, newline=newline, trailing=separator if trailing else "")
    table = parse_table(text.encode())
    assert table.values is not None  # the numbers-only path, no strings per field
    assert (table.separator, table.decimal) == (separator, decimal)
    assert table.crlf is (newline == "\r\n")
    np.testing.assert_array_equal(table.values, _reference(text, separator, decimal))


def test_blank_lines_bom_and_no_final_newline():
    text = "\ufeff\n\nt,ax\n0.0,1.5\n\n0.01,2.5\n   \n0.02,3.5"
    table = parse_table(text.encode())
    assert table.header == ("t", "ax")
    np.testing.assert_array_equal(table.values, [[0.0, 1.5], [0.01, 2.5], [0.02, 3.5]])


def test_old_mac_line_ends():
    table = parse_table(b"t,ax\r0.0,1.5\r0.01,2.5\r")
    np.testing.assert_array_equal(table.values, [[0.0, 1.5], [0.01, 2.5]])


def test_spaces_around_fields_and_nan():
    table = parse_table(b"t, ax, ay\n0.0, 1.5, NaN\n0.01 ,nan, -inf\n")
    assert table.header == ("t", "ax", "ay")
    np.testing.assert_array_equal(table.values, [[0.0, 1.5, np.nan], [0.01, np.nan, -np.inf]])


def test_across_chunk_boundaries():
    n = CHUNK_BYTES // 20 + 1000  # more than one chunk
    body = "".join(f"{i},{i % 7}.25\n" for i in range(n))
    table = parse_table(("i,x\n" + body).encode())
    assert table.values is not None and table.values.shape == (n, 2)
    np.testing.assert_array_equal(table.values[:, 0], np.arange(n))
    np.testing.assert_array_equal(table.values[:, 1], np.arange(n) % 7 + 0.25)


@pytest.mark.parametrize(
    "odd_row,expected",
    [
        ("0.5,,2", [0.5, np.nan, 2.0]),  # an empty field
        ('0.5,"1.5","2"', [0.5, 1.5, 2.0]),  # quoted numbers
        ("0.5,2.5,7,8", [0.5, 2.5, 7.0]),  # a ragged row
        ("0.5,abc,2", [0.5, np.nan, 2.0]),  # text in a number column
    ],
)
def test_irregular_bodies_fall_back_to_strings(odd_row, expected):
    rows = [f"{i * 0.01:.2f},1.5,3" for i in range(20)]
    rows[10] = odd_row
    table = parse_table(("t,ax,ay\n" + "\n".join(rows)).encode())
    assert table.values is None
    got = np.column_stack([table.numeric(i) for i in range(3)])
    assert got.shape == (20, 3)
    np.testing.assert_array_equal(got[10], expected)
    np.testing.assert_array_equal(got[11], [0.11, 1.5, 3.0])


def test_datetime_time_column_is_kept_as_text():
    lines = ["time;gFx;gFy;gFz;"]
    lines += [f"2018-10-03 17:23:55.{i:02d}00;0,01;0,02;1,00;" for i in range(30)]
    table = parse_table("\n".join(lines).encode())
    assert table.values is None
    assert table.column_strings(0)[1] == "2018-10-03 17:23:55.0100"
    assert table.numeric(3)[0] == pytest.approx(1.0)


def test_samples_are_capped_at_a_named_limit():
    data = b"t,ax\n" + b"0,1\n" * (MAX_SAMPLES + 100)
    with pytest.raises(RecordingError, match="2,000,000 samples"):
        read_recording(data, units="g")


def test_an_hour_at_500_hz_is_read():
    # the cap is above an hour at 500 Hz (1.8 M samples), so such a recording is read
    assert MAX_SAMPLES >= 3600 * 500


_DIALECTS = [(",", "."), ("\t", "."), (";", "."), ("\t", ","), (";", ",")]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    dialect=st.sampled_from(_DIALECTS),
    newline=st.sampled_from(["\n", "\r\n"]),
    trailing=st.booleans(),
    values=st.lists(
        st.lists(
            st.floats(
                allow_nan=False, allow_infinity=False, width=64, min_value=-1e9, max_value=1e9
            ),
            min_size=3,
            max_size=3,
        ),
        min_size=2,
        max_size=60,
    ),
    style=st.sampled_from(["{:.9E}", "{:.6f}", "{!r}", "{:.3g}"]),
)
def test_any_numeric_table_parses_as_the_csv_module_reads_it(
    dialect, newline, trailing, values, style
):
    separator, decimal = dialect
    end = separator if trailing else ""
    lines = [separator.join(["t", "ax", "ay"]) + end]
    for i, row in enumerate(values):
        cells = [f"{i * 0.01:.2f}", *(style.format(v) for v in row[1:])]
        lines.append(separator.join(c.replace(".", decimal) for c in cells) + end)
    text = newline.join(lines) + newline
    table = parse_table(text.encode())
    assert table.values is not None
    np.testing.assert_array_equal(table.values, _reference(text, separator, decimal))
