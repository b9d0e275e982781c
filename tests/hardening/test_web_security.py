"""Web security: headers on every response, no inline script in any page, cookie flags,
CSRF on every cookie-authenticated write (enumerated from the router), and no start in
production with the default secret key."""

from __future__ import annotations

import html.parser
import secrets
import subprocess

import pytest
from pydantic import ValidationError

from app.core.config import DEFAULT_SECRET_KEY, Settings
from app.main import create_app
from tests.app.conftest import PASSWORD
from tests.hardening.conftest import (
    FIGURES,
    LEGPRESS,
    dump_database,
    make_settings,
    seed_team,
    service_env,
)
from tests.hardening.test_isolation import PUBLIC, Caller, _request, _urls, app_routes


@pytest.fixture
def seeded(app, recordings):
    return seed_team(app, "Team A", recordings), seed_team(app, "Team B", recordings)


def _directives(csp: str) -> dict[str, list[str]]:
    out = {}
    for part in csp.split(";"):
        words = part.split()
        if words:
            out[words[0]] = words[1:]
    return out


class _ScriptFinder(html.parser.HTMLParser):
    """Inline scripts, event-handler attributes and javascript: URLs in a page."""

    def __init__(self) -> None:
        super().__init__()
        self.problems: list[str] = []
        self._inline = False

    def handle_starttag(self, tag, attrs) -> None:
        attributes = dict(attrs)
        for name, value in attrs:
            if name.startswith("on"):
                self.problems.append(f"<{tag} {name}=...>")
            if value and value.strip().lower().startswith("javascript:"):
                self.problems.append(f"<{tag} {name}={value[:30]}>")
        data_block = (attributes.get("type") or "").lower() in ("application/json",)
        self._inline = tag == "script" and "src" not in attributes and not data_block

    def handle_data(self, data) -> None:
        if self._inline and data.strip():
            self.problems.append(f"inline <script>: {data.strip()[:40]!r}")

    def handle_endtag(self, tag) -> None:
        if tag == "script":
            self._inline = False


def _get_routes(app) -> list[str]:
    return sorted(p for m, p in app_routes(app) if m == "GET")


def test_security_headers_on_every_response_and_no_inline_script(app, seeded) -> None:
    team_a, _ = seeded
    browser = team_a.team.browser
    checked = pages = 0
    for path in [*_get_routes(app), "/static/css/app.css", "/no/such/page", "/api/v1/nope"]:
        for url in _urls(path, team_a.ids):
            response = browser.get(url, follow_redirects=False)
            assert response.status_code < 500, url
            headers = response.headers
            csp = _directives(headers["content-security-policy"])
            assert csp["frame-ancestors"] == ["'none'"], url
            assert headers["x-content-type-options"] == "nosniff", url
            assert headers["referrer-policy"] in ("same-origin", "strict-origin-when-cross-origin")
            assert headers["x-frame-options"] == "DENY"
            assert csp["object-src"] == ["'none'"]
            checked += 1
            assert "'unsafe-inline'" not in csp["script-src"], url
            assert "'unsafe-eval'" not in csp["script-src"], url
            assert all(s.startswith("'") for s in csp["script-src"]), url  # no other host
            if headers.get("content-type", "").startswith("text/html"):
                finder = _ScriptFinder()
                finder.feed(response.text)
                assert finder.problems == [], (url, finder.problems)
                pages += 1
            if url.startswith("/api/"):
                assert headers["cache-control"] == "no-store", url
    assert pages >= 10
    FIGURES["web security: responses checked for headers"] += checked
    FIGURES["web security: HTML pages without inline script"] += pages


def test_production_sends_hsts(tmp_path, sqlite_url) -> None:
    from fastapi.testclient import TestClient

    settings = Settings(
        env="production",
        data_dir=tmp_path,
        database_url=sqlite_url,
        secret_key=secrets.token_urlsafe(48),
    )
    application = create_app(settings)
    response = TestClient(application, base_url="https://testserver").get("/login")
    assert response.headers["strict-transport-security"].startswith("max-age=")
    application.state.db.dispose()


