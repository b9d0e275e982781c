"""The grammar of column names: what a column measures, on which axis, in which unit.

A header names a column as ``<quantity><axis>`` followed, optionally, by a unit:

=============== ============================================================ ====================
part            written as                                                   examples
=============== ============================================================ ====================
quantity        acceleration: ``a``, ``acc``, ``accel``, ``acceleration``,   ``ax``, ``accX``,
                ``accelerometer`` (``linear``/``user`` may precede);         ``acc_x``, ``accel_x``
                angular rate: ``g``, ``gyr``, ``gyro``, ``gyroscope``,       ``gx``, ``gyroX``,
                ``w``, ``omega``, ``rot``, ``rotationrate``;                 ``gyro_x``
                time: ``t``, ``time``, ``timestamp``, ``seconds``,           ``time``, ``t``
                ``elapsed``
axis            ``x``, ``y`` or ``z``, after the quantity with or without a  ``acc_x``, ``accX``
                separator (``_``, ``-``, ``.``, space)
unit, bracketed ``(...)`` or ``[...]`` at the end                            ``ax (m/s²)``,
                                                                             ``ax [m/s^2]``,
                                                                             ``gx (deg/s)``
unit, suffixed  ``_``, ``-`` or space, then a unit spelled without ``/``     ``ax_m_s2``,
                (``m_s2``, ``mps2``, ``g``, ``rad_s``, ``deg_s``, ``s``,     ``ax_g``, ``gx_rad_s``,
                ``ms``, ``us``, ``ns``)                                      ``time_s``, ``t_ms``
=============== ============================================================ ====================

Unit spellings are compared after :func:`canonical_unit` (lower case, no
spaces, ``²`` as ``2``, no ``^``/``*``/``·``, ``_`` as ``/``), against the
tables :data:`ACCELERATION_UNITS`, :data:`ANGULAR_RATE_UNITS` and
:data:`TIME_UNITS`, which give the factor to SI.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from engine import domain
from engine.errors import RecordingError

#: Standard gravity [m/s²], the factor of exports in units of g (engine.domain).
STANDARD_GRAVITY = domain.STANDARD_GRAVITY_M_S2

#: Factor to m/s² of each canonical acceleration unit.
ACCELERATION_UNITS: dict[str, float] = {
    **dict.fromkeys(("m/s2", "m/s/2", "m/s/s", "ms-2", "m/s-2", "mps2", "mpss", "ms2"), 1.0),
    **dict.fromkeys(("g", "gs", "g-force", "gforce", "gn"), STANDARD_GRAVITY),
}
#: Factor to rad/s of each canonical angular-rate unit.
ANGULAR_RATE_UNITS: dict[str, float] = {
    **dict.fromkeys(("rad/s", "rads-1", "rad/sec", "rads", "radps"), 1.0),
    **dict.fromkeys(("deg/s", "°/s", "degs-1", "deg/sec", "dps", "degps"), math.pi / 180),
}
#: Factor to s of each canonical time unit.
TIME_UNITS: dict[str, float] = {
    **dict.fromkeys(("s", "sec", "secs", "seconds"), 1.0),
    **dict.fromkeys(("ms", "msec", "millis", "milliseconds"), 1e-3),
    **dict.fromkeys(("us", "µs", "μs", "usec", "micros", "microseconds"), 1e-6),
    **dict.fromkeys(("ns", "nsec", "nanos", "nanoseconds"), 1e-9),
}

#: Units written after an underscore, where ``/`` cannot stand (``ax_m_s2``, ``gx_rad_s``).
_SUFFIX_UNITS = (
    "m_s_2",
    "m_s2",
    "m_s\\^2",
    "m_s²",
    "mps2",
    "mpss",
    "ms2",
    "g",
    "rad_s",
    "deg_s",
    "dps",
    "s",
    "sec",
    "ms",
    "us",
    "µs",
    "ns",
)
_BRACKETED = re.compile(r"^(?P<base>.*?)\s*[\(\[](?P<unit>[^\)\]]*)[\)\]]\s*$")
_SUFFIXED = re.compile(rf"^(?P<base>.+?)[_\- ]+(?P<unit>{'|'.join(_SUFFIX_UNITS)})$")

_ACCELERATION = re.compile(
    r"(linear|user)?(a|acc|accel|acceleration|accelerometer|accelerometeracceleration)"
    r"(?P<axis>[xyz])"
)
_ANGULAR_RATE = re.compile(
    r"(g|gyr|gyro|gyroscope|w|omega|rot|rotation|rotationrate|angularvelocity)(?P<axis>[xyz])"
)
_TIME = re.compile(r"t|time|timestamp|timestamps|seconds|elapsed|elapsedtime|timeelapsed")


@dataclass(frozen=True)
class ColumnName:
    """A column name read with the grammar above.

    Attributes
    ----------
    quantity : str or None
        ``"acceleration"``, ``"angular rate"``, ``"time"``, or None when the
        name is none of them.
    axis : str or None
        ``"x"``, ``"y"`` or ``"z"`` for an acceleration or angular rate.
    unit : str or None
        The unit as written (without brackets), or None when none is stated.
    """

    quantity: str | None
    axis: str | None
    unit: str | None


def canonical_unit(unit: str) -> str:
    """The spelling of ``unit`` that the unit tables are keyed by."""
    text = unit.strip().lower().replace("²", "2")
    for char in " ^*·":
        text = text.replace(char, "")
    return text.replace("_", "/")


def split_unit(name: str) -> tuple[str, str | None]:
    """Split a column name into its base and the unit it states (None when it states none)."""
    text = " ".join(name.strip().strip('"').split())
    match = _BRACKETED.match(text)
    if match:
        return match["base"], match["unit"].strip() or None
    match = _SUFFIXED.match(text.lower())
    if match:
        return text[: len(match["base"])], match["unit"]
    return text, None


def read_column_name(name: str) -> ColumnName:
    """Read what a column measures, on which axis, and in which unit."""
    base, unit = split_unit(name)
    key = re.sub(r"[\s_\-.]", "", base.lower())
    for quantity, pattern in (("acceleration", _ACCELERATION), ("angular rate", _ANGULAR_RATE)):
        match = pattern.fullmatch(key)
        if match:
            return ColumnName(quantity, match["axis"], unit)
    if _TIME.fullmatch(key):
        return ColumnName("time", None, unit)
    return ColumnName(None, None, unit)


def _factor(table: dict[str, float], unit: str, refusal: str) -> float:
    factor = table.get(canonical_unit(unit))
    if factor is None:
        raise RecordingError(refusal)
    return factor


def acceleration_factor(unit: str) -> float:
    """Factor [m/s² per unit] from an acceleration unit; RecordingError for an unknown one."""
    return _factor(
        ACCELERATION_UNITS,
        unit,
        f"unknown acceleration unit '{unit}': write the columns in m/s^2 or g "
        "(e.g. 'ax_m_s2' or 'ax (g)')",
    )


def angular_rate_factor(unit: str | None) -> float:
    """Factor [rad/s per unit] from a gyroscope unit (rad/s when none is stated)."""
    if unit is None:
        return 1.0
    return _factor(
        ANGULAR_RATE_UNITS,
        unit,
        f"unknown gyroscope unit '{unit}': write the gyroscope columns in rad/s or deg/s "
        "(e.g. 'gx_rad_s' or 'gx (deg/s)')",
    )


def time_factor(unit: str | None) -> float:
    """Factor [s per unit] from a time unit (seconds when none is stated)."""
    if unit is None:
        return 1.0
    return _factor(
        TIME_UNITS,
        unit,
        f"unknown time unit '{unit}': write the time in s, ms, us or ns (e.g. 'time_s')",
    )
