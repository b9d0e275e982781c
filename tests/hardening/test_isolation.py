"""Isolation: every route of the app (API and pages), every id, read and write, with another
team's session cookie and API token answers 404 and changes nothing; a revoked token, a
logged-out session and a coach removed from the team open nothing.

The route list comes from the app's router: a new route fails :func:`test_every_route_is_covered`
until it is filled in here, so no route escapes the check.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass

import pytest
from fastapi import routing
from fastapi.testclient import TestClient
from sqlalchemy import select

from app.accounts import service as account_service
from app.models import Coach
from tests.app.conftest import PASSWORD
from tests.hardening.conftest import FIGURES, dump_database, seed_team

PARAM = re.compile(r"{(\w+)}")
#: Path parameters that are not ids (filled with each of these values).
NON_ID_PARAMS = {"kind": ("reps", "fits")}

#: Token management, which no API token does (a 403 before any id is looked at).
TOKEN_MANAGEMENT = {"DELETE /api/v1/tokens/{token_id}"}

#: Routes that need no login (nothing of a team's behind them).
PUBLIC = {
    ("POST", "/api/v1/auth/login"),
    ("GET", "/login"),
    ("POST", "/login"),
    ("GET", "/healthz"),
    ("GET", "/vendor/plotly.min.js"),
    ("GET", "/openapi.json"),
    ("GET", "/docs"),
}

#: Routes without an id of a row: they act on the caller's own team only. Reads are checked for
#: the other team's names; writes with an id in their body or query are in ``ID_FIELDS``.
OWN_TEAM = {
    ("GET", "/api/v1/me"),
    ("GET", "/api/v1/tokens"),
    ("POST", "/api/v1/tokens"),
    ("GET", "/api/v1/athletes"),
    ("POST", "/api/v1/athletes"),
    ("GET", "/api/v1/machines"),
    ("POST", "/api/v1/machines"),
    ("GET", "/api/v1/plans"),
    ("POST", "/api/v1/plans"),
    ("GET", "/api/v1/sessions"),
    ("POST", "/api/v1/sessions"),
    ("GET", "/api/v1/team/overview"),
    ("GET", "/api/v1/export/reps.csv"),
    ("GET", "/api/v1/export/fits.csv"),
    ("POST", "/api/v1/auth/logout"),
    ("POST", "/logout"),
    ("GET", "/"),
    ("GET", "/team/map"),
    ("GET", "/help/estimates"),
    ("GET", "/upload"),
    ("GET", "/record"),
    ("POST", "/upload"),
    ("GET", "/manage/athletes"),
    ("POST", "/manage/athletes"),
    ("GET", "/manage/machines"),
    ("POST", "/manage/machines"),
    ("GET", "/manage/plans"),
    ("POST", "/manage/plans"),
    ("GET", "/manage/tokens"),
    ("POST", "/manage/tokens"),
    ("GET", "/export/team/{kind}.csv"),
}
#: Writes that would change the caller's own team (not sent in the 'nothing changed' pass).
OWN_TEAM_WRITES = {r for r in OWN_TEAM if r[0] != "GET"}

#: Routes without an id in the path that take one in the query or the body: (route, how).
ID_FIELDS = [
    (("GET", "/api/v1/sessions"), {"params": {"athlete_id": "athlete_id"}}),
    (("GET", "/api/v1/export/reps.csv"), {"params": {"athlete_id": "athlete_id"}}),
    (("GET", "/api/v1/export/fits.csv"), {"params": {"athlete_id": "athlete_id"}}),
    (("POST", "/api/v1/sessions"), {"json": {"athlete_id": "athlete_id", "machine_id": "mine"}}),
    (("POST", "/api/v1/sessions"), {"json": {"athlete_id": "mine", "machine_id": "machine_id"}}),
    (("POST", "/api/v1/athletes"), {"json": {"plan_id": "plan_id"}}),
    (("GET", "/manage/machines"), {"params": {"edit": "machine_id"}}),
    (("POST", "/manage/machines"), {"form": {"machine_id": "machine_id"}}),
    (("GET", "/manage/plans"), {"params": {"edit": "plan_id"}}),
    (("POST", "/manage/plans"), {"form": {"plan_id": "plan_id"}}),
    (("POST", "/manage/athletes"), {"form": {"plan_id": "plan_id"}}),
    (("POST", "/upload"), {"form": {"session_id": "session_id"}}),
    (("POST", "/upload"), {"form": {"athlete_id": "athlete_id", "machine_id": "mine"}}),
    (("POST", "/upload"), {"form": {"athlete_id": "mine", "machine_id": "machine_id"}}),
]

#: Valid bodies, so that a refusal is about the id, not the input.
API_JSON = {
    "POST /api/v1/athletes/{athlete_id}/anthropometrics": {
        "measured_on": "2026-03-01",
        "body_mass_kg": 70,
    },
    "PATCH /api/v1/athletes/{athlete_id}": {"name": "stolen"},
    "PATCH /api/v1/machines/{machine_id}": {"name": "stolen"},
    "PATCH /api/v1/plans/{plan_id}": {"name": "stolen"},
    "PATCH /api/v1/sessions/{session_id}": {"notes": "stolen"},
    "PATCH /api/v1/reps/{rep_id}": {"excluded": True},
    "POST /api/v1/sessions": {"test_date": "2026-03-02"},
    # any machine: another team's athlete answers 404 whichever machine is named
    "POST /api/v1/athletes/{athlete_id}/test-plan": {"machine_id": 1},
    "POST /api/v1/athletes": {
        "name": "Intruder",
        "anthropometrics": {"measured_on": "2026-01-01", "body_mass_kg": 70},
    },
}
PAGE_FORMS = {
    "POST /sessions/{session_id}/reps/{rep_id}": {"excluded": "1"},
    "POST /manage/athletes/{athlete_id}": {"name": "stolen", "plan_id": ""},
    "POST /manage/athletes/{athlete_id}/measures": {
        "measured_on": "2026-03-01",
        "body_mass_kg": "70",
        "limb_length_m": "0.48",
        "moment_arm_ratio": "0.075",
    },
    "POST /manage/athletes/{athlete_id}/delete": {"confirm": "{athlete_name}"},
    "POST /manage/machines": {"name": "stolen", "ramp_angle_deg": "30", "chair_mass_kg": "0"},
    "POST /manage/plans": {
        "name": "stolen",
        "start_date": "2026-01-05",
        "end_date": "2026-03-29",
    },
    "POST /manage/athletes": {
        "name": "Intruder",
        "measured_on": "2026-01-01",
        "body_mass_kg": "70",
        "limb_length_m": "0.48",
        "moment_arm_ratio": "0.075",
    },
    "POST /upload": {"test_date": "2026-03-02", "knee_angle_deg": "70", "load": "100"},
}


def app_routes(app) -> set[tuple[str, str]]:
    """Every (method, path) the app answers (HEAD aside), from its router."""
    out = set()
    for context in routing.iter_route_contexts(app.routes):
        for method in getattr(context, "methods", None) or ():
            if method != "HEAD":
                out.add((method, context.path))
    return out


def _is_api(path: str) -> bool:
    return path.startswith("/api/")


def _id_routes(app) -> list[tuple[str, str]]:
    return sorted(
        (m, p)
        for m, p in app_routes(app)
        if any(name not in NON_ID_PARAMS for name in PARAM.findall(p))
    )


def _urls(path: str, ids: dict[str, int]) -> list[str]:
    urls = [path]
    for name, values in NON_ID_PARAMS.items():
        if "{" + name + "}" in path:
            urls = [u.replace("{" + name + "}", v) for u in urls for v in values]
    return [PARAM.sub(lambda m: str(ids[m.group(1)]), u) for u in urls]


@dataclass
class Caller:
    """One way of calling: a client, its headers, and whether it is a browser (cookie)."""

    label: str
    client: TestClient
    cookie: bool
    csrf: str = ""


def _request(caller: Caller, method: str, url: str, route: str, recording: bytes, **extra):
    """Send ``method url`` as ``caller`` with a valid body for ``route``."""
    kwargs: dict = {"follow_redirects": False, "headers": {}}
    extra_json, extra_form = extra.pop("json", {}), extra.pop("form", {})
    api = _is_api(url)
    if caller.cookie and api:
        kwargs["headers"]["X-CSRF-Token"] = caller.csrf
    if api:
        if route.endswith("/recordings") and method == "POST":
            kwargs["files"] = {"file": ("x.csv", recording)}
            kwargs["data"] = {"load_kg": "100"}
        elif route in API_JSON or extra_json:
            kwargs["json"] = {**API_JSON.get(route, {}), **extra_json}
    elif method == "POST":
        form = {**PAGE_FORMS.get(route, {}), **extra_form}
        form["csrf_token"] = caller.csrf
        kwargs["data"] = form
        if route == "POST /upload":
            kwargs["files"] = {"file": ("x.csv", recording)}
    kwargs.update(extra)
    return caller.client.request(method, url, **kwargs)


def _callers(team) -> list[Caller]:
    return [
        Caller("token", team.api, cookie=False),
        Caller("cookie", team.browser, cookie=True, csrf=team.csrf),
    ]


def _fill(value, theirs: dict, mine: dict, key: str):
    if value == "mine":
        return mine[key]
    if isinstance(value, str) and value in theirs:
        return theirs[value]
    return value


def _check_cross_team(app, callers: list[Caller], mine: dict, victim, recording: bytes) -> int:
    """Every id route and every id field with the victim's ids: 404; returns requests made."""
    theirs = victim.ids | {"athlete_name": victim.names[2]}
    checked = 0
    for method, path in _id_routes(app):
        route = f"{method} {path}"
        for url in _urls(path, theirs):
            for caller in callers:
                if not _is_api(path) and not caller.cookie:
                    continue  # pages take no token; see test_pages_refuse_tokens
                form = {
                    k: v.format(**theirs) for k, v in PAGE_FORMS.get(route, {}).items() if "{" in v
                }
                response = _request(caller, method, url, route, recording, form=form)
                # no token manages tokens, its own team's or any (test_permissions.py)
                refused = 403 if not caller.cookie and route in TOKEN_MANAGEMENT else 404
                assert response.status_code == refused, (caller.label, route, response.text[:300])
                if _is_api(path):
                    code = "forbidden" if refused == 403 else "not_found"
                    assert response.json()["error"]["code"] == code
                checked += 1
    for (method, path), how in ID_FIELDS:
        route = f"{method} {path}"
        for caller in callers:
            if not _is_api(path) and not caller.cookie:
                continue
            extra: dict = {}
            for where, fields in how.items():
                key = {"athlete_id": "athlete_id", "machine_id": "machine_id"}
                extra[where] = {f: _fill(v, theirs, mine, key.get(f, f)) for f, v in fields.items()}
            response = _request(caller, method, path, route, recording, **extra)
            assert response.status_code == 404, (caller.label, route, how, response.text[:300])
            checked += 1
    return checked


