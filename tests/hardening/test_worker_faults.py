"""Worker faults: real ``legpress worker`` processes killed mid-fit, stopped, and a database
restart under them; every job still ends done exactly once with one result row.

The jobs are made through the app in this process (the uploads enqueue them on the real
SqliteHuey file); the workers are subprocesses sharing the data directory. Short heartbeat,
staleness and reaper intervals (``LEGPRESS_JOB_*``, ``LEGPRESS_REAPER_INTERVAL_S``) make a
killed worker's job come back within seconds.
"""

from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import time

import pytest
from sqlalchemy import create_engine, text
from sqlalchemy.exc import OperationalError

from app.main import create_app
from app.migrate import upgrade
from tests.hardening.conftest import (
    FIGURES,
    children,
    free_port,
    kill_group,
    make_settings,
    make_team,
    service_env,
    start_process,
    stop_process,
    upload,
    wait_until,
)

FAST_REAPING = {
    "job_heartbeat_s": 0.25,
    "job_stale_after_s": 1.0,
    "reaper_interval_s": 1,
    "job_max_attempts": 100,
    "worker_processes": 1,
}
KILLS = 20


class Jobs:
    """The fit jobs' rows, read with plain SQL (the test's own connection)."""

    def __init__(self, url: str) -> None:
        self.engine = create_engine(url, pool_pre_ping=True)

    def rows(self) -> list[tuple]:
        for _ in range(100):
            try:
                with self.engine.connect() as conn:
                    return conn.execute(
                        text(
                            "SELECT j.id, j.status, j.attempts, "
                            "(SELECT count(*) FROM fit_results r WHERE r.job_id = j.id) "
                            "FROM fit_jobs j ORDER BY j.id"
                        )
                    ).all()
            except OperationalError:  # the database is restarting
                time.sleep(0.2)
        raise AssertionError("the database did not come back")

    def running(self, seen: set[tuple[int, int]] = frozenset()) -> tuple | None:
        """A job some worker is fitting now (not one of the ``seen`` (id, attempt) pairs)."""
        return next(
            (r for r in self.rows() if r[1] == "running" and r[3] == 0 and r[:3:2] not in seen),
            None,
        )

    def all_done(self) -> bool:
        rows = self.rows()
        return bool(rows) and all(r[1] == "done" for r in rows)

    def assert_each_done_once(self) -> list[tuple]:
        rows = self.rows()
        assert rows, "no fit jobs were made"
        assert [r for r in rows if r[1] != "done" or r[3] != 1] == [], rows
        with self.engine.connect() as conn:
            results = conn.execute(text("SELECT count(*) FROM fit_results")).scalar_one()
            statuses = conn.execute(text("SELECT DISTINCT fit_status FROM test_sessions")).all()
        assert results == len(rows)
        assert [s for (s,) in statuses] == ["done"]
        return rows

    def dispose(self) -> None:
        self.engine.dispose()


def _make_jobs(tmp_path: pathlib.Path, url: str, recordings, n_sessions: int):
    """A team with ``n_sessions`` sessions, one upload each (one queued fit job each)."""
    settings = make_settings(tmp_path, url, **FAST_REAPING)
    app = create_app(settings)
    team = make_team(app, "Faults")
    api = team.api
    machine = api.post("/api/v1/machines", json={"name": "Sled"}).json()["id"]
    athlete = api.post(
        "/api/v1/athletes",
        json={"name": "Kim", "anthropometrics": {"measured_on": "2026-01-01", "body_mass_kg": 80}},
    ).json()["id"]
    load = sorted(recordings)[1]
    sessions = []
    for day in range(n_sessions):
        sid = api.post(
            "/api/v1/sessions",
            json={
                "athlete_id": athlete,
                "machine_id": machine,
                "test_date": f"2026-02-{day + 1:02d}",
            },
        ).json()["id"]
        assert upload(api, sid, recordings[load], load).status_code == 201
        sessions.append(sid)
    return app, team, settings, sessions


def _worker(settings, log: pathlib.Path) -> subprocess.Popen:
    return start_process(["worker"], service_env(settings, **FAST_REAPING), log)


def _log_tail(log: pathlib.Path) -> str:
    return log.read_text(errors="replace")[-3000:] if log.exists() else ""


@pytest.mark.slow
def test_sigkill_mid_fit_again_and_again(tmp_path, recordings) -> None:
    """SIGKILL the worker mid-fit >= 20 times (its fit process, or the whole ``legpress worker``
    and start it again): every job ends done once, with one result row."""
    url = f"sqlite:///{tmp_path / 'legpress.db'}"
    upgrade(url)
    app, team, settings, sessions = _make_jobs(tmp_path, url, recordings, n_sessions=8)
    jobs = Jobs(url)
    log = tmp_path / "worker.log"
    worker = _worker(settings, log)
    kills = {"fit process": 0, "whole worker": 0}
    cut: set[tuple[int, int]] = set()  # (job id, attempt) of every fit cut
    try:
        while sum(kills.values()) < KILLS:
            if not any(r[1] in ("queued", "running") for r in jobs.rows()):
                # Every job is done: ask for more fits (a coach's re-fit) to keep killing.
                for sid in sessions:
                    assert team.api.post(f"/api/v1/sessions/{sid}/fit").status_code == 202
            job_id, _status, attempts, _n = wait_until(
                lambda: jobs.running(cut), timeout=90, interval=0.02, what="a worker to start a fit"
            )
            whole = sum(kills.values()) % 4 == 3  # every fourth kill takes the consumer too
            if whole:
                kill_group(worker)
            else:
                for pid in children(worker.pid):
                    os.kill(pid, signal.SIGKILL)
            # Counted only if the fit was really cut: still running, same attempt, no result.
            row = next(r for r in jobs.rows() if r[0] == job_id)
            if row[1] == "running" and row[2] == attempts and row[3] == 0:
                cut.add((job_id, attempts))
                kills["whole worker" if whole else "fit process"] += 1
            if whole:
                worker = _worker(settings, log)
        wait_until(jobs.all_done, timeout=120, interval=0.2, what="every job to end done")
        rows = jobs.assert_each_done_once()
        assert sum(r[2] for r in rows) >= len(rows) + KILLS  # the cut attempts are counted
        assert worker.poll() is None, "the consumer itself died: " + _log_tail(log)
    except BaseException:
        print(_log_tail(log))
        raise
    finally:
        stop_process(worker)
        jobs.dispose()
        app.state.db.dispose()
    FIGURES["worker SIGKILLs mid-fit survived"] += sum(kills.values())
    print(f"kills survived: {kills}; jobs: {len(rows)}, attempts: {sum(r[2] for r in rows)}")


