// Test-day page: while the fit is queued or running, poll its state and, when it changes,
// swap in the updated result section (no manual reload).
(function () {
  "use strict";
  var section = document.getElementById("fit-result");
  if (!section) { return; }
  var id = section.dataset.session;
  var status = section.dataset.status;
  var delay = 1000;

  function active(s) { return s === "queued" || s === "running"; }

  function refresh() {
    return fetch(window.location.pathname, { credentials: "same-origin" })
      .then(function (r) { return r.text(); })
      .then(function (html) {
        var doc = new DOMParser().parseFromString(html, "text/html");
        var fresh = doc.getElementById("fit-result");
        if (!fresh) { return; }
        section.innerHTML = fresh.innerHTML;
        section.dataset.status = fresh.dataset.status;
        if (window.legpressCharts) { window.legpressCharts.drawAll(section); }
      });
  }

  function poll() {
    fetch("/sessions/" + id + "/fit.json", { credentials: "same-origin", cache: "no-store" })
      .then(function (r) { return r.ok ? r.json() : { status: status }; })
      .then(function (body) {
        if (body.status !== status) {
          status = body.status;
          return refresh().then(function () { return status; });
        }
        return status;
      })
      .catch(function () { return status; })
      .then(function (s) {
        if (active(s)) {
          delay = Math.min(delay * 1.3, 5000);
          window.setTimeout(poll, delay);
        }
      });
  }

  if (active(status)) { window.setTimeout(poll, delay); }
})();
