"""Turn the bytes of a delimited text export into a header and numeric columns.

Phone apps write CSV in a handful of dialects: phyphox alone offers five
separator/decimal choices (``,``/``.``, tab/``.``, ``;``/``.``, tab/``,``,
``;``/``,``). :class:`csv.Sniffer` cannot tell a decimal comma from a
separator (with ``;`` and decimal ``,`` both characters are equally regular on
every line, and it prefers ``,``), so the dialect is chosen here with a small
rule, on the first lines only, with the :mod:`csv` module splitting them.

The body is then parsed in two ways:

- **numbers only** (nearly every export): in chunks of :data:`CHUNK_BYTES`,
  each checked to hold the same number of fields on every line and no empty
  field, its separators and decimal commas translated to ``' '``/``'.'`` in C
  (:meth:`bytes.translate`) and parsed by :func:`numpy.fromstring`. No Python
  object per row or field; the memory is the file's bytes, one chunk and the
  float array.
- **anything else** (quoted fields, date-time stamps, empty fields, ragged
  rows): the :mod:`csv` module, row by row, as strings.

Why both numpy and pandas: ``numpy.fromstring`` is the fastest number parser
numpy has (``loadtxt`` and ``float`` over ``bytes.split`` are slower), about
0.2 µs a field, so an hour at 500 Hz (7-9 M fields) took 1.8-3 s of CPU.
``pandas.read_csv`` (C tokenizer) parses the same numbers several times faster,
to the same bits, but its import costs ~0.3 s of CPU and ~30 MB, more than a
set of 1-2 min takes to parse with numpy (15-130 ms). So a body of
:data:`PANDAS_BYTES` or more is parsed by pandas (imported then), a smaller one
by numpy. pandas reads each chunk's own text (the file's separator and decimal
mark: no translated copy, no check of the rows in numpy; an hour's generic CSV
parses in 0.45 s of CPU instead of 1.2 s); a chunk it does not give as
``n_fields`` numbers on every line (ragged rows, empty fields, ``nan`` or
``inf`` spelled out, a separator ending every line) is judged the way above,
so both ways give the same array or both refuse.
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

#: Most data rows read: a bit above one hour at 500 Hz (1.8 M samples).
MAX_SAMPLES = 2_000_000

#: Most lines of a file read: :data:`MAX_SAMPLES` rows, a header and a few lines of notes.
MAX_LINES = MAX_SAMPLES + SNIFF_LINES

#: Bytes parsed at a time by the numbers-only path (bounds the memory of a parse).
CHUNK_BYTES = 1_000_000

#: Smallest body [bytes] parsed by pandas, where installed (its import then pays off).
PANDAS_BYTES = 8_000_000

#: Bytes parsed at a time by pandas (fewer calls: each costs ~2 ms besides the parse).
PANDAS_CHUNK_BYTES = 4_000_000

#: Bytes of the start of a file decoded to choose the dialect and check for binary data.
HEAD_BYTES = 65_536

_DECIMAL_COMMA = re.compile(r"^[+-]?\d+,\d+([eE][+-]?\d+)?$")
_NUMBER = re.compile(r"^[+-]?(\d+([.,]\d*)?|[.,]\d+)([eE][+-]?\d+)?$|^[+-]?(nan|inf)$", re.I)
_NEWLINE = ord("\n")
_SPACE = ord(" ")
#: Bytes that text holds hardly ever (ASCII control characters other than tab and line ends).
_CONTROL_BYTES = bytes(c for c in range(32) if c not in b"\t\n\r")


@dataclass(frozen=True)
class Table:
    """A parsed delimited text file.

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
        The body as float64, where every field of it is a number.
    cells : list of list of str or None
        The body as strings (trailing empty fields removed), where it is not.
    """

    header: tuple[str, ...] | None
    separator: str
    decimal: str
    quoted_header: bool
    crlf: bool
    values: np.ndarray | None = None
    cells: list[list[str]] | None = None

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
    """Split an export into header and body, choosing separator and decimal mark.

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
    n_lines = data.count(b"\n") + 1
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
    common = {
        "header": header,
        "separator": separator,
        "decimal": decimal,
        "quoted_header": header is not None and head_lines[0].lstrip().startswith('"'),
        "crlf": b"\r\n" in data[:4096],
    }
    n_fields = len(sniff_rows[0]) if sniff_rows else 0
    values = _parse_numbers(data, body_start, separator, decimal, n_fields, n_lines)
    if values is not None:
        return Table(**common, values=values)
    return Table(**common, cells=_parse_cells(data, body_start, separator))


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
) -> np.ndarray | None:
    """The body as an (n_rows, n_fields) float64 array, or None where a field is not a number.

    Chunk by chunk (cut at line ends), so that the text copies stay small. ``max_rows``
    bounds the rows (the file's line count, where the caller counted it: no second pass).
    """
    if n_fields < 1 or start >= len(data):
        return None
    sep = separator.encode()
    # separators to spaces and, where the decimal mark is a comma, commas to points
    comma = decimal == ","
    to_space = bytes.maketrans(sep + b"," * comma, b" " + b"." * comma)
    blanks = b" \r" if separator != " " else b"\r"
    if max_rows is None:
        max_rows = data.count(b"\n", start) + 1
    out = np.empty((max_rows, n_fields))
    large = len(data) - start >= PANDAS_BYTES
    parse = _pandas_parser(separator, decimal) if large else None
    spaced = _pandas_parser(r"\s+", ".") if large else None  # for the translated text
    rows = 0
    size = CHUNK_BYTES if parse is None else PANDAS_CHUNK_BYTES
    for begin, end in _chunks(data, start, size):
        chunk = data[begin:end]
        if b'"' in chunk:
            return None
        # pandas reads the file's own text; whatever it does not read as n_fields numbers on
        # every line (ragged rows, empty fields, NaN spelled out, a trailing separator) is
        # judged as the smaller files are, so both ways give the same array or both refuse
        numbers = parse(chunk) if parse is not None else None
        if numbers is None or numbers.shape[1] != n_fields or np.isnan(numbers).any():
            parse = None  # the file is not of that kind (e.g. a separator ends every line)
            numbers = _parse_translated(chunk, to_space, blanks, n_fields, spaced)
            if numbers is None:
                return None
        out[rows : rows + numbers.shape[0]] = numbers
        rows += numbers.shape[0]
    return out[:rows]


