"""Write a synthetic recording as the bytes of a phone app's export.

The writers take any object with the attributes of :class:`PhoneRecording`: a
:class:`~engine.synthetic.SyntheticSet` or a
:class:`~engine.synthetic_kinematic.KinematicSet`. Where the object also carries a
gyroscope (``gyro_rad_s``, shape (N, 3), rad/s), the generic CSV writes it as the columns
``gx_rad_s,gy_rad_s,gz_rad_s``, the Sensor Logger zip as a ``Gyroscope.csv`` member and
the Physics Toolbox multi-record export in its ``wx,wy,wz`` columns.

Each writer copies the quirks of the real exports (see
``shared/fixtures/real/README.md`` and the tests of :mod:`engine.recordings`):
phyphox's quoted header, ``E`` notation and five separator/decimal choices;
Sensor Logger's ``time,seconds_elapsed,z,y,x`` in ns epoch with a first row
of zeros; Physics Toolbox's values in g, blank first line, trailing
separator and sample-and-hold rows; SensorLog's iOS sign convention (at rest
lying flat, z reads -1 g).
"""

from __future__ import annotations

import datetime as dt
import io
import json
import re
import zipfile
from collections.abc import Callable, Iterable
from typing import Any, Protocol

import numpy as np

from engine.errors import RecordingError
from engine.formats.legpress_json import COLUMNS as LEGPRESS_COLUMNS
from engine.formats.readers import STANDARD_GRAVITY


class PhoneRecording(Protocol):
    """What the writers read from a synthetic recording.

    ``t_s`` (N,) timestamps [s]; ``acc_m_s2`` (N, 3) specific force with gravity [m/s²] in
    the phone's axes; ``gravity_m_s2`` the gravity the app removes [m/s²], (3,) or (N, 3)
    per sample (a rotating phone); ``linear_acc_m_s2`` (N, 3) what an app without gravity
    writes [m/s²]; ``sample_rate_hz`` the nominal rate [Hz]. Optionally ``gyro_rad_s``
    (N, 3) angular rate [rad/s] or None (read with :func:`getattr`, not part of the
    protocol so that objects without it qualify).
    """

    @property
    def t_s(self) -> np.ndarray: ...

    @property
    def acc_m_s2(self) -> np.ndarray: ...

    @property
    def gravity_m_s2(self) -> np.ndarray: ...

    @property
    def linear_acc_m_s2(self) -> np.ndarray: ...

    @property
    def sample_rate_hz(self) -> float: ...


#: Header spellings of the generic CSV (``units_style``): the time column, the acceleration
#: columns (``{a}`` the axis), the single-axis column, the factor from m/s² to the unit.
GENERIC_UNITS_STYLES: dict[str, tuple[str, str, str, float]] = {
    "ax (m/s^2)": ("t (s)", "a{a} (m/s^2)", "a (m/s^2)", 1.0),
    "ax_m_s2": ("time_s", "a{a}_m_s2", "a_m_s2", 1.0),
    "ax_mps2": ("time_s", "a{a}_mps2", "a_mps2", 1.0),
    "acc_x [m/s²]": ("time [s]", "acc_{a} [m/s²]", "acc [m/s²]", 1.0),
    "ax (g)": ("t (s)", "a{a} (g)", "a (g)", 1.0 / STANDARD_GRAVITY),
}
#: Gyroscope columns of the generic CSV [rad/s].
GENERIC_GYRO_COLUMNS = ("gx_rad_s", "gy_rad_s", "gz_rad_s")


def _gyro(s: PhoneRecording) -> np.ndarray | None:
    gyro = getattr(s, "gyro_rad_s", None)
    return None if gyro is None else np.asarray(gyro, dtype=float)


#: The five separator/decimal choices phyphox offers.
PHYPHOX_DIALECTS: tuple[tuple[str, str], ...] = (
    (",", "."),
    ("\t", "."),
    (";", "."),
    ("\t", ","),
    (";", ","),
)
#: Sensor Logger's epoch of the synthetic recordings [ns].
EPOCH_NS = 1_707_663_721_334_068_000


