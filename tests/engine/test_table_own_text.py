"""Bodies are parsed by numpy.loadtxt on the file's own text: the same array as the translated
path (separators to spaces, every line's fields counted), bit for bit, or the same refusal, in
every dialect and with every irregular line, across several chunks; and a reader's columns
parsed on their own are the whole table's."""

from __future__ import annotations

import numpy as np
import pytest

from engine.formats import table
from engine.formats.table import CHUNK_BYTES, parse_table

ROWS = 3 * CHUNK_BYTES // 38 + 1000  # "t,ax,ay,az" at ~38 bytes a line: over three chunks


def _body(separator: str = ",", decimal: str = ".") -> list[str]:
    rng = np.random.default_rng(11)
    values = np.column_stack([np.arange(ROWS) / 500, rng.normal(0, 3, (ROWS, 3))])
    lines = [separator.join(f"{v:.6f}" for v in row) for row in values]
    return [line.replace(".", decimal) for line in lines] if decimal != "." else lines


def _file(lines: list[str], header: str = "t,ax,ay,az", end: str = "\n") -> bytes:
    return (header + end + end.join(lines) + end).encode()


def _with_line(lines: list[str], line: str) -> list[str]:
    return [*lines[: ROWS // 2], line, *lines[ROWS // 2 + 1 :]]


CASES = {
    "comma": lambda: _file(_body()),
    "semicolon, decimal comma": lambda: _file(_body(";", ","), "t;ax;ay;az"),
    "tab": lambda: _file(_body("\t"), "t\tax\tay\taz"),
    "CRLF, blanks after separators": lambda: _file(
        [line.replace(",", ", ") for line in _body()], end="\r\n"
    ),
    "a separator ending every line": lambda: _file([line + "," for line in _body()]),
    "nan spelled out": lambda: _file(_with_line(_body(), "1.0,nan,2,3")),
    "an empty field": lambda: _file(_with_line(_body(), "1.0,,2,3")),
    "a short line": lambda: _file(_with_line(_body(), "1.0,2,3")),
    "a long line": lambda: _file(_with_line(_body(), "1.0,2,3,4,5")),
    "blank lines": lambda: _file(_with_line(_with_line(_body(), ""), "   ")),
}


@pytest.mark.parametrize("case", CASES)
def test_own_text_and_translated_text_read_a_large_body_alike(case, monkeypatch) -> None:
    data = CASES[case]()
    assert len(data) >= 3 * CHUNK_BYTES
    by_own_text = parse_table(data)
    monkeypatch.setattr(table, "_parse_own_text", lambda *args: None)  # translated path only
    translated = parse_table(data)
    assert (by_own_text.values is None) == (translated.values is None)
    if translated.values is None:
        assert by_own_text.cells == translated.cells
    else:
        assert by_own_text.values.shape == translated.values.shape
        assert np.array_equal(by_own_text.values.view(np.uint64), translated.values.view(np.uint64))


@pytest.mark.parametrize("case", CASES)
def test_columns_parsed_on_their_own_are_the_whole_tables(case) -> None:
    data = CASES[case]()
    whole = parse_table(data)
    t, acc, missing = parse_table(data).numeric_groups([0], [3, 1], [4])
    assert np.array_equal(t[:, 0].view(np.uint64), whole.numeric(0).view(np.uint64))
    assert np.array_equal(acc.view(np.uint64), whole.numeric_columns([3, 1]).view(np.uint64))
    assert acc.flags.c_contiguous
    # past the first line's fields: NaN, as Table.numeric reads them (a long line's own)
    np.testing.assert_array_equal(missing[:, 0], whole.numeric(4))
