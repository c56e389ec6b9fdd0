// heli-cosim's report page: reads the model and the data blobs the page carries (page.py),
// draws them with uPlot. Every time plot shares one view of the time axis (a drag on one
// zooms all, a double-click shows the whole run) and one cursor, whose time the readout
// panel reads every recorded value at, from the full data. What is drawn is the full data
// reduced to the plot's pixels: the min and max of each pixel column, so that a peak is
// never lost; zoomed in to fewer points than pixels, every point as it is.
"use strict";
(function () {
const DEG = 180 / Math.PI;
const COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"];
const AXES = ["elevation", "travel", "pitch"];
const REF = {elevation: "reference.elevation_ref", travel: "reference.travel_ref", pitch: "position_ctrl.pitch_ref"};
const M = JSON.parse(document.getElementById("model").textContent);
const charts = [];            // the time plots: {u, series, el}
let full = [0, 1], view = [0, 1];
const R = window.heliReport = {model: M, charts, errors: [], ready: false, drawn: 0};
window.addEventListener("error", e => R.errors.push(String(e.message)));

function el(tag, attrs, ...kids) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k === "class") e.className = v; else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v);
  }
  for (const k of kids) if (k != null) e.append(k instanceof Node ? k : String(k));
  return e;
}
function fmt(v, d) {
  if (v == null || (typeof v === "number" && !isFinite(v))) return "n/a";
  if (typeof v !== "number") return String(v);
  if (v === 0) return "0";
  const a = Math.abs(v);
  if (Number.isInteger(v) && a < 1e15) return String(v);
  if (a >= 1e5 || a < 1e-3) return v.toExponential(3).replace(/\.?0+e/, "e");
  const text = v.toPrecision(d || 5);
  return text.includes(".") ? text.replace(/\.?0+$/, "") : text;
}
async function blob(id) {
  const text = document.getElementById("blob-" + id).textContent;
  let bytes;
  if (Uint8Array.fromBase64) bytes = Uint8Array.fromBase64(text.trim());     // (a tenth of atob's time)
  else {
    const bin = atob(text);
    bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  }
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("deflate"));
  return new Uint8Array(await new Response(stream).arrayBuffer());
}
// the columns of a blob: each column's bytes come in planes (every value's first byte,
// then every second byte, ...: page.py), put back in order here
async function columns(id, layout, rows) {
  const planes = await blob(id), out = {};
  let offset = 0;
  for (const [name, kind] of layout) {
    const words = kind === "f8" ? 2 : 1, w = new Uint32Array(rows * words);
    for (let h = 0; h < words; h++) {        // (a float64: its low word, then its high one)
      const base = offset + 4 * h * rows;
      const p0 = planes.subarray(base, base + rows), p1 = planes.subarray(base + rows, base + 2 * rows),
        p2 = planes.subarray(base + 2 * rows, base + 3 * rows), p3 = planes.subarray(base + 3 * rows, base + 4 * rows);
      for (let i = 0, j = h; i < rows; i++, j += words) w[j] = p0[i] | (p1[i] << 8) | (p2[i] << 16) | (p3[i] << 24);
    }
    out[name] = words === 2 ? new Float64Array(w.buffer) : new Float32Array(w.buffer);
    offset += rows * 4 * words;
  }
  return out;
}
function lower(t, x) {           // the first index with t[i] >= x
  let a = 0, b = t.length;
  while (a < b) { const m = (a + b) >> 1; if (t[m] < x) a = m + 1; else b = m; }
  return a;
}

