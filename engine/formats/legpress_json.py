"""legpress's own recording format: the browser's ``devicemotion`` events, kept verbatim.

A recording made in the app's browser page is a JSON document (UTF-8), version 1::

    {
      "format": "legpress-recording",
      "version": 1,
      "client_id": "3f0c1e1a-...",          # made by the phone: the upload's idempotency key
      "user_agent": "Mozilla/5.0 ...",       # navigator.userAgent
      "started_at": "2026-12-18T02:58:00.000Z",   # new Date().toISOString() at Start
      "source": "devicemotion",
      "columns": ["time_stamp_ms", "interval_ms",
                  "aig_x", "aig_y", "aig_z", "acc_x", "acc_y", "acc_z",
                  "rot_alpha", "rot_beta", "rot_gamma"],
      "samples": [[1234.5, 16, 0.01, -0.02, 9.79, 0.0, 0.0, -0.01, 0.1, -0.2, 0.0], ...]
    }

One row of ``samples`` per event, its values in the order of ``columns`` (the reader finds
them by name, so a later version may add columns), ``null`` where the browser gave none:

- ``time_stamp_ms``: the event's ``timeStamp`` [ms] (a ``DOMHighResTimeStamp`` from the
  page's time origin), as the browser gave it;
- ``interval_ms``: the event's ``interval`` [ms], the sensor's reported interval, which the
  specification requires to be constant;
- ``aig_*``: ``accelerationIncludingGravity`` x, y, z [m/s²];
- ``acc_*``: ``acceleration`` x, y, z [m/s²], gravity removed (needs a gyroscope);
- ``rot_*``: ``rotationRate`` alpha, beta, gamma [deg/s], about the z, x and y axes.

Conventions, from the W3C *Device Orientation and Motion* specification
(https://www.w3.org/TR/orientation-event/, ``DeviceMotionEvent``): the axes are the
device's (x to the right of the screen, y to its top, z out of the screen);
``accelerationIncludingGravity`` is the specific force, so a phone lying still with the
screen up reads z = +9.8 m/s² (iOS Safari has been seen to report the opposite sign of
all three axes; the analysis finds the vertical from the data, so a sign common to the
three axes changes nothing); ``rotationRate`` is in deg/s, alpha about z, beta about x,
gamma about y, right-handed.

The engine reads the specific force from ``accelerationIncludingGravity`` where the
recording holds it, else the gravity-free ``acceleration``; the gyroscope from
``rotationRate``, turned to x, y, z order.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from engine.errors import RecordingError
from engine.formats.readers import RawSeries
from engine.formats.table import MAX_SAMPLES, too_many_samples

__all__ = ["COLUMNS", "FORMAT_NAME", "VERSION", "read_legpress"]

#: The ``format`` key's value (and the registry's name of the format).
FORMAT_NAME = "legpress-recording"
#: The version this reader reads.
VERSION = 1
#: Version 1's columns, in the order the page writes them.
COLUMNS = (
    "time_stamp_ms",
    "interval_ms",
    "aig_x",
    "aig_y",
    "aig_z",
    "acc_x",
    "acc_y",
    "acc_z",
    "rot_alpha",
    "rot_beta",
    "rot_gamma",
)
_WITH_GRAVITY = ("aig_x", "aig_y", "aig_z")
_WITHOUT_GRAVITY = ("acc_x", "acc_y", "acc_z")
#: rotationRate's alpha, beta, gamma are about z, x, y: the x, y, z order is beta, gamma, alpha
_ROTATION_XYZ = ("rot_beta", "rot_gamma", "rot_alpha")
#: The document's keys kept as the recording's metadata.
_METADATA_KEYS = ("client_id", "user_agent", "started_at", "source")


def read_legpress(document: Mapping[str, Any]) -> RawSeries:
    """The series of a legpress recording (the parsed JSON document, see the module).

    Parameters
    ----------
    document : Mapping
        The parsed JSON object.

    Returns
    -------
    RawSeries
        Times [ms], specific force [m/s²] (or gravity-free acceleration, where the
        recording holds no ``accelerationIncludingGravity``) and angular rate [deg/s].

    Raises
    ------
    RecordingError
        Where the document is not a version-1 legpress recording with samples.
    """
    version = document.get("version")
    if version != VERSION:
        raise RecordingError(
            f"this legpress recording is version {version!r}; this app reads version {VERSION}: "
            "update the app, or record again"
        )
    columns, samples = document.get("columns"), document.get("samples")
    if not isinstance(columns, list) or not isinstance(samples, list):
        raise RecordingError(
            "the legpress recording needs a 'columns' list and a 'samples' list: record again"
        )
    if len(samples) > MAX_SAMPLES:
        raise too_many_samples(f"the recording has {len(samples):,} samples")
    values = _matrix(samples, len(columns))
    index = {name: i for i, name in enumerate(columns)}
    if "time_stamp_ms" not in index:
        raise RecordingError("the legpress recording has no 'time_stamp_ms' column: record again")
    acc, gravity = _acceleration(values, index)
    gyro = _columns(values, index, _ROTATION_XYZ)
    if gyro is not None and not np.isfinite(gyro).any():
        gyro = None  # a phone without a gyroscope gives rotationRate null
    interval = _columns(values, index, ("interval_ms",))
    metadata = {key: str(document[key]) for key in _METADATA_KEYS if key in document}
    if interval is not None and np.isfinite(interval).any():
        metadata["interval_ms"] = f"{np.nanmedian(interval):.6g}"
    used = ("time_stamp_ms", *(_WITH_GRAVITY if gravity else _WITHOUT_GRAVITY))
    return RawSeries(
        t=values[:, index["time_stamp_ms"]].copy(),
        acc=acc,
        includes_gravity=gravity,
        columns=used + (_ROTATION_XYZ if gyro is not None else ()),
        time_unit="ms",
        acc_units=("m/s^2",),
        gyro=gyro,
        gyro_unit="deg/s",
        metadata=metadata,
    )


def _matrix(samples: list[Any], n_columns: int) -> np.ndarray:
    """The samples as an (N, n_columns) float array, ``null`` as NaN."""
    try:
        values = np.array(samples, dtype=float)
    except (TypeError, ValueError):  # nulls (or rows of other lengths, refused below)
        try:
            cells = np.array(samples, dtype=object)
            values = np.where(cells == None, np.nan, cells).astype(float)  # noqa: E711
        except (TypeError, ValueError):
            raise RecordingError(
                "the legpress recording's samples are not rows of numbers: record again"
            ) from None
    if values.ndim != 2 or values.shape[1] != n_columns:
        raise RecordingError(
            f"each sample of the legpress recording must hold its {n_columns} columns' "
            "values: record again"
        )
    return values


def _columns(
    values: np.ndarray, index: Mapping[str, int], names: tuple[str, ...]
) -> np.ndarray | None:
    """The named columns as an (N, len(names)) array, or None where one is missing."""
    if not all(name in index for name in names):
        return None
    return np.take(values, [index[name] for name in names], axis=1)


def _acceleration(values: np.ndarray, index: Mapping[str, int]) -> tuple[np.ndarray, bool]:
    """The specific force where the recording holds it, else the gravity-free acceleration."""
    for names, gravity in ((_WITH_GRAVITY, True), (_WITHOUT_GRAVITY, False)):
        acc = _columns(values, index, names)
        if acc is not None and np.isfinite(acc).any():
            return acc, gravity
    raise RecordingError(
        "the legpress recording holds no acceleration (the browser gave no motion data): "
        "allow motion access and record again"
    )
