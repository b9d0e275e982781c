"""The HTML side of the app: every page's router, included by ``create_app()``.

Pages are server-rendered (Jinja2); charts are drawn by plotly.js, served
from the installed plotly package (never a CDN); no inline script anywhere
(the CSP forbids it): the JavaScript lives in ``static/js``.
"""

from __future__ import annotations

from fastapi import APIRouter

from app.web import assets, pages_auth, pages_exports, pages_manage, pages_sessions, pages_team

router = APIRouter(include_in_schema=False)
router.include_router(assets.router)
router.include_router(pages_auth.router)
router.include_router(pages_team.router)
router.include_router(pages_sessions.router)
router.include_router(pages_manage.router)
router.include_router(pages_exports.router)
