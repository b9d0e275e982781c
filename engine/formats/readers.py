"""Column layouts of the apps' CSV exports.

Each reader takes a parsed :class:`~engine.formats.table.Table`, finds its
time and acceleration columns and returns a :class:`RawSeries` in SI units
(seconds, m/s²). Cleaning (NaN rows, duplicate times, monotonic time) is
done afterwards, the same way for every format, in :mod:`engine.recordings`.
"""

from __future__ import annotations

import datetime as dt
import re
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from engine.errors import RecordingError
from engine.formats.table import Table, is_number, to_float

#: Standard gravity [m/s²], the factor of exports in units of g (ISO 80000-3).
STANDARD_GRAVITY = 9.80665

#: A median acceleration magnitude above this [m/s²] means gravity is in the signal.
GRAVITY_PRESENT_M_S2 = 4.9


@dataclass(frozen=True)
class RawSeries:
    """Time and acceleration as found in the file, in SI units, before cleaning."""

    t_s: np.ndarray
    acc_m_s2: np.ndarray
    includes_gravity: bool | None
    columns: tuple[str, ...]
    sample_and_hold: bool = False
    zero_rows_invalid: bool = False
    metadata: dict[str, str] = field(default_factory=dict)


def _norm(name: str) -> str:
    return " ".join(name.strip().strip('"').lower().split())


def _find(header: tuple[str, ...], pattern: str) -> int | None:
    regex = re.compile(pattern)
    for i, name in enumerate(header):
        if regex.fullmatch(_norm(name)):
            return i
    return None


def _require_header(table: Table, fmt: str) -> tuple[str, ...]:
    if table.header is None:
        raise RecordingError(f"the file has no header line, so it is not a {fmt} export")
    return table.header


def _not_this_format(table: Table, fmt: str) -> RecordingError:
    names = ", ".join(table.header or ())[:200]
    return RecordingError(
        f"the file is not a {fmt} export (its columns are: {names}); "
        "choose the format that matches the app, or leave the format on automatic"
    )


def _columns(table: Table, indices: list[int]) -> np.ndarray:
    return np.column_stack([table.numeric(i) for i in indices])


def _names(table: Table, indices: list[int]) -> tuple[str, ...]:
    header = table.header or ()
    return tuple(header[i] if i < len(header) else f"column {i + 1}" for i in indices)


# --- phyphox -------------------------------------------------------------------------


def is_phyphox(header: tuple[str, ...]) -> bool:
    return _find(header, r"time \(s\)") is not None and (
        _find(header, r"(linear )?acceleration x \(m/s\^2\)") is not None
    )


def read_phyphox(table: Table) -> RawSeries:
    """phyphox "Acceleration with g" / "Acceleration without g" (``Time (s)`` first)."""
    header = _require_header(table, "phyphox")
    time = _find(header, r"time \(s\)")
    with_g = [_find(header, rf"acceleration {axis} \(m/s\^2\)") for axis in "xyz"]
    without_g = [_find(header, rf"linear acceleration {axis} \(m/s\^2\)") for axis in "xyz"]
    if time is not None and all(i is not None for i in with_g):
        axes, gravity = with_g, True
    elif time is not None and all(i is not None for i in without_g):
        axes, gravity = without_g, False
    else:
        raise _not_this_format(table, "phyphox")
    indices = [time, *axes]
    return RawSeries(
        t_s=table.numeric(time),
        acc_m_s2=_columns(table, axes),
        includes_gravity=gravity,
        columns=_names(table, indices),
        metadata={"header": "quoted" if table.quoted_header else "unquoted (re-saved)"},
    )


# --- Sensor Logger ---------------------------------------------------------------------

_SENSORLOGGER_HEADER = ("time", "seconds_elapsed", "z", "y", "x")


def is_sensorlogger(table: Table) -> bool:
    if table.header is not None:
        return tuple(_norm(h) for h in table.header[:5]) == _SENSORLOGGER_HEADER
    row = table.rows[0]
    if len(row) != 5 or not all(is_number(f) for f in row):
        return False
    return to_float([row[0]])[0] > 1e15  # nanoseconds since the epoch


