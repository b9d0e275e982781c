"""Read a phone-sensor export (CSV or zip bytes) into a :class:`Recording`.

Supported exports (one entry each in :mod:`engine.formats.registry`, where their names,
detection, readers and gravity live; detected automatically, or forced):

========================== ===================================================== ========
format                     file                                                  gravity
========================== ===================================================== ========
phyphox-csv                phyphox "Acceleration with/without g" CSV, any of its   both
                           five separator/decimal choices, or re-saved by a
                           spreadsheet (unquoted header, CRLF)
phyphox-zip                phyphox zip: ``Raw Data.csv`` + ``meta/*.csv``          both
sensorlogger-accelerometer Sensor Logger ``Accelerometer.csv``                     without
sensorlogger-total         Sensor Logger ``TotalAcceleration.csv``                 with
sensorlogger-zip           Sensor Logger zip export (reads TotalAcceleration)      with
physicstoolbox-gforce      Physics Toolbox ``time,gFx,gFy,gFz`` (g)                with
physicstoolbox-linear      Physics Toolbox multi-record ``ax,ay,az`` (m/s²)        without
sensorlog-ios              SensorLog ``accelerometerAcceleration*(G)`` or          both
                           ``motionUserAcceleration*(G)``
generic-csv                a time column and 1 or 3 acceleration columns           by data
legpress-recording         the app's own recording page (JSON, see                 both
                           :mod:`engine.formats.legpress_json`)
========================== ===================================================== ========

Where an export carries a gyroscope (generic ``gx_rad_s``/``gyro_x``/``gx (deg/s)``
columns, phyphox ``Gyroscope x (rad/s)``, Sensor Logger's ``Gyroscope.csv`` in
its zip, Physics Toolbox ``wx``, SensorLog ``gyroRotation*``), it is read into
:attr:`Recording.gyro_rad_s`, on the acceleration's times.

Every failure raises :class:`engine.errors.RecordingError` with a one-line
message a coach can act on. The checks run in the order that names the real
fault: structure (columns, rows, numbers), then time (units, monotonic,
enough samples, duration, rate), then the acceleration's units. Accelerations
are converted to m/s² here (1 g = 9.80665 m/s²), angular rates to rad/s.
"""

from __future__ import annotations

import io
import json
import zipfile
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from engine.errors import RecordingError
from engine.formats import readers, registry, units
from engine.formats.table import MAX_LINES, MAX_SAMPLES, Table, parse_table, too_many_samples

#: The formats' names (:mod:`engine.formats.registry`, where each is one entry).
FORMATS: tuple[str, ...] = registry.names()

#: Fewest valid samples a recording may hold.
MIN_SAMPLES = 20
#: Plausible sampling rates [Hz] of a phone accelerometer export.
MIN_RATE_HZ, MAX_RATE_HZ = 5.0, 5000.0
#: Longest recording read [s] (a set lasts a minute or two).
MAX_DURATION_S = 3600.0
#: Largest uncompressed zip member read [bytes] (protects against zip bombs).
MAX_MEMBER_BYTES = 200_000_000

__all__ = ["FORMATS", "MAX_SAMPLES", "Recording", "read_recording"]


@dataclass(frozen=True)
class Recording:
    """An accelerometer recording in SI units.

    Attributes
    ----------
    format : str
        The detected (or forced) export format, one of :data:`FORMATS`.
    t_s : numpy.ndarray, shape (N,)
        Sample times [s] from the first sample, non-decreasing (a batch's samples may
        share a stamp).
    acc_m_s2 : numpy.ndarray, shape (N, 3) or (N, 1)
        Acceleration [m/s²] in the phone's axes.
    includes_gravity : bool
        Whether the signal contains gravity (read from the format, or decided
        from the data when the format does not say).
    sample_rate_hz : float
        Sampling rate [Hz]: one over the median interval (samples per second over the
        recording where the stamps come in batches).
    columns : tuple of str
        The file's columns used (time first).
    metadata : Mapping[str, str]
        What else the file says (device, header style, dropped rows, ...).
    gyro_rad_s : numpy.ndarray or None, shape (N, 3)
        Angular rate [rad/s] in the phone's axes at ``t_s``, where the export
        carries a gyroscope; None otherwise.
    """

    format: str
    t_s: np.ndarray
    acc_m_s2: np.ndarray
    includes_gravity: bool
    sample_rate_hz: float
    columns: tuple[str, ...] = ()
    metadata: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))
    gyro_rad_s: np.ndarray | None = field(default=None, repr=False)

    @property
    def n_samples(self) -> int:
        return int(self.t_s.size)

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])


