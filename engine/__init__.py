"""legpress engine: the science, as pure functions over numpy arrays.

The engine never imports the app (``app``), a database, the web framework or
the worker; ``tests/test_import_contract.py`` enforces it.
"""

from engine.errors import (
    FitError,
    LegpressError,
    LiftFailedError,
    ModelError,
    RecordingError,
    SolverError,
)

__all__ = [
    "FitError",
    "LegpressError",
    "LiftFailedError",
    "ModelError",
    "RecordingError",
    "SolverError",
]
