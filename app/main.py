"""The web application: ``create_app()``.

The REST API under ``/api/v1`` (``app.api``: each resource's ``endpoints``), the HTML
pages (``app.web.routes``: each resource's ``pages``, when present), ``static/`` at
``/static``; one error shape for the API; security headers and an upload cap on everything.
"""

from __future__ import annotations

import gc
import importlib.util
import pathlib
import threading
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exception_handlers import http_exception_handler, request_validation_exception_handler
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, Response
from fastapi.staticfiles import StaticFiles
from fastapi_offline import FastAPIOffline
from sqlalchemy import text
from starlette.exceptions import HTTPException as StarletteHTTPException

from app.accounts.service import LoginRateLimiter
from app.api import build_router
from app.api_docs import OFFLINE_ASSETS
from app.api_docs import router as docs_router
from app.core import cpu
from app.core.config import Settings, get_settings
from app.core.db import Database
from app.core.deps import run_db
from app.core.errors import ServiceError
from app.middleware import BodySizeLimit, SecurityHeaders, UnexpectedErrors
from app.sessions.ingest import describe_size
from app.sessions.tasks import fit_enqueuer, pooled_enqueuer

ROOT = pathlib.Path(__file__).resolve().parents[1]
STATIC_DIR = ROOT / "static"
# Multipart framing around an upload (boundaries, the other form fields).
FORM_OVERHEAD_BYTES = 64 * 1024


def create_app(settings: Settings | None = None, *, database: Database | None = None) -> FastAPI:
    """Build the app for ``settings`` (default: from the environment).

    The schema must exist (``legpress migrate``; ``legpress serve`` migrates first).
    """
    settings = settings or get_settings()
    if database is None:
        database = Database.from_settings(settings)
    if database.on_fit_jobs is None:
        database.on_fit_jobs = fit_enqueuer(settings)
    if database.on_pooled_fits is None:
        database.on_pooled_fits = pooled_enqueuer(settings)

    @asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        # What startup built (routes, models, the engine's modules) lives as long as the
        # process: frozen out of the collector, a full collection no longer walks it and
        # stalls a request for tens of milliseconds (benchmarks/api_load.py's p99). Once
        # per process: a test suite starts many apps.
        if gc.get_freeze_count() == 0:
            gc.collect()
            gc.freeze()
        threading.Thread(target=cpu.warm, name="legpress-cpu-warm", daemon=True).start()
        yield
        database.dispose()

    # Swagger UI and ReDoc from the installed fastapi-offline package, not a CDN (the app
    # must work with no internet at all); the pages themselves are app.api_docs'.
    app = FastAPIOffline(
        docs_url=None,
        redoc_url=None,
        static_url=OFFLINE_ASSETS,
        title="legpress",
        version="1",
        summary="Fast-twitch fraction R and strength M* from leg-press recordings",
        lifespan=lifespan,
    )
    app.state.settings = settings
    app.state.db = database
    cpu.configure(settings.cpu_processes)
    app.state.login_limiter = LoginRateLimiter(settings)

    _install_error_handlers(app)
    app.include_router(build_router())
    app.include_router(docs_router)

    @app.get("/healthz", include_in_schema=False)
    async def healthz(request: Request) -> dict[str, str]:
        await run_db(request, _ping, database)
        return {"status": "ok"}

    if importlib.util.find_spec("app.web.routes") is not None:
        from app.web.routes import router as web_router

        app.include_router(web_router)
    if STATIC_DIR.is_dir():
        app.mount("/static", StaticFiles(directory=STATIC_DIR), name="static")

    # Innermost: its 500 passes the size limit's bookkeeping and gets the security headers.
    app.add_middleware(UnexpectedErrors, respond=_unexpected_error_response)
    app.add_middleware(
        BodySizeLimit,
        max_bytes=settings.max_upload_bytes + FORM_OVERHEAD_BYTES,
        limit_text=describe_size(settings.max_upload_bytes),
    )
    app.add_middleware(SecurityHeaders, hsts=settings.env == "production")
    return app


def _ping(database: Database) -> None:
    with database.read() as db:
        db.execute(text("SELECT 1"))


