"""Upload fuzzing: arbitrary bytes, CSV-like text, zips and mutated real phone exports through
the upload route. Never a 500; always a clear 4xx or a stored recording; nothing half-written.

The CI profile (``CI=true``) runs >= 1,000 examples; a developer's run fewer (see conftest).
Real files are cut to their first kilobytes so each example stays fast.
"""

from __future__ import annotations

import hashlib
import io
import math
import zipfile

import pytest
from hypothesis import given
from hypothesis import settings as hsettings
from hypothesis import strategies as st

from app.models import Recording
from engine.recordings import FORMATS
from tests.hardening.conftest import FIGURES, FUZZ_PROFILE, make_team, table_counts

PREFIX_BYTES = 12_000
CLEAR_4XX = {400, 404, 409, 413, 415, 422}
NASTY_NAMES = [
    "../../etc/passwd",
    "..\\..\\windows\\system32\\x.csv",
    "/abs/path.csv",
    "C:\\Users\\x.csv",
    "a\x00b.csv",
    "\u202ecod.exe",
    "con",
    "",
    "." * 300,
    "%2e%2e%2fpasswd",
]


def _real_bases(real_fixtures, synthetic: bytes) -> list[bytes]:
    bases = [synthetic[:PREFIX_BYTES], synthetic]
    for path in sorted(real_fixtures.iterdir()):
        if path.suffix == ".csv":
            bases.append(path.read_bytes()[:PREFIX_BYTES])
        elif path.suffix == ".zip":
            bases.append(path.read_bytes())
    return bases


@st.composite
def _mutated(draw, bases: list[bytes]) -> bytes:
    data = bytearray(draw(st.sampled_from(bases)))
    for _ in range(draw(st.integers(0, 4))):
        if not data:
            break
        i = draw(st.integers(0, len(data) - 1))
        op = draw(st.sampled_from(["flip", "cut", "insert", "truncate", "repeat", "swap-sep"]))
        if op == "flip":
            data[i] ^= 1 << draw(st.integers(0, 7))
        elif op == "cut":
            del data[i : i + draw(st.integers(1, 200))]
        elif op == "insert":
            data[i:i] = draw(st.binary(min_size=1, max_size=40))
        elif op == "truncate":
            del data[i:]
        elif op == "repeat":
            data[i:i] = data[i : i + draw(st.integers(1, 400))] * draw(st.integers(1, 5))
        else:
            data = bytearray(bytes(data).replace(b",", draw(st.sampled_from([b";", b"\t", b""]))))
    return bytes(data)


_CSV_TEXT = st.text(alphabet='0123456789.,;\t\n\r-+eE "abcxyzNaN', max_size=600).map(str.encode)


@st.composite
def _zipped(draw, inner) -> bytes:
    buffer = io.BytesIO()
    method = draw(st.sampled_from([zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED]))
    with zipfile.ZipFile(buffer, "w", method) as archive:
        names = ["Raw Data.csv", "meta/device.csv", "../x.csv", "a.csv"]
        for name in draw(st.lists(st.sampled_from(names), min_size=1, max_size=3, unique=True)):
            archive.writestr(name, draw(inner))
    data = buffer.getvalue()
    if draw(st.booleans()):  # a damaged archive
        i = draw(st.integers(0, len(data) - 1))
        data = data[:i] + bytes([data[i] ^ 0xFF]) + data[i + 1 :]
    return data


def _payloads(bases: list[bytes]):
    mutated = _mutated(bases)
    return st.one_of(
        st.binary(max_size=2048),
        _CSV_TEXT,
        mutated,
        mutated,
        _zipped(st.one_of(mutated, _CSV_TEXT, st.binary(max_size=512))),
    )


_VALID_LOAD = st.floats(20, 400).map(lambda x: f"{x:.1f}")
_LOADS = st.one_of(
    _VALID_LOAD,
    _VALID_LOAD,
    _VALID_LOAD,
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["100", "0", "-5", "", "abc", "1e400", "nan", "120,5"]),
)
_NAMES = st.one_of(st.sampled_from(NASTY_NAMES), st.text(max_size=80))
_FORMATS = st.one_of(st.none(), st.sampled_from([*FORMATS, "nonsense", ""]))


