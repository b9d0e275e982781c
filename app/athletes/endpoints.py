"""Athletes, their anthropometrics and their progress."""

from __future__ import annotations

import datetime as dt

from fastapi import APIRouter, Query, Request, Response

from app.accounts.deps import CurrentActor, OwnerActor
from app.athletes import queries, vbt
from app.athletes import service as athletes
from app.athletes.schemas import (
    AnthropometricsIn,
    AnthropometricsOut,
    AthleteCreate,
    AthleteOut,
    AthleteUpdate,
    LoadSuggestionOut,
    RepHistoryOut,
    VelocityZonesOut,
)
from app.core import queries as core_queries
from app.core.deps import DbSession, run_db
from app.core.responses import json_response
from app.core.schemas import Offset, Page, PathId
from app.sessions import pooling
from app.team import read_model
from app.team import service as progress
from app.team.schemas import PooledFitOut, ProgressOut

router = APIRouter(prefix="/athletes", tags=["athletes"])


@router.get("", response_model=Page[AthleteOut])
def list_athletes(
    actor: CurrentActor,
    db: DbSession,
    limit: int = Query(50, ge=1, le=core_queries.MAX_PAGE),
    offset: Offset = 0,
) -> Page[AthleteOut]:
    rows, total = core_queries.page(db, queries.athletes(actor.team_id), limit=limit, offset=offset)
    return Page[AthleteOut](
        items=[AthleteOut.model_validate(r) for r in rows], total=total, limit=limit, offset=offset
    )


@router.post("", response_model=AthleteOut, status_code=201)
def create_athlete(body: AthleteCreate, actor: CurrentActor, db: DbSession) -> AthleteOut:
    return AthleteOut.model_validate(athletes.create_athlete(db, actor.team_id, body))


@router.get("/{athlete_id}", response_model=AthleteOut)
def get_athlete(athlete_id: PathId, actor: CurrentActor, db: DbSession) -> AthleteOut:
    return AthleteOut.model_validate(queries.athlete(db, actor.team_id, athlete_id))


@router.patch("/{athlete_id}", response_model=AthleteOut)
def update_athlete(
    athlete_id: PathId, body: AthleteUpdate, actor: CurrentActor, db: DbSession
) -> AthleteOut:
    return AthleteOut.model_validate(athletes.update_athlete(db, actor.team_id, athlete_id, body))


@router.delete("/{athlete_id}", status_code=204)
def delete_athlete(athlete_id: PathId, actor: OwnerActor, db: DbSession) -> None:
    """Delete the athlete and all their data (sessions, recordings, fits, measures)."""
    athletes.delete_athlete(db, actor.team_id, athlete_id)


@router.post("/{athlete_id}/anthropometrics", response_model=AnthropometricsOut, status_code=201)
def add_anthropometrics(
    athlete_id: PathId, body: AnthropometricsIn, actor: CurrentActor, db: DbSession
) -> AnthropometricsOut:
    """Record body measures on a date (replacing that date's ones); fits use each day's values.

    The test days whose fit reads other measures now are fitted again; until the new fit
    lands their session reads `stale: true`. A body mass is one the fit takes
    (engine.domain: 20-300 kg).
    """
    row = athletes.add_anthropometrics(db, actor.team_id, athlete_id, body)
    return AnthropometricsOut.model_validate(row)


@router.delete("/{athlete_id}/anthropometrics/{measure_id}", status_code=204)
def delete_anthropometrics(
    athlete_id: PathId, measure_id: PathId, actor: CurrentActor, db: DbSession
) -> None:
    """Delete the measures of a date; the test days that read them are fitted again."""
    athletes.delete_anthropometrics(db, actor.team_id, athlete_id, measure_id)


