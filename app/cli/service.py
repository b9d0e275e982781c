"""Service commands: serve, worker, migrate, create-coach, create-token, demo, backup, restore."""

from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import sys
import threading
import time
from typing import TYPE_CHECKING

import click

from app.cli import tls
from app.core.errors import AppError

if TYPE_CHECKING:
    from app.core.config import Settings


class CommandError(AppError):
    """A service command that cannot do what was asked (the message says why)."""


def _settings():
    from pydantic import ValidationError

    from app.core.config import Settings

    try:
        return Settings()
    except ValidationError as exc:
        raise CommandError(
            "; ".join(str(e["msg"]).removeprefix("Value error, ") for e in exc.errors())
        ) from None


def _migrate(settings) -> None:
    from sqlalchemy.exc import OperationalError

    from app.migrate import upgrade

    try:
        upgrade(settings.effective_database_url)
    except OperationalError as exc:
        raise CommandError(
            f"cannot reach the database ({exc.orig}); check LEGPRESS_DATABASE_URL"
        ) from None


@click.command()
@click.option("--host", default="127.0.0.1", show_default=True, help="address to listen on")
@click.option(
    "--port",
    default=8000,
    show_default=True,
    type=click.IntRange(1, 65535),
    help="port to listen on",
)
@click.option(
    "--workers",
    default=None,
    type=int,
    help="fit worker processes (default: LEGPRESS_WORKER_PROCESSES)",
)
@click.option("--no-worker", is_flag=True, help="run the web app only (workers run elsewhere)")
@click.option(
    "--web-processes",
    default=None,
    type=click.IntRange(1, 64),
    help="web server processes (default: LEGPRESS_WEB_PROCESSES)",
)
@click.option(
    "--https",
    is_flag=True,
    help="serve over TLS (a phone's motion sensors need it): with --certfile/--keyfile, or a "
    "self-signed certificate made and kept in DATA_DIR/tls",
)
@click.option(
    "--certfile",
    type=click.Path(dir_okay=False, path_type=pathlib.Path),
    help="PEM certificate (chain) to serve; implies --https",
)
@click.option(
    "--keyfile",
    type=click.Path(dir_okay=False, path_type=pathlib.Path),
    help="its unencrypted PEM private key",
)
def serve(
    host: str,
    port: int,
    workers: int | None,
    no_worker: bool,
    web_processes: int | None,
    https: bool,
    certfile: pathlib.Path | None,
    keyfile: pathlib.Path | None,
) -> None:
    """Migrate the database, then run the web app and a fit worker together."""
    import uvicorn

    settings = _settings()
    certificate = _certificate(settings, host, https, certfile, keyfile)
    _check_port_free(host, port)
    _migrate(settings)
    worker = None if no_worker else WorkerSupervisor(workers)
    if worker is not None:
        worker.start()
    _exit_on_sigterm(worker)
    scheme = "https" if certificate is not None else "http"
    click.echo(
        f"legpress: serving on {scheme}://{host}:{port}  (API docs: {scheme}://{host}:{port}/docs)"
    )
    if certificate is not None:
        _tell_about_the_certificate(certificate, host, port)
    click.echo(f"legpress: database {_redacted(settings.effective_database_url)}", err=True)
    try:
        uvicorn.run(
            "app.main:create_app",
            factory=True,
            host=host,
            port=port,
            log_level="warning",
            access_log=False,
            # X-Forwarded-For only from the configured proxies: believed from anyone (uvicorn
            # trusts loopback by default), one guesser could pose as many login addresses
            proxy_headers=bool(settings.forwarded_allow_ips.strip()),
            forwarded_allow_ips=settings.forwarded_allow_ips.strip() or None,
            workers=web_processes or settings.web_processes,
            ssl_certfile=None if certificate is None else str(certificate.certfile),
            ssl_keyfile=None if certificate is None else str(certificate.keyfile),
        )
    finally:
        if worker is not None:
            worker.stop()