// ---- the plots' data for the view: every point, or the min and max of each pixel
function reduced(series, lo, hi, px) {
  const t0 = series[0].t, nb = Math.max(16, Math.floor(px));
  const same = series.every(s => s.t === t0);
  const i0 = Math.max(0, lower(t0, lo) - 1), i1 = Math.min(t0.length, lower(t0, hi) + 1);
  if (same && i1 - i0 <= 2 * nb) {
    return [t0.subarray(i0, i1), ...series.map(s => s.y.subarray(i0, i1))];
  }
  const w = (hi - lo) / nb, x = new Float64Array(2 * nb);
  for (let b = 0; b < nb; b++) { x[2 * b] = lo + (b + 0.25) * w; x[2 * b + 1] = lo + (b + 0.75) * w; }
  const out = [x];
  for (const s of series) {
    const y = new Array(2 * nb).fill(null), t = s.t, v = s.y;
    const j0 = lower(t, lo), j1 = lower(t, hi);
    let b = -1, mn = 0, mx = 0, imn = 0, imx = 0;
    const flush = () => {
      if (b < 0) return;
      if (imn === imx) y[2 * b] = mn;
      else if (imn < imx) { y[2 * b] = mn; y[2 * b + 1] = mx; } else { y[2 * b] = mx; y[2 * b + 1] = mn; }
    };
    for (let i = j0; i < j1; i++) {
      const val = v[i];
      if (val !== val) continue;
      const k = Math.min(nb - 1, Math.floor((t[i] - lo) / w));
      if (k !== b) { flush(); b = k; mn = mx = val; imn = imx = i; }
      else if (val < mn) { mn = val; imn = i; } else if (val > mx) { mx = val; imx = i; }
    }
    flush();
    out.push(y);
  }
  return out;
}
function setView(lo, hi) {
  if (!(hi > lo)) return;
  view = [Math.max(full[0], lo), Math.min(full[1], hi)];
  if (!(view[1] > view[0])) view = full.slice();
  for (const c of charts) redraw(c);
}
function redraw(c) {
  c.u.setData(reduced(c.series, view[0], view[1], c.u.bbox.width / devicePixelRatio || c.width), true);
  R.drawn++;
}
R.setView = setView;
R.view = () => view.slice();

let known = 0;
function width() {           // (read once: each read would lay the page out again)
  return known || (known = Math.max(420, Math.min(1100, document.getElementById("main").clientWidth - 10)));
}

// a time plot: series [{label, t, y, colour, dash, width}]
function timePlot(parent, title, ylabel, series, marks) {
  const box = el("div", {class: "plot"});
  parent.append(box);
  const c = {series, el: box, width: width()};
  const opts = {
    title, width: c.width, height: 230,
    scales: {x: {time: false, range: () => view.slice()}},
    series: [{label: "time [s]"}, ...series.map(s => ({label: s.label, stroke: s.colour, width: s.width || 1.2,
      dash: s.dash, spanGaps: true, points: {show: false}}))],
    axes: [{label: "time [s]"}, {label: ylabel, size: 64, values: ticks}],
    legend: {live: false},
    cursor: {sync: {key: "heli", setSeries: false}, drag: {x: true, y: false, setScale: false},
             bind: {dblclick: () => null}},
    hooks: {
      setSelect: [u => {
        if (u.select.width > 3) setView(u.posToVal(u.select.left, "x"), u.posToVal(u.select.left + u.select.width, "x"));
        u.setSelect({left: 0, top: 0, width: 0, height: 0}, false);
      }],
      setCursor: [u => readout(u)],
      draw: [u => lateMarks(u, marks)],
    },
  };
  c.u = new uPlot(opts, reduced(series, view[0], view[1], c.width), box);
  c.u.over.addEventListener("dblclick", () => setView(full[0], full[1]));
  charts.push(c);
  return c;
}
// an axis's tick labels: as fmt writes numbers (uPlot's own show a range of 1e-5 as 0s)
function ticks(u, splits) { return splits.map(v => v == null ? "" : fmt(+v.toPrecision(12), 4)); }
function lateMarks(u, marks) {
  if (!marks || !marks.length) return;
  const ctx = u.ctx, top = u.bbox.top + u.bbox.height - 10 * devicePixelRatio;
  ctx.save(); ctx.fillStyle = "rgba(214,39,40,0.8)";
  for (const t of marks) {
    if (t < view[0] || t > view[1]) continue;
    ctx.fillRect(u.valToPos(t, "x", true), top, Math.max(1, devicePixelRatio), 10 * devicePixelRatio);
  }
  ctx.restore();
}