@pytest.mark.slow
def test_fuzzed_uploads_never_500_and_leave_nothing_half_written(
    app, real_fixtures, recordings, tmp_path
) -> None:
    team = make_team(app, "Fuzz")
    api = team.api
    machine = api.post("/api/v1/machines", json={"name": "Sled"}).json()["id"]
    athlete = api.post(
        "/api/v1/athletes",
        json={"name": "Ann", "anthropometrics": {"measured_on": "2026-01-01", "body_mass_kg": 80}},
    ).json()["id"]
    sid = api.post(
        "/api/v1/sessions",
        json={"athlete_id": athlete, "machine_id": machine, "test_date": "2026-01-12"},
    ).json()["id"]
    enqueued: list[int] = []
    app.state.db.on_fit_jobs = enqueued.extend  # no queue needed here
    files_before = sorted(p.name for p in tmp_path.iterdir())
    bases = _real_bases(real_fixtures, recordings[sorted(recordings)[0]])
    outcomes: dict[int, int] = {}

    @hsettings(hsettings.get_profile(FUZZ_PROFILE))
    @given(data=_payloads(bases), name=_NAMES, load=_LOADS, format=_FORMATS)
    def one_upload(data: bytes, name: str, load: str, format: str | None) -> None:
        before = table_counts(app)
        form = {"load_kg": load} | ({"format": format} if format is not None else {})
        response = api.post(
            f"/api/v1/sessions/{sid}/recordings",
            files={"file": (name, data, "application/octet-stream")},
            data=form,
        )
        outcomes[response.status_code] = outcomes.get(response.status_code, 0) + 1
        after = table_counts(app)
        assert response.status_code < 500, response.text
        if response.status_code == 201:
            body = response.json()["recording"]
            with app.state.db.read() as db:
                stored = db.get(Recording, body["id"])
                assert stored.content == data and stored.sha256 == hashlib.sha256(data).hexdigest()
                assert len(stored.reps) == len(body["reps"])
                if not body["reps"]:  # kept verbatim, but the coach is told why nothing was found
                    assert len(body["message"]) >= 10, body
                assert "/" not in stored.original_filename and "\\" not in stored.original_filename
            assert math.isfinite(float(load)) and body["load_kg"] > 0
            assert after["recordings"] == before["recordings"] + 1
            return
        assert response.status_code in CLEAR_4XX, response.text
        error = response.json()["error"]
        assert error["code"] and len(error["message"]) >= 10, error
        assert after == before, "a refused upload left rows behind"

    one_upload()
    assert sorted(p.name for p in tmp_path.iterdir()) == files_before  # no file from a name
    cases = sum(outcomes.values())
    FIGURES["upload fuzz cases run"] += cases
    print(f"upload fuzz: {cases} cases, answers {dict(sorted(outcomes.items()))}")
    assert outcomes.get(201, 0) > 0, "no fuzzed upload was accepted: the fuzzing is too blind"


PAGE_EXAMPLES = {"hardening-ci": 300, "hardening-dev": 60}


@pytest.mark.slow
def test_fuzzed_page_uploads_never_500_and_keep_only_whole_files(
    app, real_fixtures, recordings
) -> None:
    """The upload page (several files per form, cookie and CSRF): a 303 or a 422 page, never a
    500; every recording it keeps is one of the files sent, byte for byte, with its reps."""
    from sqlalchemy import select

    from app.models import Rep

    team = make_team(app, "PageFuzz")
    api = team.api
    machine = api.post("/api/v1/machines", json={"name": "Sled"}).json()["id"]
    athlete = api.post(
        "/api/v1/athletes",
        json={"name": "Bo", "anthropometrics": {"measured_on": "2026-01-01", "body_mass_kg": 80}},
    ).json()["id"]
    sid = api.post(
        "/api/v1/sessions",
        json={"athlete_id": athlete, "machine_id": machine, "test_date": "2026-01-12"},
    ).json()["id"]
    app.state.db.on_fit_jobs = lambda ids: None
    bases = _real_bases(real_fixtures, recordings[sorted(recordings)[0]])
    outcomes: dict[int, int] = {}
    profile = hsettings.get_profile(FUZZ_PROFILE)

    @hsettings(profile, max_examples=PAGE_EXAMPLES[FUZZ_PROFILE])
    @given(
        files=st.lists(st.tuples(_payloads(bases), _NAMES, _LOADS), min_size=1, max_size=3),
        unit=st.sampled_from(["kg", "lb", "stone", ""]),
    )
    def one_form(files, unit) -> None:
        with app.state.db.read() as db:
            known = set(db.scalars(select(Recording.id)))
        before = table_counts(app)
        response = team.browser.post(
            "/upload",
            data={"csrf_token": team.csrf, "session_id": str(sid), "unit": unit}
            | {"load": [load for _d, _n, load in files]},
            files=[("file", (name or "x.csv", data)) for data, name, _l in files],
            follow_redirects=False,
        )
        outcomes[response.status_code] = outcomes.get(response.status_code, 0) + 1
        assert response.status_code in (303, 409, 413, 422), response.text[:500]
        sent = {data for data, _n, _l in files}
        with app.state.db.read() as db:
            new = [r for r in db.scalars(select(Recording)) if r.id not in known]
            for rec in new:
                assert rec.content in sent and rec.session_id == sid
                n_reps = len(db.scalars(select(Rep).where(Rep.recording_id == rec.id)).all())
                assert n_reps == len(rec.reps)
        if not new:
            assert table_counts(app) == before, "a refused form left rows behind"
        if response.status_code == 303:
            assert new, "the page said saved but kept nothing"

    one_form()
    cases = sum(outcomes.values())
    FIGURES["upload fuzz cases run (upload page)"] += cases
    print(f"page upload fuzz: {cases} forms, answers {dict(sorted(outcomes.items()))}")
