"""The upload page: several files at once, loads in kg or lb, errors next to the file."""

from __future__ import annotations

import re

import pytest
from fastapi.testclient import TestClient

from app.core.config import Settings
from app.models import Recording, TestSession
from tests.app.web_fixtures import login, make_app, seed, signed_in


@pytest.fixture(scope="module")
def recordings():
    from engine.params import Athlete, Lift, Machine
    from engine.synthetic import synthesize_set
    from engine.synthetic_writers import write_recording

    athlete = Athlete(body_mass_kg=75.0, one_rm_kg=200.0, fast_fraction=0.5)
    return {
        load: write_recording(synthesize_set(athlete, Machine(), Lift(load), n_reps=2), fmt)
        for load, fmt in ((90.0, "phyphox-csv"), (130.0, "sensorlogger-total"))
    }


@pytest.fixture()
def world(tmp_path):
    with signed_in(tmp_path) as world:
        yield world


def _form(ours, csrf, **extra):
    return {
        "csrf_token": csrf,
        "athlete_id": str(ours["athlete"]),
        "machine_id": str(ours["machine"]),
        "test_date": "2026-03-30",
        "knee_angle_deg": "70",
        "unit": "kg",
    } | extra


def test_two_files_make_one_session_with_each_load_and_reps(world, recordings):
    application, client, ours = world
    files = [
        ("file", ("set-90.csv", recordings[90.0], "text/csv")),
        ("file", ("TotalAcceleration.csv", recordings[130.0], "text/csv")),
    ]
    data = _form(ours, client.csrf, load=["90", "130"])
    r = client.post("/upload", data=data, files=files, follow_redirects=False)
    assert r.status_code == 303, r.text
    session_id = int(re.search(r"/sessions/(\d+)", r.headers["location"]).group(1))
    with application.state.db.read() as db:
        s = db.get(TestSession, session_id)
        recs = sorted(s.recordings, key=lambda rec: rec.load_kg)
        assert [rec.load_kg for rec in recs] == [90.0, 130.0]
        assert [rec.format for rec in recs] == ["phyphox-csv", "sensorlogger-total"]
        assert all(len(rec.reps) >= 2 for rec in recs)
        assert s.fit_status == "queued"
    page = client.get(r.headers["location"]).text
    assert "phyphox-csv" in page and "sensorlogger-total" in page
    assert 'data-status="queued"' in page and "/static/js/session.js" in page


def test_pounds_are_stored_as_kilograms(world, recordings):
    application, client, ours = world
    files = [("file", ("set.csv", recordings[90.0], "text/csv"))]
    data = _form(ours, client.csrf, unit="lb", load=["200"])
    r = client.post("/upload", data=data, files=files, follow_redirects=False)
    assert r.status_code == 303
    with application.state.db.read() as db:
        loads = [rec.load_kg for rec in db.query(Recording).all()]
    assert any(abs(load - 90.718474) < 1e-6 for load in loads)


def test_a_bad_file_is_named_beside_it_the_good_one_is_kept_and_the_form_too(world, recordings):
    application, client, ours = world
    files = [
        ("file", ("good.csv", recordings[90.0], "text/csv")),
        ("file", ("notes.csv", b"these are my notes, not numbers\n", "text/csv")),
    ]
    data = _form(ours, client.csrf, knee_angle_deg="75", load=["90", "110"])
    r = client.post("/upload", data=data, files=files)
    assert r.status_code == 422
    html = r.text
    error = re.search(r'id="file-error-1" role="alert">([^<]+)<', html)
    assert error and len(error.group(1)) > 20
    assert "file-error-0" not in html and "saved:" in html
    assert 'value="75"' in html and 'value="110"' in html  # what was typed is kept
    session_id = re.search(r'name="session_id" value="(\d+)"', html).group(1)
    # sending the corrected file adds it to the same test session
    retry = {
        "csrf_token": client.csrf,
        "session_id": session_id,
        "unit": "kg",
        "load": ["130"],
    }
    files = [("file", ("fixed.csv", recordings[130.0], "text/csv"))]
    r = client.post("/upload", data=retry, files=files, follow_redirects=False)
    assert r.headers["location"] == f"/sessions/{session_id}"
    with application.state.db.read() as db:
        assert len(db.get(TestSession, int(session_id)).recordings) == 2


def test_nothing_is_left_behind_when_no_file_can_be_read(world):
    application, client, ours = world
    files = [("file", ("x.csv", b"\x00\x01garbage", "text/csv"))]
    r = client.post("/upload", data=_form(ours, client.csrf, load=["90"]), files=files)
    assert r.status_code == 422 and 'id="file-error-0"' in r.text
    assert 'name="session_id" value=""' in r.text
    with application.state.db.read() as db:
        assert db.query(TestSession).filter(TestSession.test_date == "2026-03-30").count() == 0


def test_missing_choices_are_named(world, recordings):
    _, client, ours = world
    files = [("file", ("good.csv", recordings[90.0], "text/csv"))]
    data = _form(ours, client.csrf, athlete_id="", load=["90"])
    r = client.post("/upload", data=data, files=files)
    assert r.status_code == 422 and "choose the athlete" in r.text
    r = client.post("/upload", data=_form(ours, client.csrf, load=[""]))
    assert r.status_code == 422 and "choose at least one recording" in r.text


def _submit(client, url: str, **fields: str) -> None:
    """Post a session page's form (with the CSRF token); it answers with a redirect."""
    r = client.post(url, data={"csrf_token": client.csrf, **fields}, follow_redirects=False)
    assert r.status_code == 303, r.text