def write_recording(synthetic: PhoneRecording, format: str, **options: Any) -> bytes:
    """The bytes of ``synthetic`` exported in ``format`` (one of :data:`engine.recordings.FORMATS`).

    Options by format (all optional):

    - ``phyphox-csv``: ``separator`` and ``decimal`` (one of :data:`PHYPHOX_DIALECTS`),
      ``gravity`` (True: "Acceleration with g"), ``resaved`` (unquoted header, CRLF,
      plain decimals, as a spreadsheet writes it back).
    - ``phyphox-zip``: ``gravity``.
    - ``sensorlogger-*``: ``header`` (False: no header line).
    - ``physicstoolbox-gforce``, ``physicstoolbox-linear``: ``ios`` (absolute
      timestamps), ``european`` (``;`` with decimal ``,``).
    - ``sensorlog-ios``: ``gravity`` (False: only ``motionUserAcceleration``).
    - ``generic-csv``: ``units`` (``"m/s^2"`` or ``"g"``), ``axes`` (1 or 3),
      ``units_style`` (a key of :data:`GENERIC_UNITS_STYLES`: the header's spelling, and
      its unit, instead of ``units``), ``gyro`` (False: leave out a gyroscope the
      recording carries; a single-axis file never has one).
    - ``sensorlogger-zip``, ``physicstoolbox-linear``: ``gyro`` (False: leave it out).
    - ``legpress-recording``: ``gravity`` (False: ``accelerationIncludingGravity`` null, as
      from a browser that gives only ``acceleration``), ``gyro`` (False: ``rotationRate``
      null), ``ios`` (the specific force's sign reversed, as iOS Safari reports it).

    Raises
    ------
    RecordingError
        For a format without a writer.
    """
    writer = _WRITERS.get(format)
    if writer is None:
        raise RecordingError(
            f"no writer for format '{format}': choose one of {', '.join(_WRITERS)}"
        )
    return writer(synthetic, **options)


# --- phyphox ---------------------------------------------------------------------------


def _phyphox_number(x: float) -> str:
    if not np.isfinite(x):
        return "NaN"
    mantissa, exponent = f"{x:.9E}".split("E")
    return f"{mantissa}E{int(exponent)}"


#: An exponent as Python writes it (``E+01``) and a non-finite number (``nan``, ``-INF``).
_EXPONENT = re.compile(r"E[+-]\d+")
_NON_FINITE = re.compile(r"-?(?:nan|inf|NAN|INF)")


def _phyphox_rows(values: np.ndarray, separator: str, resaved: bool, newline: str) -> str:
    """The data lines: what :func:`_phyphox_number` gives per cell, formatted a row at a time
    and the exponents rewritten in one pass (the writers' time goes here)."""
    row = separator.join(["{:.9g}" if resaved else "{:.9E}"] * values.shape[1])
    body = newline.join(row.format(*r) for r in values.tolist())
    if not resaved:
        body = _EXPONENT.sub(lambda m: f"E{int(m.group(0)[1:])}", body)
    return _NON_FINITE.sub("NaN", body)


def _phyphox_text(
    s: PhoneRecording,
    *,
    separator: str = ",",
    decimal: str = ".",
    gravity: bool = True,
    resaved: bool = False,
) -> str:
    if (separator, decimal) not in PHYPHOX_DIALECTS:
        raise RecordingError(f"phyphox has no separator/decimal choice {separator!r}/{decimal!r}")
    acc = s.acc_m_s2 if gravity else s.linear_acc_m_s2
    prefix = "Acceleration" if gravity else "Linear Acceleration"
    names = ["Time (s)", *(f"{prefix} {a} (m/s^2)" for a in "xyz"), "Absolute acceleration (m/s^2)"]
    values = np.column_stack([s.t_s, acc, np.linalg.norm(acc, axis=1)])
    values[5::700, 1:] = np.nan  # phyphox pads a sensor's gaps with NaN
    header = separator.join(names if resaved else (f'"{n}"' for n in names))
    newline = "\r\n" if resaved else "\n"
    if not len(values):
        return header + newline
    body = _phyphox_rows(values, separator, resaved, newline)
    if decimal == ",":
        body = body.replace(".", ",")
    return header + newline + body + newline


def _write_phyphox_csv(s: PhoneRecording, **options: Any) -> bytes:
    return _phyphox_text(s, **options).encode()


