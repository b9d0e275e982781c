// Draws every chart of the page from its JSON data block (no inline scripts: CSP).
// <div class="plot" data-figure="ID"> reads <script type="application/json" id="ID">.
(function () {
  "use strict";
  var CONFIG = { responsive: true, displaylogo: false, modeBarButtonsToRemove: ["lasso2d", "select2d"] };

  function draw(el, figure) {
    if (!window.Plotly) { el.textContent = "The chart library did not load."; return Promise.resolve(); }
    var layout = figure.layout || {};
    if (window.matchMedia && window.matchMedia("(max-width: 40rem)").matches) {
      // Phone: the legend goes under the plot, where it can take several rows.
      layout.margin = { l: 48, r: 8, t: 24, b: 40 };
      layout.legend = { orientation: "h", x: 0, y: -0.25, yanchor: "top", font: { size: 11 } };
      layout.height = Math.max(layout.height || 0, 420);
      // A plan's phases are a few weeks wide here: their labels stand upright, so that
      // neighbours do not run into each other ("HypertrophyStrength").
      (layout.annotations || []).forEach(function (a) {
        if (a.name !== "phase") { return; }
        a.textangle = -90;
        a.font = { size: 10 };
        a.bgcolor = "rgba(255, 255, 255, 0.8)";
      });
    }
    return window.Plotly.react(el, figure.data || [], layout, CONFIG).then(function () {
      el.dataset.drawn = String((figure.data || []).length);
    });
  }

  function drawAll(root) {
    var plots = (root || document).querySelectorAll(".plot[data-figure]");
    Array.prototype.forEach.call(plots, function (el) {
      var block = document.getElementById(el.dataset.figure);
      if (!block) { return; }
      draw(el, JSON.parse(block.textContent));
    });
  }

  window.legpressCharts = { draw: draw, drawAll: drawAll };
  if (document.readyState === "loading") {
    document.addEventListener("DOMContentLoaded", function () { drawAll(); });
  } else {
    drawAll();
  }
  window.addEventListener("beforeprint", function () {
    Array.prototype.forEach.call(document.querySelectorAll(".plot[data-drawn]"), function (el) {
      if (window.Plotly) { window.Plotly.Plots.resize(el); }
    });
  });
})();
