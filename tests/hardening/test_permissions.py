"""Roles and tokens (issue 14, item 7): the permission model of the README, as a matrix over
every route of the app, read from its router.

- Owners may do everything; coaches manage athletes, machines, plans and test days and may
  correct them (a measure, a recording), but only owners delete what other records hang on
  (athletes, machines, plans, test days) and create or revoke API tokens.
- A token acts with its creator's role on data and never creates or revokes tokens; it dies
  with its creator's account (deactivated, deleted, moved to another team). A team token
  (``legpress create-token``, no creator) acts as the owner on data.

Before the fix a coach could delete athletes and create and revoke the owner's tokens, a
token could mint tokens, and a token outlived its creator's account: the matrix and the
lifecycle tests failed.
"""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import delete, select

from app.accounts import service as account_service
from app.models import ApiToken, Coach, Team
from app.tokens import service as token_service
from tests.app.conftest import PASSWORD
from tests.hardening.conftest import FIGURES, dump_database, seed_team
from tests.hardening.test_isolation import PUBLIC, Caller, _is_api, _request, _urls, app_routes

#: Deleting what other records hang on, and managing tokens: the owner's alone.
OWNER_ONLY = {
    ("DELETE", "/api/v1/athletes/{athlete_id}"),
    ("DELETE", "/api/v1/machines/{machine_id}"),
    ("DELETE", "/api/v1/plans/{plan_id}"),
    ("DELETE", "/api/v1/sessions/{session_id}"),
    ("POST", "/manage/athletes/{athlete_id}/delete"),
    ("POST", "/api/v1/tokens"),
    ("DELETE", "/api/v1/tokens/{token_id}"),
    ("POST", "/manage/tokens"),
    ("POST", "/manage/tokens/{token_id}/revoke"),
}
#: Of those, what no token ever does, whoever made it.
TOKEN_MANAGEMENT = {("POST", "/api/v1/tokens"), ("DELETE", "/api/v1/tokens/{token_id}")}
#: Removals a coach makes to correct a record: a mistyped measure, a wrong file.
COACH_CORRECTIONS = {
    ("DELETE", "/api/v1/athletes/{athlete_id}/anthropometrics/{measure_id}"),
    ("POST", "/manage/athletes/{athlete_id}/measures/{measure_id}/delete"),
    ("DELETE", "/api/v1/recordings/{recording_id}"),
    ("POST", "/sessions/{session_id}/recordings/{recording_id}/delete"),
}
#: Ending one's own session: anyone's own business (and it would end the caller here).
OWN_LOGOUT = {("POST", "/logout"), ("POST", "/api/v1/auth/logout")}


def _destructive(method: str, path: str) -> bool:
    return (
        method == "DELETE"
        or path.endswith(("/delete", "/revoke"))
        or ("tokens" in path and method != "GET")
    )


def test_every_route_that_removes_or_manages_tokens_is_decided(app) -> None:
    """A new deleting or token route fails here until it is put in one of the two sets."""
    decided = OWNER_ONLY | COACH_CORRECTIONS
    destructive = {r for r in app_routes(app) if _destructive(*r)}
    assert destructive - decided == set(), f"undecided routes: {sorted(destructive - decided)}"
    assert decided - app_routes(app) == set(), "routes listed here that the app no longer has"
    assert TOKEN_MANAGEMENT <= OWNER_ONLY


def _forbidden_for(kind: str) -> set[tuple[str, str]]:
    return {
        "owner": set(),
        "coach": OWNER_ONLY,
        "owner's token": TOKEN_MANAGEMENT,
        "team token": TOKEN_MANAGEMENT,
        "coach's token": OWNER_ONLY,
    }[kind]


@pytest.fixture
def team(app, recordings):
    """A seeded team, a second coach (logged in) and tokens of every kind."""
    seeded = seed_team(app, "Falcons", recordings)
    settings = app.state.settings
    with app.state.db.write() as db:
        row = db.get(Team, seeded.team.team_id)
        coach = account_service.create_coach(
            db, team=row, email="coach2@falcons.org", password=PASSWORD
        )
        assert coach.role == "coach"
        _t, team_token = token_service.create_api_token(db, settings, team_id=row.id, name="team")
        # e.g. made by an owner who is a coach now: it acts as a coach
        _t, coach_token = token_service.create_api_token(
            db, settings, team_id=row.id, name="coach's", coach_id=coach.id
        )
    browser = TestClient(app, base_url="https://testserver")
    login = browser.post(
        "/api/v1/auth/login", json={"email": "coach2@falcons.org", "password": PASSWORD}
    )
    assert login.status_code == 200

    def bearer(token: str) -> TestClient:
        return TestClient(
            app, base_url="https://testserver", headers={"Authorization": f"Bearer {token}"}
        )

    t = seeded.team
    callers = {
        "owner's token": Caller("owner's token", t.api, cookie=False),
        "team token": Caller("team token", bearer(team_token), cookie=False),
        "coach's token": Caller("coach's token", bearer(coach_token), cookie=False),
        "coach": Caller("coach", browser, cookie=True, csrf=login.json()["csrf_token"]),
        "owner": Caller("owner", t.browser, cookie=True, csrf=t.csrf),
    }
    return seeded, callers


