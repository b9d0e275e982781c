"""Turn the bytes of a delimited text export into a header and numeric columns.

Phone apps write CSV in a handful of dialects: phyphox alone offers five
separator/decimal choices (``,``/``.``, tab/``.``, ``;``/``.``, tab/``,``,
``;``/``,``). :class:`csv.Sniffer` cannot tell a decimal comma from a
separator (with ``;`` and decimal ``,`` both characters are equally regular on
every line, and it prefers ``,``), so the dialect is chosen here with a small
rule, on the first lines only, with the :mod:`csv` module splitting them.

The body is then parsed in two ways:

- **numbers only** (nearly every export): in chunks of :data:`CHUNK_BYTES`, each
  parsed by :func:`numpy.loadtxt` (its C reader, on the chunk's own text: the
  file's separator, a decimal comma turned into a point by :meth:`bytes.translate`).
  A chunk it does not read as ``n_fields`` numbers on every line (ragged rows,
  empty fields, ``nan`` or ``inf`` spelled out, a separator ending every line) is
  judged the stricter way: checked to hold the same number of fields on every line
  and no empty field, its separators translated to spaces and parsed again, so
  both ways give the same array or both refuse. No Python object per row or field.
- **anything else** (quoted fields, date-time stamps, empty fields, ragged
  rows): the :mod:`csv` module, row by row, as strings.

The body is parsed when it is first asked for, not by :func:`parse_table`. A reader
that names the columns it uses (:meth:`Table.numeric_groups`) gets them in one pass
straight into their own arrays: the memory is the file's bytes, one chunk and the
columns kept (an hour of phyphox at 500 Hz: 58 MB of time and acceleration, not
72 MB of five columns and then the copies of four).

Why :func:`numpy.loadtxt`: it parses an hour at 500 Hz (7-9 M fields) in 0.3-0.7 s
of CPU, faster than ``numpy.fromstring`` on translated text (0.9 s) and than
``pandas.read_csv`` once its import (~0.45 s of CPU and ~30 MB) is counted; its
numbers are those of :func:`float`, to the bit.
"""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from engine.errors import RecordingError

#: Separators tried, in order of preference: a file whose lines split
#: consistently on tab or ``;`` uses ``,`` (if at all) as its decimal mark.
SEPARATORS = ("\t", ";", ",")

#: Lines sampled to choose the dialect.
SNIFF_LINES = 40

#: Most data rows read: a bit above one hour at 500 Hz (1.8 M samples).
MAX_SAMPLES = 2_000_000

#: Most lines of a file read: :data:`MAX_SAMPLES` rows, a header and a few lines of notes.
MAX_LINES = MAX_SAMPLES + SNIFF_LINES

#: Bytes parsed at a time by the numbers-only path (bounds the memory of a parse; a call
#: of :func:`numpy.loadtxt` costs ~0.1 ms besides the parse).
CHUNK_BYTES = 1_000_000

#: Bytes of the start of a file decoded to choose the dialect and check for binary data.
HEAD_BYTES = 65_536

_DECIMAL_COMMA = re.compile(r"^[+-]?\d+,\d+([eE][+-]?\d+)?$")
_NUMBER = re.compile(r"^[+-]?(\d+([.,]\d*)?|[.,]\d+)([eE][+-]?\d+)?$|^[+-]?(nan|inf)$", re.I)
_NOT_BLANK = re.compile(rb"\S")
_NEWLINE = ord("\n")
_SPACE = ord(" ")
#: Bytes that text holds hardly ever (ASCII control characters other than tab and line ends).
_CONTROL_BYTES = bytes(c for c in range(32) if c not in b"\t\n\r")