def _write_phyphox_zip(s: PhoneRecording, *, gravity: bool = True) -> bytes:
    device = '"property","value"\n"version","1.1.12"\n"deviceModel","synthetic"\n'
    duration = float(s.t_s[-1])
    time_csv = (
        '"event","experiment time","system time","system time text"\n'
        f'"START",0.000000000E0,1695674132.382,"2023-09-25 17:35:32.382 UTC-03:00"\n'
        f'"PAUSE",{_phyphox_number(duration)},{1695674132.382 + duration:.3f},"-"\n'
    )
    return _zip(
        {
            "Raw Data.csv": _phyphox_text(s, gravity=gravity),
            "meta/device.csv": device,
            "meta/time.csv": time_csv,
        }
    )


# --- Sensor Logger ---------------------------------------------------------------------


def _sensorlogger_text(s: PhoneRecording, *, gravity: bool, header: bool = True) -> str:
    acc = s.acc_m_s2 if gravity else s.linear_acc_m_s2
    time_ns = EPOCH_NS + np.round(s.t_s * 1e9).astype(np.int64)
    elapsed = s.t_s + 0.046
    lines = ["time,seconds_elapsed,z,y,x"] if header else []
    if not gravity:  # Accelerometer.csv starts with a row of zeros
        lines.append(f"{EPOCH_NS - 10_000_000},{0.036:.15g},0,0,0")
    rows = zip(time_ns.tolist(), elapsed.tolist(), np.asarray(acc).tolist(), strict=True)
    lines += [f"{ns},{e!r},{z!r},{y!r},{x!r}" for ns, e, (x, y, z) in rows]
    return "\n".join(lines) + "\n"


def _write_sensorlogger_total(s: PhoneRecording, *, header: bool = True) -> bytes:
    return _sensorlogger_text(s, gravity=True, header=header).encode()


def _write_sensorlogger_accelerometer(s: PhoneRecording, *, header: bool = True) -> bytes:
    return _sensorlogger_text(s, gravity=False, header=header).encode()


def _sensorlogger_gyro_text(s: PhoneRecording, gyro: np.ndarray, *, header: bool = True) -> str:
    """``Gyroscope.csv``: the same time columns as the accelerometer's, axes z, y, x [rad/s]."""
    time_ns = EPOCH_NS + np.round(s.t_s * 1e9).astype(np.int64)
    elapsed = s.t_s + 0.046
    lines = ["time,seconds_elapsed,z,y,x"] if header else []
    rows = zip(time_ns.tolist(), elapsed.tolist(), gyro.tolist(), strict=True)
    lines += [f"{ns},{e!r},{z!r},{y!r},{x!r}" for ns, e, (x, y, z) in rows]
    return "\n".join(lines) + "\n"


def _write_sensorlogger_zip(s: PhoneRecording, *, header: bool = True, gyro: bool = True) -> bytes:
    rates = _gyro(s) if gyro else None
    sensors = "Accelerometer|TotalAcceleration" + ("|Gyroscope" if rates is not None else "")
    metadata = (
        "version,device name,recording epoch time,recording time,recording timezone,platform,"
        "appVersion,device id,sensors,sampleRateMs\n"
        f"3,synthetic,{EPOCH_NS // 1_000_000},2024-02-11_15-02-01,UTC,android,1.28,0,"
        f"{sensors},10|10" + ("|10" if rates is not None else "")
    )
    members = {
        "TotalAcceleration.csv": _sensorlogger_text(s, gravity=True, header=header),
        "Accelerometer.csv": _sensorlogger_text(s, gravity=False, header=header),
    }
    if rates is not None:
        members["Gyroscope.csv"] = _sensorlogger_gyro_text(s, rates, header=header)
    members["Metadata.csv"] = metadata
    return _zip(members)


# --- Physics Toolbox -------------------------------------------------------------------


def _toolbox_time(t_s: np.ndarray, ios: bool) -> list[str]:
    if not ios:
        return [f"{t:.6f}" for t in t_s.tolist()]
    start = dt.datetime(2018, 10, 3, 17, 23, 55)
    return [
        (start + dt.timedelta(seconds=t)).strftime("%Y-%m-%d %H:%M:%S.%f")[:-2]
        for t in t_s.tolist()
    ]


def _toolbox_rows(rows: Iterable[list[str]], sep: str, decimal: str, blank_first: bool) -> bytes:
    out = io.StringIO()
    if blank_first:
        out.write("\n")
    for cells in rows:
        line = sep.join(
            c.replace(".", decimal) if decimal == "," and ":" not in c else c for c in cells
        )
        out.write(line + sep + "\n")
    return out.getvalue().encode()


