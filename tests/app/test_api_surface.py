"""The edges a caller meets: the login redirect, the schema's security, a body not JSON."""

from __future__ import annotations

from fastapi.testclient import TestClient


def test_a_page_sends_a_logged_out_visitor_to_the_login_with_no_json_body(app) -> None:
    client = TestClient(app, base_url="https://testserver")
    response = client.get("/", follow_redirects=False)
    assert response.status_code == 303
    assert response.headers["location"] == "/login?next=%2F"
    assert response.content == b""
    assert "json" not in response.headers.get("content-type", "")


def test_the_openapi_schema_declares_the_token_and_the_cookie_on_authenticated_routes(
    app, team_a
) -> None:
    spec = TestClient(app).get("/openapi.json").json()
    schemes = spec["components"]["securitySchemes"]
    bearer = next(s for s in schemes.values() if s["type"] == "http")
    cookie = next(s for s in schemes.values() if s["type"] == "apiKey")
    assert bearer["scheme"] == "bearer"
    assert (cookie["in"], cookie["name"]) == ("cookie", app.state.settings.session_cookie_name)
    names = set(schemes)
    athletes = spec["paths"]["/api/v1/athletes"]["get"]
    assert {name for requirement in athletes["security"] for name in requirement} == names
    assert "security" not in spec["paths"]["/api/v1/auth/login"]["post"]
    # Documentation only: the token and the cookie authenticate as before, nothing else does.
    assert team_a.api.get("/api/v1/athletes").status_code == 200
    assert team_a.browser.get("/api/v1/athletes").status_code == 200
    anonymous = TestClient(app, base_url="https://testserver")
    assert anonymous.get("/api/v1/athletes").status_code == 401
    basic = anonymous.get("/api/v1/athletes", headers={"Authorization": "Basic eDp5"})
    assert basic.status_code == 401 and "Bearer" in basic.json()["error"]["message"]


def test_a_body_that_is_not_json_is_named_so_with_its_line_and_column(app, team_a) -> None:
    body = b'{"name": "Leg press",\n "ramp_angle_deg": 30,,\n}'
    response = team_a.api.post(
        "/api/v1/machines", content=body, headers={"Content-Type": "application/json"}
    )
    assert response.status_code == 422
    error = response.json()["error"]
    assert error["code"] == "invalid_json" and error["field"] == "body"
    assert "not valid JSON at line 2, column 23" in error["message"], error["message"]
    # a valid body with a wrong field still names the field
    wrong = team_a.api.post("/api/v1/machines", json={"name": "Z", "ramp_angle_deg": "steep"})
    assert wrong.status_code == 422 and wrong.json()["error"]["field"] == "ramp_angle_deg"
