"""Sessions, cookies, CSRF, login rate limits, security headers, secrets, upload checks."""

from __future__ import annotations

import io
import secrets
import zipfile

import pytest
from fastapi.testclient import TestClient
from pydantic import ValidationError
from sqlalchemy import func, select

from app.core.config import Settings
from app.main import create_app
from app.models import Recording
from tests.app.conftest import PASSWORD, make_settings, make_team, seed_session, upload


def test_session_cookie_flags_and_rotation(app, team_a) -> None:
    response = team_a.browser.post(
        "/api/v1/auth/login", json={"email": team_a.email, "password": PASSWORD}
    )
    cookie = response.headers["set-cookie"]
    for flag in ("HttpOnly", "Secure", "SameSite=lax", "Path=/"):
        assert flag in cookie
    old_csrf = team_a.csrf
    # The new session has a new id (and CSRF token); the old id is ended.
    assert response.json()["csrf_token"] != old_csrf
    stale = team_a.browser.post(
        "/api/v1/machines", json={"name": "M"}, headers={"X-CSRF-Token": old_csrf}
    )
    assert stale.status_code == 403


def test_cookie_writes_need_the_csrf_token(app, team_a) -> None:
    browser = team_a.browser
    for headers in ({}, {"X-CSRF-Token": "forged"}):
        refused = browser.post("/api/v1/machines", json={"name": "M"}, headers=headers)
        assert refused.status_code == 403
        assert "CSRF" in refused.json()["error"]["message"]
    assert browser.get("/api/v1/machines").json()["total"] == 0
    ok = browser.post("/api/v1/machines", json={"name": "M"}, headers=team_a.cookie_headers())
    assert ok.status_code == 201
    # Bearer tokens are not sent by browsers on their own, so they need no CSRF token.
    assert team_a.api.post("/api/v1/machines", json={"name": "N"}).status_code == 201


def test_login_is_rate_limited(tmp_path, database_url) -> None:
    application = create_app(make_settings(tmp_path, database_url, login_rate_limit="3/minute"))
    team = make_team(application, "Limited")  # one successful login (not counted)
    client = TestClient(application, base_url="https://testserver")
    codes = [
        client.post(
            "/api/v1/auth/login", json={"email": team.email, "password": "wrong"}
        ).status_code
        for _ in range(4)
    ]
    assert codes == [401, 401, 401, 429]
    blocked = client.post("/api/v1/auth/login", json={"email": team.email, "password": PASSWORD})
    assert blocked.status_code == 429 and int(blocked.headers["Retry-After"]) >= 1
    assert "wait" in blocked.json()["error"]["message"]
    # Another account is not blocked by this one's attempts.
    other = make_team(application, "Other")
    assert other.browser.get("/api/v1/me").status_code == 200
    application.state.db.dispose()


def test_security_headers(app, team_a) -> None:
    response = team_a.api.get("/api/v1/team/overview")
    csp = response.headers["content-security-policy"]
    assert "frame-ancestors 'none'" in csp
    script_src = next(p for p in csp.split(";") if p.strip().startswith("script-src"))
    assert "'unsafe-inline'" not in script_src
    assert response.headers["x-content-type-options"] == "nosniff"
    assert response.headers["referrer-policy"] == "same-origin"
    assert response.headers["cache-control"] == "no-store"


def test_production_refuses_the_default_secret(tmp_path) -> None:
    with pytest.raises(ValidationError, match="LEGPRESS_SECRET_KEY"):
        Settings(env="production", data_dir=tmp_path)
    with pytest.raises(ValidationError, match="at least 32"):
        Settings(env="production", data_dir=tmp_path, secret_key="short")
    with pytest.raises(ValidationError, match="not a word, a pattern or one character"):
        Settings(env="production", data_dir=tmp_path, secret_key="x" * 40)
    Settings(env="production", data_dir=tmp_path, secret_key=secrets.token_urlsafe(48))


def _zip(members: dict[str, bytes], compression: int = zipfile.ZIP_DEFLATED) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression) as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return buffer.getvalue()


def _recording_count(app) -> int:
    with app.state.db.read() as db:
        return db.scalar(select(func.count()).select_from(Recording))


def test_upload_checks(tmp_path, database_url, recordings) -> None:
    application = create_app(make_settings(tmp_path, database_url, max_upload_bytes=200_000))
    team = make_team(application, "Uploads")
    sid = seed_session(team.api)["session_id"]
    load, data = next(iter(recordings.items()))

    big = upload(team.api, sid, b"t,x\n" + b"0,0\n" * 60_000, load)
    assert big.status_code == 413
    assert "200 kB" in big.json()["error"]["message"]
    huge = upload(team.api, sid, b"0" * 2_000_000, load)  # refused before the body is read
    assert huge.status_code == 413 and "200 kB" in huge.json()["error"]["message"]

    cases = {
        "binary": b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR" + bytes(200),
        "empty": b"",
        "traversal": _zip({"../../etc/passwd": b"root"}),
        "absolute": _zip({"/abs/Raw Data.csv": data}),
        "many": _zip({f"m{i}.csv": b"1" for i in range(60)}),
        "bomb": _zip({"Raw Data.csv": b"0" * 3_000_000}),
        "damaged": b"PK\x03\x04" + b"garbage" * 10,
        "not-a-recording": b"name,age\nann,31\n",
    }
    for name, payload in cases.items():
        response = upload(team.api, sid, payload, load, name=f"{name}.csv")
        assert response.status_code in (413, 422), (name, response.text)
        error = response.json()["error"]
        assert error["field"] == "file" and len(error["message"]) > 20, name
    assert _recording_count(application) == 0

    # The client's file name is only a label: no path survives.
    ok = upload(team.api, sid, data, load, name="..\\..\\x\\..\\evilname.csv")
    assert ok.status_code == 201, ok.text
    assert ok.json()["recording"]["original_filename"] == "evilname.csv"
    again = upload(team.api, sid, data, load, name="copy.csv")
    assert again.status_code == 409 and "already" in again.json()["error"]["message"]
    both = team.api.post(
        f"/api/v1/sessions/{sid}/recordings",
        files={"file": ("x.csv", data)},
        data={"load_kg": "100", "load_lb": "220"},
    )
    assert both.status_code == 422 and both.json()["error"]["field"] == "load_kg"
    with application.state.db.read() as db:
        stored = db.scalars(select(Recording)).one()
        assert stored.content == data  # verbatim
    application.state.db.dispose()


def test_upload_of_a_zip_python_cannot_read_is_a_clear_422(app, team_a) -> None:
    # Found by the upload fuzzer: zipfile raises NotImplementedError for such a directory.
    from tests.engine.test_recordings import _zip_needing_version

    sid = seed_session(team_a.api)["session_id"]
    response = upload(team_a.api, sid, _zip_needing_version(64), 100, name="export.zip")
    assert response.status_code == 422, response.text
    error = response.json()["error"]
    assert error["field"] == "file" and "zip" in error["message"]
    assert _recording_count(app) == 0