// ---- the readout: every recorded value at the cursor's time, from the full data
let readoutRuns = [], pending = null;
function readout(u) {
  if (u.cursor.left == null || u.cursor.left < 0) return;
  const t = u.posToVal(u.cursor.left, "x");
  if (pending === null) pending = requestAnimationFrame(() => { pending = null; showReadout(t); });
}
function showReadout(t) {
  const panel = document.getElementById("readout");
  if (!panel || !readoutRuns.length) return;
  panel.classList.remove("hidden");
  const names = [...new Set(readoutRuns.flatMap(r => Object.keys(r.cols)))];
  const at = readoutRuns.map(r => {
    const i = Math.min(r.time.length - 1, lower(r.time, t));
    const j = i > 0 && Math.abs(r.time[i - 1] - t) < Math.abs(r.time[i] - t) ? i - 1 : i;
    return j;
  });
  const head = el("tr", {}, el("th", {class: "text"}, "t = " + fmt(t, 6) + " s"), ...readoutRuns.map(r => el("th", {}, r.label)));
  const rows = names.map(n => el("tr", {}, el("td", {class: "text"}, n),
    ...readoutRuns.map((r, k) => el("td", {}, n in r.cols ? fmt(n === "time" ? r.time[at[k]] : r.cols[n][at[k]], 6) : ""))));
  panel.replaceChildren(el("table", {id: "readout-table"}, head, ...rows));
  R.readoutTime = t;
}

// ---- the summary of a run
function table(head, rows, opts) {
  opts = opts || {};
  const t = el("table", opts.id ? {id: opts.id} : {}, el("tr", {}, ...head.map((h, i) => el("th", {class: i === 0 ? "text" : ""}, h))));
  rows.forEach((r, k) => {
    const tr = el("tr", opts.click ? {class: "clickable"} : {}, ...r.map((v, i) => el("td", {class: typeof v === "number" ? "" : "text"}, typeof v === "number" ? fmt(v) : (v == null ? "" : v))));
    if (opts.click) tr.addEventListener("click", () => { t.querySelectorAll("tr.chosen").forEach(x => x.classList.remove("chosen")); tr.classList.add("chosen"); opts.click(k); });
    t.append(tr);
  });
  return t;
}
function verdict(v) { return el("span", {class: "verdict " + (v || "failed")}, v || "failed"); }
function summaryCard(run) {
  const s = run.summary, card = el("div", {class: "card"}, el("h3", {}, run.label));
  const tr = s.tracking || {};
  card.append(el("div", {}, "tracking: ", verdict(tr.verdict), s.completed ? "" : el("span", {class: "error"}, " run failed: " + s.error)));
  for (const reason of tr.reasons || []) card.append(el("div", {class: "note"}, reason));
  if (s.errors_deg) card.append(table(["error [deg]", "peak", "steady max", "steady rms"],
    Object.entries(s.errors_deg).map(([a, e]) => [a, e.peak, e.steady_max, e.steady_rms])));
  const facts = [["mission", s.mission], ["stop time [s]", s.stop_time], ["steps", s.steps], ["coupling", s.coupling],
    ["wall time [s]", s.wall_time_s], ["motor saturation [s]", s.saturation_time_s],
    ["pitch [deg]", s.pitch_deg ? fmt(s.pitch_deg.min) + " .. " + fmt(s.pitch_deg.max) : null]];
  const vs = s.values_set;
  if (vs) facts.push(["values set", vs.count + ", read back " + vs.read_back + (vs.ignored && vs.ignored.length ? "; ignored: " + vs.ignored.join(", ") : "")]);
  for (const [k, v] of Object.entries((s.spec || {}).parameters || {})) facts.push(["set " + k, v]);
  for (const [k, v] of Object.entries(s.interfaces || {})) facts.push([k, v + (s.how_run && s.how_run[k] ? "; " + s.how_run[k] : "")]);
  for (const [k, v] of Object.entries(s.how_run || {})) if (!(s.interfaces || {})[k]) facts.push([k, v]);
  const rt = s.real_time;
  if (rt) facts.push(["real time", "factor " + fmt(rt.factor) + " (achieved " + fmt(rt.achieved_factor) + "), " + rt.periods_late +
    " of " + rt.steps + " periods late (> " + fmt(rt.deadline_threshold_ms) + " ms), lateness p99 " + fmt(rt.lateness_ms.p99) + " ms, max " + fmt(rt.lateness_ms.max) + " ms"]);
  card.append(table(["", ""], facts.filter(f => f[1] != null).map(([k, v]) => [k, typeof v === "object" ? JSON.stringify(v) : v]), {id: "facts"}));
  return card;
}