def _write_toolbox_gforce(s: PhoneRecording, *, ios: bool = False, european: bool = False) -> bytes:
    sep, decimal = (";", ",") if european else (",", ".")
    gf = s.acc_m_s2 / STANDARD_GRAVITY
    times = _toolbox_time(s.t_s, ios)
    rows = [["time", "gFx", "gFy", "gFz", "TgF"]]
    rows += [
        [tt, *(f"{x:.4f}" for x in g), f"{np.linalg.norm(row):.4f}"]
        for tt, g, row in zip(times, gf.tolist(), gf, strict=True)
    ]
    return _toolbox_rows(rows, sep, decimal, blank_first=False)


def _write_toolbox_linear(
    s: PhoneRecording, *, ios: bool = False, european: bool = False, gyro: bool = True
) -> bytes:
    """Multi-record export: a row whenever g-force or linear acceleration updates, others held.

    The gyroscope columns ``wx,wy,wz`` [rad/s] hold the recording's gyroscope where it has
    one (updated with the g-force), zeros otherwise.
    """
    sep, decimal = (";", ",") if european else (",", ".")
    gf = s.acc_m_s2 / STANDARD_GRAVITY
    lin = s.linear_acc_m_s2
    rates = _gyro(s) if gyro else None
    rows = [["time", "gFx", "gFy", "gFz", "ax", "ay", "az", "wx", "wy", "wz"]]
    w = ["0.0000", "0.0000", "0.0000"]
    held_lin = ["0.0000"] * 3
    t_rows = np.column_stack([s.t_s, s.t_s + 1e-4]).ravel()
    times = _toolbox_time(t_rows, ios)
    gf_rows, lin_rows = gf.tolist(), np.asarray(lin).tolist()
    rate_rows = rates.tolist() if rates is not None else None
    for k in range(s.t_s.size):
        g = [f"{x:.4f}" for x in gf_rows[k]]
        if rate_rows is not None:
            w = [f"{x:.4f}" for x in rate_rows[k]]
        rows.append([times[2 * k], *g, *held_lin, *w])
        held_lin = [f"{x:.4f}" for x in lin_rows[k]]
        rows.append([times[2 * k + 1], *g, *held_lin, *w])
    return _toolbox_rows(rows, sep, decimal, blank_first=True)


# --- SensorLog -------------------------------------------------------------------------


def _write_sensorlog(s: PhoneRecording, *, gravity: bool = True) -> bytes:
    # iOS reports acceleration in g with the opposite sign of the specific force
    raw = -s.acc_m_s2 / STANDARD_GRAVITY
    user = -s.linear_acc_m_s2 / STANDARD_GRAVITY
    boot = 50_000.0
    start = dt.datetime(2019, 1, 26, 16, 15, 39, tzinfo=dt.UTC)
    names = ["loggingTime(txt)", "loggingSample(N)", "identifierForVendor(txt)"]
    if gravity:
        names += ["accelerometerTimestamp_sinceReboot(s)"] + [
            f"accelerometerAcceleration{a}(G)" for a in "XYZ"
        ]
    names += ["motionTimestamp_sinceReboot(s)"] + [f"motionUserAcceleration{a}(G)" for a in "XYZ"]
    lines = [",".join(names)]
    raw_rows, user_rows = raw.tolist(), np.asarray(user).tolist()
    for k, t in enumerate(s.t_s.tolist()):
        stamp = (start + dt.timedelta(seconds=t)).strftime("%Y-%m-%d %H:%M:%S.%f")[:-3]
        cells = [f"{stamp} +0100", str(k), "5A3B9C1D-0000-4000-8000-000000000000"]
        if gravity:
            cells += [f"{boot + t:.6f}", *(f"{x:.6f}" for x in raw_rows[k])]
        cells += [f"{boot + t:.6f}", *(f"{x:.6f}" for x in user_rows[k])]
        lines.append(",".join(cells))
    return ("\n".join(lines) + "\n").encode()


# --- generic ---------------------------------------------------------------------------