@dataclass(frozen=True)
class Table:
    """A delimited text file: its dialect and header, and its body parsed on demand.

    Attributes
    ----------
    header : tuple of str or None
        Column names (stripped), or None when the first line holds data.
    separator : str
        Field separator.
    decimal : str
        Decimal mark, ``"."`` or ``","``.
    quoted_header : bool
        Whether the header's fields were quoted in the file.
    crlf : bool
        Whether lines end with CR LF.
    values : numpy.ndarray or None, shape (n_rows, n_fields)
        The body as float64, where every field of it is a number (parsed when first read).
    cells : list of list of str or None
        The body as strings (trailing empty fields removed), where it is not.
    """

    header: tuple[str, ...] | None
    separator: str
    decimal: str
    quoted_header: bool
    crlf: bool
    #: the file's bytes (the caller's, not a copy), where its body starts, the fields of a
    #: line and the file's line count (the most rows a parse allocates for)
    data: bytes = field(repr=False, compare=False, default=b"")
    body_start: int = field(repr=False, default=0)
    n_fields: int = field(repr=False, default=0)
    n_lines: int = field(repr=False, default=0)

    @cached_property
    def _body(self) -> tuple[np.ndarray | None, list[list[str]] | None]:
        """(values, cells), one of them None: the whole body, parsed once."""
        parsed = _parse_numbers(
            self.data, self.body_start, self.separator, self.decimal, self.n_fields, self.n_lines
        )
        if parsed is not None:
            return parsed[0], None
        return None, _parse_cells(self.data, self.body_start, self.separator)

    @property
    def values(self) -> np.ndarray | None:
        return self._body[0]

    @property
    def cells(self) -> list[list[str]] | None:
        return self._body[1]

    @property
    def has_rows(self) -> bool:
        """Whether the body holds a line that is not blank (without parsing it)."""
        if "_body" in self.__dict__:
            return self.n_rows > 0
        return _NOT_BLANK.search(self.data, self.body_start) is not None

    @property
    def n_rows(self) -> int:
        if self.values is not None:
            return int(self.values.shape[0])
        return len(self.cells or ())

    @property
    def n_columns(self) -> int:
        if self.header is not None:
            return len(self.header)
        if self.values is not None:
            return int(self.values.shape[1])
        return len(self.cells[0]) if self.cells else 0

    def row(self, index: int) -> list[str]:
        """One data row as strings."""
        if self.values is not None:
            return [repr(float(x)) for x in self.values[index]]
        return list((self.cells or [])[index])

    def column_strings(self, index: int) -> list[str]:
        """The strings of one column (missing fields as empty strings)."""
        if self.values is not None:
            return [repr(float(x)) for x in self.numeric(index)]
        return [row[index] if index < len(row) else "" for row in self.cells or ()]

    def numeric_groups(self, *groups: Sequence[int]) -> list[np.ndarray]:
        """Each group of columns as an (n_rows, len(group)) float64 array [their file's
        units], row-major, as :meth:`numeric_columns` gives it.

        Where the body has not been parsed yet and every field of it is a number, the
        groups are parsed in one pass straight into their own arrays, and the other
        columns are never kept (no whole table in memory beside them).
        """
        if "_body" not in self.__dict__:
            parsed = _parse_numbers(
                self.data,
                self.body_start,
                self.separator,
                self.decimal,
                self.n_fields,
                self.n_lines,
                [list(group) for group in groups],
            )
            if parsed is not None:
                return parsed
            # not numbers only: the same check fails on the whole body, so it is not repeated
            self.__dict__["_body"] = (
                None,
                _parse_cells(self.data, self.body_start, self.separator),
            )
        return [self.numeric_columns(list(group)) for group in groups]

    def numeric_columns(self, indices: list[int]) -> np.ndarray:
        """Columns as an (n_rows, len(indices)) float64 array [their file's units]."""
        if self.values is not None and max(indices) < self.values.shape[1]:
            # one copy, no column-by-column intermediates, row-major (np.take; fancy indexing
            # gives a column-major array): the clock's grid can then be this very array
            return np.take(self.values, indices, axis=1)
        return np.column_stack([self.numeric(i) for i in indices])

    def numeric(self, index: int) -> np.ndarray:
        """One column as float64 [its file's unit]; empty or unparsable fields are NaN."""
        if self.values is not None:
            if index >= self.values.shape[1]:
                return np.full(self.values.shape[0], np.nan)
            # a copy: a reader that keeps one column must not keep the whole table alive
            return np.ascontiguousarray(self.values[:, index])
        return to_float(self.column_strings(index), self.decimal)


