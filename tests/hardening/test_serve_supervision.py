"""``legpress serve`` supervises its fit worker (issue 14, item 4), with real processes.

Before the fix a consumer killed by SIGKILL left its Huey worker and scheduler re-parented to
PID 1, ignoring SIGTERM and fitting on after ``serve`` ended, and ``serve`` started no new
worker: fits stopped. Now the consumer's children die with it, ``serve`` starts another
consumer at once, fits still run, and killing ``serve`` itself leaves nothing behind.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import signal
import subprocess
import sys
import textwrap

from sqlalchemy import select

from app.main import create_app
from app.migrate import upgrade
from app.models import FitJob
from tests.hardening.conftest import (
    FIGURES,
    children,
    free_port,
    kill_group,
    make_settings,
    make_team,
    service_env,
    start_process,
    upload,
    wait_until,
)
from tests.hardening.test_worker_faults import _alive

FAST = {"job_heartbeat_s": 0.25, "job_stale_after_s": 1.0, "reaper_interval_s": 1}


def _consumer_and_its_children(serve_pid: int) -> tuple[int, list[int]] | None:
    """serve's worker (a consumer) once it runs its Huey worker and scheduler (serve's other
    child is the forkserver of its CPU pool, app.core.cpu)."""
    consumers = [p for p in children(serve_pid) if b"worker" in _cmdline(p)]
    if len(consumers) != 1:
        return None
    below = children(consumers[0])
    return (consumers[0], below) if len(below) >= 2 else None


def _cmdline(pid: int) -> bytes:
    try:
        return pathlib.Path(f"/proc/{pid}/cmdline").read_bytes()
    except (FileNotFoundError, ProcessLookupError):
        return b""


def _queue_a_fit(app, recordings, day: int, api) -> int:
    machine = api.get("/api/v1/machines").json()["items"][0]["id"]
    athlete = api.get("/api/v1/athletes").json()["items"][0]["id"]
    session = api.post(
        "/api/v1/sessions",
        json={"athlete_id": athlete, "machine_id": machine, "test_date": f"2026-02-{day:02d}"},
    ).json()["id"]
    load = sorted(recordings)[1]
    assert upload(api, session, recordings[load], load).status_code == 201
    return session


def _fits_done(app) -> bool:
    with app.state.db.read() as db:
        statuses = list(db.scalars(select(FitJob.status)))
    return bool(statuses) and all(s == "done" for s in statuses)


def test_a_killed_worker_takes_its_children_along_and_serve_starts_another(
    tmp_path: pathlib.Path, recordings
) -> None:
    settings = make_settings(tmp_path, **FAST)
    upgrade(settings.effective_database_url)
    app = create_app(settings)
    api = make_team(app, "Supervised").api
    api.post("/api/v1/machines", json={"name": "Sled"})
    api.post(
        "/api/v1/athletes",
        json={"name": "Kim", "anthropometrics": {"measured_on": "2026-01-01", "body_mass_kg": 80}},
    )
    log = tmp_path / "serve.log"
    server = start_process(
        ["serve", "--port", str(free_port()), "--workers", "1"], service_env(settings, **FAST), log
    )
    seen: list[int] = []
    try:
        consumer, below = wait_until(
            lambda: _consumer_and_its_children(server.pid), 90, what="serve's worker"
        )
        seen += [consumer, *below]
        _queue_a_fit(app, recordings, 1, api)
        wait_until(lambda: _fits_done(app), 120, what="the first fit")

        os.kill(consumer, signal.SIGKILL)
        wait_until(
            lambda: not any(_alive(p) for p in below),
            20,
            what=f"the killed consumer's children {below} to die",
        )
        new_consumer, new_below = wait_until(
            lambda: _consumer_and_its_children(server.pid), 60, what="a new worker"
        )
        seen += [new_consumer, *new_below]
        assert new_consumer != consumer
        assert "the fit worker" in log.read_text() and "starting another" in log.read_text()

        _queue_a_fit(app, recordings, 2, api)
        wait_until(lambda: _fits_done(app), 120, what="a fit after the restart")

        os.kill(server.pid, signal.SIGKILL)  # serve alone, not its process group
        server.wait(timeout=30)
        wait_until(lambda: not any(_alive(p) for p in seen), 60, what=f"no process left of {seen}")
    finally:
        kill_group(server)
        for pid in filter(_alive, seen):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        app.state.db.dispose()
    FIGURES["serve restarts a SIGKILLed worker, no orphan left"] += 1


def test_a_sigterm_that_lands_in_a_finaliser_still_ends_serve() -> None:
    """serve's SIGTERM handler may run inside a weakref callback (a garbage collection while
    uvicorn starts): an exception raised there is ignored, so SystemExit left serve running,
    deaf to the SIGTERM it had swallowed (a CI run's SIGTERM test waited 40 s). The handler
    ends the process itself."""
    code = textwrap.dedent(
        """
        import os, signal, weakref
        from app.cli.service import _exit_on_sigterm
        _exit_on_sigterm(None)
        class Thing: pass
        thing = Thing()
        ref = weakref.ref(thing, lambda _: os.kill(os.getpid(), signal.SIGTERM))
        del thing
        print("serve ran on", flush=True)
        """
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=False
    )
    assert "serve ran on" not in done.stdout
    assert done.returncode == 128 + signal.SIGTERM, done.stderr
