"""app.core holds what every resource shares (issue 13, item 6), and nothing is left behind.

The settings, the database, the errors and the request's database session live in
``app.core``; the old modules are gone rather than kept as re-exports, and the database
dependency has left ``app.auth``.
"""

from __future__ import annotations

import importlib.util

import app.auth
from app.core import config, db, deps, errors


def test_settings_database_errors_and_the_request_session_live_in_app_core():
    assert config.Settings.__module__ == "app.core.config"
    assert db.Database.__module__ == "app.core.db"
    assert errors.AppError.__module__ == "app.core.errors"
    assert deps.get_db.__module__ == "app.core.deps"


def test_the_old_modules_are_gone_and_auth_keeps_no_database_dependency():
    for old in ("app.db", "app.config", "app.services.errors"):
        assert importlib.util.find_spec(old) is None, old
    assert not hasattr(app.auth, "get_db")
    assert app.auth.DbSession is deps.DbSession  # auth's own dependencies take the session