def _check_no_leak_in_lists(app, attacker, victim) -> int:
    checked = 0
    for _method, path in sorted(OWN_TEAM - OWN_TEAM_WRITES):
        for url in _urls(path, attacker.ids):
            for caller in _callers(attacker.team):
                if not _is_api(path) and not caller.cookie:
                    continue
                response = caller.client.get(url, follow_redirects=False)
                assert response.status_code == 200, (caller.label, url, response.text[:300])
                leaked = [n for n in victim.names if n in response.text]
                assert leaked == [], (caller.label, url, leaked)
                checked += 1
    return checked


@pytest.fixture
def two_teams(app, recordings):
    return seed_team(app, "Team A", recordings), seed_team(app, "Team B", recordings)


def test_every_route_is_covered(app) -> None:
    """Each route is public, acts on the caller's own team, or carries an id checked below."""
    routes = app_routes(app)
    with_ids = set(_id_routes(app))
    id_fields = {r for r, _how in ID_FIELDS}
    uncovered = routes - PUBLIC - OWN_TEAM - with_ids
    assert uncovered == set(), f"routes missing from the isolation matrix: {sorted(uncovered)}"
    assert id_fields <= OWN_TEAM
    stale = (PUBLIC | OWN_TEAM) - routes
    assert stale == set(), f"routes listed here that the app no longer has: {sorted(stale)}"
    assert all(k.split(" ", 1)[1] in {p for _m, p in routes} for k in API_JSON | PAGE_FORMS)


