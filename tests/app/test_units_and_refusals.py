"""The acceleration unit of a file that states none, on the page, in the API and on
re-reads; and a file the engine refuses, named in the same one line by the CLI, the page
and the API (issue 11)."""

from __future__ import annotations

import html
import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest

from app.models import Recording
from tests.app.conftest import seed_session, upload
from tests.app.web_fixtures import signed_in

LEGPRESS = pathlib.Path(sys.executable).parent / "legpress"
STANDARD_GRAVITY = 9.80665


@pytest.fixture(scope="module")
def unitless() -> bytes:
    """A 3-rep set as a generic CSV in g whose header names no unit (``t,x,y,z``)."""
    from engine.params import Athlete, Lift, Machine
    from engine.synthetic import synthesize_set

    s = synthesize_set(
        Athlete(body_mass_kg=80, one_rm_kg=250, fast_fraction=0.5),
        Machine(),
        Lift(110.0),
        n_reps=3,
        rng=np.random.default_rng(0),
    )
    acc = np.asarray(s.acc_m_s2) / STANDARD_GRAVITY
    rows = [f"{t:.5f},{x:.6f},{y:.6f},{z:.6f}" for t, (x, y, z) in zip(s.t_s, acc, strict=True)]
    return ("\n".join(["t,x,y,z", *rows]) + "\n").encode()


def cli_error(tmp_path: pathlib.Path, content: bytes, *args: str) -> str:
    """The one line `legpress analyze` prints on stderr for ``content`` (exit status 2)."""
    path = tmp_path / "upload.csv"
    path.write_bytes(content)
    done = subprocess.run(
        [str(LEGPRESS), "analyze", str(path), *args],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 2 and done.stdout == "" and "Traceback" not in done.stderr
    (line,) = done.stderr.strip().splitlines()
    return line.removeprefix("legpress: error: ")


def test_the_api_takes_the_unit_validates_it_and_re_reads_with_it(app, team_a, unitless):
    api = team_a.api
    sid = seed_session(api)["session_id"]
    refused = upload(api, sid, unitless, 110)
    assert refused.status_code == 422
    error = refused.json()["error"]
    assert error["code"] == "invalid" and error["field"] == "units"
    assert "unit" in error["message"] and "\n" not in error["message"]

    bogus = api.post(
        f"/api/v1/sessions/{sid}/recordings",
        files={"file": ("set.csv", unitless, "text/csv")},
        data={"load_kg": "110", "units": "furlongs"},
    )
    assert bogus.status_code == 422 and bogus.json()["error"]["field"] == "units"

    done = api.post(
        f"/api/v1/sessions/{sid}/recordings",
        files={"file": ("set.csv", unitless, "text/csv")},
        data={"load_kg": "110", "units": "g"},
    )
    assert done.status_code == 201, done.text
    recording = done.json()["recording"]
    assert recording["units"] == "g" and recording["format"] == "generic-csv"
    peaks = [rep["peak_velocity_m_s"] for rep in recording["reps"]]
    assert len(peaks) == 3 and all(0.3 < p < 3 for p in peaks)  # read in g, not in m/s²

    # Re-reading the stored file uses the unit given with it.
    again = api.post(f"/api/v1/sessions/{sid}/reprocess")
    assert again.status_code == 200, again.text
    (rec,) = again.json()
    assert rec["units"] == "g" and [r["peak_velocity_m_s"] for r in rec["reps"]] == peaks


def test_the_openapi_schema_documents_the_unit(app, team_a):
    spec = team_a.api.get("/openapi.json").json()
    body = spec["paths"]["/api/v1/sessions/{session_id}/recordings"]["post"]["requestBody"]
    ref = body["content"]["multipart/form-data"]["schema"]["$ref"].rsplit("/", 1)[-1]
    units = spec["components"]["schemas"][ref]["properties"]["units"]
    enum = [v for option in units.get("anyOf", [units]) for v in option.get("enum", [])]
    assert enum == ["m/s^2", "g"] and "header" in units["description"]
    rep = spec["components"]["schemas"]["RepOut"]["properties"]
    assert {"start_kind", "flags", "confidence", "fittable"} <= set(rep)
    assert "drift" in rep["flags"]["description"]


@pytest.fixture()
def world(tmp_path):
    with signed_in(tmp_path) as world:
        yield world


def _post(client, ours, files: list[tuple[str, bytes]], **fields):
    data = {
        "csrf_token": client.csrf,
        "athlete_id": str(ours["athlete"]),
        "machine_id": str(ours["machine"]),
        "test_date": "2026-03-30",
        "knee_angle_deg": "70",
        "unit": "kg",
        "load": ["110"] * len(files),
    } | fields
    parts = [("file", (name, content, "text/csv")) for name, content in files]
    return client.post("/upload", data=data, files=parts, follow_redirects=False)


def _file_error(page: str, index: int) -> str | None:
    found = re.search(rf'id="file-error-{index}" role="alert">([^<]+)<', page)
    return html.unescape(found.group(1)) if found else None


def _selected_units(page: str) -> str:
    select = re.search(r'(?s)<select id="units".*?</select>', page).group(0)
    return re.search(r'<option value="([^"]*)" selected>', select).group(1)


def test_the_upload_form_takes_the_unit_and_keeps_it_on_a_422(world, unitless):
    application, client, ours = world
    r = _post(client, ours, [("set.csv", unitless)])
    assert r.status_code == 422
    assert "unit" in _file_error(r.text, 0) and _selected_units(r.text) == ""

    # The unit chosen is kept when another file of the form fails; the good file is saved.
    files = [("set.csv", unitless), ("notes.csv", b"hello world\nthis is text\n")]
    r = _post(client, ours, files, units="g")
    assert r.status_code == 422 and _selected_units(r.text) == "g"
    assert _file_error(r.text, 0) is None and _file_error(r.text, 1)
    with application.state.db.read() as db:
        saved = db.query(Recording).filter_by(original_filename="set.csv").one()
        assert saved.units == "g" and len(saved.reps) == 3

    r = _post(client, ours, [("set.csv", unitless)], units="furlongs")
    assert r.status_code == 422
    assert 'id="units-error"' in r.text and "choose m/s^2 or g" in r.text


@pytest.mark.parametrize(
    "content",
    [
        pytest.param(b"hello world\nthis is text\n", id="text"),
        pytest.param(b"t (s),ax (g),ay (g),az (g)\n0,0,0,1\n0.01,0,0,1\n", id="two-rows"),
        pytest.param(None, id="no-unit"),
    ],
)
def test_a_refusal_is_the_same_one_line_in_the_cli_the_page_and_the_api(
    world, tmp_path, unitless, content
):
    _, client, ours = world
    field = "units" if content is None else "file"  # the input that answers the fault
    content = unitless if content is None else content
    in_cli = cli_error(tmp_path, content)
    page = _post(client, ours, [("upload.csv", content)])
    assert page.status_code == 422
    in_page = _file_error(page.text, 0)
    api = client.post(
        f"/api/v1/sessions/{ours['sessions'][0]}/recordings",
        files={"file": ("upload.csv", content, "text/csv")},
        data={"load_kg": "110"},
        headers={"X-CSRF-Token": client.csrf},
    )
    assert api.status_code == 422
    error = api.json()["error"]
    assert error["field"] == field
    assert in_cli == in_page == error["message"]
    assert "\n" not in in_cli and len(in_cli) > 20
