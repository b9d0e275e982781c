// Upload form: drop files on the form (several at once fill the file rows in order),
// and guess each file's load from a number with "kg"/"lb" in its name.
(function () {
  "use strict";
  var form = document.getElementById("upload-form");
  if (!form) { return; }
  var rows = form.querySelectorAll(".file-row");

  function guessLoad(row, name) {
    var load = row.querySelector('input[name="load"]');
    var m = /(\d+(?:[.,]\d+)?)\s*(kg|lb)/i.exec(name);
    if (load && m && !load.value) { load.value = m[1].replace(",", "."); }
  }

  function place(files, startIndex) {
    var i = startIndex;
    Array.prototype.forEach.call(files, function (file) {
      while (i < rows.length && rows[i].querySelector('input[type="file"]').files.length) { i++; }
      if (i >= rows.length) { return; }
      var input = rows[i].querySelector('input[type="file"]');
      var dt = new DataTransfer();
      dt.items.add(file);
      input.files = dt.files;
      guessLoad(rows[i], file.name);
      i++;
    });
  }

  var many = document.getElementById("many-files");
  var manyField = document.getElementById("many-files-field");
  if (many && manyField) {
    manyField.hidden = false;
    many.addEventListener("change", function () {
      Array.prototype.forEach.call(rows, function (row) {
        row.querySelector('input[type="file"]').value = "";
      });
      place(many.files, 0);
      many.value = "";
    });
    manyField.addEventListener("dragover", function (e) { e.preventDefault(); manyField.classList.add("dragover"); });
    manyField.addEventListener("dragleave", function () { manyField.classList.remove("dragover"); });
    manyField.addEventListener("drop", function (e) {
      e.preventDefault();
      manyField.classList.remove("dragover");
      if (e.dataTransfer && e.dataTransfer.files.length) { place(e.dataTransfer.files, 0); }
    });
  }

  // A file over the size limit is named beside it before anything is sent.
  var maxBytes = Number(form.dataset.maxBytes || 0);
  function sizeText(n) {
    if (n >= 1e6) { return (n / 1e6).toPrecision(3) + " MB"; }
    if (n >= 1e3) { return (n / 1e3).toPrecision(3) + " kB"; }
    return n + " bytes";
  }
  form.addEventListener("submit", function (e) {
    var first = null;
    Array.prototype.forEach.call(rows, function (row, index) {
      var input = row.querySelector('input[type="file"]');
      var old = row.querySelector(".file-error.client");
      if (old) { old.remove(); }
      input.removeAttribute("aria-invalid");
      var file = input.files[0];
      if (maxBytes && file && file.size > maxBytes) {
        var msg = document.createElement("span");
        msg.className = "file-error client";
        msg.id = "file-size-error-" + index;
        msg.setAttribute("role", "alert");
        msg.textContent = "This file is " + sizeText(file.size) + "; the limit is " +
          form.dataset.maxText + ". Trim the recording to the set, or export it as a zip.";
        input.insertAdjacentElement("afterend", msg);
        input.setAttribute("aria-invalid", "true");
        input.setAttribute("aria-describedby", msg.id);
        first = first || input;
      }
    });
    if (first) { e.preventDefault(); first.focus(); }
  });

  Array.prototype.forEach.call(rows, function (row, index) {
    var input = row.querySelector('input[type="file"]');
    input.addEventListener("change", function () {
      if (input.files.length) { guessLoad(row, input.files[0].name); }
    });
    row.addEventListener("dragover", function (e) { e.preventDefault(); row.classList.add("dragover"); });
    row.addEventListener("dragleave", function () { row.classList.remove("dragover"); });
    row.addEventListener("drop", function (e) {
      e.preventDefault();
      row.classList.remove("dragover");
      if (e.dataTransfer && e.dataTransfer.files.length) {
        input.value = "";
        place(e.dataTransfer.files, index);
      }
    });
  });
})();
