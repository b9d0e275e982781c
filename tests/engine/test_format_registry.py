"""The format registry: each phone format is one entry, and a new one needs nothing else.

A throw-away format ("Blip", a made-up app writing a marker column, milliseconds and
milli-g) is registered here only; detection, forced reading, the checks and the analysis
then take it like any built-in format, without a line of engine code naming it.
"""

from __future__ import annotations

import contextlib
import io
import zipfile

import numpy as np
import pytest

from engine.errors import RecordingError
from engine.formats import registry
from engine.formats.readers import RawSeries
from engine.formats.table import Table
from engine.recordings import FORMATS, read_recording
from engine.signal import analyze_bytes

G0 = 9.80665
RATE_HZ = 200.0


def _blip_file(seconds: float = 12.0) -> bytes:
    """A Blip export: ``BLIP,t_ms,x_mg,y_mg,z_mg``, a phone lying still (1 g on z) with two
    pushes of the stack."""
    t = np.arange(round(seconds * RATE_HZ)) / RATE_HZ
    z = 1000.0 + 200.0 * np.sin(2 * np.pi * (t - 3.0) / 1.5) * ((t > 3.0) & (t < 6.0))
    rows = [f"1,{1000 * ti:.3f},{2.0:.1f},{-3.0:.1f},{zi:.2f}" for ti, zi in zip(t, z, strict=True)]
    return ("BLIP,t_ms,x_mg,y_mg,z_mg\n" + "\n".join(rows) + "\n").encode()


def _read_blip(table: Table, units: str | None) -> RawSeries:
    t, acc = table.numeric_groups([1], [2, 3, 4])
    return RawSeries(
        t=t[:, 0],
        acc=acc / 1000.0,  # milli-g to g
        includes_gravity=True,
        columns=("t_ms", "x_mg", "y_mg", "z_mg"),
        time_unit="ms",
        acc_units=("g",),
    )


BLIP = registry.Format(
    name="blip-csv",
    label="Blip CSV (t_ms, x_mg, y_mg, z_mg)",
    read=_read_blip,
    includes_gravity=True,
    detect=lambda table: "blip-csv" if (table.header or ("",))[0] == "BLIP" else None,
)


@pytest.fixture
def blip():
    registry.register(BLIP)
    try:
        yield BLIP
    finally:
        registry.unregister(BLIP.name)


def test_a_registered_format_is_detected_and_read(blip) -> None:
    recording = read_recording(_blip_file())
    assert recording.format == "blip-csv"
    assert recording.includes_gravity
    assert recording.sample_rate_hz == pytest.approx(RATE_HZ)
    assert recording.t_s[-1] == pytest.approx((recording.n_samples - 1) / RATE_HZ)  # ms to s
    np.testing.assert_allclose(recording.acc_m_s2[0], [0.002 * G0, -0.003 * G0, G0])


def test_a_registered_format_is_forced_and_analysed(blip) -> None:
    assert read_recording(_blip_file(), format="blip-csv").format == "blip-csv"
    result = analyze_bytes(_blip_file())
    assert result.format == "blip-csv"
    assert result.sample_rate_hz == pytest.approx(RATE_HZ)


def test_without_its_entry_the_format_is_unknown() -> None:
    assert registry.get("blip-csv") is None
    with pytest.raises(RecordingError, match="unknown format 'blip-csv'"):
        read_recording(_blip_file(), format="blip-csv")
    # the fallback reads it, or refuses it: either way it is not a Blip file
    with contextlib.suppress(RecordingError):
        assert read_recording(_blip_file(), units="g").format == "generic-csv"


def test_a_registered_zip_export_reads_its_member(blip) -> None:
    blip_zip = registry.Format(
        name="blip-zip",
        label="Blip zip export (blip.csv and notes.txt)",
        read=_read_blip,
        includes_gravity=True,
        archive=True,
        members=(("blip.csv", "blip-csv"),),
        companion=lambda raw, table, archive, member: (raw, {"member": archive.base[member]}),
    )
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as archive:
        archive.writestr("export/Blip.csv", _blip_file())
        archive.writestr("export/notes.txt", "a set of two pushes")
    registry.register(blip_zip)
    try:
        recording = read_recording(out.getvalue())
    finally:
        registry.unregister(blip_zip.name)
    assert recording.format == "blip-zip"
    assert recording.metadata["member"] == "export/Blip.csv"
    np.testing.assert_allclose(recording.acc_m_s2[0], [0.002 * G0, -0.003 * G0, G0])


def test_a_name_is_registered_once(blip) -> None:
    with pytest.raises(ValueError, match="registered already"):
        registry.register(BLIP)


def test_every_format_is_one_entry() -> None:
    assert registry.names() == FORMATS
    for name in FORMATS:
        fmt = registry.get(name)
        assert fmt is not None and fmt.name == name and fmt.label
        assert fmt.includes_gravity in (True, False, None)
    assert registry.fallback().name == "generic-csv"
    assert {name for name in FORMATS if registry.get(name).archive} == {
        "phyphox-zip",
        "sensorlogger-zip",
    }
