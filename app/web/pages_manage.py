"""Management pages: athletes with dated anthropometrics, machines, training plans, API tokens.

Each form posts to the service use case through its pydantic schema; a
validation error is shown next to the field it names and the form keeps
what was typed.
"""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response
from pydantic import BaseModel, ValidationError

from app import auth
from app.core.deps import DbSession
from app.core.errors import NotFoundError, ServiceError
from app.schemas import (
    AnthropometricsIn,
    AthleteCreate,
    AthleteUpdate,
    MachineCreate,
    MachineUpdate,
    PhaseIn,
    PlanCreate,
    PlanUpdate,
    TokenIn,
)
from app.services import athletes as athlete_service
from app.services import machines as machine_service
from app.services import plans as plan_service
from app.web import queries
from app.web.deps import CheckedForm, OwnerCoach, PageCoach, page
from app.web.errors import PageRoute
from engine import domain

router = APIRouter(prefix="/manage", route_class=PageRoute)
PHASE_ROWS = 6


def _blank_to_none(values: dict[str, Any]) -> dict[str, Any]:
    """Drop the fields left empty, so the schema's defaults apply."""
    return {k: v for k, v in values.items() if v != ""}


def _errors(exc: ValidationError) -> dict[str, str]:
    out: dict[str, str] = {}
    for err in exc.errors():
        loc = [str(p) for p in err.get("loc", ())]
        key = ".".join(loc) or "form"
        out.setdefault(key, err["msg"].removeprefix("Value error, "))
        out.setdefault("form", "check the fields marked below")
    return out


def _parse(schema: type[BaseModel], values: dict[str, Any]) -> BaseModel:
    return schema.model_validate(_blank_to_none(values))


def _fields(data, names: tuple[str, ...]) -> dict[str, str]:
    return {name: str(data.get(name, "")).strip() for name in names}


# --- athletes ---------------------------------------------------------------------------------

ATHLETE_FIELDS = ("name", "sex", "birth_year", "notes", "plan_id")
MEASURE_FIELDS = ("measured_on", "body_mass_kg", "limb_length_m", "moment_arm_ratio")
DEFAULT_MEASURES = {
    "limb_length_m": f"{domain.LIMB_LENGTH_M:g}",
    "moment_arm_ratio": f"{domain.MOMENT_ARM_RATIO:g}",
}


def _athletes_page(request, db, coach, values=None, errors=None, status_code=200):
    context = {
        "athletes": queries.athletes(db, coach.team_id),
        "plans": queries.plans(db, coach.team_id),
        "values": values or DEFAULT_MEASURES,
        "errors": errors or {},
        "latest": queries.latest_anthropometrics,
    }
    return page(
        request, coach, "manage/athletes.html", context, active="athletes", status_code=status_code
    )


@router.get("/athletes", response_class=HTMLResponse)
def athletes_page(request: Request, db: DbSession, coach: PageCoach) -> HTMLResponse:
    return _athletes_page(request, db, coach)


@router.post("/athletes", response_class=HTMLResponse)
def athlete_create(
    request: Request, db: DbSession, coach: PageCoach, data: CheckedForm
) -> Response:
    values = _fields(data, ATHLETE_FIELDS + MEASURE_FIELDS)
    try:
        measures = _parse(AnthropometricsIn, {k: values[k] for k in MEASURE_FIELDS})
        payload = {k: values[k] for k in ATHLETE_FIELDS} | {"anthropometrics": measures}
        created = athlete_service.create_athlete(
            db, coach.team_id, AthleteCreate.model_validate(_blank_to_none(payload))
        )
    except ValidationError as exc:
        return _athletes_page(request, db, coach, values, _errors(exc), 422)
    except NotFoundError:
        raise  # another team's plan: 404, like every other team's id
    except ServiceError as exc:
        return _athletes_page(request, db, coach, values, {exc.field or "form": exc.message}, 422)
    return RedirectResponse(f"/manage/athletes/{created.id}", status_code=303)


