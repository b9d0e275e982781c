"""Team home, athlete progress, printable report and the team map with leaderboards."""

from __future__ import annotations

import itertools

from fastapi import APIRouter, Request
from fastapi.responses import HTMLResponse

from app import charts
from app.auth import DbSession
from app.web import model_curves, queries, views
from app.web.deps import PageCoach, page
from app.web.errors import PageRoute

router = APIRouter(route_class=PageRoute)


@router.get("/", response_class=HTMLResponse)
def team_home(request: Request, db: DbSession, coach: PageCoach) -> HTMLResponse:
    summaries = queries.team_summaries(db, coach.team_id)
    thresholds = views.team_thresholds(summaries)
    rows = [
        {
            "s": s,
            "r": views.r_estimate(s.latest) if s.latest else None,
            "m": views.m_star_estimate(s.latest) if s.latest else None,
            "changes": views.session_changes(s.previous, s.latest, thresholds),
        }
        for s in summaries
    ]
    context = {"rows": rows, "thresholds": thresholds}
    return page(request, coach, "home.html", context, active="home")


def _progress_context(db, coach, athlete_id: int) -> dict:
    athlete = queries.athlete(db, coach.team_id, athlete_id)
    sessions = queries.sessions_of_athlete(db, coach.team_id, athlete_id)
    plan = queries.plan(db, coach.team_id, athlete.plan_id) if athlete.plan_id else None
    thresholds = views.team_thresholds(queries.team_summaries(db, coach.team_id))
    fitted = [s for s in sessions if s.fit_r is not None]
    days = views.load_days(sessions)
    changes = []
    for before, after in itertools.pairwise(fitted):
        changes.append((after, views.session_changes(before, after, thresholds)))
    return {
        "athlete": athlete,
        "sessions": sessions,
        "plan": plan,
        "measures": list(reversed(athlete.anthropometrics)),
        "changes": changes,
        "velocity_changes": views.velocity_changes(days, thresholds.velocity_m_s),
        "thresholds": thresholds,
        "progress_figure": views.progress_figure(sessions, plan) if fitted else None,
        "velocity_figure": views.velocity_per_load_figure(days, plan) if days else None,
    }


@router.get("/athletes/{athlete_id}", response_class=HTMLResponse)
def athlete_progress(
    request: Request, athlete_id: int, db: DbSession, coach: PageCoach
) -> HTMLResponse:
    context = _progress_context(db, coach, athlete_id)
    return page(request, coach, "progress.html", context, active="home")


@router.get("/athletes/{athlete_id}/report", response_class=HTMLResponse)
def athlete_report(
    request: Request, athlete_id: int, db: DbSession, coach: PageCoach
) -> HTMLResponse:
    context = _progress_context(db, coach, athlete_id)
    return page(request, coach, "report.html", context, active="home")


@router.get("/team/map", response_class=HTMLResponse)
def team_map(request: Request, db: DbSession, coach: PageCoach) -> HTMLResponse:
    summaries = queries.team_summaries(db, coach.team_id)
    latest = [s for s in summaries if s.latest is not None]
    bm, m_star = model_curves.reference(
        [s.body_mass_kg for s in latest if s.body_mass_kg],
        [s.latest.fit_m_star_kg for s in latest if s.latest.fit_m_star_kg],
    )
    machine, knee = views.typical_setup(summaries)
    boards = views.leaderboards(summaries)
    context = {
        "reference": (bm, m_star),
        "machine": machine,
        "knee_angle_deg": knee,
        "boards": boards,
        "map_figure": charts.team_map(
            views.team_map_points(summaries),
            model_curves.curves(
                bm,
                m_star,
                knee_angle_deg=knee,
                ramp_angle_deg=machine.ramp_angle_deg if machine else 30.0,
                chair_mass_kg=machine.chair_mass_kg if machine else 0.0,
            ),
        ),
        "board_figures": {
            "m_star": charts.leaderboard(boards.m_star, "M*", "kg"),
            "m_star_per_kg": charts.leaderboard(boards.m_star_per_kg, "M* per kg body mass"),
            "r": charts.leaderboard(boards.r, "R"),
        },
    }
    return page(request, coach, "team_map.html", context, active="map")
