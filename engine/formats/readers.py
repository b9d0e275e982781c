"""Column layouts of the apps' CSV exports.

Each reader takes a parsed :class:`~engine.formats.table.Table`, finds its
time, acceleration and (where there is one) gyroscope columns and returns a
:class:`RawSeries`: the numbers as found in the file, with the units the file
states. Cleaning (NaN rows, duplicate times, monotonic time) and the units'
checks are done afterwards, the same way for every format and in the order
that names the real fault (structure, then time, then units), in
:mod:`engine.recordings`. The grammar of column names and units is in
:mod:`engine.formats.units`.
"""

from __future__ import annotations

import datetime as dt
import re
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from engine.errors import RecordingError
from engine.formats.table import Table, is_number, to_float
from engine.formats.units import STANDARD_GRAVITY, ColumnName, read_column_name

__all__ = ["GRAVITY_PRESENT_M_S2", "STANDARD_GRAVITY", "RawSeries"]

#: A median acceleration magnitude above this [m/s²] means gravity is in the signal.
GRAVITY_PRESENT_M_S2 = 4.9

#: Longest stretch [s] at either end of a recording over which a gyroscope
#: recorded apart (Sensor Logger's ``Gyroscope.csv``) is held at its edge value.
MAX_GYRO_HOLD_S = 1.0


@dataclass(frozen=True)
class RawSeries:
    """Time, acceleration and angular rate as found in the file, before cleaning.

    Attributes
    ----------
    t : numpy.ndarray, shape (N,)
        Sample times [``time_unit``].
    acc : numpy.ndarray, shape (N, 3) or (N, 1)
        Acceleration [``acc_units``] in the phone's axes.
    includes_gravity : bool or None
        Whether the signal holds gravity; None when the format does not say.
    columns : tuple of str
        The file's columns used (time first).
    time_unit : str or None
        The time unit as written (None: seconds).
    acc_units : tuple of str
        The acceleration units stated, one per axis that states one (empty:
        the file states none).
    gyro : numpy.ndarray or None, shape (N, 3)
        Angular rate [``gyro_unit``] at ``t``, where the file carries one.
    gyro_unit : str or None
        The gyroscope unit as written (None: rad/s).
    sample_and_hold : bool
        Repeated rows are a sensor's held values, not samples.
    zero_rows_invalid : bool
        Leading rows of zeros come from a sensor not yet started.
    metadata : dict
        What else the file says.
    """

    t: np.ndarray
    acc: np.ndarray
    includes_gravity: bool | None
    columns: tuple[str, ...]
    time_unit: str | None = "s"
    acc_units: tuple[str, ...] = ("m/s^2",)
    gyro: np.ndarray | None = None
    gyro_unit: str | None = "rad/s"
    sample_and_hold: bool = False
    zero_rows_invalid: bool = False
    metadata: dict[str, str] = field(default_factory=dict)


def gravity_in_data(acc: np.ndarray) -> bool:
    """Whether the median magnitude [m/s²] of the rows with numbers is gravity's."""
    magnitude = np.sqrt(np.einsum("ij,ij->i", acc, acc))  # no (N, 3) temporary
    magnitude = magnitude[np.isfinite(magnitude)]
    return magnitude.size > 0 and bool(np.median(magnitude) > GRAVITY_PRESENT_M_S2)


def _norm(name: str) -> str:
    return " ".join(name.strip().strip('"').lower().split())


def _find(header: tuple[str, ...], pattern: str) -> int | None:
    regex = re.compile(pattern)
    for i, name in enumerate(header):
        if regex.fullmatch(_norm(name)):
            return i
    return None


def _find_all(header: tuple[str, ...], pattern: str) -> list[int] | None:
    """The columns matching ``pattern`` with ``{axis}`` = x, y, z; None unless all three exist."""
    found = [_find(header, pattern.format(axis=axis)) for axis in "xyz"]
    return None if any(i is None for i in found) else found  # type: ignore[return-value]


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
    return table.numeric_columns(indices)


