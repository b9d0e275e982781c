"""The app's errors: the use cases', each with the HTTP status it maps to, and the others'.

Every error the app raises derives from :class:`AppError`, never from the engine's
``LegpressError``: an engine error says the science refused an input, an app error
that the service did. The API turns a :class:`ServiceError` into
``{"error": {"code", "message", "field"}}``; the web pages show the message next
to the form field it names.
"""

from __future__ import annotations


class AppError(Exception):
    """Base class of the app's errors: the message is for a person, and says why."""


class UnfittableSessionError(AppError):
    """A session the worker cannot fit: an input is missing (the message says which)."""


class ServiceError(AppError):
    """Base class: ``message`` is for the user; ``field`` names the input at fault, if any."""

    status_code = 400
    code = "bad_request"

    def __init__(self, message: str, *, field: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.field = field


class NotFoundError(ServiceError):
    status_code = 404
    code = "not_found"


class ConflictError(ServiceError):
    status_code = 409
    code = "conflict"


class InvalidError(ServiceError):
    status_code = 422
    code = "invalid"


class PayloadTooLargeError(ServiceError):
    status_code = 413
    code = "payload_too_large"


class NotAuthenticatedError(ServiceError):
    status_code = 401
    code = "not_authenticated"


class ForbiddenError(ServiceError):
    status_code = 403
    code = "forbidden"


class TooManyRequestsError(ServiceError):
    status_code = 429
    code = "too_many_requests"

    def __init__(self, message: str, *, retry_after_s: int) -> None:
        super().__init__(message)
        self.retry_after_s = retry_after_s
