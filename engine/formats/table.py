"""Turn the bytes of a delimited text export into a header and columns of strings.

Phone apps write CSV in a handful of dialects: phyphox alone offers five
separator/decimal choices (``,``/``.``, tab/``.``, ``;``/``.``, tab/``,``,
``;``/``,``). :class:`csv.Sniffer` cannot tell a decimal comma from a
separator (with ``;`` and decimal ``,`` both characters are equally regular on
every line, and it prefers ``,``), so the separator is chosen here with a
small rule and the splitting itself (quotes, embedded separators) is left to
the :mod:`csv` module.
"""

from __future__ import annotations

import csv
import io
import re
from dataclasses import dataclass

import numpy as np

from engine.errors import RecordingError

#: Separators tried, in order of preference: a file whose lines split
#: consistently on tab or ``;`` uses ``,`` (if at all) as its decimal mark.
SEPARATORS = ("\t", ";", ",")

#: Lines sampled to choose the dialect.
SNIFF_LINES = 40

_DECIMAL_COMMA = re.compile(r"^[+-]?\d+,\d+([eE][+-]?\d+)?$")
_NUMBER = re.compile(r"^[+-]?(\d+([.,]\d*)?|[.,]\d+)([eE][+-]?\d+)?$|^[+-]?(nan|inf)$", re.I)


@dataclass(frozen=True)
class Table:
    """A parsed delimited text file.

    Attributes
    ----------
    header : tuple of str or None
        Column names (stripped), or None when the first line holds data.
    rows : list of list of str
        Data rows as strings, trailing empty field (trailing separator) removed.
    separator : str
        Field separator.
    decimal : str
        Decimal mark, ``"."`` or ``","``.
    quoted_header : bool
        Whether the header's fields were quoted in the file.
    crlf : bool
        Whether lines end with CR LF.
    """

    header: tuple[str, ...] | None
    rows: list[list[str]]
    separator: str
    decimal: str
    quoted_header: bool
    crlf: bool

    @property
    def n_columns(self) -> int:
        return len(self.header) if self.header is not None else len(self.rows[0])

    def column_strings(self, index: int) -> list[str]:
        """The strings of one column (missing fields as empty strings)."""
        return [row[index] if index < len(row) else "" for row in self.rows]

    def numeric(self, index: int) -> np.ndarray:
        """One column as float64; empty or unparsable fields become NaN."""
        return to_float(self.column_strings(index), self.decimal)


def decode_text(data: bytes) -> str:
    """Decode an export to text, refusing binary data.

    Raises
    ------
    RecordingError
        For empty input or bytes that are not text.
    """
    if not data or not data.strip():
        raise RecordingError("the file is empty: export the recording again and upload that file")
    if b"\x00" in data[:65536]:
        raise RecordingError(
            "the file is not a text CSV (it holds binary data): upload the CSV or zip "
            "that the phone app exported"
        )
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        text = data.decode("cp1252", errors="replace")
    sample = text[:65536]
    control = sum(1 for ch in sample if ord(ch) < 32 and ch not in "\r\n\t")
    if control > 0.01 * len(sample) or sample.count("\ufffd") > 0.01 * len(sample):
        raise RecordingError(
            "the file is not a text CSV (it holds binary data): upload the CSV or zip "
            "that the phone app exported"
        )
    return text


def parse_table(text: str) -> Table:
    """Split a text export into header and rows, choosing separator and decimal mark.

    Raises
    ------
    RecordingError
        When no separator splits the lines into at least two columns.
    """
    crlf = "\r\n" in text[:4096]
    lines = [line for line in text.splitlines() if line.strip()]
    if not lines:
        raise RecordingError("the file is empty: export the recording again and upload that file")
    separator = _choose_separator(lines[:SNIFF_LINES])
    rows = list(csv.reader(io.StringIO("\n".join(lines)), delimiter=separator))
    rows = [_strip_trailing_empty([field.strip() for field in row]) for row in rows]
    first = lines[0].lstrip()
    header: tuple[str, ...] | None = None
    if _is_header(rows[0]):
        header = tuple(rows[0])
        rows = rows[1:]
    decimal = _choose_decimal(rows[:SNIFF_LINES], separator)
    if header is None and not rows:
        raise RecordingError("the file holds no data rows")
    return Table(
        header=header,
        rows=rows,
        separator=separator,
        decimal=decimal,
        quoted_header=header is not None and first.startswith('"'),
        crlf=crlf,
    )


def to_float(values: list[str], decimal: str = ".") -> np.ndarray:
    """Convert strings to float64, with NaN for empty or unparsable fields."""
    if decimal == ",":
        values = [v.replace(",", ".") for v in values]
    array = np.asarray(values, dtype=object)
    try:
        return np.asarray(array.astype(np.float64))
    except (ValueError, TypeError, OverflowError):
        out = np.empty(len(values), dtype=np.float64)
        for i, value in enumerate(values):
            try:
                out[i] = float(value)
            except (ValueError, TypeError, OverflowError):
                out[i] = np.nan
        return out


def is_number(field: str) -> bool:
    """Whether a field reads as a number (either decimal mark, E notation, NaN)."""
    return bool(_NUMBER.match(field.strip()))


def _strip_trailing_empty(row: list[str]) -> list[str]:
    while row and row[-1] == "":
        row = row[:-1]
    return row


def _split(line: str, separator: str) -> list[str]:
    try:
        return next(csv.reader([line], delimiter=separator))
    except (csv.Error, StopIteration):
        return [line]


def _choose_separator(lines: list[str]) -> str:
    for separator in SEPARATORS:
        counts = [len(_strip_trailing_empty(_split(line, separator))) for line in lines]
        data_counts = counts[1:] or counts
        if min(data_counts) >= 2 and _mostly_equal(data_counts):
            return separator
    raise RecordingError(
        "could not find the columns of this file (no comma, semicolon or tab separates "
        "them): upload the CSV exactly as the phone app exported it"
    )


def _mostly_equal(counts: list[int]) -> bool:
    most = max(set(counts), key=counts.count)
    return counts.count(most) >= 0.8 * len(counts)


def _is_header(row: list[str]) -> bool:
    numeric = sum(1 for field in row if is_number(field))
    return numeric < 0.5 * max(len(row), 1)


def _choose_decimal(rows: list[list[str]], separator: str) -> str:
    if separator == ",":
        return "."
    fields = [field for row in rows for field in row]
    if any(_DECIMAL_COMMA.match(field) for field in fields):
        return ","
    return "."