def check_text(data: bytes) -> None:
    """Refuse empty input and binary data (judged on the file's start).

    Raises
    ------
    RecordingError
        For empty input or bytes that are not text.
    """
    if not data or data.isspace():  # isspace: no copy of a large file, unlike strip
        raise RecordingError("the file is empty: export the recording again and upload that file")
    head = data[:HEAD_BYTES]
    sample = _decode(head[: head.rfind(b"\n") + 1] or head)  # no character cut at the end
    control = len(head) - len(head.translate(None, _CONTROL_BYTES))
    if b"\x00" in head or control > 0.01 * len(head) or sample.count("\ufffd") > 0.01 * len(sample):
        raise RecordingError(
            "the file is not a text CSV (it holds binary data): upload the CSV or zip "
            "that the phone app exported"
        )


def parse_table(data: bytes | str) -> Table:
    """Split an export into header and body, choosing separator and decimal mark (the
    body is parsed when first read, see :class:`Table`).

    Parameters
    ----------
    data : bytes or str
        The file's content.

    Raises
    ------
    RecordingError
        When no separator splits the lines into at least two columns, or the
        file holds more than :data:`MAX_SAMPLES` rows.
    """
    if isinstance(data, str):
        data = data.encode("utf-8")
    check_text(data)
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    if b"\n" not in data and b"\r" in data:  # old Mac line ends
        data = data.replace(b"\r", b"\n")
    n_lines = _count_lines(data)
    if n_lines > MAX_LINES:
        raise too_many_samples(f"the file has {n_lines:,} lines")
    head_lines = _first_lines(data)
    if not head_lines:
        raise RecordingError("the file is empty: export the recording again and upload that file")
    separator = _choose_separator(head_lines[:SNIFF_LINES])
    first = _strip_trailing_empty([f.strip() for f in _split(head_lines[0], separator)])
    header = tuple(first) if _is_header(first) else None
    body_start = _body_start(data, skip_first=header is not None)
    sniff_rows = [
        _strip_trailing_empty([f.strip() for f in _split(line, separator)])
        for line in head_lines[1 if header is not None else 0 : SNIFF_LINES + 1]
    ]
    decimal = _choose_decimal(sniff_rows, separator)
    if header is None and not sniff_rows:
        raise RecordingError("the file holds no data rows")
    n_fields = len(sniff_rows[0]) if sniff_rows else 0
    return Table(
        header=header,
        separator=separator,
        decimal=decimal,
        quoted_header=header is not None and head_lines[0].lstrip().startswith('"'),
        crlf=b"\r\n" in data[:4096],
        data=data,
        body_start=body_start,
        n_fields=n_fields,
        n_lines=n_lines,
    )