def test_other_teams_ids_answer_404_and_change_nothing(app, two_teams, recordings) -> None:
    team_a, team_b = two_teams
    recording = recordings[sorted(recordings)[-1]]
    before = dump_database(app)
    checked = 0
    for attacker, victim in ((team_a, team_b), (team_b, team_a)):
        callers = _callers(attacker.team)
        checked += _check_cross_team(app, callers, attacker.ids, victim, recording)
        checked += _check_no_leak_in_lists(app, attacker, victim)
    after = dump_database(app)
    changed = [t for t in before if before[t] != after[t]]
    assert changed == [], f"tables changed by refused requests: {changed}"
    routes = len(_id_routes(app)) + len(ID_FIELDS) + len(OWN_TEAM - OWN_TEAM_WRITES)
    FIGURES["isolation: routes x teams checked (cross-team)"] += routes * 2
    FIGURES["isolation: cross-team requests, all refused or clean"] += checked
    print(f"isolation: {routes} routes x 2 teams, {checked} requests")


def test_pages_refuse_tokens(app, two_teams) -> None:
    """An API token opens no page: pages send it to the login form."""
    team_a, _team_b = two_teams
    for method, path in sorted(app_routes(app) - PUBLIC):
        if _is_api(path) or method != "GET":
            continue
        for url in _urls(path, team_a.ids):
            response = team_a.team.api.get(url, follow_redirects=False)
            assert response.status_code == 303, (url, response.status_code)
            assert response.headers["location"].startswith("/login")


