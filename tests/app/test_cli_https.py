"""`legpress serve --https` (issue 17, item 4): a real server over TLS, with the self-signed
certificate it keeps in the data dir or the user's own."""

from __future__ import annotations

import datetime as dt
import pathlib
import signal
import ssl
import subprocess
import time

import httpx
import pytest
from cryptography import x509

from app.cli import tls
from tests.app.test_cli_service import LEGPRESS, _env, _free_port, _run


def _healthz_over_tls(port: int, trusted: pathlib.Path, server: subprocess.Popen) -> httpx.Response:
    """/healthz once the server answers, over TLS verified against ``trusted`` only."""
    context = ssl.create_default_context(cafile=str(trusted))
    deadline = time.monotonic() + 60
    while True:
        try:
            return httpx.get(f"https://127.0.0.1:{port}/healthz", verify=context, timeout=2)
        except httpx.ConnectError:
            if time.monotonic() > deadline or server.poll() is not None:
                raise
            time.sleep(0.3)


@pytest.mark.timeout(180)
def test_serve_https_answers_over_tls_with_the_certificate_it_keeps(tmp_path) -> None:
    env, port = _env(tmp_path), _free_port()
    server = subprocess.Popen(
        [str(LEGPRESS), "serve", "--https", "--no-worker", "--port", str(port)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    certfile = tmp_path / "data" / "tls" / "cert.pem"
    try:
        assert f"https://127.0.0.1:{port}" in server.stdout.readline()
        response = _healthz_over_tls(port, certfile, server)
        assert response.status_code == 200
        with pytest.raises(httpx.ConnectError):  # nobody else's certificate passes for it
            httpx.get(f"https://127.0.0.1:{port}/healthz", timeout=5)
    finally:
        server.send_signal(signal.SIGINT)
        try:
            _, err = server.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            server.kill()
            _, err = server.communicate()
    assert "SHA-256" in err
    assert (tmp_path / "data" / "tls" / "key.pem").stat().st_mode & 0o777 == 0o600


def test_the_self_signed_certificate_is_kept_and_names_the_machine(tmp_path) -> None:
    first = tls.self_signed_certificate(tmp_path, "0.0.0.0")
    again = tls.self_signed_certificate(tmp_path, "0.0.0.0")
    assert again.sha256 == first.sha256  # kept, not made at every start
    cert = x509.load_pem_x509_certificate(first.certfile.read_bytes())
    san = cert.extensions.get_extension_for_class(x509.SubjectAlternativeName).value
    assert "localhost" in san.get_values_for_type(x509.DNSName)
    addresses = {str(a) for a in san.get_values_for_type(x509.IPAddress)}
    assert "127.0.0.1" in addresses and "0.0.0.0" not in addresses
    if (address := tls.network_address()) is not None:
        assert address in addresses  # what a phone on the network opens
    assert cert.not_valid_after_utc - cert.not_valid_before_utc <= tls.VALIDITY + dt.timedelta(
        minutes=5
    )
    # another host name to be reached at makes it anew, naming that one too
    other = tls.self_signed_certificate(tmp_path, "legpress.gym.example")
    assert other.sha256 != first.sha256
    cert = x509.load_pem_x509_certificate(other.certfile.read_bytes())
    san = cert.extensions.get_extension_for_class(x509.SubjectAlternativeName).value
    assert "legpress.gym.example" in san.get_values_for_type(x509.DNSName)


def test_a_users_certificate_is_checked_before_serving(tmp_path) -> None:
    mine = tls.self_signed_certificate(tmp_path / "a", "127.0.0.1")
    theirs = tls.self_signed_certificate(tmp_path / "b", "127.0.0.1")
    assert tls.user_certificate(mine.certfile, mine.keyfile).sha256 == mine.sha256
    env = _env(tmp_path)
    wrong = _run(env, "serve", "--certfile", str(mine.certfile), "--keyfile", str(theirs.keyfile))
    assert wrong.returncode == 2 and "its own unencrypted PEM key" in wrong.stderr
    alone = _run(env, "serve", "--certfile", str(mine.certfile))
    assert alone.returncode == 2 and "--keyfile" in alone.stderr
