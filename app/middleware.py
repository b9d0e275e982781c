"""ASGI middleware: security headers on every response, a cap on request bodies, and the
500 answer to an unexpected error that keeps the client's connection usable."""

from __future__ import annotations

import html
import json
import logging
from collections.abc import Callable
from typing import Any

from starlette.requests import Request
from starlette.responses import Response
from starlette.types import ASGIApp, Message, Receive, Scope, Send

log = logging.getLogger(__name__)

# No inline script anywhere, the API docs included (app.api_docs); styles may be set inline
# (plotly.js and Swagger UI style their own elements); ReDoc runs a worker from a blob.
CSP = (
    "default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; "
    "img-src 'self' data: blob:; font-src 'self'; connect-src 'self'; worker-src 'self' blob:; "
    "object-src 'none'; base-uri 'self'; form-action 'self'; frame-ancestors 'none'"
)


#: Paths of the app's own unchanging files (CSS, JS, plotly.js, the API docs' assets): the only
#: answers a browser or a proxy may keep. Every other one (pages, CSV exports, the API) may hold
#: a team's data and gets ``Cache-Control: no-store``.
CACHEABLE_PREFIXES = ("/static/", "/vendor/", "/static-offline-docs/")


class SecurityHeaders:
    """CSP with frame-ancestors, nosniff, referrer policy; nothing but static files is cached."""

    def __init__(self, app: ASGIApp, *, hsts: bool = False) -> None:
        self.app = app
        self.hsts = hsts

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        path: str = scope.get("path", "")

        async def send_with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers = list(message.get("headers", []))
                present = {k.lower() for k, _ in headers}
                extra = [
                    (b"content-security-policy", CSP.encode()),
                    (b"x-content-type-options", b"nosniff"),
                    (b"x-frame-options", b"DENY"),
                    (b"referrer-policy", b"same-origin"),
                    (b"cross-origin-opener-policy", b"same-origin"),
                    (b"permissions-policy", b"camera=(), microphone=(), geolocation=()"),
                ]
                if self.hsts:
                    extra.append((b"strict-transport-security", b"max-age=31536000"))
                if not path.startswith(CACHEABLE_PREFIXES) and b"cache-control" not in present:
                    extra.append((b"cache-control", b"no-store"))
                headers += [(k, v) for k, v in extra if k not in present]
                message["headers"] = headers
            await send(message)

        await self.app(scope, receive, send_with_headers)


# The page a browser gets for a body over the limit (the app's error page, minus the
# header, which needs the session this middleware never reads).
TOO_LARGE_PAGE = """<!doctype html>
<html lang="en">
<head>
  <meta charset="utf-8">
  <meta name="viewport" content="width=device-width, initial-scale=1">
  <title>Too large · legpress</title>
  <link rel="stylesheet" href="/static/css/app.css">
</head>
<body>
<main id="main">
<h1>Too large</h1>
<p class="flash error" role="alert">{message}.</p>
<p class="actions"><a class="button" href="/upload">Back to the upload form</a>
<a class="button secondary" href="/">Back to the team</a></p>
</main>
</body>
</html>
"""


class BodySizeLimit:
    """Answer 413 (with the limit in words) to a request body larger than ``max_bytes``.

    Checks ``Content-Length`` first, then counts streamed bytes, so a chunked
    upload cannot get around it. The API (``/api/``) gets its JSON error shape;
    a page gets a small HTML page saying the same in words.
    """

    def __init__(self, app: ASGIApp, *, max_bytes: int, limit_text: str) -> None:
        self.app = app
        self.max_bytes = max_bytes
        self.limit_text = limit_text

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        declared = dict(scope.get("headers", [])).get(b"content-length")
        is_api = scope.get("path", "").startswith("/api/")
        if declared is not None and declared.isdigit() and int(declared) > self.max_bytes:
            await self._reject(send, is_api)
            return
        received = 0
        started = rejected = False

        # Past the limit the 413 is sent from here, at once, and the app is told the client
        # left: whatever the app makes of that (FastAPI's form reader turns any error into
        # 400 "There was an error parsing the body") is never sent.
        async def limited_receive() -> Message:
            nonlocal received, rejected
            if rejected:
                return {"type": "http.disconnect"}
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > self.max_bytes:
                    rejected = True
                    if not started:
                        await self._reject(send, is_api)
                    return {"type": "http.disconnect"}
            return message

        async def tracking_send(message: Message) -> None:
            nonlocal started
            if rejected:
                return
            if message["type"] == "http.response.start":
                started = True
            await send(message)

        try:
            await self.app(scope, limited_receive, tracking_send)
        except Exception:
            if not rejected:
                raise
            # the app failed on the body cut short; the client already has its 413

    async def _reject(self, send: Send, is_api: bool) -> None:
        if is_api:
            body: dict[str, Any] = {
                "error": {
                    "code": "payload_too_large",
                    "message": f"the upload is too large; the limit is {self.limit_text}",
                    "field": "file",
                }
            }
            data, content_type = json.dumps(body).encode(), b"application/json"
        else:
            message = (
                f"The files sent together are too large: the limit is {self.limit_text}. "
                "Send fewer files at once, trim the recording to the set, or export it as a zip"
            )
            page = TOO_LARGE_PAGE.format(message=html.escape(message))
            data, content_type = page.encode(), b"text/html; charset=utf-8"
        await send(
            {
                "type": "http.response.start",
                "status": 413,
                "headers": [
                    (b"content-type", content_type),
                    (b"content-length", str(len(data)).encode()),
                    (b"connection", b"close"),
                ],
            }
        )
        await send({"type": "http.response.body", "body": data})


class UnexpectedErrors:
    """Answer an exception the app did not handle with ``respond``'s 500, and end there.

    Starlette's outermost ``ServerErrorMiddleware`` sends its handler's 500 and then raises
    the exception again for the server to log; uvicorn, seeing an exception, closes the
    connection, so a client's next request on that keep-alive connection failed (issue 14,
    item 9). Here the exception is logged and the request ends with its 500, as a finished
    request. A response already started cannot be replaced: that exception goes on, and the
    server closes the connection, as it must after a body cut short.
    """

    def __init__(self, app: ASGIApp, *, respond: Callable[[Request], Response]) -> None:
        self.app = app
        self.respond = respond

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        started = False

        async def tracking_send(message: Message) -> None:
            nonlocal started
            if message["type"] == "http.response.start":
                started = True
            await send(message)

        try:
            await self.app(scope, receive, tracking_send)
        except Exception:
            if started:
                raise
            log.exception("unhandled error on %s %s", scope.get("method"), scope.get("path"))
            await self.respond(Request(scope))(scope, receive, send)