def _routes_for(app, caller: Caller) -> list[tuple[str, str]]:
    routes = sorted(app_routes(app) - PUBLIC - OWN_LOGOUT)
    return [r for r in routes if caller.cookie or _is_api(r[1])]


def _send(caller: Caller, route: tuple[str, str], ids: dict, recording: bytes):
    method, path = route
    key = f"{method} {path}"
    form = {"confirm": ids["athlete_name"]} if key.endswith("/delete") else {}
    return [_request(caller, method, url, key, recording, form=form) for url in _urls(path, ids)]


def test_each_caller_may_do_what_the_model_says_and_nothing_more(app, team, recordings) -> None:
    seeded, callers = team
    ids = seeded.ids | {"athlete_name": seeded.names[2]}
    recording = recordings[sorted(recordings)[-1]]
    before = dump_database(app)
    refused = 0
    for kind, caller in callers.items():
        for route in _routes_for(app, caller):
            if route not in _forbidden_for(kind):
                continue
            for response in _send(caller, route, ids, recording):
                assert response.status_code == 403, (kind, route, response.text[:300])
                if _is_api(route[1]):
                    assert response.json()["error"]["code"] == "forbidden"
                else:
                    assert "Not allowed" in response.text and "owner" in response.text
                refused += 1
    assert dump_database(app) == before, "a refused request changed something"
    allowed = 0
    for kind, caller in callers.items():  # the owner last: their deletions end the data
        for route in _routes_for(app, caller):
            if route in _forbidden_for(kind):
                continue
            for response in _send(caller, route, ids, recording):
                assert response.status_code not in (401, 403), (kind, route, response.text[:300])
                allowed += 1
    FIGURES["permissions: refused requests (role or token)"] += refused
    FIGURES["permissions: allowed requests"] += allowed
    api_owner_only = {r for r in OWNER_ONLY if _is_api(r[1])}
    assert refused == len(OWNER_ONLY) + len(api_owner_only) + 2 * len(TOKEN_MANAGEMENT)
    assert allowed > 100


def _token_works(app, raw: str) -> int:
    client = TestClient(app, base_url="https://testserver")
    return client.get("/api/v1/athletes", headers={"Authorization": f"Bearer {raw}"}).status_code


def test_a_token_dies_with_its_creators_account(app, team) -> None:
    seeded, _callers = team
    settings = app.state.settings
    tokens = {}
    with app.state.db.write() as db:
        row = db.get(Team, seeded.team.team_id)
        other = account_service.get_or_create_team(db, "Ravens")
        for name in ("deactivated", "deleted", "moved"):
            coach = account_service.create_coach(
                db, team=row, email=f"{name}@falcons.org", password=PASSWORD, role="owner"
            )
            _t, tokens[name] = token_service.create_api_token(
                db, settings, team_id=row.id, name=name, coach_id=coach.id
            )
        _t, tokens["team"] = token_service.create_api_token(
            db, settings, team_id=row.id, name="team"
        )
    assert {name: _token_works(app, raw) for name, raw in tokens.items()} == dict.fromkeys(
        tokens, 200
    )
    with app.state.db.write() as db:
        db.scalar(select(Coach).where(Coach.email == "deactivated@falcons.org")).is_active = False
        db.execute(delete(Coach).where(Coach.email == "deleted@falcons.org"))
        db.scalar(select(Coach).where(Coach.email == "moved@falcons.org")).team_id = other.id
    codes = {name: _token_works(app, raw) for name, raw in tokens.items()}
    assert codes == {"deactivated": 401, "deleted": 401, "moved": 401, "team": 200}
    with app.state.db.read() as db:  # the deleted coach's token went with the account
        assert db.scalar(select(ApiToken).where(ApiToken.name == "deleted")) is None
    message = TestClient(app, base_url="https://testserver").get(
        "/api/v1/athletes", headers={"Authorization": f"Bearer {tokens['deactivated']}"}
    )
    assert "creator" in message.json()["error"]["message"]


def test_a_leaked_token_cannot_outlive_its_revocation(app, team) -> None:
    """The issue's case: a token minted a successor, then was revoked; the successor lived."""
    seeded, callers = team
    leaked = callers["owner's token"].client
    assert leaked.post("/api/v1/tokens", json={"name": "successor"}).status_code == 403
    assert leaked.delete(f"/api/v1/tokens/{seeded.ids['token_id']}").status_code == 403
    assert len(leaked.get("/api/v1/tokens").json()) == 3  # the list is still readable


def test_pages_offer_a_coach_no_button_the_model_refuses(team) -> None:
    """A coach sees no delete-athlete or token form that would answer 403; the owner does."""
    seeded, callers = team
    athlete_page = f"/manage/athletes/{seeded.ids['athlete_id']}"
    for kind, owner in (("owner", True), ("coach", False)):
        client = callers[kind].client
        page, tokens = client.get(athlete_page), client.get("/manage/tokens")
        assert page.status_code == tokens.status_code == 200
        assert (f'{seeded.ids["athlete_id"]}/delete"' in page.text) is owner, kind
        assert ('action="/manage/tokens"' in tokens.text) is owner, kind
        assert ('/revoke"' in tokens.text) is owner, kind
        assert ("Only your team's owner" in page.text + tokens.text) is not owner, kind