@router.get("/{athlete_id}/progress", response_model=ProgressOut)
async def get_progress(
    athlete_id: PathId, request: Request, actor: CurrentActor, db: DbSession
) -> Response:
    """R and M* with their intervals per test day, the e1RM and mean velocity per load."""
    # async, so a bounded read of the embedded database runs inline (app.core.deps.run_db).
    found = await run_db(request, progress.athlete_progress, db, actor.team_id, athlete_id)
    return json_response(found, request)


@router.get("/{athlete_id}/velocity-zones", response_model=VelocityZonesOut)
def get_velocity_zones(athlete_id: PathId, actor: CurrentActor, db: DbSession) -> VelocityZonesOut:
    """Strength, strength-speed, speed-strength and speed zones (load and mean-velocity
    ranges) from the athlete's latest load–velocity profile (engine.vbt.velocity_zones)."""
    found = vbt.athlete_profile(db, actor.team_id, athlete_id)
    return VelocityZonesOut.of(athlete_id, found, vbt.NO_PROFILE)


@router.get("/{athlete_id}/load-suggestion", response_model=LoadSuggestionOut)
def get_load_suggestion(
    athlete_id: PathId,
    actor: CurrentActor,
    db: DbSession,
    percent_1rm: float | None = Query(None, gt=0, le=100, description="target load [% 1RM]"),
    mean_velocity_m_s: float | None = Query(
        None, gt=0, lt=10, description="target mean concentric velocity [m/s]"
    ),
    unit: vbt.Unit = "kg",
    step: float | None = Query(
        None, gt=0, le=50, description="round to this step [unit]; 0.5 kg or 1 lb by default"
    ),
) -> LoadSuggestionOut:
    """The load for exactly one target (a %1RM or a mean velocity) from the athlete's latest
    load–velocity profile, rounded to the step; 409 while the athlete has no profile."""
    found, suggestion = vbt.athlete_load_suggestion(
        db,
        actor.team_id,
        athlete_id,
        percent_1rm=percent_1rm,
        mean_velocity_m_s=mean_velocity_m_s,
        unit=unit,
        step=step,
    )
    return LoadSuggestionOut.of(athlete_id, found, suggestion)


@router.get("/{athlete_id}/rep-history", response_model=RepHistoryOut)
def get_rep_history(athlete_id: PathId, actor: CurrentActor, db: DbSession) -> RepHistoryOut:
    """Each rep's mean and peak velocity over the athlete's test days (newest first), with
    each set's velocity loss over its full reps."""
    return RepHistoryOut.of(athlete_id, vbt.rep_history(db, actor.team_id, athlete_id))


def _window(start: dt.date | None, end: dt.date | None) -> tuple[dt.date, dt.date] | None:
    """A coach-chosen window where both ends are given; else None (the athlete's plan's)."""
    return (start, end) if start is not None and end is not None else None


@router.get("/{athlete_id}/pooled-fit", response_model=PooledFitOut)
def get_pooled_fit(
    athlete_id: PathId,
    actor: CurrentActor,
    db: DbSession,
    start: dt.date | None = None,
    end: dt.date | None = None,
) -> PooledFitOut:
    """The pooled R of the athlete's test days in a window (their plan's, or start..end)."""
    window = _window(start, end)
    pooled = read_model.athlete_pooled(db, actor.team_id, athlete_id, window)
    return PooledFitOut.model_validate(pooled, from_attributes=True)


@router.post("/{athlete_id}/pooled-fit", response_model=PooledFitOut, status_code=202)
def request_pooled_fit(
    athlete_id: PathId,
    actor: CurrentActor,
    db: DbSession,
    start: dt.date | None = None,
    end: dt.date | None = None,
) -> PooledFitOut:
    """Pool the athlete's test days in start..end (their plan's window by default)."""
    window = _window(start, end)
    run = pooling.request_window(db, actor.team_id, athlete_id, window)
    db.flush()
    state = read_model.pooled_r(pooling.state(db, athlete_id, (run.window_start, run.window_end)))
    return PooledFitOut.model_validate(state, from_attributes=True)