// ---- a run's page, or runs overlaid
async function runs(main) {
  const loaded = [];
  for (const r of M.runs) {
    const cols = await columns(r.blob, r.layout, r.rows);
    const time = cols.time; delete cols.time;
    const run = {label: r.label, time, cols, model: r};
    if (r.lateness) {
      const late = (await columns(r.lateness.blob, [["lateness_ms", "f4"]], r.lateness.points)).lateness_ms;
      const step = r.lateness.step_s, limit = (r.summary.real_time || {}).deadline_threshold_ms || 0;
      const lt = new Float64Array(late.length); for (let i = 0; i < late.length; i++) lt[i] = (i + 1) * step;
      run.late = {t: lt, ms: late, limit, marks: Array.from(lt.filter((_, i) => late[i] > limit))};
    }
    loaded.push(run);
  }
  R.decodedMs = performance.now();
  readoutRuns = loaded;
  const ts = loaded.filter(r => r.time.length);
  full = ts.length ? [Math.min(...ts.map(r => r.time[0])), Math.max(...ts.map(r => r.time[r.time.length - 1]))] : [0, 1];
  if (!(full[1] > full[0])) full = [full[0], full[0] + 1];
  view = full.slice();
  main.append(el("h2", {}, "Summary"), el("div", {class: "cards"}, ...loaded.map(r => summaryCard(r.model))));
  const marks = loaded.flatMap(r => r.late ? r.late.marks : []);
  R.marks = marks.length;
  const paper = loaded.filter(r => AXES.every(a => ("plant." + a) in r.cols && REF[a] in r.cols));
  if (paper.length) {
    const sec = el("div", {id: "paper"});
    main.append(el("h2", {}, "The paper's layout: each angle against its reference (Figs. 6-7), the errors (Fig. 8)"),
      el("p", {class: "note"}, "Drag across a plot to zoom every plot; double-click for the whole run. The panel on the right reads every column at the cursor."), sec);
    const angle = (r, a) => r.cols["plant." + a + "_true"] || r.cols["plant." + a];
    for (const a of AXES) {
      const series = [{label: "reference", t: paper[0].time, y: deg(paper[0], REF[a]), colour: "#d62728", dash: [6, 4]}];
      const mission = r => (r.model.summary || {}).mission;
      paper.slice(1).filter(r => mission(r) !== mission(paper[0])).forEach(r =>      // (another mission: its own)
        series.push({label: r.label + ": reference", t: r.time, y: deg(r, REF[a]), colour: "#ff9896", dash: [6, 4]}));
      paper.forEach((r, k) => series.push({label: r.label + ": " + a, t: r.time, y: degOf(r, angle(r, a), a), colour: COLOURS[(k === 0 ? 0 : k + 1) % COLOURS.length]}));
      timePlot(sec, a + " angle", a + " [deg]", series, marks);
    }
    for (const a of ["elevation", "travel"]) {
      const series = paper.map((r, k) => ({label: r.label, t: r.time, colour: COLOURS[(k === 0 ? 0 : k + 1) % COLOURS.length],
        y: errorOf(r, angle(r, a), r.cols[REF[a]])}));
      timePlot(sec, a + " error (" + (paper[0].cols["plant." + a + "_true"] ? "true angle" : "encoder") + ")", a + " error [deg]", series, marks);
    }
  }
  const late = loaded.filter(r => r.late);
  if (late.length) {
    const sec = el("div", {id: "realtime"});
    main.append(el("h2", {}, "Real time: each period's lateness"), el("p", {class: "note"},
      "Red ticks on every time axis: the periods later than the deadline threshold."), sec);
    timePlot(sec, "lateness of each period", "lateness [ms]", late.map((r, k) => ({label: r.label, t: r.late.t, y: r.late.ms, colour: COLOURS[k]})), marks);
    histogram(sec, "lateness histogram (periods)", "lateness [ms]", late.map(r => ({label: r.label, values: r.late.ms})), true);
  }
  const names = [...new Set(loaded.flatMap(r => Object.keys(r.cols)))];
  const chosen = el("div", {id: "chosen"});
  const select = el("select", {multiple: "", size: Math.min(14, names.length), id: "columns"}, ...names.map(n => el("option", {value: n}, n)));
  select.addEventListener("change", () => {
    for (let i = charts.length - 1; i >= 0; i--) if (chosen.contains(charts[i].el)) { charts[i].u.destroy(); charts.splice(i, 1); }
    chosen.replaceChildren();
    for (const o of select.selectedOptions) {
      const n = o.value;
      timePlot(chosen, n, n, loaded.filter(r => n in r.cols).map((r, k) => ({label: r.label, t: r.time, y: r.cols[n], colour: COLOURS[k % COLOURS.length]})), marks);
    }
  });
  main.append(el("h2", {}, "Every recorded column"), el("p", {class: "note"}, "Choose one or more (Ctrl/Shift-click): each is drawn as recorded, in its own units."), select, chosen);
}
function deg(r, name) { return scaled(r.cols[name], DEG); }
function degOf(r, y) { return scaled(y, DEG); }
function scaled(y, k) { const o = new Float32Array(y.length); for (let i = 0; i < y.length; i++) o[i] = y[i] * k; return o; }
function errorOf(r, y, ref) { const o = new Float32Array(y.length); for (let i = 0; i < y.length; i++) o[i] = (y[i] - ref[i]) * DEG; return o; }