def _athlete_page(request, db, coach, athlete_id, values=None, errors=None, status_code=200):
    athlete = queries.athlete(db, coach.team_id, athlete_id)
    if values is None:
        values = {
            "name": athlete.name,
            "sex": athlete.sex or "",
            "birth_year": str(athlete.birth_year or ""),
            "notes": athlete.notes,
            "plan_id": str(athlete.plan_id or ""),
        }
        latest = queries.latest_anthropometrics(athlete)
        values["limb_length_m"] = str(latest.limb_length_m if latest else domain.LIMB_LENGTH_M)
        values["moment_arm_ratio"] = str(
            latest.moment_arm_ratio if latest else domain.MOMENT_ARM_RATIO
        )
    context = {
        "athlete": athlete,
        "plans": queries.plans(db, coach.team_id),
        "values": values,
        "errors": errors or {},
    }
    return page(
        request, coach, "manage/athlete.html", context, active="athletes", status_code=status_code
    )


@router.get("/athletes/{athlete_id}", response_class=HTMLResponse)
def athlete_page(
    request: Request, athlete_id: int, db: DbSession, coach: PageCoach
) -> HTMLResponse:
    return _athlete_page(request, db, coach, athlete_id)


@router.post("/athletes/{athlete_id}", response_class=HTMLResponse)
def athlete_update(
    request: Request, athlete_id: int, db: DbSession, coach: PageCoach, data: CheckedForm
) -> Response:
    values = _fields(data, ATHLETE_FIELDS)
    try:
        update = _parse(AthleteUpdate, values)
        athlete_service.update_athlete(db, coach.team_id, athlete_id, update)
        if not values["plan_id"]:
            queries.athlete(db, coach.team_id, athlete_id).plan_id = None
    except ValidationError as exc:
        return _athlete_page(request, db, coach, athlete_id, values, _errors(exc), 422)
    except ServiceError as exc:
        errors = {exc.field or "form": exc.message}
        return _athlete_page(request, db, coach, athlete_id, values, errors, 422)
    return RedirectResponse(f"/manage/athletes/{athlete_id}?saved=1", status_code=303)


@router.post("/athletes/{athlete_id}/measures", response_class=HTMLResponse)
def athlete_add_measures(
    request: Request, athlete_id: int, db: DbSession, coach: PageCoach, data: CheckedForm
) -> Response:
    values = _fields(data, MEASURE_FIELDS)
    try:
        measures = _parse(AnthropometricsIn, values)
        athlete_service.add_anthropometrics(db, coach.team_id, athlete_id, measures)
    except ValidationError as exc:
        return _athlete_page(request, db, coach, athlete_id, None, _errors(exc), 422)
    except ServiceError as exc:
        errors = {exc.field or "form": exc.message}
        return _athlete_page(request, db, coach, athlete_id, None, errors, 422)
    return RedirectResponse(f"/manage/athletes/{athlete_id}", status_code=303)


@router.post("/athletes/{athlete_id}/measures/{measure_id}/delete")
def athlete_delete_measures(
    request: Request,
    athlete_id: int,
    measure_id: int,
    db: DbSession,
    coach: PageCoach,
    _form: CheckedForm,
) -> Response:
    athlete_service.delete_anthropometrics(db, coach.team_id, athlete_id, measure_id)
    return RedirectResponse(f"/manage/athletes/{athlete_id}", status_code=303)


@router.post("/athletes/{athlete_id}/delete")
def athlete_delete(
    request: Request, athlete_id: int, db: DbSession, coach: OwnerCoach, data: CheckedForm
) -> Response:
    athlete = queries.athlete(db, coach.team_id, athlete_id)
    if str(data.get("confirm", "")).strip() != athlete.name:
        errors = {"confirm": f"type the athlete's name ({athlete.name}) to confirm"}
        return _athlete_page(request, db, coach, athlete_id, None, errors, 422)
    athlete_service.delete_athlete(db, coach.team_id, athlete_id)
    return RedirectResponse("/manage/athletes", status_code=303)


