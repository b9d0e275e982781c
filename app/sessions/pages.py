"""Upload a test day's recordings, see the reps, exclude one, follow the fit, see the result."""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass, field

from fastapi import APIRouter, Request
from fastapi.responses import HTMLResponse, JSONResponse, RedirectResponse, Response
from starlette.datastructures import UploadFile

from app.athletes import queries as athlete_queries
from app.athletes import vbt
from app.core.deps import DbSession
from app.core.errors import NotFoundError, ServiceError
from app.machines import queries as machine_queries
from app.models import ACCELERATION_UNITS
from app.sessions import page_actions, queries, views
from app.sessions.ingest import describe_size
from app.sessions.schemas import LB_TO_KG
from app.web.deps import CheckedForm, PageCoach, page
from app.web.errors import PageRoute
from engine import domain
from engine.signal import REP_FLAGS, START_KINDS

router = APIRouter(route_class=PageRoute)

FILE_SLOTS = 4


@dataclass
class FileSlot:
    """One file row of the upload form: the load typed, and what became of the file."""

    index: int
    load: str = ""
    filename: str = ""
    error: str = ""
    saved: str = ""
    #: The load looks unlikely for the athlete: stored once the coach confirms it.
    confirm: bool = False


@dataclass
class UploadForm:
    athlete_id: str = ""
    machine_id: str = ""
    test_date: str = ""
    knee_angle_deg: str = f"{domain.KNEE_ANGLE_DEG:g}"
    unit: str = "kg"
    #: Acceleration unit of files whose header states none; "" reads it from the file.
    units: str = ""
    notes: str = ""
    session_id: str = ""
    #: The coach confirmed the loads that look unlikely for the athlete.
    confirm_loads: bool = False
    files: list[FileSlot] = field(default_factory=list)
    errors: dict[str, str] = field(default_factory=dict)


def _form_page(request, db, coach, form: UploadForm, status_code: int = 200) -> HTMLResponse:
    limit = request.app.state.settings.max_upload_bytes
    context = {
        "form": form,
        "athletes": athlete_queries.all_athletes(db, coach.team_id),
        "machines": machine_queries.all_machines(db, coach.team_id),
        "max_upload_bytes": limit,
        "max_upload_text": describe_size(limit),
        "acceleration_units": ACCELERATION_UNITS,
    }
    return page(request, coach, "upload.html", context, active="upload", status_code=status_code)


@router.get("/upload", response_class=HTMLResponse)
def upload_form(
    request: Request, db: DbSession, coach: PageCoach, athlete_id: str = ""
) -> HTMLResponse:
    form = UploadForm(athlete_id=athlete_id, test_date=dt.date.today().isoformat())
    form.files = [FileSlot(i) for i in range(FILE_SLOTS)]
    return _form_page(request, db, coach, form)


@router.get("/record", response_class=HTMLResponse)
def record_page(
    request: Request, db: DbSession, coach: PageCoach, athlete_id: str = ""
) -> HTMLResponse:
    """Record a set with this phone's motion sensors; it is uploaded to ``POST /upload`` in
    legpress's own format (docs/recording-format.md)."""
    form = UploadForm(athlete_id=athlete_id, test_date=dt.date.today().isoformat())
    context = {
        "form": form,
        "athletes": athlete_queries.all_athletes(db, coach.team_id),
        "machines": machine_queries.all_machines(db, coach.team_id),
    }
    return page(request, coach, "record.html", context, active="upload")


def _parse_load(text: str, unit: str) -> float:
    try:
        value = float(text.replace(",", "."))
    except ValueError:
        raise ValueError(f"the load {text!r} is not a number") from None
    if not domain.LOAD_KG.low < value < domain.LOAD_KG.high:
        raise ValueError(
            f"the load must be between {domain.LOAD_KG.low:g} and {domain.LOAD_KG.high:g}"
        )
    return value * LB_TO_KG if unit == "lb" else value


def _read_upload_form(data) -> tuple[UploadForm, list[tuple[FileSlot, UploadFile]]]:
    """The typed values (kept for a re-display) and the files chosen, each with its row."""
    form = UploadForm(
        athlete_id=str(data.get("athlete_id", "")),
        machine_id=str(data.get("machine_id", "")),
        test_date=str(data.get("test_date", "")),
        knee_angle_deg=str(data.get("knee_angle_deg", f"{domain.KNEE_ANGLE_DEG:g}")),
        unit="lb" if data.get("unit") == "lb" else "kg",
        units=str(data.get("units", "")),
        notes=str(data.get("notes", "")),
        session_id=str(data.get("session_id", "")),
        confirm_loads=bool(data.get("confirm_loads")),
    )
    loads = data.getlist("load")
    files = data.getlist("file")
    chosen = []
    for i in range(max(len(loads), len(files), 1)):
        slot = FileSlot(i, load=str(loads[i]) if i < len(loads) else "")
        upload = files[i] if i < len(files) else None
        if isinstance(upload, UploadFile) and upload.filename:
            slot.filename = upload.filename
            chosen.append((slot, upload))
        form.files.append(slot)
    return form, chosen


def _analyse_files(request, db, form, chosen) -> list:
    """Read and analyse each chosen file before anything is written: no transaction, and so
    no SQLite write lock, is held meanwhile. A file that fails gets its error in words."""
    page_actions.end_reads(db)
    try:
        page_actions.check_units(form.units)
    except ServiceError:
        return []  # the form says so; no file is read with a unit the form does not offer
    analysed = []
    for slot, upload in chosen:
        try:
            name = upload.filename or "recording"
            settings = request.app.state.settings
            analysed.append(
                (slot, page_actions.analyse_file(settings, name, upload.file.read(), form.units))
            )
        except ServiceError as exc:
            slot.error = exc.message
    return analysed


