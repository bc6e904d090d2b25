/* sensorframes report: draws the figures, and the time slider that drives the replay and the cursors. */
(function () {
  "use strict";
  var config = { displaylogo: false, responsive: true, modeBarButtonsToRemove: ["sendDataToCloud", "select2d", "lasso2d"] };

  function parse(id) { return JSON.parse(document.getElementById(id).textContent); }

  var drawing = [];
  document.querySelectorAll("[data-figure]").forEach(function (div) {
    var fig = parse(div.getAttribute("data-figure"));
    drawing.push(Plotly.newPlot(div, fig.data, fig.layout, config));
  });

  var frames = parse("replay-frames");
  var slider = document.getElementById("time-slider");
  var output = document.getElementById("time-readout");
  var device = document.getElementById("replay");
  var timeplots = Array.prototype.slice.call(document.querySelectorAll("[data-timeplot]"));

  function column(points, k) { return points.map(function (p) { return p[k]; }); }

  function degrees(name, label, i) {
    var v = frames.readout[name] ? frames.readout[name][i] : undefined;
    if (v === undefined) return "";
    return " \u00b7 " + label + " " + (v === null ? "\u2013" : v.toFixed(1) + "\u00b0");
  }

  function show(i) {
    var corners = frames.corners[i], tips = frames.tips[i], t = frames.t[i];
    if (corners) {
      Plotly.restyle(device, { x: [column(corners, 0)], y: [column(corners, 1)], z: [column(corners, 2)], visible: true }, [0]);
      Plotly.restyle(device, {
        x: tips.map(function (p) { return [0, p[0]]; }),
        y: tips.map(function (p) { return [0, p[1]]; }),
        z: tips.map(function (p) { return [0, p[2]]; }),
        visible: true
      }, [1, 2, 3]);
    } else {
      Plotly.restyle(device, { visible: false }, [0, 1, 2, 3]);
    }
    timeplots.forEach(function (div) { Plotly.relayout(div, { "shapes[0].x0": t, "shapes[0].x1": t }); });
    output.textContent = frames.time_label + " " + t.toFixed(frames.time_digits) + frames.time_unit +
      " (row " + frames.row[i] + ")" + (corners ? "" : " \u00b7 invalid row") +
      degrees("compass", "heading", i) + degrees("true_heading", "true", i) + degrees("tilt", "tilt", i) +
      degrees("roll", "roll", i) + degrees("pitch", "pitch", i);
  }

  function nearest(t) {
    var lo = 0, hi = frames.t.length - 1;
    while (hi - lo > 1) { var mid = (lo + hi) >> 1; if (frames.t[mid] < t) lo = mid; else hi = mid; }
    return Math.abs(frames.t[hi] - t) < Math.abs(frames.t[lo] - t) ? hi : lo;
  }

  var timer = null;
  var play = document.getElementById("play");
  function stop() { if (timer !== null) { clearInterval(timer); timer = null; play.textContent = "Play"; } }
  play.addEventListener("click", function () {
    if (timer !== null) { stop(); return; }
    play.textContent = "Pause";
    var stride = Math.max(1, Math.round(frames.t.length / 600));
    timer = setInterval(function () {
      var i = Number(slider.value) + stride;
      if (i > Number(slider.max)) { stop(); return; }
      slider.value = i;
      show(i);
    }, 40);
  });

  Promise.all(drawing).then(function () {
    slider.addEventListener("input", function () { show(Number(slider.value)); });
    timeplots.forEach(function (div) {
      div.on("plotly_click", function (ev) {
        if (!ev.points || !ev.points.length) return;
        var i = nearest(Number(ev.points[0].x));
        slider.value = i;
        show(i);
      });
    });
    show(Number(slider.value));
    document.body.setAttribute("data-ready", "true");
  });
})();