# --- machines ---------------------------------------------------------------------------------

MACHINE_FIELDS = ("name", "ramp_angle_deg", "chair_mass_kg", "friction_n", "notes")
DEFAULT_MACHINE = {
    "ramp_angle_deg": f"{domain.RAMP_ANGLE_DEG:g}",
    "chair_mass_kg": "0",
    "friction_n": "0",
}


def _machines_page(request, db, coach, values=None, errors=None, status_code=200, edit=None):
    context = {
        "machines": queries.machines(db, coach.team_id),
        "values": values or DEFAULT_MACHINE,
        "errors": errors or {},
        "edit": edit,
    }
    return page(
        request, coach, "manage/machines.html", context, active="machines", status_code=status_code
    )


@router.get("/machines", response_class=HTMLResponse)
def machines_page(
    request: Request, db: DbSession, coach: PageCoach, edit: int | None = None
) -> HTMLResponse:
    values = None
    if edit is not None:
        m = queries.machine(db, coach.team_id, edit)
        values = {
            "name": m.name,
            "ramp_angle_deg": f"{m.ramp_angle_deg:g}",
            "chair_mass_kg": f"{m.chair_mass_kg:g}",
            "friction_n": f"{m.friction_n:g}",
            "notes": m.notes,
        }
    return _machines_page(request, db, coach, values, edit=edit)


@router.post("/machines", response_class=HTMLResponse)
def machine_save(request: Request, db: DbSession, coach: PageCoach, data: CheckedForm) -> Response:
    values = _fields(data, MACHINE_FIELDS)
    edit = int(data["machine_id"]) if str(data.get("machine_id", "")).isdigit() else None
    if edit is not None:
        queries.machine(db, coach.team_id, edit)  # another team's machine: 404, not a form error
    try:
        if edit is None:
            machine_service.create_machine(db, coach.team_id, _parse(MachineCreate, values))
        else:
            update = _parse(MachineUpdate, values)
            machine_service.update_machine(db, coach.team_id, edit, update)
    except ValidationError as exc:
        return _machines_page(request, db, coach, values, _errors(exc), 422, edit)
    except ServiceError as exc:
        errors = {exc.field or "form": exc.message}
        return _machines_page(request, db, coach, values, errors, 422, edit)
    return RedirectResponse("/manage/machines", status_code=303)


# --- plans ------------------------------------------------------------------------------------

PLAN_FIELDS = ("name", "start_date", "end_date", "goal", "notes")
PHASE_FIELDS = ("name", "start_date", "end_date", "goal")


def _phase_values(data) -> list[dict[str, str]]:
    columns = {f: data.getlist(f"phase_{f}") for f in PHASE_FIELDS}
    n = max((len(v) for v in columns.values()), default=0)
    rows = [
        {f: str(columns[f][i]).strip() if i < len(columns[f]) else "" for f in PHASE_FIELDS}
        for i in range(n)
    ]
    return [r for r in rows if any(r.values())]


def _plans_page(request, db, coach, values=None, errors=None, status_code=200, edit=None):
    values = values or {"phases": []}
    phases = list(values.get("phases", []))
    phases += [dict.fromkeys(PHASE_FIELDS, "")] * max(0, PHASE_ROWS - len(phases))
    plans = queries.plans(db, coach.team_id)
    on_plan = {
        p.id: [a for a in queries.athletes(db, coach.team_id) if a.plan_id == p.id] for p in plans
    }
    tests = {
        p.id: sorted(
            (
                s
                for a in on_plan[p.id]
                for s in queries.sessions_of_athlete(db, coach.team_id, a.id)
                if p.start_date <= s.test_date <= p.end_date
            ),
            key=lambda s: s.test_date,
        )
        for p in plans
    }
    context = {
        "plans": plans,
        "on_plan": on_plan,
        "tests": tests,
        "values": values,
        "phases": phases,
        "errors": errors or {},
        "edit": edit,
    }
    return page(
        request, coach, "manage/plans.html", context, active="plans", status_code=status_code
    )