def _check_shut_out(app, caller: Caller, ids: dict, recording: bytes) -> int:
    """Every non-public route with the team's own ids: 401 (API) or to the login page."""
    checked = 0
    for method, path in sorted(app_routes(app) - PUBLIC):
        if not _is_api(path) and not caller.cookie:
            continue
        route = f"{method} {path}"
        for url in _urls(path, ids | {"athlete_name": "x"}):
            response = _request(caller, method, url, route, recording)
            if _is_api(path):
                assert response.status_code == 401, (caller.label, route, response.text[:300])
            else:
                assert response.status_code == 303, (caller.label, route, response.status_code)
                assert response.headers["location"].startswith("/login")
            checked += 1
    return checked


def test_revoked_token_logged_out_session_removed_coach(app, two_teams, recordings) -> None:
    team_a, _team_b = two_teams
    a = team_a.team
    recording = recordings[sorted(recordings)[-1]]
    settings = app.state.settings
    cookie_name = settings.session_cookie_name
    # A second coach of team A, logged in, and a second browser session of the first coach.
    with app.state.db.write() as db:
        team_row = db.get(Coach, a.coach_id).team
        account_service.create_coach(
            db, team=team_row, email="second@example.org", password=PASSWORD
        )
    second = TestClient(app, base_url="https://testserver")
    login = second.post(
        "/api/v1/auth/login", json={"email": "second@example.org", "password": PASSWORD}
    )
    second_csrf = login.json()["csrf_token"]
    old_cookie, old_csrf = a.browser.cookies[cookie_name], a.csrf

    revoked = a.browser.delete(
        f"/api/v1/tokens/{team_a.ids['token_id']}", headers={"X-CSRF-Token": a.csrf}
    )
    assert revoked.status_code == 200
    assert a.browser.post("/logout", data={"csrf_token": a.csrf}, follow_redirects=False)
    logged_out = TestClient(app, base_url="https://testserver", cookies={cookie_name: old_cookie})
    with app.state.db.write() as db:
        db.scalar(select(Coach).where(Coach.email == "second@example.org")).is_active = False

    before = dump_database(app, skip=("login_sessions",))
    callers = [
        Caller("revoked token", a.api, cookie=False),
        Caller("logged-out session", logged_out, cookie=True, csrf=old_csrf),
        Caller("removed coach", second, cookie=True, csrf=second_csrf),
    ]
    checked = sum(_check_shut_out(app, c, team_a.ids, recording) for c in callers)
    assert dump_database(app, skip=("login_sessions",)) == before
    n_routes = len(app_routes(app) - PUBLIC)
    FIGURES["isolation: routes x shut-out callers checked"] += n_routes * len(callers)
    print(f"shut out: {n_routes} routes x {len(callers)} callers, {checked} requests")


def test_coach_moved_to_another_team_sees_only_the_new_team(app, two_teams, recordings) -> None:
    """A coach moved out of team A into team B: their live session now sees B, not A."""
    team_a, team_b = two_teams
    with app.state.db.write() as db:
        db.get(Coach, team_a.team.coach_id).team_id = team_b.team.team_id
    browser = Caller("moved coach", team_a.team.browser, cookie=True, csrf=team_a.team.csrf)
    before = dump_database(app)
    recording = recordings[sorted(recordings)[-1]]
    checked = _check_cross_team(app, [browser], team_b.ids, team_a, recording)
    assert dump_database(app) == before
    assert checked > 0


def test_out_of_range_ids_name_no_row(app, two_teams, recordings) -> None:
    """An id past the database's integer range is refused like an unknown one, never a 500."""
    team_a, _team_b = two_teams
    recording = recordings[sorted(recordings)[-1]]
    for huge, (method, path) in itertools.product((2**31, 2**63, 2**70), _id_routes(app)):
        ids = dict.fromkeys(team_a.ids, huge)
        route = f"{method} {path}"
        for caller in _callers(team_a.team):
            if not _is_api(path) and not caller.cookie:
                continue
            for url in _urls(path, ids | {"athlete_name": "x"}):
                response = _request(caller, method, url, route, recording)
                expected = {404, 422} if _is_api(path) else {404}
                if not caller.cookie and route in TOKEN_MANAGEMENT:
                    expected = {403}
                assert response.status_code in expected, (route, huge, response.text[:200])