def _certificate(
    settings: Settings,
    host: str,
    https: bool,
    certfile: pathlib.Path | None,
    keyfile: pathlib.Path | None,
) -> tls.Certificate | None:
    """The certificate to serve (None: plain HTTP); the user's where given, else self-signed."""
    if (certfile is None) != (keyfile is None):
        raise CommandError("give both --certfile and --keyfile, or neither (a self-signed one)")
    if certfile is not None and keyfile is not None:
        return tls.user_certificate(certfile, keyfile)
    return tls.self_signed_certificate(settings.data_dir, host) if https else None


def _tell_about_the_certificate(certificate: tls.Certificate, host: str, port: int) -> None:
    """Where a phone on the same network opens the app, and what its browser will show."""
    address = tls.network_address() if host in ("0.0.0.0", "::") else None
    if address is not None:
        click.echo(f"legpress: from a phone on this network open https://{address}:{port}/record")
    elif host in ("127.0.0.1", "localhost", "::1"):
        click.echo(
            "legpress: only this machine can reach it; --host 0.0.0.0 lets a phone on the "
            "network in",
            err=True,
        )
    if certificate.self_signed:
        click.echo(
            f"legpress: self-signed certificate {certificate.certfile} (SHA-256 "
            f"{certificate.sha256}): the browser warns once; check the fingerprint, then go on",
            err=True,
        )


def _check_port_free(host: str, port: int) -> None:
    """Refuse a port another process listens on, with a message that says what to do.

    The probe binds as uvicorn does, with SO_REUSEADDR: the TIME-WAIT sockets a crashed
    server leaves behind (for about 60 s) do not stop a supervisor's restart, while a
    listening socket on the port still does.
    """
    import socket

    with socket.socket() as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind((host, port))
        except OSError as exc:
            raise CommandError(
                f"cannot listen on {host}:{port} ({exc.strerror}); is legpress already running? "
                "Choose another port with --port"
            ) from None


def _exit_on_sigterm(worker: WorkerSupervisor | None) -> None:
    """On SIGTERM (docker stop, systemd, kill) stop the worker, then end ``serve``.

    uvicorn catches SIGTERM, shuts down, then raises the signal again under the handler it
    found; the default handler would end this process on the spot and orphan the worker.
    The handler does the stopping itself rather than raise SystemExit: a signal arriving
    while uvicorn starts can land in a weakref callback or a finaliser, where Python
    ignores an exception, and ``serve`` would have run on, deaf to the SIGTERM it swallowed.
    """
    stopping = threading.Event()

    def stop_and_exit(*_: object) -> None:
        if worker is not None and not stopping.is_set():  # a second SIGTERM: exit now
            stopping.set()
            worker.stop()
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(128 + signal.SIGTERM)

    signal.signal(signal.SIGTERM, stop_and_exit)


