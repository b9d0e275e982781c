"""Errors raised by the engine.

Every error the engine raises on purpose derives from :class:`LegpressError`,
and its message is written for the person who can act on it (a coach, or a
developer calling the engine): it names the problem and what to do.
"""


class LegpressError(Exception):
    """Base class of every deliberate engine error."""


class ModelError(LegpressError):
    """A parameter set outside the model's domain (e.g. a negative mass)."""


class LiftFailedError(LegpressError):
    """The load is at or above the athlete's 1RM at the start angle: the knee cannot extend."""


class SolverError(LegpressError):
    """A numerical solver did not reach its tolerance."""


class RecordingError(LegpressError):
    """A recording that cannot be read or holds no usable lift."""


class FitError(LegpressError):
    """The inverse problem cannot be solved with the data given."""