def read_recording(
    data: bytes,
    *,
    filename: str | None = None,
    format: str | None = None,
    units: str | None = None,
) -> Recording:
    """Read the bytes of a phone export.

    Parameters
    ----------
    data : bytes
        The file's content (CSV text or zip).
    filename : str, optional
        The uploaded file's name; helps to tell Sensor Logger's
        ``Accelerometer.csv`` from ``TotalAcceleration.csv``.
    format : str, optional
        Force one of :data:`FORMATS` instead of detecting it.
    units : str, optional
        Acceleration unit (``"m/s^2"`` or ``"g"``) of a generic CSV whose
        header does not state it.

    Returns
    -------
    Recording

    Raises
    ------
    RecordingError
        For anything that is not a readable accelerometer recording.
    """
    if not isinstance(data, bytes | bytearray | memoryview):
        raise RecordingError("the recording must be given as bytes")
    data = bytes(data)
    forced = registry.get(format) if format is not None else None
    if format is not None and forced is None:
        raise RecordingError(
            f"unknown format '{format}': choose one of {', '.join(registry.names())}"
        )
    if data[:4] == b"PK\x03\x04":
        return _read_zip(data, format=format, units=units)
    if _is_json_object(data):
        return _read_document(data, forced)
    if forced is not None and forced.document is not None:
        raise RecordingError(f"the file is not a JSON document, so it is not a {format} file")
    if forced is not None and forced.archive:
        raise RecordingError(f"the file is not a zip archive, so it is not a {format} export")
    # the table is not kept while cleaning: only the columns used stay in memory
    name, raw = _read_table(parse_table(data), filename=filename, format=format, units=units)
    return _finish(name, raw, raw.metadata)


def _read_table(
    table: Table,
    *,
    filename: str | None,
    format: str | None,
    units: str | None,
) -> tuple[str, readers.RawSeries]:
    """The format's name and the series as found in the file."""
    if not table.has_rows:
        raise RecordingError("the file has a header but no data rows: record again")
    if "gyroscope" in (filename or "").lower() and readers.is_sensorlogger(table):
        raise RecordingError(
            "this is Sensor Logger's Gyroscope.csv, not an accelerometer recording: upload "
            "TotalAcceleration.csv (or the whole zip, which reads the gyroscope too)"
        )
    fmt = registry.get(format) if format is not None else _detect(table)
    # read_recording refuses an unknown format, and a zip export's members name registered ones
    assert fmt is not None
    raw = fmt.read(table, units)
    name = fmt.name
    if format is None and fmt.refine is not None:
        name = fmt.refine(raw, filename)
    return name, raw


def _detect(table: Table) -> registry.Format:
    """The format a table is (:func:`engine.formats.registry.detect`); a metadata file that
    no format reads is refused as one."""
    name = registry.detect(table)
    if name is not None:
        fmt = registry.get(name)
        assert fmt is not None  # a detector names a registered format
        return fmt
    header = table.header
    if header is not None:
        if len(header) >= 2 and all(h.lower() == "property" for h in header[:1]):
            raise RecordingError(
                "this is a metadata file, not a recording: upload the accelerometer CSV"
            )
        if [h.lower() for h in header[:3]] == ["version", "device name", "recording epoch time"]:
            raise RecordingError(
                "this is Sensor Logger's Metadata.csv, not a recording: upload "
                "TotalAcceleration.csv or Accelerometer.csv (or the whole zip)"
            )
    return registry.fallback()