@router.get("/plans", response_class=HTMLResponse)
def plans_page(
    request: Request, db: DbSession, coach: PageCoach, edit: int | None = None
) -> HTMLResponse:
    values = None
    if edit is not None:
        p = queries.plan(db, coach.team_id, edit)
        values = {
            "name": p.name,
            "start_date": p.start_date.isoformat(),
            "end_date": p.end_date.isoformat(),
            "goal": p.goal,
            "notes": p.notes,
            "phases": [
                {
                    "name": ph.name,
                    "start_date": ph.start_date.isoformat(),
                    "end_date": ph.end_date.isoformat(),
                    "goal": ph.goal,
                }
                for ph in p.phases
            ],
        }
    return _plans_page(request, db, coach, values, edit=edit)


@router.post("/plans", response_class=HTMLResponse)
def plan_save(request: Request, db: DbSession, coach: PageCoach, data: CheckedForm) -> Response:
    values: dict[str, Any] = _fields(data, PLAN_FIELDS)
    phases = _phase_values(data)
    edit = int(data["plan_id"]) if str(data.get("plan_id", "")).isdigit() else None
    if edit is not None:
        queries.plan(db, coach.team_id, edit)  # another team's plan: 404, not a form error
    try:
        phase_models = [_parse(PhaseIn, ph) for ph in phases]
        payload = _blank_to_none(values) | {"phases": phase_models}
        if edit is None:
            plan_service.create_plan(db, coach.team_id, PlanCreate.model_validate(payload))
        else:
            plan_service.update_plan(db, coach.team_id, edit, PlanUpdate.model_validate(payload))
    except ValidationError as exc:
        values["phases"] = phases
        return _plans_page(request, db, coach, values, _errors(exc), 422, edit)
    except ServiceError as exc:
        values["phases"] = phases
        errors = {exc.field or "form": exc.message}
        return _plans_page(request, db, coach, values, errors, 422, edit)
    return RedirectResponse("/manage/plans", status_code=303)


# --- API tokens -------------------------------------------------------------------------------


def _tokens_page(request, db, coach, created=None, errors=None, status_code=200):
    context = {
        "tokens": auth.list_api_tokens(db, coach.team_id),
        "created": created,
        "errors": errors or {},
    }
    return page(
        request, coach, "manage/tokens.html", context, active="tokens", status_code=status_code
    )


@router.get("/tokens", response_class=HTMLResponse)
def tokens_page(request: Request, db: DbSession, coach: PageCoach) -> HTMLResponse:
    return _tokens_page(request, db, coach)


@router.post("/tokens", response_class=HTMLResponse)
def token_create(request: Request, db: DbSession, coach: OwnerCoach, data: CheckedForm) -> Response:
    try:
        body = TokenIn.model_validate({"name": str(data.get("name", "")).strip()})
        row, raw = auth.create_api_token(
            db, request.app.state.settings, team_id=coach.team_id, name=body.name, coach_id=coach.id
        )
    except ValidationError as exc:
        return _tokens_page(request, db, coach, errors=_errors(exc), status_code=422)
    except ServiceError as exc:
        return _tokens_page(request, db, coach, errors={"name": exc.message}, status_code=422)
    # Shown once, on this response only (never stored in clear, never in a redirect URL).
    response = _tokens_page(request, db, coach, created=(row, raw))
    response.headers["Cache-Control"] = "no-store"
    return response


@router.post("/tokens/{token_id}/revoke")
def token_revoke(
    request: Request, token_id: int, db: DbSession, coach: OwnerCoach, _form: CheckedForm
) -> Response:
    auth.revoke_api_token(db, team_id=coach.team_id, token_id=token_id)
    return RedirectResponse("/manage/tokens", status_code=303)
