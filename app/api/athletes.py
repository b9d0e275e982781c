"""Athletes, their anthropometrics and their progress."""

from __future__ import annotations

from fastapi import APIRouter, Query

from app import queries
from app.auth import CurrentActor, DbSession
from app.schemas import (
    AnthropometricsIn,
    AnthropometricsOut,
    AthleteCreate,
    AthleteOut,
    AthleteUpdate,
    Interval,
    LoadVelocity,
    Offset,
    Page,
    PathId,
    PlanOut,
    ProgressOut,
    ProgressPoint,
)
from app.services import athletes, progress

router = APIRouter(prefix="/athletes", tags=["athletes"])


@router.get("", response_model=Page[AthleteOut])
def list_athletes(
    actor: CurrentActor,
    db: DbSession,
    limit: int = Query(50, ge=1, le=queries.MAX_PAGE),
    offset: Offset = 0,
) -> Page[AthleteOut]:
    rows, total = queries.page(db, queries.athletes(actor.team_id), limit=limit, offset=offset)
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
def delete_athlete(athlete_id: PathId, actor: CurrentActor, db: DbSession) -> None:
    """Delete the athlete and all their data (sessions, recordings, fits, measures)."""
    athletes.delete_athlete(db, actor.team_id, athlete_id)


@router.post("/{athlete_id}/anthropometrics", response_model=AnthropometricsOut, status_code=201)
def add_anthropometrics(
    athlete_id: PathId, body: AnthropometricsIn, actor: CurrentActor, db: DbSession
) -> AnthropometricsOut:
    """Record body measures on a date (replacing that date's ones); fits use each day's values."""
    row = athletes.add_anthropometrics(db, actor.team_id, athlete_id, body)
    return AnthropometricsOut.model_validate(row)


@router.delete("/{athlete_id}/anthropometrics/{measure_id}", status_code=204)
def delete_anthropometrics(
    athlete_id: PathId, measure_id: PathId, actor: CurrentActor, db: DbSession
) -> None:
    athletes.delete_anthropometrics(db, actor.team_id, athlete_id, measure_id)


@router.get("/{athlete_id}/progress", response_model=ProgressOut)
def get_progress(athlete_id: PathId, actor: CurrentActor, db: DbSession) -> ProgressOut:
    """R and M* with their intervals per test day, the e1RM and mean velocity per load."""
    found = progress.athlete_progress(db, actor.team_id, athlete_id)
    return ProgressOut(
        athlete_id=found.athlete.id,
        name=found.athlete.name,
        plan=PlanOut.model_validate(found.plan) if found.plan else None,
        points=[
            ProgressPoint(
                session_id=p.session_id,
                test_date=p.test_date,
                fit_status=p.fit_status,  # type: ignore[arg-type]
                r=Interval(**p.r.__dict__),
                m_star_kg=Interval(**p.m_star_kg.__dict__),
                e1rm_kg=p.e1rm_kg,
                body_mass_kg=p.body_mass_kg,
                mean_velocity_by_load=[
                    LoadVelocity(**lv.__dict__) for lv in p.mean_velocity_by_load
                ],
            )
            for p in found.points
        ],
    )