# --- JSON documents (legpress's own recordings) ----------------------------------------


def _is_json_object(data: bytes) -> bool:
    """Whether the first character but white space (and a BOM) opens a JSON object."""
    head = data[:64].removeprefix(b"\xef\xbb\xbf").lstrip()
    return head[:1] == b"{"


def _read_document(data: bytes, forced: registry.Format | None) -> Recording:
    """A JSON document, read as the format its ``"format"`` key names (or ``forced``)."""
    try:
        document = json.loads(data)
    except (UnicodeDecodeError, ValueError) as exc:
        raise RecordingError(
            f"the file is not valid JSON ({exc}): upload it as the recording page saved it"
        ) from None
    if not isinstance(document, dict):
        raise RecordingError("the JSON file holds no recording object: upload the recording")
    name = document.get("format")
    fmt = forced or registry.get(str(name))
    if fmt is None or fmt.document is None:
        documents = [f.name for f in map(registry.get, registry.names()) if f and f.document]
        raise RecordingError(
            f"the JSON file names no recording format this app reads (format: {name!r}); "
            f"it reads {', '.join(documents)}"
        )
    raw = fmt.document(document)
    del document  # the parsed lists go before the samples are cleaned
    return _finish(fmt.name, raw, raw.metadata)


# --- zip archives ----------------------------------------------------------------------


def _read_zip(data: bytes, *, format: str | None, units: str | None) -> Recording:
    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
        names = archive.namelist()
    # NotImplementedError: a directory entry of a zip version Python cannot read.
    except (zipfile.BadZipFile, OSError, ValueError, EOFError, NotImplementedError) as exc:
        raise RecordingError(f"the zip archive is damaged ({exc}): export it again") from None
    base = {name.rsplit("/", 1)[-1].lower(): name for name in names}
    view = registry.Archive(names, base, lambda name: parse_table(_member(archive, name)))
    with archive:
        for fmt in registry.archives():  # each zip export's members, in its order
            for member, kind in fmt.members:
                if member in base and format in (None, fmt.name, kind):
                    table = view.table(base[member])
                    _, raw = _read_table(table, filename=member, format=kind, units=units)
                    metadata = dict(raw.metadata)
                    if fmt.companion is not None:
                        raw, metadata = fmt.companion(raw, table, view, member)
                    del table  # the member's bytes go before the samples are cleaned
                    return _finish(fmt.name, raw, metadata)
    raise RecordingError(
        "the zip archive holds no accelerometer recording that this app reads "
        "(expected phyphox 'Raw Data.csv' or Sensor Logger 'TotalAcceleration.csv')"
    )


#: Bytes inflated from a zip member per read: the most one read allocates, whatever it claims.
_MEMBER_CHUNK_BYTES = 1 << 20


def _member(archive: zipfile.ZipFile, name: str) -> bytes:
    """The member's bytes, inflated as a stream and cut off past :data:`MAX_MEMBER_BYTES`
    or :data:`~engine.formats.table.MAX_LINES` lines.

    The sizes a zip's directory states are the archive's word only: a member that claims 1 kB
    may inflate to gigabytes. Each read inflates at most one chunk, and the bytes and lines
    actually produced are counted, so no archive makes this allocate more than the limit,
    and a member of too many samples is refused once the limit's lines are read (a 49 MB
    member of 12 M short rows costs its first 8 MB, not 49 MB and a count).
    """
    try:
        info = archive.getinfo(name)
        if info.file_size > MAX_MEMBER_BYTES:
            raise RecordingError(f"'{name}' in the zip is too large to be a phone recording")
        out = io.BytesIO()
        lines = 0
        with archive.open(info) as member:
            while chunk := member.read(_MEMBER_CHUNK_BYTES):
                if out.tell() + len(chunk) > MAX_MEMBER_BYTES:
                    raise RecordingError(
                        f"'{name}' in the zip is too large to be a phone recording"
                    )
                lines += chunk.count(b"\n")
                if lines >= MAX_LINES:
                    raise too_many_samples(f"'{name}' in the zip has {MAX_LINES:,} lines or more")
                out.write(chunk)
        return out.getvalue()
    except (
        zipfile.BadZipFile,
        OSError,
        ValueError,
        EOFError,
        NotImplementedError,
        zlib.error,
    ) as exc:
        raise RecordingError(f"could not unpack '{name}' from the zip ({exc})") from None
    except RuntimeError as exc:  # encrypted member
        raise RecordingError(f"could not unpack '{name}' from the zip ({exc})") from None


