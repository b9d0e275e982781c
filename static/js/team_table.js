// The team home's table: sort by a column, filter by plan, phase, quality and name, in the page.
// Progressive enhancement: without JavaScript the filter form is sent and the server filters;
// with it, each sortable header gets a button and the filters act as the coach chooses.
(function () {
  "use strict";
  var table = document.getElementById("team-table");
  var form = document.getElementById("team-filters");
  if (!table) { return; }
  var tbody = table.tBodies[0];
  var rows = Array.prototype.slice.call(tbody.rows);
  var count = document.getElementById("filter-count");
  var none = document.getElementById("no-match");
  var total = parseInt(table.dataset.total || String(rows.length), 10);

  function key(row, name, type) {
    var value = row.dataset[name.replace(/-([a-z])/g, function (_m, c) { return c.toUpperCase(); })] || "";
    if (type === "number") { return value === "" ? null : parseFloat(value); }
    return value.toLocaleLowerCase();
  }

  function compare(a, b, descending) {
    // missing values sort last whichever way
    if (a === null || a === "") { return (b === null || b === "") ? 0 : 1; }
    if (b === null || b === "") { return -1; }
    var order = a < b ? -1 : (a > b ? 1 : 0);
    return descending ? -order : order;
  }

  function sortBy(th) {
    var name = th.dataset.sort, type = th.dataset.type || "text";
    var descending = th.getAttribute("aria-sort") === "ascending";
    Array.prototype.forEach.call(table.tHead.rows[0].cells, function (cell) { cell.removeAttribute("aria-sort"); });
    th.setAttribute("aria-sort", descending ? "descending" : "ascending");
    var sorted = rows.slice().sort(function (a, b) {
      return compare(key(a, name, type), key(b, name, type), descending) ||
        compare(key(a, "name", "text"), key(b, "name", "text"), false);
    });
    sorted.forEach(function (row) { tbody.appendChild(row); });
  }

  Array.prototype.forEach.call(table.tHead.rows[0].cells, function (th) {
    if (!th.dataset.sort) { return; }
    var button = document.createElement("button");
    button.type = "button";
    button.className = "sort";
    button.dataset.sortKey = th.dataset.sort;
    while (th.firstChild) { button.appendChild(th.firstChild); }
    var arrow = document.createElement("span");
    arrow.className = "sort-arrow";
    arrow.setAttribute("aria-hidden", "true");
    button.appendChild(arrow);
    th.appendChild(button);
    button.addEventListener("click", function () { sortBy(th); });
  });

  function filter() {
    if (!form) { return; }
    var chosen = {};
    Array.prototype.forEach.call(form.querySelectorAll("[data-filter]"), function (el) {
      chosen[el.dataset.filter] = el.value.trim();
    });
    var shown = 0;
    rows.forEach(function (row) {
      var d = row.dataset;
      var ok = (!chosen.plan || d.plan === chosen.plan) &&
        (!chosen.phase || d.phase === chosen.phase) &&
        (!chosen.quality || d.qualityGroup === chosen.quality) &&
        (!chosen.name || d.name.toLocaleLowerCase().indexOf(chosen.name.toLocaleLowerCase()) !== -1);
      row.hidden = !ok;
      if (ok) { shown += 1; }
    });
    if (count) { count.textContent = shown + " of " + total + " athletes shown."; }
    if (none) { none.hidden = shown > 0; }
  }

  if (form) {
    var submit = document.getElementById("filter-submit");
    if (submit) { submit.hidden = true; }
    form.addEventListener("input", filter);
    form.addEventListener("change", filter);
    form.addEventListener("submit", function (event) { event.preventDefault(); filter(); });
  }
})();