def read_sensorlogger(table: Table) -> RawSeries:
    """Sensor Logger ``Accelerometer.csv`` or ``TotalAcceleration.csv``.

    Columns ``time,seconds_elapsed,z,y,x``.

    ``time`` is UTC epoch in nanoseconds; the axis order is z, y, x. Whether
    gravity is included is not in the file (only its name tells), so it is
    decided from the data by the caller.
    """
    if table.header is not None and not is_sensorlogger(table):
        raise _not_this_format(table, "Sensor Logger")
    if table.header is None and table.n_columns < 5:
        raise RecordingError("the file is not a Sensor Logger export: it needs five columns")
    time_ns = table.numeric(0)
    acc = _columns(table, [4, 3, 2])  # x, y, z
    start = time_ns[np.isfinite(time_ns)][:1]
    t_s = (time_ns - (start[0] if start.size else 0.0)) * 1e-9
    return RawSeries(
        t_s=t_s,
        acc_m_s2=acc,
        includes_gravity=None,
        columns=("time", "x", "y", "z"),
        zero_rows_invalid=True,
        metadata={"header": "present" if table.header is not None else "absent"},
    )


# --- Physics Toolbox Sensor Suite ------------------------------------------------------


def is_physicstoolbox(header: tuple[str, ...]) -> bool:
    has_time = _find(header, r"time") is not None
    return has_time and (_find(header, r"gfx") is not None or _find(header, r"ax") is not None)


def _physicstoolbox_time(table: Table, index: int) -> np.ndarray:
    t = table.numeric(index)
    if np.isfinite(t).sum() >= 0.5 * len(t):
        return t
    return parse_datetimes(table.column_strings(index))


def read_physicstoolbox(table: Table, *, linear: bool | None = None) -> RawSeries:
    """Physics Toolbox g-force (``gFx,gFy,gFz`` in g, with gravity) or linear (``ax,ay,az`` m/s²).

    The multi-record export writes a row whenever any sensor reports and holds
    the others' last values, so its repeated rows are marked for removal; rows
    of zeros come from a sensor not yet started. With
    ``linear=None`` the multi-record export's linear columns are used unless
    they update less than half as often as the g-force columns.
    """
    header = _require_header(table, "Physics Toolbox")
    time = _find(header, r"time")
    gforce = [_find(header, rf"gf{axis}") for axis in "xyz"]
    lin = [_find(header, rf"a{axis}") for axis in "xyz"]
    have_g = time is not None and all(i is not None for i in gforce)
    have_lin = time is not None and all(i is not None for i in lin)
    if linear is None:
        linear = have_lin and (not have_g or _updates(table, lin) >= 0.5 * _updates(table, gforce))
    if linear and not have_lin:
        raise _not_this_format(table, "Physics Toolbox linear-acceleration")
    if not linear and not have_g:
        raise _not_this_format(table, "Physics Toolbox g-force")
    axes = lin if linear else gforce
    acc = _columns(table, axes)
    if not linear:
        acc = acc * STANDARD_GRAVITY
    return RawSeries(
        t_s=_physicstoolbox_time(table, time),
        acc_m_s2=acc,
        includes_gravity=not linear,
        columns=_names(table, [time, *axes]),
        sample_and_hold=have_g and have_lin,
        zero_rows_invalid=True,
        metadata={"export": "multi-record" if (have_g and have_lin) else "single sensor"},
    )


def _updates(table: Table, axes: list[int]) -> int:
    values = _columns(table, axes)
    return int(np.count_nonzero(np.any(np.diff(values, axis=0) != 0, axis=1)))


# --- SensorLog (iOS) -------------------------------------------------------------------


def is_sensorlog(header: tuple[str, ...]) -> bool:
    return any(
        _norm(h).startswith(("accelerometeracceleration", "motionuseracceleration")) for h in header
    )


def read_sensorlog(table: Table) -> RawSeries:
    """SensorLog (iOS): ``accelerometerAcceleration*(G)`` or ``motionUserAcceleration*(G)``."""
    header = _require_header(table, "SensorLog")
    raw = [_find(header, rf"accelerometeracceleration{a}\(g\)") for a in "xyz"]
    user = [_find(header, rf"motionuseracceleration{a}\(g\)") for a in "xyz"]
    if all(i is not None for i in raw):
        axes, gravity = raw, True
        time = _find(header, r"accelerometertimestamp_sincereboot\(s\)")
    elif all(i is not None for i in user):
        axes, gravity = user, False
        time = _find(header, r"motiontimestamp_sincereboot\(s\)")
    else:
        raise _not_this_format(table, "SensorLog")
    if time is not None:
        t_s = table.numeric(time)
    else:
        time = _find(header, r"loggingtime\(txt\)")
        if time is None:
            raise RecordingError("the SensorLog file has no timestamp column: enable it in the app")
        t_s = parse_datetimes(table.column_strings(time))
    return RawSeries(
        t_s=t_s,
        acc_m_s2=_columns(table, axes) * STANDARD_GRAVITY,
        includes_gravity=gravity,
        columns=_names(table, [time, *axes]),
    )


# --- generic ---------------------------------------------------------------------------