# --- cleaning and checks, the same for every format --------------------------------------


def _finish(name: str, raw: readers.RawSeries, metadata: Mapping[str, str]) -> Recording:
    """Check and clean ``raw``: structure, then time, then units (each names its fault)."""
    _check_structure(raw)
    # raw is this reader's own and dropped afterwards: its times are scaled (where they are
    # not in seconds) and shifted in place, no 14 MB copy an hour at 500 Hz
    t = np.asarray(raw.t, dtype=np.float64)
    factor = units.time_factor(raw.time_unit)
    if factor != 1.0:
        t = t * factor
    acc = np.asarray(raw.acc, dtype=np.float64)
    rows = _valid_rows(raw, t, acc)
    t_used = _taken(t, rows)
    t_used -= t_used[0]
    rate = _check_span(t_used)
    # scaled in place, without a copy where every row is used (an hour at 500 Hz is 43 MB);
    # raw is this reader's own and dropped afterwards
    acc_used = acc if rows.size == acc.shape[0] else acc[rows]
    acc_used *= _acceleration_factor(raw.acc_units)
    gyro = _gyro(raw, rows, t_used)
    gravity = raw.includes_gravity
    if gravity is None:
        gravity = readers.gravity_in_data(acc_used)
    used = {"rows": str(t.size), "rows used": str(t_used.size)}
    return Recording(
        format=name,
        t_s=t_used,
        acc_m_s2=acc_used,
        includes_gravity=bool(gravity),
        sample_rate_hz=rate,
        columns=raw.columns,
        metadata=MappingProxyType({**metadata, **used}),
        gyro_rad_s=gyro,
    )


def _check_structure(raw: readers.RawSeries) -> None:
    """Rows, and numbers in the acceleration and time columns."""
    if raw.t.size == 0:
        raise RecordingError("the file has a header but no data rows: record again")
    if raw.t.size > MAX_SAMPLES:
        raise too_many_samples(f"the recording has {raw.t.size:,} samples")
    if not np.isfinite(raw.acc).any():
        raise RecordingError(
            "the acceleration columns hold no numbers (all empty or NaN): record again"
        )
    if not np.isfinite(raw.t).any():
        raise RecordingError("the time column holds no numbers: export the file again")


def _valid_rows(raw: readers.RawSeries, t: np.ndarray, acc: np.ndarray) -> np.ndarray:
    """Indices of the rows that are samples, checked to run forwards in time.

    Dropped: rows with a missing number or an impossible value, a sensor's
    leading zeros, sample-and-hold repeats and repeated times.
    """
    # a phone accelerometer saturates far below 1e4 m/s² (or g); NaN fails both comparisons
    plausible = np.all((acc > -1e4) & (acc < 1e4), axis=1)
    rows = np.flatnonzero(np.isfinite(t) & plausible)
    if raw.zero_rows_invalid:
        nonzero = np.flatnonzero(np.any(acc[rows] != 0, axis=1))
        rows = rows[nonzero[0] :] if nonzero.size else rows[:0]
    if raw.sample_and_hold and rows.size > 1:
        fresh = np.concatenate(([True], np.any(np.diff(acc[rows], axis=0) != 0, axis=1)))
        rows = rows[fresh]
    if rows.size == 0:
        raise RecordingError("the acceleration columns hold only zeros: record again")
    t_rows = _taken(t, rows)
    _check_forwards(t_rows)
    # equal stamps are kept: Android delivers samples in batches stamped alike (the clock
    # under them is found by engine.clock); only a row repeated whole is a duplicate
    same = np.flatnonzero(np.diff(t_rows) == 0)  # few: compare only those rows
    if same.size:
        whole = np.all(acc[rows[same]] == acc[rows[same + 1]], axis=1)
        rows = np.delete(rows, same[whole] + 1)
    if rows.size < MIN_SAMPLES:
        raise RecordingError(
            f"the recording has only {rows.size} valid samples (at least {MIN_SAMPLES} needed): "
            "record the whole set"
        )
    return rows


