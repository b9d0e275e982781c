"""The team overview."""

from __future__ import annotations

from fastapi import APIRouter

from app.auth import CurrentActor, DbSession
from app.schemas import Interval, OverviewAthlete, OverviewOut
from app.services import progress

router = APIRouter(prefix="/team", tags=["team"])


@router.get("/overview", response_model=OverviewOut)
def overview(actor: CurrentActor, db: DbSession) -> OverviewOut:
    """Every athlete's latest R and M* (with intervals), the change since the test before."""
    found = progress.team_overview(db, actor.team_id)
    return OverviewOut(
        team_id=found.team_id,
        team_name=found.team_name,
        athletes=[
            OverviewAthlete(
                **(
                    a.__dict__
                    | {"r": Interval(**a.r.__dict__), "m_star_kg": Interval(**a.m_star_kg.__dict__)}
                )
            )
            for a in found.athletes
        ],
    )
