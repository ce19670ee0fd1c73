// uframe: small live updates on top of plain form pages.
// - live TCP position and still/moving state over server-sent events (capture screen)
// - the live distance from the TCP to the predicted position of the current marker
// - a verification run's live progress
// - no double submission of a form while a capture or a move runs
(function () {
  "use strict";
  // "Back" on the error page: the previous page where there is one (no inline script: CSP).
  document.querySelectorAll("a[data-back]").forEach(function (a) {
    a.addEventListener("click", function (event) {
      if (window.history.length > 1) { event.preventDefault(); window.history.back(); }
    });
  });
  document.querySelectorAll("form").forEach(function (form) {
    form.addEventListener("submit", function () {
      form.querySelectorAll("button").forEach(function (b) { b.disabled = true; });
    });
  });

  // A verification run's progress (cycle k of n, time left); the page reloads when it ends.
  var run = document.getElementById("run-live");
  if (run && run.dataset.run && window.EventSource) {
    var progress = new EventSource("/verifications/" + run.dataset.run + "/live");
    var clock = function (s) { var t = Math.max(0, Math.round(s)); return Math.floor(t / 60) + ":" + ("0" + t % 60).slice(-2); };
    progress.addEventListener("progress", function (event) {
      var l = JSON.parse(event.data);
      if (l.finished) { progress.close(); window.location.reload(); return; }
      if (!l.progress) { return; }
      document.getElementById("run-cycle").textContent = l.progress.cycle;
      document.getElementById("run-taken").textContent = l.progress.samples_done;
      document.getElementById("run-progress").value = l.progress.samples_done;
      document.getElementById("run-left").textContent = l.progress.time_left_s === null ? "—" : clock(l.progress.time_left_s);
    });
    window.addEventListener("pagehide", function () { progress.close(); });
  }

  // A page shown again from the back/forward cache is a copy of the past: its live stream was
  // closed on pagehide and its buttons may still be disabled. Load it as it is now, which
  // reopens the stream (wizard pages are no-store, yet browsers may still restore a page).
  window.addEventListener("pageshow", function (event) {
    if (event.persisted) { window.location.reload(); }
  });

  var live = document.getElementById("live");
  if (!live || !window.EventSource) { return; }
  var motion = document.getElementById("motion");
  var distance = document.getElementById("distance-to");
  var predicted = live.dataset.px === undefined ? null :
    [parseFloat(live.dataset.px), parseFloat(live.dataset.py), parseFloat(live.dataset.pz)];
  var fmt = function (v) { return v === null || v === undefined ? "—" : v.toFixed(2); };
  var source = new EventSource("/robots/" + encodeURIComponent(live.dataset.robot) + "/live");
  source.addEventListener("tcp", function (event) {
    var s = JSON.parse(event.data);
    document.getElementById("tcp-x").textContent = fmt(s.x);
    document.getElementById("tcp-y").textContent = fmt(s.y);
    document.getElementById("tcp-z").textContent = fmt(s.z);
    if (!s.connected) {
      motion.textContent = "Robot not connected" + (s.reason ? ": " + s.reason : ""); motion.className = "motion lost";
    } else if (live.dataset.busy) {
      // A verification run owns the robot: never "ready to capture", moving or not.
      motion.textContent = live.dataset.busy; motion.className = "motion moving";
    } else if (s.moving) {
      motion.textContent = "Moving: wait"; motion.className = "motion moving";
    } else {
      motion.textContent = "Still: ready to capture"; motion.className = "motion still";
    }
    if (distance && predicted && s.x !== null) {
      var dx = s.x - predicted[0], dy = s.y - predicted[1], dz = s.z - predicted[2];
      distance.textContent = Math.sqrt(dx * dx + dy * dy + dz * dz).toFixed(2);
    }
  });
  // Close the stream when the page goes away (or into the back-forward cache): browsers allow
  // only six connections per host, and forgotten streams would stall the next page loads.
  window.addEventListener("pagehide", function () { source.close(); });
  source.onerror = function () { motion.textContent = "Connection lost: retrying…"; motion.className = "motion lost"; };
})();

// Copy buttons of the frame page: the Clipboard API where the page may use it (HTTPS or
// localhost); otherwise the text is selected, for a long press or Ctrl+C.
(function () {
  "use strict";
  document.querySelectorAll("button[data-copy]").forEach(function (button) {
    var text = button.parentElement.querySelector(".copy-text");
    button.addEventListener("click", function () {
      var selectIt = function () { text.focus(); text.select(); button.textContent = "Selected: copy it"; };
      if (navigator.clipboard && window.isSecureContext) {
        navigator.clipboard.writeText(text.value).then(function () { button.textContent = "Copied"; }, selectIt);
      } else {
        selectIt();
      }
    });
  });
})();
