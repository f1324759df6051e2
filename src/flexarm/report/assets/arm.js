// flexarm report: the plots (Plotly) and the animation of the deforming arm (canvas).
// The centre line is that of flexarm.report.shapes.node_positions (eq. 2.4): node k of
// link i at r_i + R(phi_i) [x_k, K w_ik], phi_i = theta_1 + ... + theta_i (+ K psi of the
// upstream tip sections under "complete" kinematics).
(function () {
  "use strict";
  var D = window.FLEXARM || {};
  var R = window.flexarmReport = { frame: 0, playing: false, magnify: 1, drawn: null,
                                   plotsReady: false, errors: [] };
  var figs = D.figures || [];
  var timeFigs = [];

  // one figure per task, top first: the page is drawn and usable before the last plot
  function plotOne(f) {
    var el = document.getElementById(f.id);
    if (!el) { return Promise.resolve(); }
    var cfg = { responsive: true, displaylogo: false };
    return Plotly.newPlot(el, f.data, f.layout, cfg).then(function () {
      if (f.time) { timeFigs.push({ el: el, shapes: (f.layout.shapes || []).slice() }); }
      el.on("plotly_click", function (ev) {
        var p = ev && ev.points && ev.points[0];
        if (!p) { return; }
        if (f.links) {
          if (p.customdata) { window.location.href = p.customdata; }
        } else if (f.time && D.arm) {
          R.setTime(+p.x);
        }
      });
    });
  }
  // plotly.js is inlined as text and run after the first paint: the summary, the margins
  // and the arm are on screen while it initializes (~1 MB of JavaScript)
  function loadPlotly() {
    if (typeof window.Plotly === "undefined") {
      var src = document.getElementById("flexarm-plotly");
      (0, eval)(src.textContent);  // eslint-disable-line no-eval
    }
    return window.Plotly;
  }
  var started = false;
  function plotAll() {  // after the next paint (or 200 ms, where no frame is painted)
    window.requestAnimationFrame(function () { window.setTimeout(plotQueue, 0); });
    window.setTimeout(plotQueue, 200);
  }
  function plotQueue() {
    if (started) { return; }
    started = true;
    if (!loadPlotly()) { R.errors.push("Plotly missing"); return; }
    var queue = figs.slice();
    function next() {
      if (!queue.length) {
        R.plotsReady = true;
        R.readyMs = window.performance.now();
        document.body.setAttribute("data-plots", "ready");
        if (D.arm) { drawCursor(true); }
        return;
      }
      plotOne(queue.shift()).then(function () {
        if (R.firstMs === undefined) { R.firstMs = window.performance.now(); }
        window.setTimeout(next, 0);
      });
    }
    next();
  }

  // ------------------------------------------------------------------ the arm
  var A = D.arm;
  if (!A) { plotAll(); return; }
  var canvas = document.getElementById("arm-canvas");
  var ctx = canvas.getContext("2d");
  var nF = A.t.length, m = A.lengths.length;
  var mags = A.magnifications || [1];
  var timeIn = document.getElementById("arm-time");
  var magIn = document.getElementById("arm-magnify");
  var playBtn = document.getElementById("arm-play");
  var speedIn = document.getElementById("arm-speed");
  timeIn.max = String(nF - 1);
  magIn.max = String(mags.length - 1);
  if (A.note) { document.getElementById("arm-note").textContent = A.note; }

  // node positions of frame f at magnification K: array of [x, z], 1 + sum(max(ne, 1))
  function nodes(f, K) {
    var q = A.q[f], qf = A.qf[f];
    var pts = [[0, 0]], rx = 0, rz = 0, phi = 0, off = 0;
    for (var i = 0; i < m; i++) {
      phi += q[i];
      var ne = A.elements[i], n = Math.max(ne, 1), c = Math.cos(phi), s = Math.sin(phi);
      var px = rx, pz = rz;
      for (var k = 1; k <= n; k++) {
        var x = k * A.lengths[i] / n, w = ne ? K * qf[off + 2 * (k - 1)] : 0;
        px = rx + c * x - s * w; pz = rz + s * x + c * w;
        pts.push([px, pz]);
      }
      rx = px; rz = pz;
      if (ne && A.complete) { phi += K * qf[off + 2 * ne - 1]; }
      off += 2 * ne;
    }
    return pts;
  }
  R.nodes = nodes;

  // view: every joint and tip position of the rigid chain, the path, the goal and ε
  var lo = [0, 0], hi = [0, 0];
  function grow(p) {
    lo[0] = Math.min(lo[0], p[0]); lo[1] = Math.min(lo[1], p[1]);
    hi[0] = Math.max(hi[0], p[0]); hi[1] = Math.max(hi[1], p[1]);
  }
  for (var f = 0; f < nF; f++) { nodes(f, 0).forEach(grow); }
  A.path.forEach(grow);
  grow([A.goal[0] + A.tolerance, A.goal[1] + A.tolerance]);
  grow([A.goal[0] - A.tolerance, A.goal[1] - A.tolerance]);
  var span = Math.max(hi[0] - lo[0], hi[1] - lo[1]) * 1.15 + 1e-9;
  var cx = 0.5 * (lo[0] + hi[0]), cz = 0.5 * (lo[1] + hi[1]);
  var scale = Math.min(canvas.width, canvas.height) / span;
  function px(p) {
    return [canvas.width / 2 + (p[0] - cx) * scale, canvas.height / 2 - (p[1] - cz) * scale];
  }

  function polyline(pts, color, width, dash) {
    ctx.beginPath();
    ctx.setLineDash(dash || []);
    ctx.strokeStyle = color; ctx.lineWidth = width;
    pts.forEach(function (p, i) { var q = px(p); if (i) { ctx.lineTo(q[0], q[1]); } else { ctx.moveTo(q[0], q[1]); } });
    ctx.stroke();
    ctx.setLineDash([]);
  }
  function dot(p, r, color) {
    var q = px(p);
    ctx.beginPath(); ctx.arc(q[0], q[1], r, 0, 2 * Math.PI); ctx.fillStyle = color; ctx.fill();
  }

  function joints(pts) {
    var idx = [0], acc = 0;
    for (var i = 0; i < m; i++) { acc += Math.max(A.elements[i], 1); idx.push(acc); }
    return idx.map(function (j) { return pts[j]; });
  }

  function draw() {
    var f = R.frame, K = R.magnify;
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    // ground and base
    var b = px([0, 0]);
    ctx.fillStyle = "#999"; ctx.fillRect(b[0] - 18, b[1] + 6, 36, 6);
    polyline(A.path, "#aaa", 1.2);
    var g = px(A.goal);
    ctx.beginPath(); ctx.setLineDash([4, 3]); ctx.strokeStyle = "#2ca02c"; ctx.lineWidth = 1.2;
    ctx.arc(g[0], g[1], Math.max(A.tolerance * scale, 2), 0, 2 * Math.PI); ctx.stroke();
    ctx.setLineDash([]);
    dot(A.start, 4, "#555"); dot(A.goal, 4, "#2ca02c");
    var rigid = nodes(f, 0), pts = nodes(f, K);
    polyline(rigid, "#9ab", 1, [5, 4]);
    polyline(pts, "#23395d", 5);
    joints(pts).forEach(function (p, i) { dot(p, i === m ? 4 : 6, i === m ? "#d62728" : "#f5a623"); });
    R.drawn = pts;
    // readout
    var lines = ["t = " + A.t[f].toFixed(3) + " s" + (A.t[f] > A.duration * (1 + 1e-9) ? "  (hold)" : "")];
    for (var j = 0; j < m; j++) {
      var tm = A.tau_max[Math.min(j, A.tau_max.length - 1)];
      lines.push("τ" + (j + 1) + " = " + A.tau[f][j].toFixed(2) + " N·m  (" +
                 (100 * Math.abs(A.tau[f][j]) / tm).toFixed(0) + "% of " + tm + ")");
    }
    var e = A.tip_error[f];
    lines.push("tip error = " + (1000 * e).toFixed(2) + " mm  (ε = " + (1000 * A.tolerance).toFixed(1) +
               " mm" + (e <= A.tolerance ? ", inside)" : ")"));
    lines.push("deflection drawn ×" + K);
    document.getElementById("arm-readout").textContent = lines.join("\n");
    document.getElementById("arm-time-label").textContent = A.t[f].toFixed(3) + " s";
    document.getElementById("arm-magnify-label").textContent = String(K);
    timeIn.value = String(f);
    drawCursor(false);
  }

  // the time cursor of the time-series plots: one relayout per 250 ms at most (a relayout
  // redraws the plot; the slider and the animation move much faster)
  var cursorTimer = null;
  function drawCursor(now) {
    if (!R.plotsReady) { return; }
    if (now) { updateCursor(); return; }
    if (cursorTimer === null) { cursorTimer = window.setTimeout(updateCursor, 250); }
  }
  function updateCursor() {
    cursorTimer = null;
    var t = A.t[R.frame];
    timeFigs.forEach(function (tf) {
      var cur = { type: "line", xref: "x", yref: "paper", x0: t, x1: t, y0: 0, y1: 1,
                  line: { color: "#d62728", width: 1 } };
      Plotly.relayout(tf.el, { shapes: tf.shapes.concat([cur]) });
    });
  }

  R.setFrame = function (f) { R.frame = Math.max(0, Math.min(nF - 1, f | 0)); draw(); };
  R.setTime = function (t) {
    var best = 0;
    for (var i = 0; i < nF; i++) { if (Math.abs(A.t[i] - t) < Math.abs(A.t[best] - t)) { best = i; } }
    R.setFrame(best);
  };
  R.setMagnify = function (i) {
    i = Math.max(0, Math.min(mags.length - 1, i | 0));
    magIn.value = String(i); R.magnify = mags[i]; draw();
  };

  var t0 = null, simT = 0;
  function step(ts) {
    if (!R.playing) { return; }
    if (t0 === null) { t0 = ts; simT = A.t[R.frame]; }
    var dt = (ts - t0) / 1000; t0 = ts;
    simT += dt * parseFloat(speedIn.value);
    var f = R.frame;
    while (f < nF - 1 && A.t[f + 1] <= simT) { f++; }
    R.frame = f; draw();
    if (f >= nF - 1) { pause(); return; }
    window.requestAnimationFrame(step);
  }
  function play() {
    if (R.frame >= nF - 1) { R.frame = 0; }
    R.playing = true; t0 = null; playBtn.textContent = "❚❚ pause";
    window.requestAnimationFrame(step);
  }
  function pause() { R.playing = false; playBtn.textContent = "▶ play"; drawCursor(true); }
  playBtn.addEventListener("click", function () { if (R.playing) { pause(); } else { play(); } });
  timeIn.addEventListener("input", function () { R.setFrame(+timeIn.value); });
  magIn.addEventListener("input", function () { R.setMagnify(+magIn.value); });
  draw();
  R.drawnMs = window.performance.now();
  plotAll();
})();