def _exclude(client, session_id: int, rep_id: int) -> None:
    """Exclude a rep through the session page's form."""
    _submit(client, f"/sessions/{session_id}/reps/{rep_id}", excluded="1")


def test_rep_exclusion_marks_the_rep_and_asks_for_a_fit(world):
    _, client, ours = world
    session_id = ours["sessions"][0]
    _exclude(client, session_id, ours["rep"])
    page = client.get(f"/sessions/{session_id}").text
    assert "1 (excluded)" in page and 'data-status="queued"' in page


def test_removing_a_recording_keeps_the_others_and_another_sessions_answer_404(world):
    application, client, ours = world
    first, second = ours["sessions"]
    with application.state.db.read() as db:
        recs = [r.id for r in db.get(TestSession, first).recordings]
    r = client.post(
        f"/sessions/{second}/recordings/{recs[0]}/delete", data={"csrf_token": client.csrf}
    )
    assert r.status_code == 404  # a recording of another session is not reachable this way
    _submit(client, f"/sessions/{first}/recordings/{recs[0]}/delete")
    with application.state.db.read() as db:
        assert [rec.id for rec in db.get(TestSession, first).recordings] == recs[1:]
        assert db.get(TestSession, first).fit_status == "queued"


def test_a_page_request_over_the_size_limit_gets_a_page_in_words(tmp_path, recordings):
    settings = Settings(
        env="test",
        data_dir=tmp_path,
        cookie_secure=False,
        login_rate_limit="1000/minute",
        max_upload_bytes=200_000,
    )
    application = make_app(settings)
    with application.state.db.write() as db:
        ours = seed(db, "Falcons", "coach@falcons.test")
    big = b"t,x\n" + b"0,0\n" * 400_000  # 1.6 MB, over the limit with the form around it
    with TestClient(application, base_url="http://127.0.0.1") as client:
        csrf = login(client, ours["coach"])
        files = [("file", ("whole-day.csv", big, "text/csv"))]
        r = client.post("/upload", data=_form(ours, csrf, load="90"), files=files)
        assert r.status_code == 413
        assert r.headers["content-type"].startswith("text/html")
        assert "<h1>Too large</h1>" in r.text and "the limit is 200 kB" in r.text
        assert 'href="/upload"' in r.text and "<script" not in r.text
        # streamed without a Content-Length: counted as it arrives, the same page
        chunks = (big[i : i + 65536] for i in range(0, len(big), 65536))
        streamed = client.post(
            "/upload", content=chunks, headers={"content-type": "multipart/form-data; boundary=x"}
        )
        assert streamed.status_code == 413 and "the limit is 200 kB" in streamed.text
        assert streamed.headers["content-type"].startswith("text/html")
        # the API keeps its JSON error shape
        api = client.post(
            f"/api/v1/sessions/{ours['sessions'][0]}/recordings",
            files={"file": ("whole-day.csv", big, "text/csv")},
            data={"load_kg": "90"},
            headers={"X-CSRF-Token": csrf},
        )
        assert api.status_code == 413
        assert api.json()["error"]["code"] == "payload_too_large"
        assert "200 kB" in api.json()["error"]["message"]
    with application.state.db.read() as db:
        assert db.query(Recording).filter_by(original_filename="whole-day.csv").count() == 0


def test_excluding_every_rep_leaves_the_session_without_an_estimate(world):
    application, client, ours = world
    session_id = ours["sessions"][0]
    assert "Fast-twitch fraction R" in client.get(f"/sessions/{session_id}").text
    with application.state.db.read() as db:
        reps = [rep.id for rec in db.get(TestSession, session_id).recordings for rep in rec.reps]
    for rep_id in reps:
        _exclude(client, session_id, rep_id)
    page = client.get(f"/sessions/{session_id}").text
    assert 'data-status="none"' in page and "No rep left to fit" in page
    assert "Fast-twitch fraction R" not in page  # the old estimate is gone
    assert client.get(f"/sessions/{session_id}/fit.json").json()["status"] == "none"


def test_reading_the_files_again_keeps_exclusions_and_names_an_unreadable_file(world, recordings):
    application, client, ours = world
    data = _form(ours, client.csrf, load=["90"])
    files = [("file", ("set-90.csv", recordings[90.0], "text/csv"))]
    r = client.post("/upload", data=data, files=files, follow_redirects=False)
    session_id = int(re.search(r"/sessions/(\d+)", r.headers["location"]).group(1))
    with application.state.db.read() as db:
        (rec,) = db.get(TestSession, session_id).recordings
        first = rec.reps[0].id
    _exclude(client, session_id, first)
    assert "Read the files again" in client.get(f"/sessions/{session_id}").text

    _submit(client, f"/sessions/{session_id}/reprocess")
    with application.state.db.read() as db:
        (rec,) = db.get(TestSession, session_id).recordings
        assert [rep.excluded for rep in rec.reps][:2] == [True, False]
        assert db.get(TestSession, session_id).fit_status == "queued"

    # The seeded session's stored bytes are no recording: said in words, nothing changed.
    seeded = ours["sessions"][0]
    with application.state.db.read() as db:
        before = [
            (rep.id, rep.excluded)
            for r_ in db.get(TestSession, seeded).recordings
            for rep in r_.reps
        ]
    r = client.post(f"/sessions/{seeded}/reprocess", data={"csrf_token": client.csrf})
    assert r.status_code == 422 and "recording" in r.text
    with application.state.db.read() as db:
        after = [
            (rep.id, rep.excluded)
            for r_ in db.get(TestSession, seeded).recordings
            for rep in r_.reps
        ]
    assert after == before