def _parse_translated(
    chunk: bytes, to_space: bytes, blanks: bytes, n_fields: int, parse=None
) -> np.ndarray | None:
    """A chunk's (n_rows, n_fields) numbers, or None where a line does not hold ``n_fields``
    numbers (see :func:`_rows_if_regular`): blanks out and separators to spaces, then
    ``parse`` (pandas on whitespace, where given) or :func:`numpy.fromstring`, which judges
    any chunk pandas refuses."""
    # one pass: blanks out, then separators to spaces (the only spaces left)
    chunk = chunk.translate(to_space, blanks)
    n_rows = _rows_if_regular(chunk, _SPACE, n_fields)
    if n_rows is None:
        return None
    numbers = parse(chunk) if parse is not None else None
    if numbers is not None and numbers.shape == (n_rows, n_fields):
        return numbers
    try:
        numbers = np.fromstring(chunk, sep=" ")
    except ValueError:  # a field that is not a number
        return None
    if numbers.size != n_rows * n_fields:
        return None
    return numbers.reshape(n_rows, n_fields)


def _pandas_parser(separator: str, decimal: str):
    """A parser of a chunk of lines by ``pandas.read_csv`` (its C tokenizer, the file's own
    separator and decimal mark), or None without pandas.

    It returns None for a chunk it does not read (NaN or infinity spelled out, anything that
    is not a number, a line of more fields than the first); a line of fewer fields comes back
    padded with NaN. The caller judges either chunk the other way.
    """
    try:
        import pandas as pd  # imported here: ~0.3 s, paid only by large files
    except ImportError:
        return None

    def parse(chunk: bytes) -> np.ndarray | None:
        try:
            frame = pd.read_csv(
                io.BytesIO(chunk),
                sep=separator,
                decimal=decimal,
                header=None,
                dtype=np.float64,
                na_filter=False,
                engine="c",
            )
        except (ValueError, pd.errors.ParserError, pd.errors.EmptyDataError):
            return None
        return frame.to_numpy()

    return parse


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
