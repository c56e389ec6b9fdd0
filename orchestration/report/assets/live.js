// heli-cosim's live view (report/live.py): the report's page (report.js, its plots and
// their shared time axis) fed by the server's stream (Server-Sent Events at /feed) while
// the run flies: each angle and its reference as it comes, every period's lateness and
// the deadline figures. Each message is kept in arrays made once (the run's length is
// known from the first message) and drawn at the next animation frame. At the end the
// stream names the report written, and the page loads it.
"use strict";
window.heliLive = function (main, R, h) {
  const L = R.live = {updates: 0, frames: 0, stamps: [], drawn: [], rows: 0, periods: 0, ended: false, report: null, figures: null};
  const status = h.el("p", {id: "live-status"}, "waiting for the run\u2026");
  const figures = h.el("div", {id: "deadline"});
  const plots = h.el("div", {id: "paper"}), lateBox = h.el("div", {id: "realtime"});
  main.append(h.el("h2", {}, "Live: the run as it flies"), status, figures, plots, lateBox);
  let head = null, time = null, cols = [], late = null, lateT = null, charts = [], lateChart = null;
  let pending = null, lastFigures = 0;

  function setup(m) {
    head = m;
    const n = m.capacity, step = m.step, periods = Math.ceil(m.stop / step) + 2;
    time = new Float64Array(n);
    cols = m.names.slice(1).map(name => ({name, y: new Float32Array(n)}));
    late = new Float32Array(periods); lateT = new Float64Array(periods);
    for (let i = 0; i < periods; i++) lateT[i] = (i + 1) * step;
    h.setFull(0, m.stop);
    const by = Object.fromEntries(cols.map(c => [c.name, c]));
    const paper = h.AXES.every(a => ("plant." + a) in by && h.REF[a] in by);
    if (paper) {
      for (const a of h.AXES) {
        charts.push(h.timePlot(plots, a + " angle", a + " [deg]", [
          {label: "reference", col: by[h.REF[a]], colour: "#d62728", dash: [6, 4], t: time.subarray(0, 0), y: new Float32Array(0)},
          {label: a, col: by["plant." + a], colour: h.COLOURS[0], t: time.subarray(0, 0), y: new Float32Array(0)}]));
      }
    } else {
      cols.forEach((c, k) => charts.push(h.timePlot(plots, c.name, c.name, [
        {label: c.name, col: c, colour: h.COLOURS[k % h.COLOURS.length], t: time.subarray(0, 0), y: new Float32Array(0)}])));
    }
    L.degrees = paper;                  // (the paper's angles: drawn in degrees)
    lateChart = h.timePlot(lateBox, "lateness of each period", "lateness [ms]", [
      {label: "lateness", colour: h.COLOURS[0], t: lateT.subarray(0, 0), y: late.subarray(0, 0)}]);
  }
  function add(m) {
    const scale = L.degrees ? h.DEG : 1;
    for (const row of m.rows || []) {
      if (L.rows >= time.length) break;
      time[L.rows] = row[0];
      for (let j = 0; j < cols.length; j++) cols[j].y[L.rows] = row[j + 1] == null ? NaN : row[j + 1] * scale;
      L.rows++;
    }
    for (const v of m.late || []) if (L.periods < late.length) late[L.periods++] = v;
    if (m.t != null) L.t = m.t;
  }
  function percentile(sorted, q) {       // (numpy's: linear between the two nearest)
    if (!sorted.length) return 0;
    const x = q / 100 * (sorted.length - 1), i = Math.floor(x), f = x - i;
    return i + 1 < sorted.length ? sorted[i] + f * (sorted[i + 1] - sorted[i]) : sorted[i];
  }
  function showFigures() {
    const n = L.periods, values = late.slice(0, n).sort(), limit = head.threshold_ms;
    let over = 0;
    for (let i = 0; i < n; i++) if (values[i] > limit) over++;
    L.figures = {periods: n, late: over, p50: percentile(values, 50), p99: percentile(values, 99),
      "p99.9": percentile(values, 99.9), max: n ? values[n - 1] : 0};
    const f = L.figures;
    figures.replaceChildren(h.el("table", {id: "deadline-table"},
      h.el("tr", {}, ...["periods", "late (> " + h.fmt(limit) + " ms)", "lateness p50 [ms]", "p99", "p99.9", "max"].map(x => h.el("th", {}, x))),
      h.el("tr", {}, ...[f.periods, f.late, f.p50, f.p99, f["p99.9"], f.max].map(v => h.el("td", {}, h.fmt(v, 3))))));
  }
  function draw() {
    pending = null;
    if (!head) return;
    const t = time.subarray(0, L.rows);
    for (const c of charts) {
      for (const s of c.series) { s.t = t; s.y = s.col.y.subarray(0, L.rows); }
      h.redraw(c);
    }
    lateChart.series[0].t = lateT.subarray(0, L.periods); lateChart.series[0].y = late.subarray(0, L.periods);
    h.redraw(lateChart);
    const now = performance.now();
    if (now - lastFigures > 250 || L.ended) { showFigures(); lastFigures = now; }
    status.textContent = (head.label ? head.label + ": " : "") + "t = " + h.fmt(L.t == null ? 0 : L.t, 4) + " s of " +
      h.fmt(head.stop) + " s, real time x" + h.fmt(head.factor) + (L.ended ? "; ended" : "");
    L.frames++; L.drawn.push(now);
  }
  const es = new EventSource(R.model.live.feed);
  es.onmessage = e => {
    const m = JSON.parse(e.data);
    if (m.names) setup(m);
    if (!head) return;
    add(m);
    L.updates++; L.stamps.push(performance.now());
    if (pending === null) pending = requestAnimationFrame(draw);
  };
  es.addEventListener("end", e => {
    const m = JSON.parse(e.data);
    es.close();
    L.ended = true; L.report = m.report;
    draw();
    if (m.report) { status.textContent += "; loading its report\u2026"; location.replace(m.report); }
    else status.textContent += " (no report: the run left no summary)";
  });
  es.onerror = () => {
    if (!L.ended && es.readyState === EventSource.CLOSED) status.textContent += " (the live view's server is gone)";
  };
  return Promise.resolve();
};