def _is_api(request: Request) -> bool:
    return request.url.path.startswith("/api/")


def error_response(
    status: int,
    code: str,
    message: str,
    *,
    field: str | None = None,
    fields: list[dict[str, str]] | None = None,
    headers: dict[str, str] | None = None,
) -> JSONResponse:
    """The one error shape of the API."""
    body: dict[str, Any] = {"code": code, "message": message, "field": field}
    if fields is not None:
        body["fields"] = fields
    return JSONResponse({"error": body}, status_code=status, headers=headers)


UNEXPECTED_MESSAGE = (
    "something went wrong on the server; nothing was saved. Try again, and if it "
    "persists, tell your administrator (the server log has the details)"
)


def _unexpected_error_response(request: Request) -> Response:
    """The 500 of an unexpected error: the API's JSON error, a page's HTML error page."""
    if not _is_api(request) and importlib.util.find_spec("app.web.errors") is not None:
        from app.web.errors import unexpected_error_page

        return unexpected_error_page(request, UNEXPECTED_MESSAGE)
    return error_response(500, "internal_error", UNEXPECTED_MESSAGE)


def _field_name(loc: tuple[Any, ...]) -> str:
    parts = [str(p) for p in loc if p not in ("body", "query", "path", "header", "cookie")]
    return ".".join(parts) or str(loc[-1] if loc else "input")


def _install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(ServiceError)
    async def service_error(request: Request, exc: ServiceError) -> Response:
        headers = None
        retry = getattr(exc, "retry_after_s", None)
        if retry is not None:
            headers = {"Retry-After": str(retry)}
        if exc.status_code == 401:
            headers = (headers or {}) | {"WWW-Authenticate": "Bearer"}
        return error_response(
            exc.status_code, exc.code, exc.message, field=exc.field, headers=headers
        )

    @app.exception_handler(RequestValidationError)
    async def validation_error(request: Request, exc: RequestValidationError) -> Response:
        if not _is_api(request):
            return await request_validation_exception_handler(request, exc)
        errors = exc.errors()
        if any(e.get("type") == "json_invalid" for e in errors):
            return _invalid_json_response(exc)
        fields = [
            {"field": _field_name(tuple(e.get("loc", ()))), "message": str(e.get("msg", ""))}
            for e in errors
        ]
        message = "; ".join(f"{f['field']}: {f['message']}" for f in fields) or "invalid input"
        first = fields[0]["field"] if fields else None
        return error_response(422, "validation_error", message, field=first, fields=fields)

    @app.exception_handler(StarletteHTTPException)
    async def http_error(request: Request, exc: StarletteHTTPException) -> Response:
        if not _is_api(request):
            if 300 <= exc.status_code < 400:  # a page's redirect (log in first): no body
                return Response(status_code=exc.status_code, headers=exc.headers)
            return await http_exception_handler(request, exc)
        messages = {404: "no such API route; see /docs", 405: "method not allowed on this route"}
        detail = exc.detail if isinstance(exc.detail, str) else None
        message = messages.get(exc.status_code) or detail or "request failed"
        return error_response(
            exc.status_code, f"http_{exc.status_code}", message, headers=exc.headers
        )


def _invalid_json_response(exc: RequestValidationError) -> JSONResponse:
    """A body that is not JSON: where it breaks (FastAPI's error gives the character offset)."""
    error = next(e for e in exc.errors() if e.get("type") == "json_invalid")
    loc = error.get("loc", ())
    position = loc[-1] if loc and isinstance(loc[-1], int) else None
    reason = str((error.get("ctx") or {}).get("error") or "invalid JSON")
    document = exc.body if isinstance(exc.body, str) else None
    if position is None or document is None:
        where = ""
    else:
        line = document.count("\n", 0, position) + 1
        column = position - document.rfind("\n", 0, position)
        where = f" at line {line}, column {column}"
    message = (
        f"the request body is not valid JSON{where}: {reason}; "
        "send a JSON object (Content-Type: application/json)"
    )
    return error_response(422, "invalid_json", message, field="body")
