"""Backup and restore of the embedded SQLite database (SQLite's online backup API).

PostgreSQL deployments use ``pg_dump -Fc`` / ``pg_restore --clean`` (see the README).
"""

from __future__ import annotations

import pathlib
import sqlite3

from sqlalchemy.engine import make_url

from app.core.config import Settings
from app.core.errors import AppError

PG_HINT = (
    "backup and restore here are for the embedded SQLite database; for PostgreSQL use "
    "'pg_dump -Fc \"$URL\" > legpress.dump' and 'pg_restore --clean -d \"$URL\" legpress.dump'"
)


class BackupError(AppError):
    """A backup or restore that cannot be done (the message says why)."""


def _sqlite_path(settings: Settings) -> pathlib.Path:
    url = make_url(settings.effective_database_url)
    if url.get_backend_name() != "sqlite" or not url.database:
        raise BackupError(PG_HINT)
    return pathlib.Path(url.database)


def backup_sqlite(settings: Settings, target: pathlib.Path) -> None:
    """Copy the live database to ``target`` (consistent even while the app writes)."""
    source_path = _sqlite_path(settings)
    if not source_path.exists():
        raise BackupError(f"no database at {source_path}: run 'legpress migrate' first")
    if target.exists():
        raise BackupError(f"{target} exists already; choose a new file name")
    target.parent.mkdir(parents=True, exist_ok=True)
    source = sqlite3.connect(source_path)
    dest = sqlite3.connect(target)
    try:
        source.backup(dest)
    finally:
        dest.close()
        source.close()


def restore_sqlite(settings: Settings, backup: pathlib.Path) -> None:
    """Replace the database with ``backup`` after checking that it is a legpress database."""
    target_path = _sqlite_path(settings)
    source = sqlite3.connect(f"file:{backup}?mode=ro", uri=True)
    try:
        ok = source.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        tables = {r[0] for r in source.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    except sqlite3.DatabaseError:
        raise BackupError(f"{backup} is not a SQLite database") from None
    if not ok or "alembic_version" not in tables or "test_sessions" not in tables:
        source.close()
        raise BackupError(f"{backup} is not a legpress backup (or it is damaged)")
    target_path.parent.mkdir(parents=True, exist_ok=True)
    dest = sqlite3.connect(target_path)
    try:
        source.backup(dest)
    finally:
        dest.close()
        source.close()