def _series(
    table: Table, time: int, axes: list[int], gyro: list[int] | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """The time column, the acceleration's and the gyroscope's (where there is one), in one
    pass over the body (:meth:`Table.numeric_groups`: no whole table beside them)."""
    t, acc, *rate = table.numeric_groups([time], axes, *([gyro] if gyro else []))
    return t[:, 0], acc, (rate[0] if rate else None)


def _names(table: Table, indices: list[int]) -> tuple[str, ...]:
    header = table.header or ()
    return tuple(header[i] if i < len(header) else f"column {i + 1}" for i in indices)


# --- phyphox -------------------------------------------------------------------------


def is_phyphox(header: tuple[str, ...]) -> bool:
    return _find(header, r"time \(s\)") is not None and (
        _find(header, r"(linear )?acceleration x \(m/s\^2\)") is not None
    )


def read_phyphox(table: Table) -> RawSeries:
    """phyphox "Acceleration with g" / "Acceleration without g" (``Time (s)`` first).

    A table that also carries ``Gyroscope x (rad/s)`` (y, z) columns gives the
    gyroscope too.
    """
    header = _require_header(table, "phyphox")
    time = _find(header, r"time \(s\)")
    with_g = _find_all(header, r"acceleration {axis} \(m/s\^2\)")
    without_g = _find_all(header, r"linear acceleration {axis} \(m/s\^2\)")
    if time is not None and with_g is not None:
        axes, gravity = with_g, True
    elif time is not None and without_g is not None:
        axes, gravity = without_g, False
    else:
        raise _not_this_format(table, "phyphox")
    gyro = _find_all(header, r"gyroscope {axis} \(rad/s\)")
    t, acc, rate = _series(table, time, axes, gyro)
    return RawSeries(
        t=t,
        acc=acc,
        includes_gravity=gravity,
        columns=_names(table, [time, *axes, *(gyro or [])]),
        gyro=rate,
        metadata={"header": "quoted" if table.quoted_header else "unquoted (re-saved)"},
    )


# --- Sensor Logger ---------------------------------------------------------------------

_SENSORLOGGER_HEADER = ("time", "seconds_elapsed", "z", "y", "x")


def is_sensorlogger(table: Table) -> bool:
    if table.header is not None:
        return tuple(_norm(h) for h in table.header[:5]) == _SENSORLOGGER_HEADER
    if table.n_rows == 0:
        return False
    row = table.row(0)
    if len(row) != 5 or not all(is_number(f) for f in row):
        return False
    first: float = to_float([row[0]])[0]
    return first > 1e15  # nanoseconds since the epoch


def read_sensorlogger(table: Table) -> RawSeries:
    """Sensor Logger ``Accelerometer.csv`` or ``TotalAcceleration.csv``.

    Columns ``time,seconds_elapsed,z,y,x``.

    ``time`` is UTC epoch in nanoseconds; the axis order is z, y, x. Whether
    gravity is included is not in the file (only its name tells), so it is
    decided from the data by the caller.
    """
    time_ns, xyz = _sensorlogger_columns(table)
    start = _first_finite(time_ns)
    return RawSeries(
        t=time_ns - start,
        acc=xyz,
        includes_gravity=None,
        columns=("time", "x", "y", "z"),
        time_unit="ns",
        zero_rows_invalid=True,
        metadata={"header": "present" if table.header is not None else "absent"},
    )


def with_sensorlogger_gyro(raw: RawSeries, acc_table: Table, gyro_table: Table) -> RawSeries:
    """``raw`` (read from ``acc_table``) with Sensor Logger's ``Gyroscope.csv`` beside it.

    The gyroscope has its own stamps (the same ns epoch), so it is resampled
    onto the accelerometer's by linear interpolation, holding its first and
    last values where it starts late or stops early (at most
    :data:`MAX_GYRO_HOLD_S` at either end; beyond, it is left out and the
    metadata says why).
    """
    t_acc_ns, _ = _sensorlogger_columns(acc_table)
    t_gyro_ns, rate = _sensorlogger_columns(gyro_table, fmt="Sensor Logger gyroscope")
    origin = _first_finite(t_acc_ns)
    t_acc, t_gyro = (t_acc_ns - origin) * 1e-9, (t_gyro_ns - origin) * 1e-9
    ok = np.isfinite(t_gyro) & np.all(np.isfinite(rate), axis=1)
    t_gyro, rate = t_gyro[ok], rate[ok]
    span = t_acc[np.isfinite(t_acc)]
    if t_gyro.size < 2 or span.size == 0:
        return _without_gyro(raw, "Gyroscope.csv holds fewer than two samples")
    held = max(t_gyro.min() - span.min(), span.max() - t_gyro.max(), 0.0)
    if held > MAX_GYRO_HOLD_S:
        return _without_gyro(raw, f"Gyroscope.csv misses {held:.3g} s at an end of the recording")
    order = np.argsort(t_gyro, kind="stable")
    return replace(
        raw,
        gyro=resample_hold(t_gyro[order], rate[order], t_acc),
        gyro_unit="rad/s",
        columns=(*raw.columns, "gyro x", "gyro y", "gyro z"),
        metadata={**raw.metadata, "gyroscope": "Gyroscope.csv, resampled"},
    )


def _without_gyro(raw: RawSeries, why: str) -> RawSeries:
    return replace(raw, metadata={**raw.metadata, "gyroscope": f"not used: {why}"})


def _sensorlogger_columns(
    table: Table, fmt: str = "Sensor Logger"
) -> tuple[np.ndarray, np.ndarray]:
    """``time`` [ns epoch] and the x, y, z columns of a Sensor Logger table (stored z, y, x)."""
    if table.header is not None and not is_sensorlogger(table):
        raise _not_this_format(table, fmt)
    if table.header is None and table.n_columns < 5:
        raise RecordingError(f"the file is not a {fmt} export: it needs five columns")
    t, xyz, _ = _series(table, 0, [4, 3, 2], None)
    return t, xyz


def _first_finite(values: np.ndarray) -> float:
    finite = values[np.isfinite(values)]
    return float(finite[0]) if finite.size else 0.0


def resample_hold(t_from: np.ndarray, values: np.ndarray, t_to: np.ndarray) -> np.ndarray:
    """``values`` (rows at increasing ``t_from``) linearly interpolated at ``t_to``, edges held."""
    return np.column_stack([np.interp(t_to, t_from, values[:, k]) for k in range(values.shape[1])])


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
    they update less than half as often as the g-force columns. Its gyroscope
    (``wx,wy,wz``, rad/s; any name of :mod:`engine.formats.units`) is read where present.
    """
    header = _require_header(table, "Physics Toolbox")
    time = _find(header, r"time")
    gforce = _find_all(header, r"gf{axis}")
    lin = _find_all(header, r"a{axis}")
    have_g = time is not None and gforce is not None
    have_lin = time is not None and lin is not None
    if linear is None:
        # spelled out (have_lin, then gforce as have_g given a time) so that mypy narrows lin
        linear = (
            time is not None
            and lin is not None
            and (gforce is None or _updates(table, lin) >= 0.5 * _updates(table, gforce))
        )
    if linear and not have_lin:
        raise _not_this_format(table, "Physics Toolbox linear-acceleration")
    if not linear and not have_g:
        raise _not_this_format(table, "Physics Toolbox g-force")
    axes = lin if linear else gforce
    assert time is not None and axes is not None  # have_lin or have_g held above
    gyro, gyro_unit = _gyroscope(header)
    return RawSeries(
        t=_physicstoolbox_time(table, time),
        acc=_columns(table, axes),
        includes_gravity=not linear,
        columns=_names(table, [time, *axes, *(gyro or [])]),
        acc_units=("m/s^2",) if linear else ("g",),
        gyro=None if gyro is None else _columns(table, gyro),
        gyro_unit=gyro_unit,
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
    """SensorLog (iOS): ``accelerometerAcceleration*(G)`` or ``motionUserAcceleration*(G)``.

    The gyroscope is ``gyroRotation*(rad/s)`` (raw) or ``motionRotationRate*(rad/s)``.
    """
    header = _require_header(table, "SensorLog")
    raw = _find_all(header, r"accelerometeracceleration{axis}\(g\)")
    user = _find_all(header, r"motionuseracceleration{axis}\(g\)")
    if raw is not None:
        axes, gravity = raw, True
        time = _find(header, r"accelerometertimestamp_sincereboot\(s\)")
    elif user is not None:
        axes, gravity = user, False
        time = _find(header, r"motiontimestamp_sincereboot\(s\)")
    else:
        raise _not_this_format(table, "SensorLog")
    gyro = _find_all(header, r"gyrorotation{axis}\(rad/s\)") or _find_all(
        header, r"motionrotationrate{axis}\(rad/s\)"
    )
    if time is not None:
        t, acc, rate = _series(table, time, axes, gyro)
    else:
        time = _find(header, r"loggingtime\(txt\)")
        if time is None:
            raise RecordingError("the SensorLog file has no timestamp column: enable it in the app")
        t = parse_datetimes(table.column_strings(time))
        acc, rate = _columns(table, axes), None if gyro is None else _columns(table, gyro)
    return RawSeries(
        t=t,
        acc=acc,
        includes_gravity=gravity,
        columns=_names(table, [time, *axes, *(gyro or [])]),
        acc_units=("g",),
        gyro=rate,
    )


# --- generic ---------------------------------------------------------------------------

#: Names of columns that are not an acceleration, however numeric (other sensors, counters).
_NOT_ACCELERATION = re.compile(
    r"(?:^|[\s_\-(])(abs|total|magnitude|norm|grav|mag|orient|quat|roll|pitch|yaw|lat|lon|alt"
    r"|speed|pressure|light|prox|temp|heading|bearing|time|elapsed|second|stamp|date|index"
    r"|sample|count|id|logging)|\|a\|"
)


def read_generic(table: Table, *, units: str | None = None) -> RawSeries:
    """A time column, one or three acceleration columns and, optionally, three gyroscope ones.

    Column names are read with :func:`engine.formats.units.read_column_name`:
    the time column is the one named ``t``/``time``/``timestamp`` (unit from
    its name, seconds otherwise), or the first column; the acceleration
    columns are those named ``ax``/``acc_x``/``accX``/``accel_x``... (else the
    other numeric columns, in file order), with their unit from their names
    or ``units``; gyroscope columns (``gx``/``gyro_x``/``gyroX``...) are rad/s
    unless their names say deg/s, and never taken for acceleration.
    """
    n = table.n_columns
    if n < 2:
        raise RecordingError("the file needs a time column and at least one acceleration column")
    header = table.header or tuple(f"column {i + 1}" for i in range(n))
    names = [
        read_column_name(h) if table.header is not None else ColumnName(None, None, None)
        for h in header
    ]
    time = next((i for i, c in enumerate(names) if c.quantity == "time"), 0)
    gyro, gyro_unit = _gyroscope(header) if table.header is not None else (None, None)
    acc = _named_axes(names, "acceleration") or _unnamed_axes(table, header, names, time)
    if not acc:
        raise RecordingError("the file has no acceleration column with numbers in it")
    if len(acc) not in (1, 3):
        acc = acc[:1]
    stated = tuple(unit for i in acc if (unit := names[i].unit))
    time_values, acc_values, rate = _series(table, time, acc, gyro)
    time_unit: str | None
    if np.isfinite(time_values).sum() < 0.5 * len(time_values):
        t, time_unit = parse_datetimes(table.column_strings(time)), "s"
    else:
        t, time_unit = time_values, names[time].unit
    return RawSeries(
        t=t,
        acc=acc_values,
        includes_gravity=None,
        columns=_names(table, [time, *acc, *(gyro or [])]),
        time_unit=time_unit,
        acc_units=(units,) if units is not None else stated,
        gyro=rate,
        gyro_unit=gyro_unit,
    )


def _named_axes(names: list[ColumnName], quantity: str) -> list[int]:
    """The x, y, z columns of ``quantity`` (first of each), or those named if not all three."""
    found: dict[str, int] = {}
    for i, name in enumerate(names):
        if name.quantity == quantity and name.axis not in found:
            found[name.axis or ""] = i
    if all(axis in found for axis in "xyz"):
        return [found[axis] for axis in "xyz"]
    return sorted(found.values())


def _unnamed_axes(
    table: Table, header: tuple[str, ...], names: list[ColumnName], time: int
) -> list[int]:
    """Columns that no name ties to a quantity, hold numbers, and are no other sensor's."""
    rest = [i for i, c in enumerate(names) if i != time and c.quantity is None]
    rest = [
        i for i in rest if table.header is None or not _NOT_ACCELERATION.search(_norm(header[i]))
    ]
    rest = [i for i in rest if np.isfinite(table.numeric(i)).any()]
    return rest[:3] if len(rest) >= 3 else rest[:1]


def _gyroscope(header: tuple[str, ...]) -> tuple[list[int] | None, str | None]:
    """The x, y, z angular-rate columns and their unit (None: rad/s); None unless all three."""
    names = [read_column_name(h) for h in header]
    axes = _named_axes(names, "angular rate")
    if len(axes) != 3:
        return None, None
    return axes, next((names[i].unit for i in axes if names[i].unit), None)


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
