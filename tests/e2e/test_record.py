"""The recording page (issue 17, item 1): synthetic DeviceMotionEvents from a set the engine
generates, dispatched in the page at the recording's timing, are uploaded in our own format
and stored with the reps the engine finds offline in the same samples."""

from __future__ import annotations

import json
import re

import numpy as np

from engine.params import Athlete, Lift, Machine
from engine.signal import analyze_bytes
from engine.synthetic import PhoneArtifacts, synthesize_set
from engine.synthetic_writers import write_recording
from tests.e2e.conftest import axe_violations, log_in

#: Dispatches the events at their times (a busy wait: timers are too coarse for 100 Hz), each
#: a DeviceMotionEvent as a phone's browser makes it.
DISPATCH = """(events) => {
  const t0 = performance.now() + 50;
  for (const [t, g, a, r] of events) {
    while (performance.now() < t0 + t) { /* wait for the sample's time */ }
    window.dispatchEvent(new DeviceMotionEvent("devicemotion", {
      accelerationIncludingGravity: {x: g[0], y: g[1], z: g[2]},
      acceleration: {x: a[0], y: a[1], z: a[2]},
      rotationRate: {alpha: r[0], beta: r[1], gamma: r[2]},
      interval: 10,
    }));
  }
}"""


#: Keeps the text of each file the page sends (the browser does not show a form's blobs).
KEEP_SENT_FILES = """() => {
  const send = window.fetch;
  window.sentFiles = [];
  window.fetch = async (url, options) => {
    window.sentFiles.push(await options.body.get("file").text());
    return send(url, options);
  };
}"""


def _set():
    return synthesize_set(
        Athlete(80.0, 250.0, 0.5),
        Machine(),
        Lift(150.0),
        n_reps=3,
        artifacts=PhoneArtifacts(sample_rate_hz=100.0, noise_m_s2=0.05),
        rng=np.random.default_rng(170),
    )


def test_a_set_recorded_in_the_page_is_stored_with_the_engines_reps(page, server) -> None:
    s = _set()
    gyro = np.zeros_like(s.acc_m_s2) if s.gyro_rad_s is None else s.gyro_rad_s
    rotation = np.degrees(gyro)[:, [2, 0, 1]]  # alpha (z), beta (x), gamma (y)
    events = [
        [1000.0 * (t - s.t_s[0]), g, a, r]
        for t, g, a, r in zip(
            s.t_s.tolist(),
            s.acc_m_s2.tolist(),
            np.asarray(s.linear_acc_m_s2).tolist(),
            rotation.tolist(),
            strict=True,
        )
    ]
    log_in(page, server)
    page.goto("/upload")
    page.click("#record-link")
    page.wait_for_url(re.compile(r"/record$"))
    assert page.evaluate("window.isSecureContext")  # 127.0.0.1 is a secure context
    assert page.is_hidden("#record-insecure")
    # iOS's permission prompt, stubbed: it is asked from the tap on Start
    page.evaluate(
        "() => { window.asked = 0; DeviceMotionEvent.requestPermission = async () => "
        "{ window.asked += 1; return 'granted'; }; }"
    )
    page.select_option("#athlete_id", index=1)
    page.select_option("#machine_id", index=1)
    page.fill("#record-load", "150")
    page.click("#record-start")
    page.wait_for_selector("#record-stop", state="visible")
    assert page.evaluate("window.asked") == 1
    page.evaluate(DISPATCH, events)
    page.evaluate(KEEP_SENT_FILES)
    page.click("#record-stop")
    page.wait_for_selector("#record-session-link", timeout=60_000)
    (sent,) = page.evaluate("window.sentFiles")
    uploaded = sent.encode()
    session_id = page.get_attribute("#record-session-link", "href").rsplit("/", 1)[1]

    (stored,) = page.request.get(f"/api/v1/sessions/{session_id}/recordings").json()
    assert stored["format"] == "legpress-recording"
    # the engine's offline analysis of the samples the page recorded, and of the set itself
    offline = analyze_bytes(uploaded)
    assert offline.format == "legpress-recording"
    # headless Chromium adds one event of its own, all null, kept verbatim: the dispatched
    # events are all there, once each
    samples = json.loads(uploaded)["samples"]
    assert [row[2:5] for row in samples if row[2] is not None] == [e[1] for e in events]
    assert len(stored["reps"]) == len(offline.reps) == len(s.reps)
    for rep, expected in zip(stored["reps"], offline.reps, strict=True):
        assert abs(rep["mean_velocity_m_s"] / expected.mean_velocity_m_s - 1) < 0.01
        assert abs(rep["peak_velocity_m_s"] / expected.peak_velocity_m_s - 1) < 0.01
    # the test day is kept for the next load
    generated = analyze_bytes(write_recording(s, "legpress-recording"))
    for rep, expected in zip(stored["reps"], generated.reps, strict=True):  # the page's stamps
        assert abs(rep["mean_velocity_m_s"] / expected.mean_velocity_m_s - 1) < 0.03
    assert page.is_disabled("#athlete_id")
    assert page.input_value("#record-session") == session_id


def test_an_insecure_context_says_what_to_do(page, server) -> None:
    log_in(page, server)
    page.goto("/record")
    # what an http:// address on the network gives a page: no secure context
    page.evaluate("() => Object.defineProperty(window, 'isSecureContext', {value: false})")
    page.add_init_script("Object.defineProperty(window, 'isSecureContext', {value: false})")
    page.reload()
    assert page.is_visible("#record-insecure")
    assert "legpress serve" in page.inner_text("#record-insecure")
    assert page.is_disabled("#record-start")


def test_the_athlete_page_links_the_recording_page(page, server) -> None:
    log_in(page, server)
    page.goto("/upload")
    athlete = page.eval_on_selector("#athlete_id option:nth-child(2)", "o => o.value")
    page.goto(f"/athletes/{athlete}")
    page.get_by_role("link", name="Record a set").click()
    page.wait_for_url(re.compile(rf"/record\?athlete_id={athlete}$"))
    assert page.input_value("#athlete_id") == athlete


def test_the_page_fits_a_phone_and_passes_axe(phone, server) -> None:
    log_in(phone, server)
    phone.goto("/record")
    assert phone.evaluate("document.documentElement.scrollWidth") <= 375
    start = phone.locator("#record-start").bounding_box()
    assert start is not None and start["height"] >= 44  # a thumb's target
    assert axe_violations(phone) == []
