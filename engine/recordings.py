"""Read a phone-sensor export (CSV or zip bytes) into a :class:`Recording`.

Supported exports (names in :data:`FORMATS`, detected automatically, or forced):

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
========================== ===================================================== ========

Every failure raises :class:`engine.errors.RecordingError` with a message a
coach can act on. Accelerations are converted to m/s² here (1 g = 9.80665 m/s²).
"""

from __future__ import annotations

import io
import zipfile
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from engine.errors import RecordingError
from engine.formats import readers
from engine.formats.table import Table, decode_text, parse_table

FORMATS: tuple[str, ...] = (
    "phyphox-csv",
    "phyphox-zip",
    "sensorlogger-accelerometer",
    "sensorlogger-total",
    "sensorlogger-zip",
    "physicstoolbox-gforce",
    "physicstoolbox-linear",
    "sensorlog-ios",
    "generic-csv",
)

#: Fewest valid samples a recording may hold.
MIN_SAMPLES = 20
#: Plausible sampling rates [Hz] of a phone accelerometer export.
MIN_RATE_HZ, MAX_RATE_HZ = 5.0, 5000.0
#: Longest recording read [s] (a set lasts a minute or two).
MAX_DURATION_S = 3600.0
#: Largest uncompressed zip member read [bytes] (protects against zip bombs).
MAX_MEMBER_BYTES = 200_000_000