@pytest.mark.slow
def test_sigterm_lets_the_running_fit_finish_or_hands_it_back(tmp_path, recordings) -> None:
    url = f"sqlite:///{tmp_path / 'legpress.db'}"
    upgrade(url)
    app, _team, settings, _sessions = _make_jobs(tmp_path, url, recordings, n_sessions=3)
    jobs = Jobs(url)
    log = tmp_path / "worker.log"
    worker = _worker(settings, log)
    try:
        job_id = wait_until(jobs.running, timeout=90, interval=0.02, what="a fit to start")[0]
        worker.send_signal(signal.SIGTERM)  # the consumer only, as `docker stop` does
        assert worker.wait(timeout=60) == 0, _log_tail(log)
        status = next(r for r in jobs.rows() if r[0] == job_id)[1]
        # Finished, or back in the queue; never left "running" for a dead worker.
        assert status in ("done", "queued"), (status, _log_tail(log))
        assert children(worker.pid) == []
        worker = _worker(settings, log)
        wait_until(jobs.all_done, timeout=120, interval=0.2, what="every job to end done")
        jobs.assert_each_done_once()
    finally:
        stop_process(worker)
        jobs.dispose()
        app.state.db.dispose()
    print(f"SIGTERM during job {job_id}: it ended {status!r}")


def _pg_cluster() -> list[str]:
    version = sorted(os.listdir("/etc/postgresql"))[-1]
    return ["pg_ctlcluster", "--skip-systemctl-redirect", version, "main"]


def _pg_ready() -> bool:
    return subprocess.run(["pg_isready", "-q", "-h", "127.0.0.1", "-p", "5432"]).returncode == 0


def _ensure_pg_up() -> None:
    if not _pg_ready():
        subprocess.run([*_pg_cluster(), "start"], check=False)
    for _ in range(60):
        if _pg_ready():
            return
        time.sleep(0.5)


@pytest.mark.slow
@pytest.mark.postgres
def test_postgres_restart_during_work_loses_no_job(tmp_path, recordings, postgres_server_url):
    url = postgres_server_url
    engine = create_engine(url)
    with engine.begin() as conn:
        conn.execute(text("DROP SCHEMA public CASCADE"))
        conn.execute(text("CREATE SCHEMA public"))
    engine.dispose()
    upgrade(url)
    app, _team, settings, _sessions = _make_jobs(tmp_path, url, recordings, n_sessions=6)
    app.state.db.dispose()
    jobs = Jobs(url)
    log = tmp_path / "worker.log"
    worker = _worker(settings, log)
    try:
        wait_until(jobs.running, timeout=90, interval=0.02, what="a fit to start")
        restart = subprocess.run([*_pg_cluster(), "restart"], capture_output=True, text=True)
        assert restart.returncode == 0, restart.stderr
        wait_until(_pg_ready, timeout=60, interval=0.5, what="PostgreSQL to be back")
        wait_until(jobs.all_done, timeout=150, interval=0.3, what="every job to end done")
        rows = jobs.assert_each_done_once()
        assert worker.poll() is None, _log_tail(log)
    except BaseException:
        print(_log_tail(log))
        raise
    finally:
        stop_process(worker)
        _ensure_pg_up()
        jobs.dispose()
    print(f"PostgreSQL restarted under {len(rows)} jobs: all done once")
    FIGURES["PostgreSQL restarts survived"] += 1


def _alive(pid: int) -> bool:
    try:
        state = pathlib.Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.parametrize("stop", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_stopping_serve_stops_its_worker(tmp_path, stop: signal.Signals) -> None:
    """docker stop and systemd send SIGTERM, an OOM kill is SIGKILL: no orphaned worker."""
    settings = make_settings(tmp_path)
    upgrade(settings.effective_database_url)
    server = start_process(
        ["serve", "--port", str(free_port())], service_env(settings), tmp_path / "serve.log"
    )
    workers: list[int] = []
    try:
        workers = wait_until(lambda: children(server.pid), 60, what="serve's worker")
        wait_until(lambda: "serving on" in (tmp_path / "serve.log").read_text(), 60)
        os.kill(server.pid, stop)  # serve alone, not its process group
        server.wait(timeout=40)
        wait_until(
            lambda: not any(_alive(w) for w in workers), 40, what=f"worker {workers} to stop"
        )
    finally:
        kill_group(server)
        for pid in filter(_alive, workers):
            os.kill(pid, signal.SIGKILL)
    FIGURES["serve stops (SIGTERM, SIGKILL) without an orphaned worker"] += 1
