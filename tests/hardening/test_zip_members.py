"""Issue 14 item 2: a zip whose directory understates a member's size is inflated as a stream
with a hard cap on the bytes actually produced; the declared sizes are never trusted.

Before the fix ``zipfile.read()`` inflated the whole member in one call (up to 2 GiB) before
the CRC check failed: the test's 120 MB member claimed 1,000 bytes and cost 120 MB.
"""

from __future__ import annotations

import io
import struct
import tracemalloc
import zipfile

import pytest

from engine import recordings
from engine.errors import RecordingError
from engine.recordings import read_recording

CLAIMED = 1000


def _lying_zip(member: str, real_bytes: int, claimed: int = CLAIMED) -> bytes:
    """A deflated zip of ``real_bytes`` of CSV-ish text whose headers claim ``claimed`` bytes."""
    buffer = io.BytesIO()
    row = b"0,1\n"
    block = row * (1 << 18)
    with (
        zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive,
        archive.open(member, "w") as out,
    ):
        out.write(b"Time (s),Acceleration (m/s^2)\n")
        for _ in range(real_bytes // len(block)):
            out.write(block)
    data = bytearray(buffer.getvalue())
    local = data.find(b"PK\x03\x04")
    central = data.find(b"PK\x01\x02")
    assert local == 0 and central > 0
    # the uncompressed size in the local header (offset 22) and the directory (offset 24)
    struct.pack_into("<I", data, local + 22, claimed)
    struct.pack_into("<I", data, central + 24, claimed)
    return bytes(data)


def _peak_bytes(function) -> tuple[int, BaseException | None]:
    tracemalloc.start()
    error = None
    try:
        function()
    except BaseException as exc:
        error = exc
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak, error


def test_understated_member_is_not_inflated_past_what_it_claims():
    data = _lying_zip("Raw Data.csv", real_bytes=120_000_000)
    assert len(data) < 2_000_000
    peak, error = _peak_bytes(lambda: read_recording(data, filename="set.zip"))
    assert isinstance(error, RecordingError), error
    assert "could not unpack 'Raw Data.csv' from the zip" in str(error)
    assert peak < 20_000_000, f"reading a zip that claims 1 kB allocated {peak / 1e6:.0f} MB"


def test_member_past_the_cap_is_refused_from_the_bytes_produced(monkeypatch):
    # A member that claims exactly the cap but inflates further: cut off past the cap, with
    # the message of a member declared too large.
    cap = 3_000_000
    monkeypatch.setattr(recordings, "MAX_MEMBER_BYTES", cap)
    data = _lying_zip("Raw Data.csv", real_bytes=60_000_000, claimed=cap)
    peak, error = _peak_bytes(lambda: read_recording(data, filename="set.zip"))
    assert isinstance(error, RecordingError), error
    assert "could not unpack 'Raw Data.csv'" in str(error) or "too large" in str(error)
    assert peak < 20_000_000, f"allocated {peak / 1e6:.0f} MB for a {cap / 1e6:.0f} MB cap"


def test_honest_member_still_reads(recordings_):
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("Raw Data.csv", recordings_)
    recording = read_recording(buffer.getvalue(), filename="set.zip")
    assert recording.format == "phyphox-zip"


@pytest.fixture
def recordings_(recordings) -> bytes:
    return next(iter(recordings.values()))
