"""A recording in legpress's own format (docs/recording-format.md) is uploaded like any export:
stored verbatim, analysed to the reps of the same set in a phone app's CSV."""

from __future__ import annotations

import hashlib

import numpy as np
from sqlalchemy import select

from app.models import Recording
from engine.params import Athlete, Lift, Machine
from engine.synthetic import synthesize_set
from engine.synthetic_writers import write_recording
from tests.app.conftest import seed_session, upload


def test_our_json_recording_is_stored_verbatim_and_gives_the_csvs_reps(app, team_a) -> None:
    athlete = Athlete(body_mass_kg=80, one_rm_kg=250, fast_fraction=0.5)
    s = synthesize_set(athlete, Machine(), Lift(150.0), n_reps=3, rng=np.random.default_rng(4))
    ours, csv = write_recording(s, "legpress-recording"), write_recording(s, "phyphox-csv")
    sid = seed_session(team_a.api)["session_id"]

    got = upload(team_a.api, sid, ours, 150.0, name="set.json")
    assert got.status_code == 201, got.text
    again = upload(team_a.api, sid, csv, 150.0, name="set.csv")
    assert again.status_code == 201, again.text
    json_rec, csv_rec = got.json()["recording"], again.json()["recording"]
    assert json_rec["format"] == "legpress-recording"
    assert len(json_rec["reps"]) == len(csv_rec["reps"]) == 3
    for a, b in zip(json_rec["reps"], csv_rec["reps"], strict=True):
        assert abs(a["mean_velocity_m_s"] / b["mean_velocity_m_s"] - 1) < 0.005
        assert abs(a["peak_velocity_m_s"] / b["peak_velocity_m_s"] - 1) < 0.005

    with app.state.db.read() as db:
        stored = db.scalars(select(Recording).where(Recording.id == json_rec["id"])).one()
        assert stored.content == ours
        assert stored.sha256 == hashlib.sha256(ours).hexdigest()
