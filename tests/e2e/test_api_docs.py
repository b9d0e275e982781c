"""The API documentation page draws in a real browser under the app's strict CSP, offline."""

from __future__ import annotations


def test_swagger_ui_lists_the_api_operations(page) -> None:
    page.goto("/docs")
    page.wait_for_selector(".swagger-ui .opblock", timeout=20_000)
    assert page.locator(".swagger-ui .opblock").count() >= 30
    assert "legpress" in page.locator(".swagger-ui .info").inner_text()


def test_swagger_ui_has_an_authorize_button_for_a_token(page) -> None:
    page.goto("/docs")
    page.get_by_role("button", name="Authorize").first.click()
    dialog = page.locator(".swagger-ui .auth-container")
    dialog.first.wait_for(timeout=10_000)
    text = " ".join(dialog.all_inner_texts())
    assert "apiToken" in text and "Bearer" in text
