"""An unexpected error (issue 14, item 9): the 500 leaves the client's keep-alive connection
usable, and a page's 500 is an HTML page while the API's stays JSON.

Before the fix Starlette's ``ServerErrorMiddleware`` sent the 500 and raised the exception
again; uvicorn then closed the connection, so the next request on it failed
(``ConnectionResetError`` or an empty reply).
"""

from __future__ import annotations

import http.client
import threading
import time
from collections.abc import Iterator

import pytest
import uvicorn
from fastapi import APIRouter
from fastapi.testclient import TestClient

from app.web.errors import PageRoute
from tests.hardening.conftest import free_port


def _add_failing_routes(app) -> None:
    """A page route and an API route that fail as a bug would (an exception nobody handles)."""

    def fail() -> None:
        raise RuntimeError("a bug in a handler")

    pages = APIRouter(route_class=PageRoute)
    pages.add_api_route("/failing-page", fail)
    app.include_router(pages)
    app.add_api_route("/api/v1/failing", fail)


@pytest.fixture(params=["httptools", "h11"])
def server(request, app) -> Iterator[int]:
    """The app behind a real uvicorn (both of its HTTP parsers) on a free port."""
    _add_failing_routes(app)
    port = free_port()
    config = uvicorn.Config(
        app, host="127.0.0.1", port=port, log_level="critical", http=request.param
    )
    server = uvicorn.Server(config)
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 20
    while not server.started:
        assert time.monotonic() < deadline, "uvicorn did not start"
        time.sleep(0.02)
    yield port
    server.should_exit = True
    thread.join(timeout=20)


@pytest.mark.parametrize("path", ["/api/v1/failing", "/failing-page"])
def test_the_connection_serves_the_next_request_after_a_500(server: int, path: str) -> None:
    for _trial in range(5):
        connection = http.client.HTTPConnection("127.0.0.1", server, timeout=10)
        try:
            connection.request("GET", path)
            failed = connection.getresponse()
            failed.read()
            assert failed.status == 500
            assert failed.getheader("connection", "").lower() != "close"
            connection.request("GET", "/healthz")
            after = connection.getresponse()
            assert after.status == 200, after.read()
            assert after.read() == b'{"status":"ok"}'
        finally:
            connection.close()


def test_a_page_500_is_an_html_page_and_the_api_500_is_json(app) -> None:
    _add_failing_routes(app)
    client = TestClient(app, base_url="https://testserver", raise_server_exceptions=False)
    page = client.get("/failing-page")
    assert page.status_code == 500
    assert page.headers["content-type"].startswith("text/html")
    assert "<h1>Something went wrong</h1>" in page.text
    assert "nothing was saved" in page.text
    assert "Traceback" not in page.text and "RuntimeError" not in page.text
    assert page.headers["cache-control"] == "no-store"
    assert "frame-ancestors 'none'" in page.headers["content-security-policy"]

    api = client.get("/api/v1/failing")
    assert api.status_code == 500
    assert api.headers["content-type"] == "application/json"
    error = api.json()["error"]
    assert error["code"] == "internal_error"
    assert "nothing was saved" in error["message"]
