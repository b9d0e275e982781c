"""plotly.js straight from the installed plotly package (``static/`` is mounted by create_app).

plotly.js is not copied into the repository (4.8 MB minified): the route
below serves the very file the ``plotly`` Python package ships, so the charts
drawn in the page always match the figures that package builds, and the app
needs no CDN and no internet at all.
"""

from __future__ import annotations

import functools
import hashlib
import pathlib

import plotly
from fastapi import APIRouter, Request
from fastapi.responses import FileResponse, Response

ROOT = pathlib.Path(__file__).resolve().parents[2]
PLOTLY_JS = pathlib.Path(plotly.__file__).parent / "package_data" / "plotly.min.js"
PLOTLY_URL = "/vendor/plotly.min.js"
ONE_YEAR_S = 365 * 24 * 3600

router = APIRouter(include_in_schema=False)


@functools.lru_cache(maxsize=1)
def plotly_etag() -> str:
    """A strong ETag of the installed plotly.js (its content hash)."""
    return '"' + hashlib.sha256(PLOTLY_JS.read_bytes()).hexdigest()[:32] + '"'


@router.get(PLOTLY_URL, name="plotly_js")
def plotly_js(request: Request) -> Response:
    """The installed plotly package's own ``plotly.min.js``, cached by the browser."""
    etag = plotly_etag()
    headers = {"ETag": etag, "Cache-Control": f"public, max-age={ONE_YEAR_S}"}
    if request.headers.get("if-none-match") == etag:
        return Response(status_code=304, headers=headers)
    return FileResponse(PLOTLY_JS, media_type="text/javascript", headers=headers)
