"""Team home, athlete progress, printable report and the team map with leaderboards.

Each renders the team's read model (:mod:`app.team.read_model`), the one the API answers.
"""

from __future__ import annotations

from fastapi import APIRouter, Request
from fastapi.responses import HTMLResponse

from app import charts
from app.athletes import queries as athlete_queries
from app.athletes import vbt
from app.core.deps import DbSession
from app.sessions import queries as session_queries
from app.team import curves as model_curves
from app.team import read_model
from app.team import views as team_views
from app.web.deps import PageCoach, page
from app.web.errors import PageRoute

router = APIRouter(route_class=PageRoute)
FILTERS = ("plan", "phase", "quality", "name")


def _quality_group(a: read_model.AthleteOverview) -> str:
    """The team home's quality filter: "good", "flagged" (not good, or stale) or "none"."""
    if not a.fitted:
        return "none"
    return "good" if a.good and not a.fit_stale else "flagged"


def _matches(a: read_model.AthleteOverview, chosen: dict[str, str]) -> bool:
    """The team home's filters without JavaScript (static/js/team_table.js does the same)."""
    return (
        (not chosen["plan"] or (a.plan_name or "-") == chosen["plan"])
        and (not chosen["phase"] or (a.phase or "-") == chosen["phase"])
        and (not chosen["quality"] or _quality_group(a) == chosen["quality"])
        and (not chosen["name"] or chosen["name"].casefold() in a.name.casefold())
    )


@router.get("/", response_class=HTMLResponse)
def team_home(request: Request, db: DbSession, coach: PageCoach) -> HTMLResponse:
    overview = read_model.team_overview(db, coach.team_id)
    chosen = {key: request.query_params.get(key, "").strip() for key in FILTERS}
    context = {
        "overview": overview,
        "athletes": [a for a in overview.athletes if _matches(a, chosen)],
        "chosen": chosen,
        "filters": {
            "plans": sorted({a.plan_name for a in overview.athletes if a.plan_name}),
            "phases": sorted({a.phase for a in overview.athletes if a.phase}),
        },
        "sparks": {a.athlete_id: team_views.season_sparklines(a) for a in overview.athletes},
    }
    return page(request, coach, "home.html", context, active="home")


@router.get("/help/estimates", response_class=HTMLResponse)
def help_estimates(request: Request, coach: PageCoach) -> HTMLResponse:
    return page(request, coach, "help_estimates.html", {}, active="help")


def _progress_context(db, coach, athlete_id: int) -> dict:
    progress = read_model.athlete_progress(db, coach.team_id, athlete_id)
    athlete = athlete_queries.athlete(db, coach.team_id, athlete_id)
    # The machine and rep count of each day's row; every number comes from the read model.
    sessions = {s.id: s for s in session_queries.sessions_of_athlete(db, coach.team_id, athlete_id)}
    return {
        "athlete": athlete,
        "progress": progress,
        "model_map": _athlete_model_map(progress, sessions),
        "sessions": sessions,
        "plan": progress.plan,
        "measures": list(reversed(athlete.anthropometrics)),
        "progress_figure": team_views.progress_figure(progress),
        "velocity_figure": team_views.velocity_per_load_figure(progress),
    }


def _athlete_model_map(progress: read_model.Progress, sessions: dict) -> dict | None:
    """The thesis' figures 14/15 for the athlete: the loads of their latest fitted day over
    their own model curves (that day's body mass and M*, on its machine from its start angle)
    for R = 0, ½, 1 and their fitted R."""
    fitted = [d for d in progress.points if d.fitted and d.body_mass_kg]
    latest = fitted[-1] if fitted else None
    points = team_views.athlete_map_points(latest) if latest else []
    if latest is None or not points:
        return None
    session = sessions.get(latest.session_id)
    machine = session.machine if session is not None else None
    knee = (session.start_knee_angle_deg if session else None) or team_views.DEFAULT_KNEE_ANGLE_DEG
    assert latest.body_mass_kg is not None and latest.m_star_kg.value is not None
    assert latest.r.value is not None
    fitted_r = round(latest.r.value, 2)
    found = model_curves.athlete_curves(
        round(latest.body_mass_kg, 1),
        round(latest.m_star_kg.value, 1),
        float(knee),
        machine.ramp_angle_deg if machine else 30.0,
        machine.chair_mass_kg if machine else 0.0,
        fitted_r,
    )
    return {
        "figure": charts.team_map(
            points, found, fitted_r=fitted_r, points_name=f"test of {latest.test_date:%Y-%m-%d}"
        ),
        "day": latest,
        "knee_angle_deg": knee,
        "machine": machine,
    }


@router.get("/athletes/{athlete_id}", response_class=HTMLResponse)
def athlete_progress(
    request: Request, athlete_id: int, db: DbSession, coach: PageCoach
) -> HTMLResponse:
    context = _progress_context(db, coach, athlete_id)
    context["vbt"] = vbt.athlete_page(db, coach.team_id, athlete_id, request.query_params)
    return page(request, coach, "progress.html", context, active="home")


@router.get("/athletes/{athlete_id}/report", response_class=HTMLResponse)
def athlete_report(
    request: Request, athlete_id: int, db: DbSession, coach: PageCoach
) -> HTMLResponse:
    context = _progress_context(db, coach, athlete_id)
    return page(request, coach, "report.html", context, active="home")


@router.get("/team/map", response_class=HTMLResponse)
def team_map(request: Request, db: DbSession, coach: PageCoach) -> HTMLResponse:
    overview = read_model.team_overview(db, coach.team_id)
    boards = read_model.leaderboards(overview)
    rows = {
        "m_star": team_views.board_rows(boards.m_star),
        "m_star_per_kg": team_views.board_rows(boards.m_star_per_kg),
        "r": team_views.board_rows(boards.r),
    }
    points = team_views.scatter_points(overview)
    on_map = {p.athlete_id for p in points}
    context = {
        "points": points,
        "off_map": [a for a in overview.athletes if a.athlete_id not in on_map],
        "boards": rows,
        "left_out": boards.left_out,
        "map_figure": charts.team_scatter(points),
        "board_figures": {
            "m_star": charts.leaderboard(rows["m_star"], "M*", "kg"),
            "m_star_per_kg": charts.leaderboard(rows["m_star_per_kg"], "M* per kg body mass"),
            "r": charts.leaderboard(rows["r"], "R"),
        },
    }
    return page(request, coach, "team_map.html", context, active="map")
