"""The REST API under ``/api/v1``: one router per resource, each thin over ``app.services``."""

from __future__ import annotations

from fastapi import APIRouter

from app.api import athletes, auth, exports, machines, plans, recordings, sessions, team, tokens
from app.schemas import ErrorResponse

ERRORS = {
    status: {"model": ErrorResponse, "description": description}
    for status, description in (
        (401, "not authenticated"),
        (403, "forbidden (e.g. CSRF check failed)"),
        (404, "not found in your team"),
        (409, "conflict with the stored data"),
        (422, "invalid input; the message names the field"),
    )
}


def build_router() -> APIRouter:
    router = APIRouter(prefix="/api/v1", responses=ERRORS)
    for module in (auth, tokens, athletes, machines, plans, sessions, recordings, team, exports):
        router.include_router(module.router)
    return router