@dataclass(frozen=True)
class Recording:
    """An accelerometer recording in SI units.

    Attributes
    ----------
    format : str
        The detected (or forced) export format, one of :data:`FORMATS`.
    t_s : numpy.ndarray, shape (N,)
        Sample times [s] from the first sample, strictly increasing.
    acc_m_s2 : numpy.ndarray, shape (N, 3) or (N, 1)
        Acceleration [m/s²] in the phone's axes.
    includes_gravity : bool
        Whether the signal contains gravity (read from the format, or decided
        from the data when the format does not say).
    sample_rate_hz : float
        Median sampling rate [Hz].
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
    if format is not None and format not in FORMATS:
        raise RecordingError(f"unknown format '{format}': choose one of {', '.join(FORMATS)}")
    if data[:4] == b"PK\x03\x04":
        return _read_zip(data, format=format, units=units)
    if format in ("phyphox-zip", "sensorlogger-zip"):
        raise RecordingError(f"the file is not a zip archive, so it is not a {format} export")
    table = parse_table(decode_text(data))
    return _read_table(table, filename=filename, format=format, units=units)


def _read_table(
    table: Table,
    *,
    filename: str | None,
    format: str | None,
    units: str | None,
    metadata: Mapping[str, str] | None = None,
) -> Recording:
    if not table.rows:
        raise RecordingError("the file has a header but no data rows: record again")
    name = format or _detect(table, filename)
    raw = _READERS[name](table, units)
    if name.startswith("sensorlogger"):
        name = _sensorlogger_kind(name, raw, filename, forced=format is not None)
    extra = {**(metadata or {}), **raw.metadata}
    return _finish(name, raw, extra)


def _detect(table: Table, filename: str | None) -> str:
    if readers.is_sensorlogger(table):
        return "sensorlogger-total"  # refined from the data and filename afterwards
    header = table.header
    if header is not None:
        if readers.is_sensorlog(header):
            return "sensorlog-ios"
        if readers.is_phyphox(header):
            return "phyphox-csv"
        if readers.is_physicstoolbox(header):
            raw = readers.read_physicstoolbox(table)
            return "physicstoolbox-gforce" if raw.includes_gravity else "physicstoolbox-linear"
        if len(header) >= 2 and all(h.lower() == "property" for h in header[:1]):
            raise RecordingError(
                "this is a metadata file, not a recording: upload the accelerometer CSV"
            )
        if [h.lower() for h in header[:3]] == ["version", "device name", "recording epoch time"]:
            raise RecordingError(
                "this is Sensor Logger's Metadata.csv, not a recording: upload "
                "TotalAcceleration.csv or Accelerometer.csv (or the whole zip)"
            )
    return "generic-csv"


def _sensorlogger_kind(
    name: str, raw: readers.RawSeries, filename: str | None, forced: bool
) -> str:
    if forced and name in ("sensorlogger-accelerometer", "sensorlogger-total"):
        return name
    lower = (filename or "").lower()
    if "totalacceleration" in lower:
        return "sensorlogger-total"
    if "accelerometer" in lower and "uncalibrated" not in lower:
        return "sensorlogger-accelerometer"
    return "sensorlogger-total" if _gravity_in_data(raw.acc_m_s2) else "sensorlogger-accelerometer"


def _gravity_in_data(acc: np.ndarray) -> bool:
    finite = acc[np.all(np.isfinite(acc), axis=1)]
    if finite.size == 0:
        return False
    return bool(np.median(np.linalg.norm(finite, axis=1)) > readers.GRAVITY_PRESENT_M_S2)


_READERS = {
    "phyphox-csv": lambda table, units: readers.read_phyphox(table),
    "phyphox-zip": lambda table, units: readers.read_phyphox(table),
    "sensorlogger-accelerometer": lambda table, units: readers.read_sensorlogger(table),
    "sensorlogger-total": lambda table, units: readers.read_sensorlogger(table),
    "sensorlogger-zip": lambda table, units: readers.read_sensorlogger(table),
    "physicstoolbox-gforce": lambda table, units: readers.read_physicstoolbox(table, linear=False),
    "physicstoolbox-linear": lambda table, units: readers.read_physicstoolbox(table, linear=True),
    "sensorlog-ios": lambda table, units: readers.read_sensorlog(table),
    "generic-csv": lambda table, units: readers.read_generic(table, units=units),
}


# --- zip archives ----------------------------------------------------------------------


def _read_zip(data: bytes, *, format: str | None, units: str | None) -> Recording:
    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
        names = archive.namelist()
    # NotImplementedError: a directory entry of a zip version Python cannot read.
    except (zipfile.BadZipFile, OSError, ValueError, EOFError, NotImplementedError) as exc:
        raise RecordingError(f"the zip archive is damaged ({exc}): export it again") from None
    base = {name.rsplit("/", 1)[-1].lower(): name for name in names}
    with archive:
        if "raw data.csv" in base and format in (None, "phyphox-zip", "phyphox-csv"):
            text = decode_text(_member(archive, base["raw data.csv"]))
            meta = _phyphox_meta(archive, names)
            rec = _read_table(parse_table(text), filename=None, format="phyphox-csv", units=units)
            return _renamed(rec, "phyphox-zip", meta)
        for member, kind in (
            ("totalacceleration.csv", "sensorlogger-total"),
            ("accelerometer.csv", "sensorlogger-accelerometer"),
        ):
            if member in base and format in (None, "sensorlogger-zip", kind):
                text = decode_text(_member(archive, base[member]))
                rec = _read_table(parse_table(text), filename=member, format=kind, units=units)
                return _renamed(rec, "sensorlogger-zip", {"member": base[member]})
    raise RecordingError(
        "the zip archive holds no accelerometer recording that this app reads "
        "(expected phyphox 'Raw Data.csv' or Sensor Logger 'TotalAcceleration.csv')"
    )


def _member(archive: zipfile.ZipFile, name: str) -> bytes:
    try:
        info = archive.getinfo(name)
        if info.file_size > MAX_MEMBER_BYTES:
            raise RecordingError(f"'{name}' in the zip is too large to be a phone recording")
        return archive.read(name)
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


def _phyphox_meta(archive: zipfile.ZipFile, names: list[str]) -> dict[str, str]:
    meta: dict[str, str] = {}
    for name in names:
        if name.lower().endswith("meta/device.csv"):
            try:
                table = parse_table(decode_text(_member(archive, name)))
            except RecordingError:
                continue
            for row in table.rows:
                if len(row) >= 2 and row[0] in ("deviceModel", "deviceBrand", "version"):
                    meta[f"phyphox {row[0]}"] = row[1]
    return meta


def _renamed(rec: Recording, name: str, meta: Mapping[str, str]) -> Recording:
    return Recording(
        format=name,
        t_s=rec.t_s,
        acc_m_s2=rec.acc_m_s2,
        includes_gravity=rec.includes_gravity,
        sample_rate_hz=rec.sample_rate_hz,
        columns=rec.columns,
        metadata=MappingProxyType({**rec.metadata, **meta}),
    )


# --- cleaning, the same for every format ------------------------------------------------


def _finish(name: str, raw: readers.RawSeries, metadata: dict[str, str]) -> Recording:
    t = np.asarray(raw.t_s, dtype=np.float64)
    acc = np.asarray(raw.acc_m_s2, dtype=np.float64)
    n_rows = t.size
    if n_rows == 0:
        raise RecordingError("the file has a header but no data rows: record again")
    acc_finite = np.isfinite(acc)
    if not acc_finite.any():
        raise RecordingError(
            "the acceleration columns hold no numbers (all empty or NaN): record again"
        )
    if not np.isfinite(t).any():
        raise RecordingError("the time column holds no numbers: export the file again")
    keep = np.isfinite(t) & np.all(acc_finite, axis=1)
    keep &= np.all(np.abs(acc) < 1e4, axis=1)  # a phone accelerometer saturates far below
    t, acc = t[keep], acc[keep]
    if raw.zero_rows_invalid:
        acc, t = _drop_leading_zeros(acc, t)
    if raw.sample_and_hold and t.size > 1:
        fresh = np.concatenate(([True], np.any(np.diff(acc, axis=0) != 0, axis=1)))
        t, acc = t[fresh], acc[fresh]
    if t.size == 0:
        raise RecordingError("the acceleration columns hold only zeros: record again")
    _check_time(t)
    distinct = np.concatenate(([True], np.diff(t) > 0))
    t, acc = t[distinct], acc[distinct]
    if t.size < MIN_SAMPLES:
        raise RecordingError(
            f"the recording has only {t.size} valid samples (at least {MIN_SAMPLES} needed): "
            "record the whole set"
        )
    t = t - t[0]
    if t[-1] > MAX_DURATION_S:
        raise RecordingError(
            f"the recording spans {t[-1] / 3600:.3g} h, far longer than a set: "
            "is the time column in seconds? Upload the recording of one set"
        )
    rate = 1.0 / float(np.median(np.diff(t)))
    if not MIN_RATE_HZ <= rate <= MAX_RATE_HZ:
        raise RecordingError(
            f"the samples are {rate:.3g} per second, not a phone accelerometer's rate "
            f"({MIN_RATE_HZ:g}-{MAX_RATE_HZ:g} Hz): is the time column in seconds?"
        )
    gravity = raw.includes_gravity
    if gravity is None:
        gravity = _gravity_in_data(acc)
    metadata = {**metadata, "rows": str(n_rows), "rows used": str(t.size)}
    return Recording(
        format=name,
        t_s=t,
        acc_m_s2=acc,
        includes_gravity=bool(gravity),
        sample_rate_hz=rate,
        columns=raw.columns,
        metadata=MappingProxyType(metadata),
    )


def _drop_leading_zeros(acc: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sensor Logger's first row, and Physics Toolbox's sensors not yet started, are all zeros."""
    nonzero = np.flatnonzero(np.any(acc != 0, axis=1))
    if nonzero.size == 0:
        return acc[:0], t[:0]
    return acc[nonzero[0] :], t[nonzero[0] :]


def _check_time(t: np.ndarray) -> None:
    if t.size < 2:
        return
    back = np.flatnonzero(np.diff(t) < 0)
    if back.size:
        i = int(back[0])
        raise RecordingError(
            f"the time runs backwards (from {t[i]:.6g} s to {t[i + 1]:.6g} s): the file is "
            "not one continuous recording; export it again without editing it"
        )
