"""The service commands as real subprocesses, and `legpress serve` over loopback."""

from __future__ import annotations

import os
import pathlib
import signal
import socket
import subprocess
import sys
import time
import uuid

import httpx
import pytest

LEGPRESS = pathlib.Path(sys.executable).with_name("legpress")


def _env(tmp_path: pathlib.Path, **extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("LEGPRESS_")}
    return env | {
        "LEGPRESS_DATA_DIR": str(tmp_path / "data"),
        "LEGPRESS_HUEY_NAME": f"cli-{uuid.uuid4().hex[:8]}",
        "LEGPRESS_COOKIE_SECURE": "false",
        **extra,
    }


def _run(env: dict[str, str], *args: str, stdin: str | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(LEGPRESS), *args], env=env, input=stdin, capture_output=True, text=True, timeout=120
    )


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_accounts_tokens_backup_restore(tmp_path: pathlib.Path) -> None:
    env = _env(tmp_path)
    assert _run(env, "migrate").returncode == 0
    made = _run(
        env,
        "create-coach",
        "--team",
        "Club",
        "--email",
        "c@club.org",
        "--password-stdin",
        stdin="a long enough password\n",
    )
    assert made.returncode == 0, made.stderr
    assert "owner" in made.stdout
    dup = _run(
        env,
        "create-coach",
        "--team",
        "Club",
        "--email",
        "C@club.org",
        "--password-stdin",
        stdin="a long enough password\n",
    )
    assert dup.returncode == 2 and dup.stderr.count("\n") == 1 and "exists" in dup.stderr
    short = _run(
        env,
        "create-coach",
        "--team",
        "Club",
        "--email",
        "d@club.org",
        "--password-stdin",
        stdin="short\n",
    )
    assert short.returncode == 2 and "10 characters" in short.stderr

    token = _run(env, "create-token", "--team", "Club", "--name", "sheet")
    assert token.returncode == 0 and token.stdout.strip().startswith("lp_")
    assert "not shown again" in token.stderr
    missing = _run(env, "create-token", "--team", "Nope", "--name", "x")
    assert missing.returncode == 2 and "no team named" in missing.stderr

    backup = tmp_path / "backup.db"
    assert _run(env, "backup", str(backup)).returncode == 0
    _run(
        env,
        "create-coach",
        "--team",
        "Club",
        "--email",
        "later@club.org",
        "--password-stdin",
        stdin="a long enough password\n",
    )
    restored = _run(env, "restore", str(backup), "--yes")
    assert restored.returncode == 0, restored.stderr
    # After the restore the later account is gone and the first is there.
    again = _run(
        env,
        "create-coach",
        "--team",
        "Club",
        "--email",
        "later@club.org",
        "--password-stdin",
        stdin="a long enough password\n",
    )
    assert again.returncode == 0, again.stderr
    not_db = tmp_path / "x.db"
    not_db.write_text("hello")
    bad = _run(env, "restore", str(not_db), "--yes")
    assert bad.returncode == 2 and "not a" in bad.stderr


def test_a_port_out_of_range_is_refused_in_one_line(tmp_path: pathlib.Path) -> None:
    result = _run(_env(tmp_path), "serve", "--port", "8121212")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.count("\n") == 1 and "--port" in result.stderr, result.stderr


def test_production_without_a_secret_refuses_to_start(tmp_path: pathlib.Path) -> None:
    result = _run(_env(tmp_path, LEGPRESS_ENV="production"), "serve", "--port", "1")
    assert result.returncode == 2
    assert "LEGPRESS_SECRET_KEY" in result.stderr and "Traceback" not in result.stderr


