"""Login limits a stranger can neither bypass nor turn into a lockout (issue 14, item 8;
OWASP ASVS 5.0 V6.3).

Before the fix ``legpress serve`` believed ``X-Forwarded-For`` from anyone on loopback (so one
guesser rotating it got 50 wrong passwords a minute instead of 10), successful logins counted
as attempts, and once an account's limit was reached the real coach got 429 from every
address, their usual one included.
"""

from __future__ import annotations

import contextlib
import pathlib

import httpx
import pytest
from fastapi.testclient import TestClient

from app.main import create_app
from tests.app.conftest import PASSWORD, make_team
from tests.hardening.conftest import (
    free_port,
    make_settings,
    service_env,
    start_process,
    stop_process,
    wait_until,
)

LOGIN = "/api/v1/auth/login"
HOST = "127.0.0.1"


@pytest.fixture
def limited_app(tmp_path: pathlib.Path, sqlite_url: str):
    """The app with 3 failures a minute per address and account (15 per account, 15 per address)."""
    application = create_app(make_settings(tmp_path, sqlite_url, login_rate_limit="3/minute"))
    yield application
    application.state.db.dispose()


def _from(app, address: str) -> TestClient:
    return TestClient(app, base_url="https://testserver", client=(address, 50000))


def _login(app, address: str, email: str, password: str) -> int:
    return _from(app, address).post(LOGIN, json={"email": email, "password": password}).status_code


def test_an_addresss_failures_block_that_address_only(limited_app) -> None:
    """A guard (it passed before): the guesser waits, the coach elsewhere does not."""
    email = make_team(limited_app, "Falcons").email
    codes = [_login(limited_app, "203.0.113.9", email, "wrong guess!") for _ in range(4)]
    assert codes == [401, 401, 401, 429]
    assert _login(limited_app, "203.0.113.9", email, PASSWORD) == 429
    assert _login(limited_app, "198.51.100.7", email, PASSWORD) == 200


def test_successful_logins_do_not_count(limited_app) -> None:
    email = make_team(limited_app, "Falcons").email
    assert [_login(limited_app, "198.51.100.7", email, PASSWORD) for _ in range(8)] == [200] * 8


def test_a_distributed_guesser_cannot_lock_the_coach_out_of_their_usual_address(
    limited_app,
) -> None:
    email = make_team(limited_app, "Falcons").email
    home = "198.51.100.7"
    assert _login(limited_app, home, email, PASSWORD) == 200  # the coach's usual address
    guesses = [_login(limited_app, f"203.0.113.{i}", email, "wrong guess!") for i in range(16)]
    assert guesses == [401] * 15 + [429]  # 15 per account from unknown addresses
    assert _login(limited_app, "192.0.2.55", email, PASSWORD) == 429  # an unknown one waits
    assert _login(limited_app, home, email, PASSWORD) == 200  # the coach does not
    # and the coach's own typos are limited at their address only, as anyone's
    assert [_login(limited_app, home, email, "typo typo!") for _ in range(4)] == [401] * 3 + [429]


def test_one_address_cannot_try_password_after_password_over_many_accounts(limited_app) -> None:
    make_team(limited_app, "Falcons")
    codes = [
        _login(limited_app, "203.0.113.9", f"someone{i}@example.org", "Summer2026!")
        for i in range(16)
    ]
    assert codes == [401] * 15 + [429]
    assert _login(limited_app, "198.51.100.7", "someone0@example.org", "Summer2026!") == 401


def _serve(tmp_path: pathlib.Path, sqlite_url: str, **extra: str):
    settings = make_settings(tmp_path, sqlite_url)
    port = free_port()
    env = service_env(settings, cookie_secure="false", **extra)
    server = start_process(
        ["serve", "--host", HOST, "--port", str(port), "--no-worker"], env, tmp_path / "serve.log"
    )
    client = httpx.Client(base_url=f"http://{HOST}:{port}", timeout=10)

    def healthy() -> bool:
        if server.poll() is not None:
            pytest.fail(f"serve exited: {(tmp_path / 'serve.log').read_text()}")
        with contextlib.suppress(httpx.TransportError):
            return client.get("/healthz").status_code == 200
        return False

    wait_until(healthy, 60, what="legpress serve")
    return server, client


def _guesses(client: httpx.Client, email: str, forwarded: list[str]) -> list[int]:
    return [
        client.post(
            LOGIN,
            json={"email": email, "password": "wrong guess!"},
            headers={"X-Forwarded-For": address},
        ).status_code
        for address in forwarded
    ]


def test_serve_ignores_x_forwarded_for_unless_from_a_configured_proxy(
    tmp_path: pathlib.Path, sqlite_url: str
) -> None:
    email = "coach@falcons.example.org"
    server, client = _serve(tmp_path, sqlite_url)
    try:
        rotating = [f"203.0.113.{i}" for i in range(11)]
        assert _guesses(client, email, rotating) == [401] * 10 + [429]
    finally:
        client.close()
        stop_process(server)


def test_serve_believes_x_forwarded_for_from_a_configured_proxy(
    tmp_path: pathlib.Path, sqlite_url: str
) -> None:
    email = "coach@falcons.example.org"
    server, client = _serve(tmp_path, sqlite_url, forwarded_allow_ips="127.0.0.1")
    try:
        assert _guesses(client, email, ["203.0.113.1"] * 11) == [401] * 10 + [429]
        assert _guesses(client, email, ["203.0.113.2"]) == [401]  # another client of the proxy
    finally:
        client.close()
        stop_process(server)