class WorkerSupervisor:
    """Keeps ``serve``'s fit worker (a ``legpress worker`` process) running.

    A watcher thread starts the worker, waits on it and starts a new one whenever it ends
    while ``serve`` runs (a worker killed by SIGKILL, the OOM killer, a crash), after a
    pause that doubles while the worker keeps dying at once. The worker gets SIGTERM when
    the watcher thread ends, so also when ``serve`` dies, even by SIGKILL
    (``PR_SET_PDEATHSIG``), and its own workers and scheduler die with it
    (:func:`app.sessions.tasks.run_consumer`): no process outlives its parent.
    """

    FIRST_PAUSE_S = 0.5
    MAX_PAUSE_S = 30.0
    #: A worker that ran this long was healthy: the next restart waits the first pause again.
    HEALTHY_RUN_S = 60.0

    def __init__(self, workers: int | None) -> None:
        self.args = ["worker"] + ([f"--workers={workers}"] if workers else [])
        self.process: subprocess.Popen[bytes] | None = None
        self.restarts = 0
        self._stopping = threading.Event()
        self._started = threading.Event()
        self._thread = threading.Thread(
            target=self._watch, name="legpress-worker-watch", daemon=True
        )

    def start(self) -> None:
        self._thread.start()
        self._started.wait()

    def stop(self) -> None:
        """Stop watching, then stop the worker (SIGTERM: a running fit finishes first)."""
        self._stopping.set()
        self._thread.join()
        if self.process is not None:
            _stop(self.process)

    def _spawn(self) -> subprocess.Popen[bytes]:
        from app.sessions.tasks import die_with_parent

        code = f"from app.cli import main; main({self.args!r})"
        serve_pid = os.getpid()

        def in_the_child() -> None:
            die_with_parent(signal.SIGTERM)
            if os.getppid() != serve_pid:  # serve died before the prctl
                os._exit(1)

        return subprocess.Popen(
            [sys.executable, "-c", code], env=os.environ.copy(), preexec_fn=in_the_child
        )

    def _watch(self) -> None:
        pause = self.FIRST_PAUSE_S
        while True:
            started = time.monotonic()
            self.process = self._spawn()
            self._started.set()
            while self.process.poll() is None:
                if self._stopping.wait(0.2):
                    return
            if self._stopping.is_set():
                return
            ran = time.monotonic() - started
            pause = self.FIRST_PAUSE_S if ran > self.HEALTHY_RUN_S else pause
            click.echo(
                f"legpress: the fit worker {self.process.pid} ended (exit status "
                f"{self.process.returncode}) after {ran:.0f} s; starting another in "
                f"{pause:.1f} s",
                err=True,
            )
            if self._stopping.wait(pause):
                return
            pause = min(2 * pause, self.MAX_PAUSE_S)
            self.restarts += 1


def _stop(process: subprocess.Popen[bytes]) -> None:
    if process.poll() is None:
        process.send_signal(signal.SIGTERM)
        try:
            process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def _redacted(url: str) -> str:
    from sqlalchemy.engine import make_url

    return make_url(url).render_as_string(hide_password=True)


@click.command()
@click.option("--workers", default=None, type=int, help="worker processes (default: setting)")
def worker(workers: int | None) -> None:
    """Run fit workers (a Huey consumer) until SIGTERM or Ctrl-C."""
    import logging

    from app.sessions.tasks import run_consumer

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    settings = _settings()
    queue = f"Redis {settings.redis_url}" if settings.redis_url else str(settings.huey_sqlite_path)
    click.echo(f"legpress: fit worker on {queue}", err=True)
    run_consumer(settings, workers=workers)


@click.command()
def migrate() -> None:
    """Bring the database schema up to date (Alembic)."""
    settings = _settings()
    _migrate(settings)
    click.echo(f"legpress: database {_redacted(settings.effective_database_url)} is up to date")


@click.command("create-coach")
@click.option("--team", "team_name", required=True, help="team name (created if new)")
@click.option("--email", required=True, help="the coach's e-mail (their login)")
@click.option("--name", default="", help="the coach's name")
@click.option(
    "--role",
    type=click.Choice(["owner", "coach"]),
    default=None,
    help="default: owner of a new team",
)
@click.option("--password-stdin", is_flag=True, help="read the password from standard input")
def create_coach(
    team_name: str, email: str, name: str, role: str | None, password_stdin: bool
) -> None:
    """Create a coach account in a team."""
    from app.accounts import service as account_service
    from app.core.db import Database
    from app.core.errors import ServiceError as UseCaseError

    settings = _settings()
    if password_stdin:
        password = sys.stdin.readline().rstrip("\r\n")
    else:
        password = click.prompt("Password", hide_input=True, confirmation_prompt=True)
    database = Database.from_settings(settings)
    try:
        with database.write() as db:
            team = account_service.get_or_create_team(db, team_name)
            coach = account_service.create_coach(
                db, team=team, email=email, password=password, name=name, role=role
            )
            summary = f"coach {coach.email} ({coach.role}) in team {team.name!r}"
    except UseCaseError as exc:
        raise CommandError(exc.message) from None
    finally:
        database.dispose()
    click.echo(f"legpress: created {summary}")


