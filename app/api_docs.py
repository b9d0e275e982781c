"""The API's documentation page, /docs (Swagger UI), with no inline script.

Swagger UI comes from the installed ``fastapi-offline`` package (no CDN: the app works
with no internet) and starts from ``static/js/swagger-init.js``, so the page keeps the
same Content-Security-Policy as every other page. There is no /redoc: ReDoc loads its
logo from its vendor's host, which the app never calls.
"""

from __future__ import annotations

from html import escape

from fastapi import APIRouter, Request
from fastapi.responses import HTMLResponse

#: Where ``fastapi_offline.FastAPIOffline`` mounts its copy of Swagger UI and ReDoc.
OFFLINE_ASSETS = "/static-offline-docs"

router = APIRouter(include_in_schema=False)


def _page(title: str, head: str, body: str) -> HTMLResponse:
    return HTMLResponse(
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        "<meta name='viewport' content='width=device-width, initial-scale=1'>"
        f"<title>{escape(title)}</title>"
        f"<link rel='icon' href='{OFFLINE_ASSETS}/favicon.png'>{head}</head>"
        f"<body>{body}</body></html>"
    )


@router.get("/docs")
def swagger_ui(request: Request) -> HTMLResponse:
    """Swagger UI over ``/openapi.json``."""
    spec = escape(request.app.openapi_url or "/openapi.json")
    return _page(
        "legpress API",
        f"<link rel='stylesheet' href='{OFFLINE_ASSETS}/swagger-ui.css'>",
        f"<div id='swagger-ui' data-openapi-url='{spec}'></div>"
        f"<script src='{OFFLINE_ASSETS}/swagger-ui-bundle.js'></script>"
        "<script src='/static/js/swagger-init.js'></script>",
    )