def _taken(values: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """``values[rows]``, or ``values`` itself where ``rows`` are all of them in order (the
    rule for an hour's clean file: no 14 MB copy per use)."""
    return values if rows.size == values.shape[0] else values[rows]


def _check_forwards(t: np.ndarray) -> None:
    back = np.flatnonzero(np.diff(t) < 0)
    if back.size:
        i = int(back[0])
        raise RecordingError(
            f"the time runs backwards (from {t[i]:.6g} s to {t[i + 1]:.6g} s): the file is "
            "not one continuous recording; export it again without editing it"
        )


def _check_span(t: np.ndarray) -> float:
    """Duration and rate of times [s] from 0; the rate [Hz] (:func:`_rate_hz`)."""
    if t[-1] > MAX_DURATION_S:
        raise RecordingError(
            f"the recording spans {t[-1] / 3600:.3g} h, far longer than a set: "
            "is the time column in seconds? Upload the recording of one set"
        )
    rate = _rate_hz(t)
    if not MIN_RATE_HZ <= rate <= MAX_RATE_HZ:
        raise RecordingError(
            f"the samples are {rate:.3g} per second, not a phone accelerometer's rate "
            f"({MIN_RATE_HZ:g}-{MAX_RATE_HZ:g} Hz): is the time column in seconds?"
        )
    return rate


def _rate_hz(t: np.ndarray) -> float:
    """Sampling rate [Hz]: one over the median interval, or, where that is faster than any
    phone (Android's batches stamp their samples nearly alike), samples per second over the
    recording (gaps are few, and counted by engine.clock)."""
    steps = np.diff(t)
    # partitioned in place: the steps are this function's own (no second 14 MB an hour)
    median = float(np.median(steps, overwrite_input=True)) if steps.size else 0.0
    if median > 0 and 1.0 / median <= MAX_RATE_HZ:
        return 1.0 / median
    return float((t.size - 1) / (t[-1] - t[0])) if t[-1] > t[0] else 0.0


def _acceleration_factor(stated: tuple[str, ...]) -> float:
    """Factor [m/s² per file unit] from the units the acceleration columns state."""
    if not stated:
        raise RecordingError(
            "the acceleration unit is not stated in the column names: state it (m/s^2 or g) "
            "in the upload form, the API field 'units' or 'legpress analyze --units', "
            "or name the columns like 'ax_m_s2' or 'ax (g)'"
        )
    factors = {units.acceleration_factor(unit) for unit in stated}
    if len(factors) > 1:
        raise RecordingError(
            f"the acceleration columns use different units ({', '.join(stated)}): use one unit"
        )
    return factors.pop()


def _gyro(raw: readers.RawSeries, rows: np.ndarray, t: np.ndarray) -> np.ndarray | None:
    """The angular rate [rad/s] of the rows used; missing values interpolated in time."""
    if raw.gyro is None:
        return None
    factor = units.angular_rate_factor(raw.gyro_unit)
    gyro: np.ndarray = np.asarray(raw.gyro, dtype=np.float64)[rows] * factor
    ok = np.all(np.isfinite(gyro), axis=1)
    if not ok.any():
        return None
    if not ok.all():  # e.g. phyphox pads one sensor's gaps with NaN
        gyro = readers.resample_hold(t[ok], gyro[ok], t)
    return gyro