@click.command("create-token")
@click.option("--team", "team_name", required=True, help="the team the token reads and writes")
@click.option("--name", required=True, help="a name for the token (e.g. the tool using it)")
def create_token(team_name: str, name: str) -> None:
    """Create an API token for a team; it is printed once."""
    from sqlalchemy import select

    from app.core.db import Database
    from app.core.errors import ServiceError as UseCaseError
    from app.models import Team
    from app.tokens import service as token_service

    settings = _settings()
    database = Database.from_settings(settings)
    try:
        with database.write() as db:
            team = db.scalar(select(Team).where(Team.name == team_name))
            if team is None:
                raise CommandError(f"no team named {team_name!r}; create a coach in it first")
            _row, raw = token_service.create_api_token(db, settings, team_id=team.id, name=name)
    except UseCaseError as exc:
        raise CommandError(exc.message) from None
    finally:
        database.dispose()
    click.echo(raw)
    click.echo(
        "legpress: store this token now; it is not shown again "
        "(send it as 'Authorization: Bearer <token>')",
        err=True,
    )


@click.command()
@click.option("--fit/--no-fit", default=True, show_default=True, help="fit the sessions now")
@click.option("--athletes", type=click.IntRange(1, 12), default=12, help="seed fewer (quicker)")
def demo(fit: bool, athletes: int) -> None:
    """Seed the demo team (idempotent): athletes, a 12-week plan, recordings, fits."""
    from app.demo import DEMO_EMAIL, DEMO_PASSWORD, seed_demo

    settings = _settings()
    _migrate(settings)
    report = seed_demo(
        settings,
        fit=fit,
        athletes=athletes,
        progress=lambda m: click.echo(f"legpress: {m}", err=True),
    )
    click.echo(f"legpress: {report}")
    click.echo(f"legpress: log in as {DEMO_EMAIL} with password {DEMO_PASSWORD}")


@click.command()
@click.option("--team", "team_name", default=None, help="one team only (default: every team)")
def reprocess(team_name: str | None) -> None:
    """Find the reps again in every stored recording with this version's analysis; re-fit.

    The fits go on the queue: a running `legpress serve` or `legpress worker` does them.
    """
    from sqlalchemy import select

    from app.core.db import Database
    from app.models import Team
    from app.sessions.reprocessing import reprocess_recordings
    from app.sessions.tasks import fit_enqueuer, pooled_enqueuer

    settings = _settings()
    _migrate(settings)
    database = Database.from_settings(settings, on_fit_jobs=fit_enqueuer(settings))
    database.on_pooled_fits = pooled_enqueuer(settings)
    try:
        team_id = None
        if team_name is not None:
            with database.read() as db:
                team_id = db.scalar(select(Team.id).where(Team.name == team_name))
            if team_id is None:
                raise CommandError(f"no team named {team_name!r}")
        report = reprocess_recordings(database, team_id=team_id)
    finally:
        database.dispose()
    for problem in report.problems:
        click.echo(f"legpress: {problem}", err=True)
    click.echo(f"legpress: {report}")
    if report.problems:
        raise CommandError(
            f"{len(report.problems)} sessions could not be re-analysed (listed above); "
            "their stored reps and fits are unchanged"
        )


@click.command()
@click.argument("path", type=click.Path(dir_okay=False, path_type=pathlib.Path))
def backup(path: pathlib.Path) -> None:
    """Copy the SQLite database to PATH while the app runs (SQLite online backup)."""
    from app.backup import backup_sqlite

    settings = _settings()
    backup_sqlite(settings, path)
    click.echo(f"legpress: backed up to {path}")


@click.command()
@click.argument("path", type=click.Path(exists=True, dir_okay=False, path_type=pathlib.Path))
@click.option("--yes", is_flag=True, help="replace the current database without asking")
def restore(path: pathlib.Path, yes: bool) -> None:
    """Replace the SQLite database with the backup at PATH (stop the app first)."""
    from app.backup import restore_sqlite

    settings = _settings()
    if not yes:
        click.confirm("Replace the current database with this backup?", abort=True)
    restore_sqlite(settings, path)
    click.echo(f"legpress: restored from {path}")