// ---- histograms and curves (not on the time axis)
function histogram(parent, title, xlabel, sets, logCounts) {
  const finite = sets.flatMap(s => Array.from(s.values).filter(v => v != null && isFinite(v)));
  if (!finite.length) return;
  let lo = Math.min(...finite.slice(0, 200000)), hi = Math.max(...finite.slice(0, 200000));
  for (const v of finite) { if (v < lo) lo = v; if (v > hi) hi = v; }
  if (!(hi > lo)) { const pad = Math.abs(lo) * 0.05 || 0.5; lo -= pad; hi += pad; }   // (one value)
  const n = 30, w = (hi - lo) / n, x = Array.from({length: n}, (_, i) => lo + (i + 0.5) * w);
  const ys = sets.map(s => { const c = new Array(n).fill(0); for (const v of s.values) if (v != null && isFinite(v)) c[Math.min(n - 1, Math.floor((v - lo) / w))]++; return logCounts ? c.map(k => k || null) : c; });
  const box = el("div", {class: "plot"}); parent.append(box);
  new uPlot({title, width: 420, height: 200, scales: {x: {time: false}, y: logCounts ? {distr: 3} : {}},
    series: [{label: xlabel}, ...sets.map((s, k) => ({label: s.label, stroke: COLOURS[k], fill: COLOURS[k] + "55", paths: uPlot.paths.bars({size: [0.9, 100]}), points: {show: false}}))],
    axes: [{label: xlabel}, {label: "count", size: 50}], legend: {live: false}}, [x, ...ys], box);
  R.drawn++;
}
function curve(parent, title, xlabel, x, series, logx) {
  const box = el("div", {class: "plot"}); parent.append(box);
  const u = new uPlot({title, width: width(), height: 300, scales: {x: {time: false, distr: logx ? 3 : 1}, y: {distr: 3}},
    series: [{label: xlabel}, ...series.map((s, k) => ({label: s.label, stroke: COLOURS[k % COLOURS.length], width: 1.5, points: {show: true, size: 7}, spanGaps: true}))],
    axes: [{label: xlabel}, {label: "[deg]", size: 64}]}, [x, ...series.map(s => s.y.map(v => v > 0 ? v : null))], box);
  R.drawn++;
  return u;
}

