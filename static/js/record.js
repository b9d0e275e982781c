// The recording page: devicemotion samples kept verbatim, uploaded in legpress's own format
// (docs/recording-format.md) to POST /upload, the same path as a file chosen on the upload page.
(() => {
  "use strict";
  const form = document.getElementById("record-form");
  if (!form) return;
  const startButton = document.getElementById("record-start");
  const stopButton = document.getElementById("record-stop");
  const status = document.getElementById("record-status");
  const count = document.getElementById("record-count");
  const session = document.getElementById("record-session");
  const COLUMNS = [
    "time_stamp_ms", "interval_ms",
    "aig_x", "aig_y", "aig_z", "acc_x", "acc_y", "acc_z",
    "rot_alpha", "rot_beta", "rot_gamma",
  ];
  let samples = [];
  let clientId = "";
  let startedAt = "";
  let wakeLock = null;

  const say = (text, isError = false) => {
    status.textContent = text;
    status.classList.toggle("field-error", isError);
  };

  if (!window.isSecureContext) {
    document.getElementById("record-insecure").hidden = false;
    startButton.disabled = true;
    return;
  }
  if (!("DeviceMotionEvent" in window)) {
    say("This browser gives pages no motion sensors: record in another browser, or upload a file.", true);
    startButton.disabled = true;
    return;
  }

  const value = (o, key) => (o && typeof o[key] === "number" ? o[key] : null);
  const onMotion = (e) => {
    const g = e.accelerationIncludingGravity, a = e.acceleration, r = e.rotationRate;
    samples.push([
      e.timeStamp, typeof e.interval === "number" ? e.interval : null,
      value(g, "x"), value(g, "y"), value(g, "z"),
      value(a, "x"), value(a, "y"), value(a, "z"),
      value(r, "alpha"), value(r, "beta"), value(r, "gamma"),
    ]);
    if (samples.length % 50 === 0) count.textContent = `${samples.length} samples`;
  };

  // iOS asks for motion access, and only from a tap: called first thing in the click handler
  const motionAllowed = async () => {
    if (typeof DeviceMotionEvent.requestPermission !== "function") return true;
    try {
      return (await DeviceMotionEvent.requestPermission()) === "granted";
    } catch {
      return false;
    }
  };

  const keepAwake = async () => {
    if (!("wakeLock" in navigator)) return;
    try {
      wakeLock = await navigator.wakeLock.request("screen");
    } catch {
      wakeLock = null; // battery saver or a hidden page: the set records all the same
    }
  };

  startButton.addEventListener("click", async () => {
    const allowed = await motionAllowed();
    if (!allowed) {
      say("Motion access was refused, so nothing can be recorded. To allow it: close this tab, " +
        "open the page again and tap Start, then Allow (on iOS, if it is not asked again: " +
        "Settings > Safari > Advanced > Website Data, remove this site, and reload).", true);
      return;
    }
    if (!form.reportValidity()) return;
    samples = [];
    clientId = crypto.randomUUID();
    startedAt = new Date().toISOString();
    window.addEventListener("devicemotion", onMotion);
    await keepAwake();
    startButton.hidden = true;
    stopButton.hidden = false;
    count.textContent = "";
    say("Recording. Lift now; tap Stop after the last rep.");
  });

  stopButton.addEventListener("click", async () => {
    window.removeEventListener("devicemotion", onMotion);
    if (wakeLock) {
      wakeLock.release().catch(() => {});
      wakeLock = null;
    }
    stopButton.hidden = true;
    if (samples.length === 0) {
      say("No motion data came from the phone: check that motion access is allowed.", true);
      startButton.hidden = false;
      return;
    }
    const body = JSON.stringify({
      format: "legpress-recording", version: 1, client_id: clientId,
      user_agent: navigator.userAgent, started_at: startedAt, source: "devicemotion",
      columns: COLUMNS, samples,
    });
    await upload(body);
    startButton.hidden = false;
  });

  // One set, its bytes fixed: a retry sends the same bytes, which the test day refuses to
  // store twice ("already in the session"), so a set lost in a reply is stored once.
  const upload = async (body) => {
    const data = new FormData(form);
    data.append("file", new Blob([body], { type: "application/json" }), `set-${clientId}.json`);
    say(`Uploading ${samples.length} samples…`);
    for (let attempt = 0; attempt < 5; attempt += 1) {
      let response;
      try {
        response = await fetch(form.action, { method: "POST", body: data, credentials: "same-origin" });
      } catch {
        say(`No connection; trying again (${attempt + 1} of 5)…`, true);
        await new Promise((done) => setTimeout(done, 1000 * 2 ** attempt));
        continue;
      }
      const stored = response.url.match(/\/sessions\/(\d+)$/);
      if (response.ok && stored) return done(stored[1]);
      const page = new DOMParser().parseFromString(await response.text(), "text/html");
      const kept = page.querySelector('input[name="session_id"]');
      const error = page.querySelector(".file-error, .field-error, .flash.error");
      const text = error ? error.textContent.trim() : `The upload failed (${response.status}).`;
      if (/already in the session/.test(text) && kept && kept.value) return done(kept.value);
      say(text, true);
      return;
    }
    say("The set could not be uploaded (no connection). It is lost when this page closes: " +
      "record it again once the phone is back online.", true);
  };

  const done = (sessionId) => {
    session.value = sessionId;
    for (const id of ["athlete_id", "machine_id", "test_date", "knee_angle_deg"]) {
      document.getElementById(id).disabled = true; // the test day is kept for the next load
    }
    const link = document.createElement("a");
    link.href = `/sessions/${sessionId}`;
    link.id = "record-session-link";
    link.textContent = "See the reps found";
    say("Uploaded. Set the next load and tap Start, or ");
    status.append(link);
    document.getElementById("record-load").value = "";
  };
})();
