"""Jinja2 set-up for the pages: one environment, number formats, the page context.

Every page gets the signed-in coach (or ``None``), the CSRF token for its
forms, and the navigation entry it belongs to. Values are escaped by Jinja's
autoescape; chart JSON goes through :func:`app.charts.to_json`, which escapes
what could close a ``<script type="application/json">`` data block.
"""

from __future__ import annotations

import datetime as dt
import math
import re
from typing import Any

import plotly
from fastapi import Request
from fastapi.responses import HTMLResponse
from fastapi.templating import Jinja2Templates

from app.charts import to_json
from app.web.assets import PLOTLY_URL, ROOT
from engine import domain

templates = Jinja2Templates(directory=ROOT / "templates")
env = templates.env
env.globals["plotly_src"] = f"{PLOTLY_URL}?v={plotly.__version__}"
#: The model's domain bounds and defaults, for the forms' min, max and default values.
env.globals["bounds"] = domain

NAV = (
    ("home", "Team", "/"),
    ("upload", "Upload", "/upload"),
    ("map", "Team map", "/team/map"),
    ("athletes", "Athletes", "/manage/athletes"),
    ("machines", "Machines", "/manage/machines"),
    ("plans", "Plans", "/manage/plans"),
    ("tokens", "API tokens", "/manage/tokens"),
)
env.globals["NAV"] = NAV


def fmt(value: float | None, digits: int = 2, unit: str = "") -> str:
    """A number for people: fixed digits, a unit, and an en dash for a missing value."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    text = f"{value:.{digits}f}"
    return f"{text} {unit}" if unit else text


def interval(low: float | None, high: float | None, digits: int = 2, unit: str = "") -> str:
    """A 95 % interval as "lo–hi unit", or an empty string when it is unknown."""
    if low is None or high is None:
        return ""
    return f"{fmt(low, digits)}–{fmt(high, digits)}" + (f" {unit}" if unit else "")


def date(value: dt.date | dt.datetime | None) -> str:
    """An ISO date (the one format every coach's locale reads the same way)."""
    if value is None:
        return "–"
    if isinstance(value, dt.datetime):
        value = value.date()
    return value.isoformat()


def machine_label(machine: Any) -> str:
    """A machine's name with its ramp angle, unless the name already gives it
    ("Leg press (30° ramp)", not "Leg press (30° ramp) (30°)")."""
    angle = f"{machine.ramp_angle_deg:.0f}°"
    if re.search(rf"(?<![\d.]){re.escape(angle)}", machine.name):
        return machine.name
    return f"{machine.name} ({angle} ramp)"


env.filters["fmt"] = fmt
env.filters["machine_label"] = machine_label
env.filters["interval"] = interval
env.filters["date"] = date
env.filters["figure_json"] = to_json


def render(
    request: Request,
    name: str,
    context: dict[str, Any] | None = None,
    *,
    status_code: int = 200,
    active: str = "",
    coach: Any = None,
    csrf_token: str = "",
) -> HTMLResponse:
    """Render template ``name`` with the page context every template expects."""
    ctx = {"active": active, "coach": coach, "csrf_token": csrf_token}
    ctx.update(context or {})
    return templates.TemplateResponse(request, name, ctx, status_code=status_code)