// ---- a campaign
function numeric(c, name) { const i = c.columns.indexOf(name); return c.rows.map(r => typeof r[i] === "number" ? r[i] : null); }
const FIGURE = /(_deg|_time_s)$/;
async function campaign(main) {
  const c = M.campaign, s = c.summary, col = n => c.columns.indexOf(n);
  const facts = Object.entries(s).filter(([k, v]) => typeof v !== "object" || v === null);
  main.append(el("h2", {}, "Summary"), el("div", {class: "cards"}, el("div", {class: "card"}, table(["", ""], facts.map(([k, v]) => [k, v]), {id: "facts"}))));
  const figures = c.columns.filter(n => FIGURE.test(n) && numeric(c, n).some(v => v != null));
  if (c.kind === "montecarlo") {
    const dist = el("div", {class: "grid", id: "distributions"});
    main.append(el("h2", {}, "The distribution of each figure over the runs"), dist);
    for (const f of figures) histogram(dist, f, f, [{label: "runs", values: numeric(c, f)}], false);
  }
  if (col("status") >= 0) {
    const failed = c.rows.filter(r => r[col("status")] !== "completed" || (col("verdict") >= 0 && r[col("verdict")] !== "ok"));
    const keep = ["run", c.columns[1], "step_size", "status", "verdict", "lost_at_s", "error"].filter((n, i, a) => col(n) >= 0 && a.indexOf(n) === i);
    main.append(el("h2", {}, "Failed rows (not completed, or tracking not ok): " + failed.length),
      failed.length ? el("div", {class: "scroll"}, table(keep, failed.map(r => keep.map(n => r[col(n)])), {id: "failed"})) : el("p", {class: "note"}, "none"));
  }
  if (c.kind === "sweep" || c.kind === "steps") {
    const xname = c.kind === "sweep" ? c.columns[1] : "step_size", order = c.rows.map((_, i) => i).sort((a, b) => c.rows[a][col(xname)] - c.rows[b][col(xname)]);
    const x = order.map(i => c.rows[i][col(xname)]);
    const sec = el("div", {id: "curve"});
    main.append(el("h2", {}, (c.kind === "sweep" ? "The sweep's curve: " : "The step study's curve: ") + "each figure against " + xname), sec);
    const chosen = c.kind === "sweep" ? figures.filter(f => f.includes((s.channel || "") + "_steady_max") || f.includes("steady_max")) : figures.filter(f => /peak|steady_max/.test(f));
    curve(sec, c.kind + " curve", xname, x, chosen.map(f => ({label: f, y: order.map(i => c.rows[i][col(f)])})), true);
  }
  if (c.kind === "tune" && s.start && s.best && s.start.gains) {
    const names = Object.keys(s.start.gains);
    main.append(el("h2", {}, "The gains: start and best (" + (s.best.feasible ? "feasible" : "none feasible: " + (s.best.reason || "")) + ")"),
      table(["gain", "start", "best"], names.map(n => [n, s.start.gains[n], (s.best.gains || {})[n]]), {id: "gains"}));
  }
  if (c.kind === "tune" && Array.isArray(s.candidates)) {
    const obj = s.candidates.map(k => typeof k.objective === "number" ? k.objective : null);
    const sec = el("div", {id: "curve"}); main.append(el("h2", {}, "Each candidate's objective (" + ((s.tuning || {}).objective || "") + ", its worst over the plants)"), sec);
    curve(sec, "candidates", "candidate", obj.map((_, i) => i + 1), [{label: "objective", y: obj}], false);
  }
  const order = c.worst_first;
  const shown = c.columns.filter(n => !/^plant\.|_phase$|_amp$/.test(n) || c.kind !== "montecarlo");
  main.append(el("h2", {}, c.kind === "montecarlo" ? "Every run, the worst first (click one for its responses)" : "The table"));
  let traj = null;
  if (c.trajectories) {
    const cols = await columns(c.trajectories.blob, c.trajectories.layout, c.trajectories.rows);
    traj = cols; full = [cols.time[0], cols.time[cols.time.length - 1]]; view = full.slice();
  }
  const view_ = el("div", {id: "run-view"});
  const open = k => {
    const row = c.rows[order[k]], run = row[col("run")];
    for (let i = charts.length - 1; i >= 0; i--) { charts[i].u.destroy(); charts.splice(i, 1); }
    view_.replaceChildren(el("h3", {}, "run " + run + ": " + (row[col("status")] || "") + ", " + (row[col("verdict")] || "")),
      table(c.columns.filter(n => n.startsWith("plant.")), [c.columns.filter(n => n.startsWith("plant.")).map(n => row[col(n)])]));
    R.opened = run;
    if (!traj || !traj["run " + run]) { view_.append(el("p", {class: "note"}, "no kept trajectory of this run (it did not complete)")); return; }
    const ref = traj.reference, travel = traj["run " + run];      // (kept in degrees)
    const angles = [["elevation", traj.elevation_ref, traj["elevation run " + run]], ["travel", ref, travel],
      ["pitch", traj["pitch_ref run " + run], traj["pitch run " + run]]].filter(a => a[1] && a[2]);
    readoutRuns = [{label: "run " + run, time: traj.time, cols: Object.fromEntries(angles.flatMap(([n, r, y]) =>
      [[n + "_ref [deg]", r], [n + " [deg]", y]]))}];
    const every = angles.length > 1 ? "" : " (its other angles kept for the worst " + c.trajectories.most_responses + " runs only)";
    for (const [name, r, y] of angles)
      timePlot(view_, "run " + run + ": " + name + " (kept every 10th point)" + (name === "travel" ? every : ""), name + " [deg]", [
        {label: "reference", t: traj.time, y: r, colour: "#d62728", dash: [6, 4]},
        {label: name, t: traj.time, y: y, colour: COLOURS[0]}]);
    timePlot(view_, "run " + run + ": tracking errors", "error [deg]", angles.map(([name, r, y], i) =>
      ({label: name + " error", t: traj.time, y: scaled(errorOf(null, y, r), 1 / DEG), colour: COLOURS[i]})));
  };
  main.append(el("div", {class: "scroll"}, table(shown, order.map(i => shown.map(n => c.rows[i][col(n)])), {id: "runs", click: c.kind === "montecarlo" ? open : null})), view_);
}

async function start() {
  const app = document.getElementById("app");
  const main = el("div", {id: "main"});
  app.append(el("p", {class: "note"}, "heli-cosim " + M.version + ", written " + M.written + "; plots by uPlot " + M.uplot), main, el("div", {id: "readout", class: "hidden"}));
  R.startMs = performance.now();
  try {
    if (M.live) await window.heliLive(main, R, {el, fmt, timePlot, redraw, COLOURS, AXES, REF, DEG,
      setFull: (lo, hi) => { full = [lo, hi]; view = full.slice(); }});   // (live.js: a run as it flies)
    else if (M.campaign) await campaign(main); else await runs(main);
  } catch (e) {
    main.append(el("p", {class: "error"}, "report: " + e)); R.errors.push(String(e)); console.error(e);
  }
  document.getElementById("loading").remove();
  R.ready = true;
  R.loadedMs = performance.now();
}
start();
})();