@pytest.mark.timeout(180)
def test_serve_runs_web_and_worker_over_loopback(tmp_path: pathlib.Path, recordings) -> None:
    env = _env(tmp_path)
    port = _free_port()
    server = subprocess.Popen(
        [str(LEGPRESS), "serve", "--port", str(port)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    base = f"http://127.0.0.1:{port}"
    try:
        assert f"http://127.0.0.1:{port}" in server.stdout.readline()
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            try:
                if httpx.get(f"{base}/healthz", timeout=2).status_code == 200:
                    break
            except httpx.TransportError:
                time.sleep(0.3)
        made = _run(
            env,
            "create-coach",
            "--team",
            "Live",
            "--email",
            "l@live.org",
            "--password-stdin",
            stdin="a long enough password\n",
        )
        assert made.returncode == 0, made.stderr
        with httpx.Client(base_url=base, timeout=30) as client:
            login = client.post(
                "/api/v1/auth/login",
                json={"email": "l@live.org", "password": "a long enough password"},
            )
            assert login.status_code == 200
            headers = {"X-CSRF-Token": login.json()["csrf_token"]}
            machine = client.post("/api/v1/machines", json={"name": "Z"}, headers=headers).json()
            athlete = client.post(
                "/api/v1/athletes",
                json={"name": "A", "anthropometrics": {"body_mass_kg": 80}},
                headers=headers,
            ).json()
            session = client.post(
                "/api/v1/sessions",
                json={"athlete_id": athlete["id"], "machine_id": machine["id"]},
                headers=headers,
            ).json()
            load = sorted(recordings)[1]
            up = client.post(
                f"/api/v1/sessions/{session['id']}/recordings",
                files={"file": ("set.csv", recordings[load])},
                data={"load_kg": str(load)},
                headers=headers,
            )
            assert up.status_code == 201, up.text
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:
                fit = client.get(f"/api/v1/sessions/{session['id']}/fit").json()
                if fit["status"] in ("done", "failed"):
                    break
                time.sleep(0.3)
            assert fit["status"] == "done", fit
    finally:
        server.send_signal(signal.SIGINT)
        try:
            server.wait(timeout=30)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()


@pytest.mark.timeout(240)
def test_demo_seeds_fitted_data_once(tmp_path: pathlib.Path) -> None:
    import sqlite3

    env = _env(tmp_path)
    first = _run(env, "demo", "--athletes", "1")
    assert first.returncode == 0, first.stderr
    assert "15 recordings added, 5 sessions fitted" in first.stdout
    assert "coach@demo.legpress.local" in first.stdout and "password" in first.stdout
    second = _run(env, "demo", "--athletes", "1")
    assert second.returncode == 0, second.stderr
    assert "0 recordings added, 0 sessions fitted" in second.stdout
    db = sqlite3.connect(tmp_path / "data" / "legpress.db")
    try:
        statuses = db.execute(
            "SELECT fit_status, count(*) FROM test_sessions GROUP BY 1"
        ).fetchall()
        summary = db.execute("SELECT test_count, latest_session_id FROM athletes").fetchall()
    finally:
        db.close()
    assert statuses == [("done", 5)]
    assert summary[0][0] == 5 and summary[0][1] is not None


def test_serve_on_a_busy_port_says_so(tmp_path: pathlib.Path) -> None:
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        result = _run(_env(tmp_path), "serve", "--port", str(port))
    assert result.returncode == 2 and "--port" in result.stderr


@pytest.mark.timeout(180)
def test_reprocess_reanalyses_the_stored_files_and_names_what_it_cannot(
    tmp_path: pathlib.Path, recordings
) -> None:
    import sqlite3

    from app.core.config import Settings
    from app.main import create_app
    from tests.app.conftest import make_team, seed_session, upload

    env = _env(tmp_path)
    assert _run(env, "migrate").returncode == 0
    settings = Settings(env="test", data_dir=tmp_path / "data", huey_name=env["LEGPRESS_HUEY_NAME"])
    app = create_app(settings)
    team = make_team(app, "Club")
    ids = seed_session(team.api)
    second = team.api.post(
        "/api/v1/sessions",
        json={"athlete_id": ids["athlete_id"], "machine_id": ids["machine_id"]},
    )
    assert second.status_code == 201, second.text
    sessions = [ids["session_id"], second.json()["id"]]
    loads = sorted(recordings)
    for sid, load in zip(sessions, loads, strict=False):
        assert upload(team.api, sid, recordings[load], load).status_code == 201
    app.state.db.dispose()

    done = _run(env, "reprocess", "--team", "Club")
    assert done.returncode == 0, done.stderr
    assert "2 sessions re-analysed (2 recordings, reps 6 -> 6), their fits queued" in done.stdout

    db = sqlite3.connect(tmp_path / "data" / "legpress.db")
    try:
        with db:
            db.execute(
                "UPDATE recordings SET content = ? WHERE session_id = ?",
                (b"not a recording", sessions[0]),
            )
        reps_before = db.execute("SELECT id, peak_velocity_m_s FROM reps ORDER BY id").fetchall()
    finally:
        db.close()
    partial = _run(env, "reprocess")
    assert partial.returncode == 2 and "Traceback" not in partial.stderr
    assert f"test session {sessions[0]}: recording" in partial.stderr
    assert "1 sessions re-analysed" in partial.stdout and "1 left as they were" in partial.stdout
    db = sqlite3.connect(tmp_path / "data" / "legpress.db")
    try:
        kept = db.execute(
            "SELECT reps.id, reps.peak_velocity_m_s FROM reps JOIN recordings "
            "ON recordings.id = reps.recording_id WHERE recordings.session_id = ? ORDER BY reps.id",
            (sessions[0],),
        ).fetchall()
    finally:
        db.close()
    assert kept and set(kept) <= set(reps_before)  # the unreadable session is untouched

    unknown = _run(env, "reprocess", "--team", "Nobody")
    assert unknown.returncode == 2 and "no team named 'Nobody'" in unknown.stderr
