"""Large bodies are parsed by pandas on the file's own text: the same array as numpy's path,
bit for bit, or the same refusal, in every dialect and with every irregular line."""

from __future__ import annotations

import numpy as np
import pytest

from engine.formats import table
from engine.formats.table import PANDAS_BYTES, parse_table

ROWS = PANDAS_BYTES // 38 + 1000  # "t,ax,ay,az" at ~38 bytes a line: just over the threshold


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
def test_pandas_and_numpy_read_a_large_body_alike(case, monkeypatch) -> None:
    data = CASES[case]()
    assert len(data) >= PANDAS_BYTES
    by_pandas = parse_table(data)
    monkeypatch.setattr(table, "PANDAS_BYTES", 10 * len(data))  # numpy's path only
    by_numpy = parse_table(data)
    assert (by_pandas.values is None) == (by_numpy.values is None)
    if by_numpy.values is None:
        assert by_pandas.cells == by_numpy.cells
    else:
        assert by_pandas.values.shape == by_numpy.values.shape
        assert np.array_equal(by_pandas.values.view(np.uint64), by_numpy.values.view(np.uint64))
