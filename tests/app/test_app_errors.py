"""The app's errors are its own: each derives from AppError, none from the engine's LegpressError.

An engine error says the science refused an input, an app error that the service did
(issue 13, item 6). Every app module is imported and every exception class it defines
is checked, so a new error that borrows the engine's base fails here.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import app
from app.backup import BackupError
from app.cli.service import CommandError
from app.core.errors import AppError, ServiceError, UnfittableSessionError
from engine.errors import LegpressError


def _app_exceptions() -> dict[str, type[BaseException]]:
    found = {}
    for info in pkgutil.walk_packages(app.__path__, prefix="app."):
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            defined_here = inspect.isclass(obj) and obj.__module__ == module.__name__
            if defined_here and issubclass(obj, BaseException):
                found[f"{module.__name__}.{name}"] = obj
    return found


def test_every_app_error_derives_from_app_error_and_none_from_the_engines():
    errors = _app_exceptions()
    assert {BackupError, CommandError, ServiceError, UnfittableSessionError} <= set(errors.values())
    assert [name for name, cls in errors.items() if issubclass(cls, LegpressError)] == []
    assert [name for name, cls in errors.items() if not issubclass(cls, AppError)] == []
