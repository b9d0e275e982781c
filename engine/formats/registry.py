"""The phone export formats: one registry entry each.

An entry (:class:`Format`) is everything the reading of a recording knows about a format:
its name and label, how a table is recognised as it (``detect``), how its columns are read
(``read``, a :mod:`engine.formats.readers` function), whether its signal holds gravity,
and how a variant is told apart once read (``refine``). :func:`engine.recordings.read_recording`
takes all of it from here: detection tries the entries by ``priority`` (then in the order
they were registered), the fallback (``generic-csv``) last, and a forced format is any
registered name. Adding a
sensor app is one :func:`register` call; nothing else in the engine lists formats.

A JSON document (``document``: legpress's own recordings, :mod:`engine.formats.legpress_json`)
names its format by its ``"format"`` key and is read from the parsed document, not a table.

A zip export (``archive``) names the members it reads (``members``: each read as a CSV
format) and what else it takes from the archive (``companion``: a gyroscope file, device
metadata); :mod:`engine.recordings` opens the archive and inflates the members.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from engine.errors import RecordingError
from engine.formats import legpress_json, readers
from engine.formats.readers import RawSeries
from engine.formats.table import Table

__all__ = ["Archive", "Format", "detect", "get", "names", "register", "unregister"]


@dataclass(frozen=True)
class Archive:
    """A zip export's members, as an archive format's ``companion`` reads them.

    Attributes
    ----------
    names : list of str
        The members' full names.
    base : dict
        Each member's full name by its base name, lower case (``"gyroscope.csv"``).
    table : callable
        ``table(name)``: the member's parsed :class:`~engine.formats.table.Table`, by full
        name (raises :class:`~engine.errors.RecordingError` where it cannot be read).
    """

    names: list[str]
    base: dict[str, str]
    table: Callable[[str], Table]


#: ``companion(raw, table, archive, member)``: the series read from the member ``member``
#: (its table ``table``) with what else the archive holds, and the recording's metadata.
Companion = Callable[[RawSeries, Table, Archive, str], tuple[RawSeries, dict[str, str]]]


@dataclass(frozen=True)
class Format:
    """One phone export format.

    Attributes
    ----------
    name : str
        Its name, e.g. ``"phyphox-csv"`` (what ``format=`` forces).
    label : str
        What a coach reads: the app and the file.
    read : callable
        ``read(table, units)``: the :class:`~engine.formats.readers.RawSeries` of a
        :class:`~engine.formats.table.Table` of this format; ``units`` is the acceleration
        unit a caller states for a file that states none (None: the file's own).
    includes_gravity : bool or None
        Whether the signal holds gravity, as the format fixes it; None where the file's
        columns (phyphox "with g" or "without g") or its data decide.
    detect : callable or None
        ``detect(table)``: this format's name where the table is one of its files (or the
        name of a variant it tells apart, as Physics Toolbox's g-force and linear exports),
        else None. None: the format is read only when forced, or from a zip.
    refine : callable or None
        ``refine(raw, filename)``: the exact format once read, where the data or the file's
        name tells variants apart (Sensor Logger's total or accelerometer file); not applied
        to a forced format.
    archive : bool
        A zip export (its members are read, :func:`engine.recordings.read_recording`).
    members : tuple of (str, str)
        An archive's members it reads, by base name (lower case), each with the CSV format
        it is read as, in order of preference: the first the archive holds is read.
    companion : callable or None
        An archive's ``companion(raw, table, archive, member)`` (:data:`Companion`).
    fallback : bool
        Detected last, when no other format's ``detect`` names the table.
    priority : int
        Detection order: lower first (the built-in detectors 10-40; a new format's default
        comes after them).
    document : callable or None
        ``document(parsed)``: the series of a JSON document whose ``"format"`` key is this
        format's name (``read`` is then never called: the file is no table).
    """

    name: str
    label: str
    read: Callable[[Table, str | None], RawSeries]
    includes_gravity: bool | None
    detect: Callable[[Table], str | None] | None = None
    refine: Callable[[RawSeries, str | None], str] | None = None
    archive: bool = False
    members: tuple[tuple[str, str], ...] = ()
    companion: Companion | None = None
    fallback: bool = False
    priority: int = 100
    document: Callable[[Mapping[str, Any]], RawSeries] | None = None


_REGISTRY: dict[str, Format] = {}


def register(fmt: Format) -> Format:
    """Add ``fmt`` (detected by its ``priority``, before the fallback).

    Raises
    ------
    ValueError
        Where a format of that name is registered already.
    """
    if fmt.name in _REGISTRY:
        raise ValueError(f"a format named '{fmt.name}' is registered already")
    _REGISTRY[fmt.name] = fmt
    return fmt


def unregister(name: str) -> None:
    """Remove the format ``name`` (a test's own format, once it is done)."""
    _REGISTRY.pop(name, None)


def get(name: str) -> Format | None:
    """The format registered as ``name``, or None."""
    return _REGISTRY.get(name)


def names() -> tuple[str, ...]:
    """The registered formats' names, in registration order."""
    return tuple(_REGISTRY)


def detect(table: Table) -> str | None:
    """The first format (by priority) whose ``detect`` names ``table``; None where none does
    but the fallback, which the caller then takes (:func:`fallback`)."""
    for fmt in sorted(_REGISTRY.values(), key=lambda fmt: fmt.priority):  # a stable sort
        if fmt.detect is not None and not fmt.fallback:
            name = fmt.detect(table)
            if name is not None:
                return name
    return None


def archives() -> tuple[Format, ...]:
    """The zip exports, in registration order (the order their members are looked for)."""
    return tuple(fmt for fmt in _REGISTRY.values() if fmt.archive)


def fallback() -> Format:
    """The format a table no other format detects is read as."""
    return next(fmt for fmt in _REGISTRY.values() if fmt.fallback)


# --- the built-in formats ----------------------------------------------------------------


def _with_header(
    test: Callable[[tuple[str, ...]], bool], name: str
) -> Callable[[Table], str | None]:
    """A detector of ``name`` from the header alone (None for a table without one)."""
    return lambda table: name if table.header is not None and test(table.header) else None


def _physicstoolbox(table: Table) -> str | None:
    """g-force or linear-acceleration export, as its columns and their updates tell."""
    if table.header is None or not readers.is_physicstoolbox(table.header):
        return None
    raw = readers.read_physicstoolbox(table)
    return "physicstoolbox-gforce" if raw.includes_gravity else "physicstoolbox-linear"


def _sensorlogger_kind(raw: RawSeries, filename: str | None) -> str:
    """``TotalAcceleration.csv`` or ``Accelerometer.csv``: by the file's name, else by
    whether gravity is in the data."""
    lower = (filename or "").lower()
    if "totalacceleration" in lower:
        return "sensorlogger-total"
    if "accelerometer" in lower and "uncalibrated" not in lower:
        return "sensorlogger-accelerometer"
    total = readers.gravity_in_data(raw.acc)
    return "sensorlogger-total" if total else "sensorlogger-accelerometer"


def _sensorlogger(table: Table) -> str | None:
    # refined from the data and the file's name once read (_sensorlogger_kind)
    return "sensorlogger-total" if readers.is_sensorlogger(table) else None


def _phyphox_device(
    raw: RawSeries, table: Table, archive: Archive, member: str
) -> tuple[RawSeries, dict[str, str]]:
    """phyphox's ``meta/device.csv``: the phone's model, brand and the app's version."""
    meta: dict[str, str] = {}
    for name in archive.names:
        if name.lower().endswith("meta/device.csv"):
            try:
                device = archive.table(name)
            except RecordingError:
                continue
            for i in range(device.n_rows):
                row = device.row(i)
                if len(row) >= 2 and row[0] in ("deviceModel", "deviceBrand", "version"):
                    meta[f"phyphox {row[0]}"] = row[1]
    return raw, {**raw.metadata, **meta}


def _sensorlogger_gyroscope(
    raw: RawSeries, table: Table, archive: Archive, member: str
) -> tuple[RawSeries, dict[str, str]]:
    """Sensor Logger's ``Gyroscope.csv`` beside the accelerometer's member, where there is one."""
    if "gyroscope.csv" in archive.base:
        gyro = archive.table(archive.base["gyroscope.csv"])
        raw = readers.with_sensorlogger_gyro(raw, table, gyro)
    return raw, {**raw.metadata, "member": archive.base[member]}


def _phyphox(table: Table, units: str | None) -> RawSeries:
    return readers.read_phyphox(table)


def _sensorlogger_read(table: Table, units: str | None) -> RawSeries:
    return readers.read_sensorlogger(table)


# listed as FORMATS lists them; detected by priority: Sensor Logger (with a header or none),
# SensorLog, phyphox, Physics Toolbox, then any CSV
for _fmt in (
    Format(
        "phyphox-csv",
        'phyphox "Acceleration with/without g" CSV',
        _phyphox,
        includes_gravity=None,
        detect=_with_header(readers.is_phyphox, "phyphox-csv"),
        priority=30,
    ),
    Format(
        "phyphox-zip",
        'phyphox zip export ("Raw Data.csv" and meta/)',
        _phyphox,
        includes_gravity=None,
        archive=True,
        members=(("raw data.csv", "phyphox-csv"),),
        companion=_phyphox_device,
    ),
    Format(
        "sensorlogger-accelerometer",
        'Sensor Logger "Accelerometer.csv"',
        _sensorlogger_read,
        includes_gravity=False,
        refine=_sensorlogger_kind,
    ),
    Format(
        "sensorlogger-total",
        'Sensor Logger "TotalAcceleration.csv"',
        _sensorlogger_read,
        includes_gravity=True,
        detect=_sensorlogger,
        refine=_sensorlogger_kind,
        priority=10,
    ),
    Format(
        "sensorlogger-zip",
        "Sensor Logger zip export (reads TotalAcceleration.csv and Gyroscope.csv)",
        _sensorlogger_read,
        includes_gravity=True,
        archive=True,
        members=(
            ("totalacceleration.csv", "sensorlogger-total"),
            ("accelerometer.csv", "sensorlogger-accelerometer"),
        ),
        companion=_sensorlogger_gyroscope,
    ),
    Format(
        "physicstoolbox-gforce",
        "Physics Toolbox g-force CSV (time, gFx, gFy, gFz in g)",
        lambda table, units: readers.read_physicstoolbox(table, linear=False),
        includes_gravity=True,
        detect=_physicstoolbox,
        priority=40,
    ),
    Format(
        "physicstoolbox-linear",
        "Physics Toolbox linear acceleration CSV (ax, ay, az in m/s²)",
        lambda table, units: readers.read_physicstoolbox(table, linear=True),
        includes_gravity=False,
    ),
    Format(
        "sensorlog-ios",
        "SensorLog (iOS) CSV",
        lambda table, units: readers.read_sensorlog(table),
        includes_gravity=None,
        detect=_with_header(readers.is_sensorlog, "sensorlog-ios"),
        priority=20,
    ),
    Format(
        "generic-csv",
        "any CSV with a time column and 1 or 3 acceleration columns",
        lambda table, units: readers.read_generic(table, units=units),
        includes_gravity=None,
        fallback=True,
    ),
):
    register(_fmt)


def _no_table(table: Table, units: str | None) -> RawSeries:
    raise RecordingError(
        "a legpress recording is a JSON document, not a CSV table: upload the file as the "
        "recording page saved it"
    )


register(
    Format(
        legpress_json.FORMAT_NAME,
        "legpress recording (JSON, from the app's recording page)",
        _no_table,
        includes_gravity=None,
        document=legpress_json.read_legpress,
    )
)