@pytest.mark.parametrize("path", ["/api/v1/auth/login", "/login"])
def test_session_cookie_flags_and_logout_clears_it(app, seeded, path) -> None:
    from fastapi.testclient import TestClient

    from tests.app.web_fixtures import login_form_token

    team_a, _ = seeded
    client = TestClient(app, base_url="https://testserver")
    credentials = {"email": team_a.team.email, "password": PASSWORD}
    if path == "/login":
        form = credentials | {"csrf_token": login_form_token(client)}
        response = client.post(path, data=form, follow_redirects=False)
        assert response.status_code == 303
    else:
        response = client.post(path, json=credentials)
        assert response.status_code == 200
    cookie = response.headers["set-cookie"]
    name = app.state.settings.session_cookie_name
    assert cookie.startswith(f"{name}=")
    flags = {f.strip().split("=")[0].lower(): f.strip() for f in cookie.split(";")[1:]}
    assert {"httponly", "secure", "samesite", "path"} <= set(flags), cookie
    assert flags["samesite"].lower() in ("samesite=lax", "samesite=strict")
    value = cookie.split(";")[0].split("=", 1)[1]
    assert len(value) >= 32  # opaque, >= 192 bits in URL-safe base64
    csrf = client.get("/manage/tokens").text.split('name="csrf_token" value="')[1].split('"')[0]
    out = client.post("/logout", data={"csrf_token": csrf}, follow_redirects=False)
    assert out.status_code == 303
    cleared = out.headers["set-cookie"]
    assert cleared.startswith(f"{name}=") and ("Max-Age=0" in cleared or "expires=" in cleared)


def test_every_cookie_authenticated_write_needs_the_csrf_token(app, seeded, recordings) -> None:
    """Every write route with the coach's cookie but no, a forged, or another session's CSRF
    token: 403, and nothing changes."""
    team_a, team_b = seeded
    writes = sorted((m, p) for m, p in app_routes(app) - PUBLIC if m not in ("GET", "HEAD"))
    assert len(writes) >= 20
    recording = recordings[sorted(recordings)[-1]]
    before = dump_database(app)
    checked = 0
    for method, path in writes:
        route = f"{method} {path}"
        for token in ("", "forged-token", team_b.team.csrf):
            caller = Caller("cookie", team_a.team.browser, cookie=True, csrf=token)
            for url in _urls(path, team_a.ids | {"athlete_name": team_a.names[2]}):
                response = _request(caller, method, url, route, recording)
                assert response.status_code == 403, (route, repr(token), response.text[:200])
                assert "CSRF" in response.text
                checked += 1
    assert dump_database(app) == before
    FIGURES["CSRF: cookie-authenticated write routes checked"] += len(writes)
    print(f"CSRF: {len(writes)} write routes, {checked} refused requests")


def test_production_refuses_a_default_or_short_secret(tmp_path) -> None:
    for key in (DEFAULT_SECRET_KEY, "short", ""):
        with pytest.raises(ValidationError, match="LEGPRESS_SECRET_KEY"):
            Settings(env="production", data_dir=tmp_path, secret_key=key)
    settings = make_settings(tmp_path)
    env = service_env(settings) | {"LEGPRESS_ENV": "production"}
    env.pop("LEGPRESS_SECRET_KEY", None)
    for args in (["worker"], ["migrate"]):
        done = subprocess.run([str(LEGPRESS), *args], env=env, capture_output=True, timeout=120)
        assert done.returncode == 2, (args, done.stderr)
        lines = done.stderr.decode().strip().splitlines()
        assert len(lines) == 1 and "LEGPRESS_SECRET_KEY" in lines[0], done.stderr
        assert "Traceback" not in done.stderr.decode()
