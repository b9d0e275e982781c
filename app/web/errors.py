"""Errors on pages: a service error becomes a page in words, never a traceback or JSON.

The pages' routes use :class:`PageRoute`, which renders a
:class:`~app.core.errors.ServiceError` (e.g. an id of another team: 404)
as the ``error.html`` page with the error's status and message. Redirects
(``HTTPException`` with a ``Location``) pass through untouched.
"""

from __future__ import annotations

from collections.abc import Callable, Coroutine
from typing import Any

from fastapi import Request, Response
from fastapi.routing import APIRoute

from app.core.errors import ServiceError
from app.web.templating import render

TITLES = {
    400: "This request cannot be done",
    401: "Log in first",
    403: "Not allowed",
    404: "Not found",
    409: "Conflict",
    413: "Too large",
    422: "Check the input",
    429: "Too many attempts",
    500: "Something went wrong",
}


def error_page(request: Request, exc: ServiceError) -> Response:
    status = exc.status_code
    context = {"title": TITLES.get(status, "Error"), "message": exc.message, "status": status}
    return render(request, "error.html", context, status_code=status)


def unexpected_error_page(request: Request, message: str) -> Response:
    """The page of an unexpected error (500); it reads nothing, not even the session."""
    context = {"title": TITLES[500], "message": message, "status": 500}
    return render(request, "error.html", context, status_code=500)


class PageRoute(APIRoute):
    """An HTML route whose service errors are shown as an error page."""

    def get_route_handler(self) -> Callable[[Request], Coroutine[Any, Any, Response]]:
        handler = super().get_route_handler()

        async def handle(request: Request) -> Response:
            try:
                return await handler(request)
            except ServiceError as exc:
                return error_page(request, exc)

        return handle
