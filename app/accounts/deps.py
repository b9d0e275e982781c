"""Who is asking: the request's actor (a coach's session or an API token) as a dependency.

The API (``endpoints``) and the pages use these; a write sent with a session cookie must
carry the CSRF token (:func:`app.accounts.service.check_csrf_header`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

from fastapi import Depends, Request, Security
from fastapi.security import APIKeyCookie, HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy.orm import Session

from app.accounts.service import check_csrf_header, coach_for_session_token
from app.core.config import Settings
from app.core.deps import SAFE_METHODS, DbSession, run_db
from app.core.errors import (
    ForbiddenError,
    NotAuthenticatedError,
)
from app.models import ApiToken, Coach
from app.tokens.service import team_for_api_token

# --- the caller of a request -----------------------------------------------------------------


@dataclass(frozen=True)
class Actor:
    """Who is calling: always one team; a coach (cookie) or an API token.

    A token acts with its creator's role (a team token, made with ``legpress create-token``,
    with the owner's), on data only: no token ever creates or revokes tokens.
    """

    team_id: int
    coach_id: int | None = None
    token_id: int | None = None
    role: str | None = None

    @property
    def is_owner(self) -> bool:
        return self.role == "owner"

    @property
    def manages_tokens(self) -> bool:
        return self.is_owner and self.token_id is None


#: The permission model (README, Security): what each kind of caller may do.
OWNER_ONLY_MESSAGE = (
    "only the team's owner deletes athletes, machines, plans and test days "
    "(a coach may correct them); ask your team's owner"
)
TOKEN_MANAGEMENT_MESSAGE = (
    "only the team's owner, logged in, creates and revokes API tokens (a token never does, "
    "so a leaked one cannot outlive its revocation)"
)


def require_owner(actor: CurrentActor) -> Actor:
    """The caller, if they may delete what other records hang on (owners); else 403."""
    if not actor.is_owner:
        raise ForbiddenError(OWNER_ONLY_MESSAGE)
    return actor


def require_token_manager(actor: CurrentActor) -> Actor:
    """The caller, if they may create and revoke tokens (an owner's session); else 403."""
    if not actor.manages_tokens:
        raise ForbiddenError(TOKEN_MANAGEMENT_MESSAGE)
    return actor


def current_coach(request: Request, db: DbSession) -> Coach | None:
    """The coach of the request's session cookie, or None (for the pages)."""
    token = request.cookies.get(request.app.state.settings.session_cookie_name)
    return coach_for_session_token(db, request.app.state.settings, token) if token else None


# The OpenAPI schema's security schemes, so that /docs has an Authorize button for a token.
# Documentation only (auto_error=False: they never refuse a request): _authenticate below
# reads the header and the cookie itself, as before.
BEARER = HTTPBearer(
    scheme_name="apiToken",
    bearerFormat="lp_...",
    description="An API token (Manage → API tokens, or `legpress create-token`).",
    auto_error=False,
)
SESSION_COOKIE = APIKeyCookie(
    name=Settings.model_fields["session_cookie_name"].default,
    scheme_name="sessionCookie",
    description="The session cookie of `POST /api/v1/auth/login` (writes also send the "
    "returned csrf_token as X-CSRF-Token).",
    auto_error=False,
)


async def get_actor(
    request: Request,
    db: DbSession,
    _bearer: Annotated[HTTPAuthorizationCredentials | None, Security(BEARER)] = None,
    _cookie: Annotated[str | None, Security(SESSION_COOKIE)] = None,
) -> Actor:
    """The caller, from a bearer token or a session cookie (with CSRF on writes); else 401."""
    return await run_db(request, _authenticate, request, db)


def _authenticate(request: Request, db: Session) -> Actor:
    """The work of :func:`get_actor`, which runs it inline or in a thread (:func:`run_db`).

    API writes with a cookie carry the CSRF token in the ``X-CSRF-Token`` header
    (HTML forms use :func:`verify_csrf`, which also reads the form field).
    """
    settings: Settings = request.app.state.settings
    authorization = request.headers.get("authorization", "")
    if authorization:
        scheme, _, credentials = authorization.partition(" ")
        if scheme.lower() != "bearer" or not credentials.strip():
            raise NotAuthenticatedError("use 'Authorization: Bearer <API token>'")
        token = team_for_api_token(db, settings, credentials.strip())
        if token is None:
            raise NotAuthenticatedError("this API token is unknown or revoked; create a new one")
        return _token_actor(db, token)
    cookie = request.cookies.get(settings.session_cookie_name)
    coach = coach_for_session_token(db, settings, cookie) if cookie else None
    if coach is None:
        raise NotAuthenticatedError(
            "log in first, or send an API token as 'Authorization: Bearer ...'"
        )
    if request.method not in SAFE_METHODS:
        check_csrf_header(request)
    return Actor(team_id=coach.team_id, coach_id=coach.id, role=coach.role)


def _token_actor(db: Session, token: ApiToken) -> Actor:
    """A token's caller: it dies with its creator's account (deactivated, deleted or moved
    to another team) and acts with their role; a team token (no creator) as the owner."""
    if token.created_by_coach_id is None:
        return Actor(team_id=token.team_id, token_id=token.id, role="owner")
    creator = db.get(Coach, token.created_by_coach_id)
    if creator is None or not creator.is_active or creator.team_id != token.team_id:
        raise NotAuthenticatedError(
            "this API token's creator no longer has an active account in the team, and "
            "the token ended with it; ask your team's owner for a new token"
        )
    return Actor(team_id=token.team_id, token_id=token.id, role=creator.role)


CurrentActor = Annotated[Actor, Depends(get_actor)]
OwnerActor = Annotated[Actor, Depends(require_owner)]
TokenManager = Annotated[Actor, Depends(require_token_manager)]