def _write_generic(
    s: PhoneRecording,
    *,
    units: str = "m/s^2",
    axes: int = 3,
    units_style: str | None = None,
    gyro: bool = True,
) -> bytes:
    factor: float | None
    if units_style is not None:
        if units_style not in GENERIC_UNITS_STYLES:
            raise RecordingError(
                f"generic-csv has no units_style {units_style!r}: choose one of "
                f"{', '.join(GENERIC_UNITS_STYLES)}"
            )
        time_name, template, single, factor = GENERIC_UNITS_STYLES[units_style]
        names = [template.format(a=a) for a in "xyz"] if axes == 3 else [single]
    else:
        factor = {"m/s^2": 1.0, "g": 1.0 / STANDARD_GRAVITY}.get(units)
        time_name = "t (s)"
        names = [f"a{a} ({units})" for a in "xyz"] if axes == 3 else [f"a ({units})"]
    if factor is None or axes not in (1, 3):
        raise RecordingError("generic-csv writes units 'm/s^2' or 'g' and 1 or 3 axes")
    if axes == 3:
        acc = np.asarray(s.acc_m_s2) * factor
    else:  # a single axis along the phone's largest gravity component
        gravity = np.asarray(s.gravity_m_s2, dtype=float)
        if gravity.ndim == 2:
            gravity = gravity.mean(axis=0)
        axis = int(np.argmax(np.abs(gravity)))
        acc = s.acc_m_s2[:, [axis]] * factor
    rates = _gyro(s) if gyro and axes == 3 else None
    if rates is not None:
        acc = np.column_stack([acc, rates])
        names = [*names, *GENERIC_GYRO_COLUMNS]
    lines = [",".join([time_name, *names])]
    row = ",".join(["{:.6f}"] * (1 + acc.shape[1]))
    lines += [row.format(t, *r) for t, r in zip(s.t_s.tolist(), acc.tolist(), strict=True)]
    return ("\n".join(lines) + "\n").encode()


# --- legpress's own recording (engine.formats.legpress_json) -----------------------------

#: The page's ``performance.now()`` at the first synthetic event [ms].
LEGPRESS_FIRST_STAMP_MS = 5321.7


def _write_legpress(
    s: PhoneRecording, *, gravity: bool = True, gyro: bool = True, ios: bool = False
) -> bytes:
    """What the recording page uploads: one row per ``devicemotion`` event (the columns of
    :data:`engine.formats.legpress_json.COLUMNS`), stamps in ms rounded to 0.1 ms as
    browsers coarsen them, rotation rate in deg/s in the order alpha (z), beta (x), gamma (y)."""
    n = s.t_s.size
    stamps = np.round(LEGPRESS_FIRST_STAMP_MS + 1000.0 * (s.t_s - s.t_s[0]), 1)
    interval = np.full(n, round(1000.0 / s.sample_rate_hz, 3))
    sign = -1.0 if ios else 1.0
    with_g = sign * np.asarray(s.acc_m_s2) if gravity else np.full((n, 3), np.nan)
    rates = _gyro(s) if gyro else None
    rotation = np.full((n, 3), np.nan) if rates is None else np.degrees(rates)[:, [2, 0, 1]]
    values = np.column_stack(
        [stamps, interval, with_g, sign * np.asarray(s.linear_acc_m_s2), rotation]
    )
    samples = [[None if v != v else v for v in row] for row in values.tolist()]  # NaN: null
    document = {
        "format": "legpress-recording",
        "version": 1,
        "client_id": "6f1c2d3e-0000-4000-8000-00000000beef",
        "user_agent": "Mozilla/5.0 (Linux; Android 14; synthetic) Chrome/131.0 Mobile",
        "started_at": "2026-12-18T02:58:00.000Z",
        "source": "devicemotion",
        "columns": list(LEGPRESS_COLUMNS),
        "samples": samples,
    }
    return json.dumps(document, separators=(",", ":")).encode()


def _zip(members: dict[str, str]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, text in members.items():
            archive.writestr(name, text)
    return buffer.getvalue()


_WRITERS: dict[str, Callable[..., bytes]] = {
    "phyphox-csv": _write_phyphox_csv,
    "phyphox-zip": _write_phyphox_zip,
    "sensorlogger-accelerometer": _write_sensorlogger_accelerometer,
    "sensorlogger-total": _write_sensorlogger_total,
    "sensorlogger-zip": _write_sensorlogger_zip,
    "physicstoolbox-gforce": _write_toolbox_gforce,
    "physicstoolbox-linear": _write_toolbox_linear,
    "sensorlog-ios": _write_sensorlog,
    "generic-csv": _write_generic,
    "legpress-recording": _write_legpress,
}
