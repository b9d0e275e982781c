"""Issue 14 item 5: ``legpress serve`` starts at once after a crash, while the port still has
sockets in TIME-WAIT (before the fix its port probe bound without SO_REUSEADDR and refused to
start for about 60 s with "Address already in use"). A port another process listens on is
still refused, saying so.
"""

from __future__ import annotations

import contextlib
import errno
import socket
import subprocess
import time

import httpx
import pytest

from app.cli.service import CommandError, _check_port_free
from app.migrate import upgrade
from tests.hardening.conftest import (
    make_settings,
    service_env,
    start_process,
    stop_process,
    wait_until,
)

HOST = "127.0.0.1"


def _time_wait_port() -> int:
    """A port on 127.0.0.1 with no listener left, only a TIME-WAIT socket (the server side
    closed first, as a crashed server's connections do)."""
    listener = socket.socket()
    listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    listener.bind((HOST, 0))
    listener.listen()
    port = listener.getsockname()[1]
    client = socket.create_connection((HOST, port))
    accepted, _ = listener.accept()
    accepted.close()  # the server's end closes first: it goes to TIME-WAIT
    time.sleep(0.1)
    client.close()
    listener.close()
    time.sleep(0.1)
    return port


def _in_time_wait(port: int) -> bool:
    """Whether /proc/net/tcp shows a TIME-WAIT socket (state 06) on 127.0.0.1:port."""
    local = f"0100007F:{port:04X}"
    with open("/proc/net/tcp") as table:
        return any(line.split()[1] == local and line.split()[3] == "06" for line in list(table)[1:])


def _plain_bind_fails(port: int) -> bool:
    with socket.socket() as probe:
        try:
            probe.bind((HOST, port))
        except OSError as exc:
            return exc.errno == errno.EADDRINUSE
        return False


@pytest.fixture
def time_wait_port() -> int:
    port = _time_wait_port()
    assert _in_time_wait(port), "the test could not leave a socket in TIME-WAIT"
    assert _plain_bind_fails(port), "a TIME-WAIT socket no longer blocks a plain bind here"
    return port


def test_port_probe_accepts_a_port_in_time_wait(time_wait_port: int) -> None:
    _check_port_free(HOST, time_wait_port)  # raised CommandError before the fix


def test_port_probe_still_refuses_a_port_that_is_listened_on() -> None:
    with socket.socket() as other:
        other.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        other.bind((HOST, 0))
        other.listen()
        with pytest.raises(CommandError, match="is legpress already running"):
            _check_port_free(HOST, other.getsockname()[1])


def test_serve_starts_at_once_on_a_port_in_time_wait(tmp_path, time_wait_port: int) -> None:
    settings = make_settings(tmp_path)
    upgrade(settings.effective_database_url)
    server = start_process(
        ["serve", "--host", HOST, "--port", str(time_wait_port), "--no-worker"],
        service_env(settings),
        tmp_path / "serve.log",
    )
    client = httpx.Client(base_url=f"http://{HOST}:{time_wait_port}", timeout=5)

    def healthy() -> bool:
        if server.poll() is not None:
            pytest.fail(
                f"serve exited ({server.returncode}): {(tmp_path / 'serve.log').read_text()}"
            )
        with contextlib.suppress(httpx.TransportError):
            return client.get("/healthz").status_code == 200
        return False

    try:
        assert _in_time_wait(time_wait_port)  # still there: the restart did not wait it out
        wait_until(healthy, 30, what="serve on a port in TIME-WAIT")
    finally:
        client.close()
        stop_process(server)
        with contextlib.suppress(subprocess.TimeoutExpired):
            server.wait(timeout=5)
