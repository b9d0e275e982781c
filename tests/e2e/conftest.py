"""Browser tests: the real app (``legpress serve``) driven by Debian's Chromium through Playwright.

The server runs as a subprocess on a free port against a temporary data
directory (SQLite database and queue) seeded with ``legpress demo --athletes N``
(``LEGPRESS_E2E_ATHLETES``, default 4: a quarter of the demo's seeding time;
12 seeds the whole demo team, as the screenshots in the README show). Every
request the browser makes is recorded; a test fails if one leaves 127.0.0.1.
Skipped, saying so, where ``/usr/bin/chromium`` is missing (``.ci/run`` installs it).
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import re
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.parse
import urllib.request

import pytest

from app.demo import LOAD_FRACTIONS, TEST_WEEKS

CHROMIUM = pathlib.Path("/usr/bin/chromium")
ROOT = pathlib.Path(__file__).resolve().parents[2]
LEGPRESS = pathlib.Path(sys.executable).with_name("legpress")
# The README's screenshots are retaken only on request (LEGPRESS_SCREENSHOTS_DIR=docs/screenshots),
# so an ordinary test run leaves the checkout as it was.
SCREENSHOTS = pathlib.Path(
    os.environ.get("LEGPRESS_SCREENSHOTS_DIR")
    or pathlib.Path(tempfile.gettempdir()) / "legpress-screenshots"
)
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
DESKTOP = {"width": 1280, "height": 900}
PHONE = {"width": 375, "height": 740}
DEMO_TIMEOUT_S = 600
#: Demo athletes seeded (at least 2: the upload tests pick the first and the second).
E2E_ATHLETES = int(os.environ.get("LEGPRESS_E2E_ATHLETES", "4"))
START_TIMEOUT_S = 60


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if CHROMIUM.exists():
        return
    skip = pytest.mark.skip(
        reason=f"browser tests need Chromium at {CHROMIUM} (apt-get install chromium; "
        ".ci/run installs it)"
    )
    for item in items:
        if "tests/e2e/" in str(item.fspath).replace(os.sep, "/"):
            item.add_marker(skip)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_healthy(url: str, process: subprocess.Popen, log: pathlib.Path) -> None:
    deadline = time.monotonic() + START_TIMEOUT_S
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"legpress serve exited early:\n{log.read_text()[-3000:]}")
        with (
            contextlib.suppress(OSError),
            urllib.request.urlopen(url + "/healthz", timeout=2) as r,
        ):
            if r.status == 200:
                return
        time.sleep(0.3)
    raise RuntimeError(f"legpress serve did not answer in {START_TIMEOUT_S} s:\n{log.read_text()}")


class Server:
    def __init__(
        self, url: str, email: str, password: str, data_dir: pathlib.Path, athletes: int
    ) -> None:
        self.url = url
        self.email = email
        self.password = password
        self.data_dir = data_dir
        self.athletes = athletes  # the demo team's athletes, each with fitted test days


@pytest.fixture(scope="session")
def server(tmp_path_factory) -> Server:
    running = os.environ.get("LEGPRESS_E2E_URL")
    if running:  # development: a server already running on a demo database
        from app.demo import DEMO_EMAIL, DEMO_PASSWORD, ROSTER

        yield Server(running.rstrip("/"), DEMO_EMAIL, DEMO_PASSWORD, pathlib.Path("."), len(ROSTER))
        return
    data_dir = tmp_path_factory.mktemp("e2e-data")
    env = os.environ | {
        "LEGPRESS_DATA_DIR": str(data_dir),
        "LEGPRESS_ENV": "development",
        "LEGPRESS_COOKIE_SECURE": "false",
        "LEGPRESS_LOGIN_RATE_LIMIT": "1000/minute",
        "LEGPRESS_WORKER_PROCESSES": "1",
    }
    env.pop("LEGPRESS_DATABASE_URL", None)
    env.pop("LEGPRESS_REDIS_URL", None)
    demo = subprocess.run(
        [str(LEGPRESS), "demo", "--athletes", str(E2E_ATHLETES)],
        env=env,
        cwd=data_dir,
        capture_output=True,
        text=True,
        timeout=DEMO_TIMEOUT_S,
    )
    assert demo.returncode == 0, demo.stderr
    found = re.search(r"log in as (\S+) with password (\S+)", demo.stdout + demo.stderr)
    assert found, f"legpress demo did not say how to log in:\n{demo.stdout}"
    days = E2E_ATHLETES * len(TEST_WEEKS)
    seeded = f"{days * len(LOAD_FRACTIONS)} recordings added, {days} sessions fitted"
    assert f"{E2E_ATHLETES} athletes" in demo.stdout and seeded in demo.stdout, demo.stdout
    port = _free_port()
    log = data_dir / "serve.log"
    with log.open("wb") as out:
        process = subprocess.Popen(
            [str(LEGPRESS), "serve", "--host", "127.0.0.1", "--port", str(port)],
            env=env,
            cwd=data_dir,
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
    url = f"http://127.0.0.1:{port}"
    try:
        _wait_healthy(url, process, log)
        yield Server(url, found.group(1), found.group(2), data_dir, E2E_ATHLETES)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()


@pytest.fixture(scope="session")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        yield b
        b.close()


class Requests:
    """Every URL the browser asked for."""

    def __init__(self) -> None:
        self.urls: list[str] = []

    def off_host(self) -> list[str]:
        return [
            u
            for u in self.urls
            if urllib.parse.urlsplit(u).scheme not in ("data", "blob", "about")
            and urllib.parse.urlsplit(u).hostname != "127.0.0.1"
        ]


def _context(browser, server: Server, viewport: dict, requests: Requests):
    context = browser.new_context(viewport=viewport, base_url=server.url)
    context.on("request", lambda r: requests.urls.append(r.url))
    return context


def _server_log_tail(server: Server) -> str:
    log = server.data_dir / "serve.log"
    if not log.is_file():
        return ""
    return "\nlast lines of the server's log:\n" + "\n".join(log.read_text().splitlines()[-40:])


def _is_error(message) -> bool:
    # A form sent back with its errors in words answers 422 on purpose.
    return message.type == "error" and "status of 422" not in message.text


@pytest.fixture()
def requests_seen() -> Requests:
    return Requests()


@pytest.fixture()
def page(browser, server, requests_seen):
    context = _context(browser, server, DESKTOP, requests_seen)
    pg = context.new_page()
    errors: list[str] = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.on("console", lambda m: errors.append(m.text) if _is_error(m) else None)
    yield pg
    context.close()
    assert not requests_seen.off_host(), f"requests left 127.0.0.1: {requests_seen.off_host()}"
    assert not errors, f"errors in the browser console: {errors}{_server_log_tail(server)}"


@pytest.fixture()
def phone(browser, server, requests_seen):
    context = _context(browser, server, PHONE, requests_seen)
    pg = context.new_page()
    yield pg
    context.close()
    assert not requests_seen.off_host(), f"requests left 127.0.0.1: {requests_seen.off_host()}"


def log_in(pg, server: Server) -> None:
    pg.goto("/login")
    pg.get_by_label("E-mail").fill(server.email)
    pg.get_by_label("Password").fill(server.password)
    pg.get_by_role("button", name="Log in").click()
    pg.wait_for_url(re.compile(r"/$"))


def shoot(pg, name: str, *, full_page: bool = True) -> pathlib.Path:
    """Save a screenshot of the page as ``<SCREENSHOTS>/<name>.png``."""
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    path = SCREENSHOTS / f"{name}.png"
    pg.screenshot(path=str(path), full_page=full_page)
    return path


def charts_drawn(pg, timeout_ms: float = 20_000) -> list[int]:
    """Wait until every chart of the page is drawn; return the number of traces of each."""
    pg.wait_for_function(
        "() => [...document.querySelectorAll('.plot[data-figure]')]"
        ".every(el => el.dataset.drawn !== undefined)",
        timeout=timeout_ms,
    )
    return pg.eval_on_selector_all(
        ".plot[data-figure]", "els => els.map(el => (el.data || []).length)"
    )


#: The WCAG 2.1 A and AA rules axe-core checks on every page.
AXE_OPTIONS = {
    "runOnly": {"type": "tag", "values": ["wcag2a", "wcag2aa", "wcag21a", "wcag21aa"]},
    "resultTypes": ["violations"],
}


def axe_violations(pg) -> list[str]:
    """axe-core's WCAG 2.1 AA violations on the page as shown, one line each."""
    from axe_playwright_python.sync_playwright import Axe

    results = Axe().run(pg, options=AXE_OPTIONS)
    return [
        f"{v['id']} ({v['impact']}): {v['help']} at {[n['target'] for n in v['nodes'][:3]]}"
        for v in results.response["violations"]
    ]