def _store_files(db, coach, session, analysed, unit: str, confirm: bool = False) -> int:
    """Store each analysed file (a short write); a file that fails gets its error. Returns saved."""
    saved = 0
    for slot, upload in analysed:
        try:
            load_kg = _parse_load(slot.load, unit)
        except ValueError as exc:
            slot.error = f"{exc}; type the load lifted in this file"
            continue
        try:
            recording = page_actions.store_file(
                db, coach.team_id, session.id, upload, load_kg, confirm
            )
        except ServiceError as exc:
            slot.error, slot.confirm = exc.message, exc.code == "needs_confirmation"
            continue
        saved += 1
        slot.saved = f"{len(recording.reps)} reps found ({recording.format})"
    return saved


@router.post("/upload", response_class=HTMLResponse)
def upload_submit(request: Request, db: DbSession, coach: PageCoach, data: CheckedForm) -> Response:
    form, chosen = _read_upload_form(data)
    analysed = _analyse_files(request, db, form, chosen)
    session = None
    created_here = not form.session_id
    try:
        page_actions.check_units(form.units)
        session = page_actions.session_for_upload(db, coach.team_id, form)
    except NotFoundError:
        raise  # another team's session, athlete or machine: 404, like every other team's id
    except ServiceError as exc:
        form.errors[exc.field or "form"] = exc.message
    except ValueError as exc:
        form.errors["form"] = str(exc)
    if not chosen and not form.errors:
        form.errors["file"] = "choose at least one recording (CSV or zip export)"

    saved = 0
    if session is not None and not form.errors:
        saved = _store_files(db, coach, session, analysed, form.unit, form.confirm_loads)
        form.session_id = str(session.id)
    if not form.errors and not any(slot.error for slot in form.files):
        return RedirectResponse(f"/sessions/{session.id}", status_code=303)
    if saved:
        db.commit()  # keep what was read; the form offers the failed files again
    elif created_here:
        db.rollback()  # nothing was read: no empty test session is left behind
        form.session_id = ""
    form.files += [FileSlot(i) for i in range(len(form.files), FILE_SLOTS)]
    return _form_page(request, db, coach, form, status_code=422)


@router.get("/sessions/{session_id}", response_class=HTMLResponse)
def session_page(
    request: Request, session_id: int, db: DbSession, coach: PageCoach
) -> HTMLResponse:
    session = queries.session_with_reps(db, coach.team_id, session_id, with_series=True)
    state = page_actions.fit_state(db, coach.team_id, session_id)
    job, day = state.job, state.day
    quality, quality_sentence = views.quality_of(day)
    fitted = session.fit_r is not None and day is not None
    context = {
        "s": session,
        "job": job,
        "status": page_actions.fit_status(state),
        "day": day,
        "quality": quality,
        "quality_sentence": quality_sentence,
        "r": views.r_estimate(session),
        "m": views.m_star_estimate(session),
        "recording_figures": {rec.id: views.recording_figure(rec) for rec in session.recordings},
        "velocity_loss": {rec.id: vbt.set_loss(rec.reps) for rec in session.recordings},
        "rep_losses": {rec.id: vbt.rep_losses(rec.reps) for rec in session.recordings},
        "left_out_notes": views.left_out_notes(session),
        "rep_state": views.rep_state,
        "rep_flags": REP_FLAGS,
        "start_kinds": START_KINDS,
        "fit_figure": views.fit_overlay_figure(session, day) if fitted else None,
        "profile_figure": views.load_velocity_figure(session, day) if fitted else None,
    }
    return page(request, coach, "session.html", context, active="upload")


@router.get("/sessions/{session_id}/fit.json")
def session_fit_status(session_id: int, db: DbSession, coach: PageCoach) -> JSONResponse:
    """What the session page polls while the fit runs."""
    state = page_actions.fit_state(db, coach.team_id, session_id)
    return JSONResponse(
        {"status": page_actions.fit_status(state), "error": state.job.error if state.job else None},
        headers={"Cache-Control": "no-store"},
    )


@router.post("/sessions/{session_id}/reps/{rep_id}")
def set_rep_excluded(
    request: Request,
    session_id: int,
    rep_id: int,
    db: DbSession,
    coach: PageCoach,
    data: CheckedForm,
) -> Response:
    excluded = data.get("excluded") == "1"
    page_actions.set_rep_excluded(db, coach.team_id, session_id, rep_id, excluded)
    return RedirectResponse(f"/sessions/{session_id}#rep-{rep_id}", status_code=303)


@router.post("/sessions/{session_id}/recordings/{recording_id}/delete")
def delete_recording(
    request: Request,
    session_id: int,
    recording_id: int,
    db: DbSession,
    coach: PageCoach,
    _form: CheckedForm,
) -> Response:
    page_actions.delete_recording(db, coach.team_id, session_id, recording_id)
    return RedirectResponse(f"/sessions/{session_id}", status_code=303)


@router.post("/sessions/{session_id}/refit")
def refit(
    request: Request, session_id: int, db: DbSession, coach: PageCoach, _form: CheckedForm
) -> Response:
    page_actions.request_refit(db, coach.team_id, session_id)
    return RedirectResponse(f"/sessions/{session_id}", status_code=303)


@router.post("/sessions/{session_id}/reprocess")
def reprocess(
    request: Request, session_id: int, db: DbSession, coach: PageCoach, _form: CheckedForm
) -> Response:
    page_actions.reprocess(db, coach.team_id, session_id)
    return RedirectResponse(f"/sessions/{session_id}", status_code=303)
