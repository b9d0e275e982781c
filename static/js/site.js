// Every page: the menu open on a wide screen, and a cue on tables wider than the screen.
(function () {
  "use strict";
  var WIDE = "(min-width: 56rem)";

  // <details id="site-menu"> works with no script (a tap opens it); on a wide screen the
  // navigation is always shown, so the menu stays open and its summary is hidden (CSS).
  function followWidth(menu, wide) {
    if (wide.matches) {
      menu.open = true;
      menu.dataset.wide = "";
    } else if (menu.dataset.wide !== undefined) {
      menu.open = false;
      delete menu.dataset.wide;
    }
  }

  // A table that scrolls sideways says so above itself, and takes the keyboard's focus
  // so that its hidden columns can be reached without a pointer.
  function markScrolling(wrap) {
    var cue = wrap.previousElementSibling;
    var hasCue = cue && cue.classList.contains("scroll-cue");
    var overflows = wrap.scrollWidth > wrap.clientWidth + 1;
    if (overflows && !hasCue) {
      cue = document.createElement("p");
      cue.className = "scroll-cue";
      cue.textContent = "Scroll sideways for more columns →";
      wrap.parentNode.insertBefore(cue, wrap);
      var caption = wrap.querySelector("caption");
      wrap.setAttribute("role", "region");
      wrap.setAttribute("aria-label", (caption ? caption.textContent.trim() + ": " : "") +
        "table, scrolls sideways");
      wrap.tabIndex = 0;
    } else if (!overflows && hasCue) {
      cue.remove();
      wrap.removeAttribute("role");
      wrap.removeAttribute("aria-label");
      wrap.removeAttribute("tabindex");
    }
  }

  function markAll() {
    Array.prototype.forEach.call(document.querySelectorAll(".table-wrap"), markScrolling);
  }

  function start() {
    var menu = document.getElementById("site-menu");
    if (menu && window.matchMedia) {
      var wide = window.matchMedia(WIDE);
      followWidth(menu, wide);
      wide.addEventListener("change", function () { followWidth(menu, wide); });
    }
    markAll();
    var pending = null;
    window.addEventListener("resize", function () {
      clearTimeout(pending);
      pending = setTimeout(markAll, 150);
    });
    window.addEventListener("load", markAll);
  }

  window.legpressSite = { markTables: markAll };
  if (document.readyState === "loading") {
    document.addEventListener("DOMContentLoaded", start);
  } else {
    start();
  }
})();