def too_many_samples(what: str) -> RecordingError:
    """The refusal of a file over :data:`MAX_SAMPLES`, naming the limit; ``what`` says how
    much the file holds ("the file has 2,600,000 lines")."""
    return RecordingError(
        f"{what}, more than the {MAX_SAMPLES:,} samples read (about an hour at 500 Hz): "
        "record at most an hour, or split the file into one file per set"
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


# --- the first lines: dialect --------------------------------------------------------


def _first_lines(data: bytes) -> list[str]:
    """The first non-blank lines (decoded), enough to choose the dialect."""
    head = data[:HEAD_BYTES]
    if len(data) > HEAD_BYTES and b"\n" in head:
        head = head[: head.rindex(b"\n")]  # no line cut in two
    text = _decode(head)
    return [line for line in text.splitlines() if line.strip()][: SNIFF_LINES + 1]


def _decode(data: bytes) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return data.decode("cp1252", errors="replace")


def _body_start(data: bytes, *, skip_first: bool) -> int:
    """Byte offset of the first data line (after leading blank lines and the header)."""
    start = 0
    while True:
        end = data.find(b"\n", start)
        line = data[start:] if end < 0 else data[start:end]
        if line.strip() or end < 0:
            break
        start = end + 1
    if not skip_first:
        return start
    end = data.find(b"\n", start)
    return len(data) if end < 0 else end + 1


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


# --- the body: numbers in C, or strings row by row ----------------------------------


def _parse_numbers(
    data: bytes,
    start: int,
    separator: str,
    decimal: str,
    n_fields: int,
    max_rows: int | None = None,
    groups: list[list[int]] | None = None,
) -> list[np.ndarray] | None:
    """The body's ``groups`` of columns (default: one of all), each an (n_rows, len(group))
    float64 array; None where a field is not a number.

    Chunk by chunk (cut at line ends), so that the text copies stay small; every field of
    every line is checked, whichever columns are kept. ``max_rows`` bounds the rows (the
    file's line count, where the caller counted it: no second pass).
    """
    if n_fields < 1 or start >= len(data):
        return None
    if groups is None:
        groups = [list(range(n_fields))]
    sep = separator.encode()
    # separators to spaces and, where the decimal mark is a comma, commas to points
    comma = decimal == ","
    to_space = bytes.maketrans(sep + b"," * comma, b" " + b"." * comma)
    to_point = bytes.maketrans(b",", b".") if comma else None
    blanks = b" \r" if separator != " " else b"\r"
    if max_rows is None:
        max_rows = data.count(b"\n", start) + 1
    outs = [np.empty((max_rows, len(group))) for group in groups]
    # columns past the line's fields read as NaN, as Table.numeric gives them
    kept = [[j for j, c in enumerate(group) if c < n_fields] for group in groups]
    for out, group in zip(outs, groups, strict=True):
        out[:, [j for j, c in enumerate(group) if c >= n_fields]] = np.nan
    own_text = True
    rows = 0
    for begin, end in _chunks(data, start):
        chunk = data[begin:end]
        if b'"' in chunk:
            return None
        # loadtxt reads the chunk's own text; whatever it does not read as n_fields numbers
        # on every line (ragged rows, empty fields, NaN spelled out, a trailing separator) is
        # judged on translated text, so both ways give the same array or both refuse
        numbers = _parse_own_text(chunk, separator, to_point) if own_text else None
        if numbers is not None and (numbers.shape[1] != n_fields or np.isnan(numbers).any()):
            numbers = None
        if numbers is None:
            own_text = False  # the file is not of that kind (e.g. a separator ends every line)
            numbers = _parse_translated(chunk, to_space, blanks, n_fields)
            if numbers is None:
                return None
        for out, group, columns in zip(outs, groups, kept, strict=True):
            at = [group[j] for j in columns]
            out[rows : rows + numbers.shape[0], columns] = numbers[:, at]
        rows += numbers.shape[0]
    return [out[:rows] for out in outs]


def _parse_own_text(chunk: bytes, separator: str, to_point: bytes | None) -> np.ndarray | None:
    """A chunk's numbers read from its own text (a decimal comma made a point first), or
    None where :func:`numpy.loadtxt` refuses them."""
    return _loadtxt(chunk.translate(to_point) if to_point else chunk, separator)


def _loadtxt(text: bytes, delimiter: str | None) -> np.ndarray | None:
    """The lines of ``text`` as a 2-D float64 array by :func:`numpy.loadtxt` (None where it
    refuses them: a field that is not a number, lines of other lengths)."""
    try:
        return np.loadtxt(
            io.BytesIO(text), delimiter=delimiter, dtype=np.float64, comments=None, ndmin=2
        )
    except ValueError:  # UnicodeDecodeError is one
        return None


def _parse_translated(
    chunk: bytes, to_space: bytes, blanks: bytes, n_fields: int
) -> np.ndarray | None:
    """A chunk's (n_rows, n_fields) numbers, or None where a line does not hold ``n_fields``
    numbers (see :func:`_rows_if_regular`): blanks out and separators to spaces, then
    :func:`numpy.loadtxt` on whitespace or, where it refuses, :func:`numpy.fromstring`."""
    # one pass: blanks out, then separators to spaces (the only spaces left)
    chunk = chunk.translate(to_space, blanks)
    n_rows = _rows_if_regular(chunk, _SPACE, n_fields)
    if n_rows is None:
        return None
    numbers = _loadtxt(chunk, None) if n_rows else None
    if numbers is not None and numbers.shape == (n_rows, n_fields):
        return numbers
    try:
        numbers = np.fromstring(chunk, sep=" ")
    except ValueError:  # a field that is not a number
        return None
    if numbers.size != n_rows * n_fields:
        return None
    return numbers.reshape(n_rows, n_fields)


def _count_lines(data: bytes, size: int = 1 << 22) -> int:
    """Line ends in ``data``, plus one; a chunk at a time (``bytes.count`` looks at a byte
    at a time: 0.09 s for an hour's phyphox file, this 0.04 s)."""
    text = np.frombuffer(data, dtype=np.uint8)
    ends = sum(
        int(np.count_nonzero(text[i : i + size] == _NEWLINE)) for i in range(0, text.size, size)
    )
    return ends + 1


def _chunks(data: bytes, start: int, size: int = CHUNK_BYTES) -> list[tuple[int, int]]:
    """(begin, end) byte offsets of about ``size`` each, cut after a line end."""
    bounds = []
    while start < len(data):
        end = min(start + size, len(data))
        if end < len(data):
            cut = data.rfind(b"\n", start, end)
            end = cut + 1 if cut >= start else len(data)
        bounds.append((start, end))
        start = end
    return bounds


def _rows_if_regular(chunk: bytes, sep: int, n_fields: int) -> int | None:
    """The number of non-blank lines of ``chunk`` if each has ``n_fields`` non-empty fields.

    A trailing separator (Physics Toolbox ends every line with one) is allowed;
    an empty field anywhere else, or another count of fields, is not.
    """
    text = np.frombuffer(chunk, dtype=np.uint8)
    if text.size == 0:
        return 0
    # positions rather than full-length masks and cumulative sums: a few times fewer bytes
    seps = np.flatnonzero(text == sep)
    if seps.size and seps[0] == 0:
        return None  # an empty field: a separator first in the text
    before = text[seps - 1]
    if np.any((before == sep) | (before == _NEWLINE)):
        return None  # an empty field: a separator first on a line or after another
    line_end = np.flatnonzero(text == _NEWLINE)
    if line_end.size == 0 or line_end[-1] != text.size - 1:
        line_end = np.append(line_end, text.size)  # the last line has no line end
    line_start = np.concatenate(([0], line_end[:-1] + 1))
    n_seps = np.searchsorted(seps, line_end) - np.searchsorted(seps, line_start)
    filled = line_end > line_start
    trailing = (text[np.maximum(line_end - 1, 0)] == sep) & filled
    fields = n_seps + 1 - trailing
    if np.any(fields[filled] != n_fields):
        return None
    return int(np.count_nonzero(filled))


def _parse_cells(data: bytes, start: int, separator: str) -> list[list[str]]:
    text = _decode(data[start:])
    lines = [line for line in text.splitlines() if line.strip()]
    rows = csv.reader(io.StringIO("\n".join(lines)), delimiter=separator)
    return [_strip_trailing_empty([field.strip() for field in row]) for row in rows]