_UNIT_PATTERNS: tuple[tuple[str, float], ...] = (
    (r"m/s\^?2|m/s²|m s-2|m\*s\^-2|ms\^-2|mps2|m_s2|m_s\^2", 1.0),
    (r"g|gs|g-force|gforce", STANDARD_GRAVITY),
)
_TIME_UNITS = {"s": 1.0, "sec": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "ns": 1e-9}
_BRACKET = re.compile(r"[\(\[]([^\)\]]*)[\)\]]|_([a-zµ/^²0-9-]+)$")


def _unit_of(name: str) -> str | None:
    match = _BRACKET.search(_norm(name))
    if not match:
        return None
    return (match.group(1) or match.group(2) or "").strip()


def acceleration_factor(unit: str) -> float:
    """Factor from an acceleration unit to m/s²; raises RecordingError for an unknown unit."""
    text = unit.strip().lower().replace(" ", "")
    for pattern, factor in _UNIT_PATTERNS:
        if re.fullmatch(pattern, text):
            return factor
    raise RecordingError(
        f"unknown acceleration unit '{unit}': use m/s^2 or g in the column names, "
        "or state the unit when uploading"
    )


def read_generic(table: Table, *, units: str | None = None) -> RawSeries:
    """A time column plus one or three acceleration columns.

    The time column is the one named ``t``/``time``/``timestamp`` (unit s, ms,
    us or ns from the header, seconds otherwise), or the first column. Units of
    acceleration come from the header (``m/s^2``, ``m/s2``, ``g``) or ``units``.
    """
    n = table.n_columns
    if n < 2:
        raise RecordingError("the file needs a time column and at least one acceleration column")
    header = table.header or tuple(f"column {i + 1}" for i in range(n))
    time = _find(header, r"(t|time|timestamp|seconds|elapsed)([ _]?[\(\[_].*)?") or 0
    rest = [i for i in range(n) if i != time]
    rest = [i for i in rest if not re.search(r"abs|total|magnitude|norm|\|a\|", _norm(header[i]))]
    rest = [i for i in rest if np.isfinite(table.numeric(i)).any()]
    if len(rest) >= 3:
        axes = rest[:3]
    elif len(rest) >= 1:
        axes = rest[:1]
    else:
        raise RecordingError("the file has no acceleration column with numbers in it")
    factor = _generic_factor(table, header, axes, units)
    t_unit = _unit_of(header[time]) if table.header is not None else None
    t_factor = _TIME_UNITS.get(t_unit or "s")
    if t_factor is None:
        raise RecordingError(f"unknown time unit '{t_unit}': write the time in s, ms, us or ns")
    time_values = table.numeric(time)
    if np.isfinite(time_values).sum() < 0.5 * len(time_values):
        t_s = parse_datetimes(table.column_strings(time))
    else:
        t_s = time_values * t_factor
    return RawSeries(
        t_s=t_s,
        acc_m_s2=_columns(table, axes) * factor,
        includes_gravity=None,
        columns=_names(table, [time, *axes]),
        metadata={"units": "m/s^2" if factor == 1.0 else "g"},
    )


def _generic_factor(
    table: Table, header: tuple[str, ...], axes: list[int], units: str | None
) -> float:
    if units is not None:
        return acceleration_factor(units)
    stated = [_unit_of(header[i]) for i in axes] if table.header is not None else []
    stated = [u for u in stated if u]
    if not stated:
        raise RecordingError(
            "the acceleration unit is not stated in the column names: "
            "name the columns like 'ax (m/s^2)' or 'ax (g)', or state the unit when uploading"
        )
    factors = {acceleration_factor(u) for u in stated}
    if len(factors) > 1:
        raise RecordingError("the acceleration columns use different units: use one unit")
    return factors.pop()


# --- timestamps ------------------------------------------------------------------------

_DATETIME = re.compile(r"(\d{4})-(\d{1,2})-(\d{1,2})[ T](\d{1,2}):(\d{2}):(\d{2})(?:[.,:](\d+))?")


def parse_datetimes(values: list[str]) -> np.ndarray:
    """Absolute local timestamps (``2018-10-03 17:23:55.4640``) to seconds since the first."""
    out = np.full(len(values), np.nan)
    for i, value in enumerate(values):
        match = _DATETIME.search(value)
        if not match:
            continue
        y, mo, d, h, mi, s, frac = match.groups()
        try:
            stamp = dt.datetime(int(y), int(mo), int(d), int(h), int(mi), int(s), tzinfo=dt.UTC)
        except ValueError:
            continue
        out[i] = stamp.timestamp() + (float("0." + frac) if frac else 0.0)
    finite = out[np.isfinite(out)]
    if finite.size:
        out = out - finite[0]
    return out


Reader = Callable[[Table], RawSeries]
