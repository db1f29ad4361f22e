// isac-uav dashboard: server-sent events in, canvases and tables out.
// No build step, no dependency. Everything the page keeps is bounded.
"use strict";

const MAX_TRAIL = 300;     // points per track trail
const MAX_HISTORY = 4096;  // metric rows
// Track colours by id modulo 20: ten hues, then the ten again lighter, so
// neighbouring ids always differ in hue (the figures use the same palette).
const COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                 "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f",
                 "#6baed6", "#fdae6b", "#74c476", "#f28e8c", "#bca8d8",
                 "#c49c94", "#f7b6d2", "#7fd8e3", "#dbdb8d", "#b0b0b0"];
const TRUTH = ["#3c3c3c", "#783c00", "#005a78", "#6e006e", "#006e28"];

let scene = null;
let frame = null;
let history = [];
let trails = new Map();      // live: id -> [[x,y,z], ...]
const seen = new Set();      // confirmed track ids seen so far
let lastMap = null;
let lastRdAbsent = null; // why there is no map (the source keeps none)

const $ = (id) => document.getElementById(id);
const colour = (id) => COLOURS[id % COLOURS.length];

function status(text, ok) {
  const s = $("status");
  s.textContent = text;
  s.className = ok ? "ok" : "bad";
}

// ---- geometry of the plan and altitude panels ---------------------------
function extent() {
  const ues = scene.ues_m || [scene.ue_m];
  const xs = [scene.gnb_m[0]].concat(ues.map((u) => u[0]));
  const ys = [scene.gnb_m[1]].concat(ues.map((u) => u[1])), zs = [0];
  for (const p of scene.truth_paths) for (const q of p.points_m) { xs.push(q[0]); ys.push(q[1]); zs.push(q[2]); }
  const pad = (a) => { const lo = Math.min(...a), hi = Math.max(...a), s = Math.max(hi - lo, 1);
                       return [lo - 0.08 * s, hi + 0.08 * s]; };
  return { x: pad(xs), y: pad(ys), z: pad(zs) };
}

// Map data to a canvas box keeping equal scales when `equal`; `box` is the
// drawn data area in px.
function mapper(cv, xr, yr, equal) {
  const m = { l: 62, r: 10, t: 10, b: 34 };
  const W = cv.width - m.l - m.r, H = cv.height - m.t - m.b;
  let sx = W / (xr[1] - xr[0]), sy = H / (yr[1] - yr[0]);
  if (equal) { sx = sy = Math.min(sx, sy); }
  const w = sx * (xr[1] - xr[0]), h = sy * (yr[1] - yr[0]);
  const l = m.l + (W - w) / 2, t = m.t + (H - h) / 2;
  return { f: (x, y) => [l + (x - xr[0]) * sx, t + h - (y - yr[0]) * sy], xr, yr, box: { l, t, w, h } };
}

// Round tick values in [lo, hi]: a step of 1, 2 or 5 times a power of ten
// giving about `n` ticks (returned as [value, label] pairs).
function ticks(lo, hi, n) {
  const raw = (hi - lo) / Math.max(n, 1), p = Math.pow(10, Math.floor(Math.log10(raw)));
  // The candidate step nearest `raw` on a log scale.
  const step = [1, 2, 5, 10].map((k) => k * p)
    .reduce((b, s) => (Math.abs(Math.log(s / raw)) < Math.abs(Math.log(b / raw)) ? s : b));
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) out.push(Math.abs(v) < 1e-9 * step ? 0 : v);
  const digits = Math.max(0, -Math.floor(Math.log10(step)));
  return out.map((v) => [v, v.toFixed(digits)]);
}

function axes(ctx, cv, mp, xl, yl) {
  const b = mp.box, sx = b.w / (mp.xr[1] - mp.xr[0]), sy = b.h / (mp.yr[1] - mp.yr[0]);
  ctx.strokeStyle = "#999"; ctx.fillStyle = "#444"; ctx.font = "11px sans-serif";
  ctx.strokeRect(b.l, b.t, b.w, b.h);
  ctx.textAlign = "center";
  for (const [v, t] of ticks(mp.xr[0], mp.xr[1], 5)) ctx.fillText(t, b.l + (v - mp.xr[0]) * sx, b.t + b.h + 13);
  ctx.fillText(xl, b.l + b.w / 2, b.t + b.h + 28);
  // Tick labels right-aligned against the axis; the title left of the widest.
  ctx.textAlign = "right";
  let widest = 0;
  for (const [v, t] of ticks(mp.yr[0], mp.yr[1], 5)) {
    ctx.fillText(t, b.l - 4, b.t + b.h - (v - mp.yr[0]) * sy + 4);
    widest = Math.max(widest, ctx.measureText(t).width);
  }
  ctx.textAlign = "center";
  ctx.save(); ctx.translate(Math.max(10, b.l - 4 - widest - 8), b.t + b.h / 2); ctx.rotate(-Math.PI / 2); ctx.fillText(yl, 0, 0); ctx.restore();
  ctx.textAlign = "left";
}

function polyline(ctx, pts, f, dashed) {
  if (pts.length < 2) return;
  ctx.setLineDash(dashed ? [6, 4] : []);
  ctx.beginPath();
  pts.forEach((p, i) => { const [x, y] = f(p); i ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
  ctx.stroke();
  ctx.setLineDash([]);
}

function currentTrails() {
  if (frame && frame.trails) {
    return new Map(Object.entries(frame.trails).map(([k, v]) => [Number(k), v]));
  }
  return trails;
}

function drawPlan() {
  const cv = $("plan"), ctx = cv.getContext("2d");
  ctx.clearRect(0, 0, cv.width, cv.height);
  if (!scene) return;
  const e = extent(), mp = mapper(cv, e.x, e.y, true), f = (p) => mp.f(p[0], p[1]);
  axes(ctx, cv, mp, "x (east), m", "y (north), m");
  ctx.save(); ctx.beginPath(); ctx.rect(mp.box.l, mp.box.t, mp.box.w, mp.box.h); ctx.clip();
  ctx.lineWidth = 1;
  scene.truth_paths.forEach((p, i) => { ctx.strokeStyle = TRUTH[i % TRUTH.length]; polyline(ctx, p.points_m, f, true); });
  if (frame) {
    ctx.fillStyle = "#999";
    for (const d of frame.detections_m) { const [x, y] = f(d); ctx.fillRect(x - 1.5, y - 1.5, 3, 3); }
    frame.truth.forEach((t) => {
      const i = scene.truth_paths.findIndex((p) => p.name === t.name);
      const [x, y] = f(t.pos_m);
      ctx.strokeStyle = TRUTH[Math.max(i, 0) % TRUTH.length]; ctx.lineWidth = 2;
      ctx.beginPath(); ctx.moveTo(x - 5, y - 5); ctx.lineTo(x + 5, y + 5); ctx.moveTo(x + 5, y - 5); ctx.lineTo(x - 5, y + 5); ctx.stroke();
      ctx.fillStyle = "#333"; ctx.font = "11px sans-serif"; ctx.fillText(t.name, x + 7, y - 6);
    });
    ctx.lineWidth = 2;
    for (const [id, pts] of currentTrails()) { ctx.strokeStyle = colour(id); polyline(ctx, pts, f, false); }
    for (const t of frame.tracks) {
      const [x, y] = f(t.pos_m);
      ctx.fillStyle = colour(t.id);
      ctx.beginPath(); ctx.arc(x, y, t.status === "confirmed" ? 5 : 3, 0, 2 * Math.PI);
      t.status === "confirmed" ? ctx.fill() : (ctx.strokeStyle = colour(t.id), ctx.stroke());
      ctx.fillText(String(t.id), x + 6, y + 12);
    }
  }
  let [gx, gy] = f(scene.gnb_m);
  ctx.fillStyle = "#000"; ctx.beginPath(); ctx.moveTo(gx, gy - 8); ctx.lineTo(gx - 7, gy + 5); ctx.lineTo(gx + 7, gy + 5); ctx.fill();
  const ues = scene.ues_m || [scene.ue_m];
  ctx.fillStyle = "#c00";
  ues.forEach((u, i) => {
    [gx, gy] = f(u);
    ctx.fillRect(gx - 5, gy - 5, 10, 10);
    if (ues.length > 1) ctx.fillText("UE " + (i + 1), gx + 7, gy - 7);
  });
  ctx.restore();
}

function drawAlt() {
  const cv = $("alt"), ctx = cv.getContext("2d");
  ctx.clearRect(0, 0, cv.width, cv.height);
  if (!scene) return;
  const e = extent();
  // Axes from the truth (and the ground): a wild tentative track is clipped.
  const mp = mapper(cv, e.y, [Math.min(0, e.z[0]), e.z[1]], false), f = (p) => mp.f(p[1], p[2]);
  axes(ctx, cv, mp, "y (north), m", "z (up), m");
  ctx.save(); ctx.beginPath(); ctx.rect(mp.box.l, mp.box.t, mp.box.w, mp.box.h); ctx.clip();
  ctx.lineWidth = 1;
  scene.truth_paths.forEach((p, i) => { ctx.strokeStyle = TRUTH[i % TRUTH.length]; polyline(ctx, p.points_m, f, true); });
  if (!frame) { ctx.restore(); return; }
  ctx.lineWidth = 2;
  for (const [id, pts] of currentTrails()) { ctx.strokeStyle = colour(id); polyline(ctx, pts, f, false); }
  for (const t of frame.tracks) {
    const [x, y] = f(t.pos_m);
    ctx.fillStyle = colour(t.id);
    ctx.beginPath(); ctx.arc(x, y, 4, 0, 2 * Math.PI); ctx.fill();
  }
  ctx.restore();
}

// ---- range-Doppler heatmap ----------------------------------------------
function heat(v) {
  const s = [[0, 68, 1, 84], [0.25, 59, 82, 139], [0.5, 33, 145, 140], [0.75, 94, 201, 98], [1, 253, 231, 37]];
  for (let i = 1; i < s.length; i++) {
    if (v <= s[i][0]) {
      const a = s[i - 1], b = s[i], f = (v - a[0]) / (b[0] - a[0]);
      return [0, 1, 2].map((c) => Math.round(a[c + 1] + (b[c + 1] - a[c + 1]) * f));
    }
  }
  return [253, 231, 37];
}

function drawRd() {
  const cv = $("rd"), ctx = cv.getContext("2d");
  ctx.clearRect(0, 0, cv.width, cv.height);
  const m = lastMap;
  if (!m) { ctx.fillText(lastRdAbsent || "no map yet", 20, 20, cv.width - 40); return; }
  $("rdcpi").textContent = String(m.cpi);
  const bytes = atob(m.cells_b64);
  const img = new ImageData(m.cols, m.rows);
  for (let r = 0; r < m.rows; r++) {
    for (let c = 0; c < m.cols; c++) {
      const v = bytes.charCodeAt(r * m.cols + c) / 255, [R, G, B] = heat(v);
      const o = ((m.rows - 1 - r) * m.cols + c) * 4; // range rate up
      img.data[o] = R; img.data[o + 1] = G; img.data[o + 2] = B; img.data[o + 3] = 255;
    }
  }
  const off = document.createElement("canvas");
  off.width = m.cols; off.height = m.rows;
  off.getContext("2d").putImageData(img, 0, 0);
  const mp = mapper(cv, [m.r0_m - m.dr_m / 2, m.r0_m + (m.cols - 0.5) * m.dr_m],
                    [m.v0_mps - m.dv_mps / 2, m.v0_mps + (m.rows - 0.5) * m.dv_mps], false);
  ctx.imageSmoothingEnabled = false;
  ctx.drawImage(off, mp.box.l, mp.box.t, mp.box.w, mp.box.h);
  axes(ctx, cv, mp, "excess range, m", "range rate, m/s");
  ctx.strokeStyle = "#ff3c3c"; ctx.lineWidth = 2;
  for (const d of m.detections) {
    const [x, y] = mp.f(d[0], d[1]);
    ctx.beginPath(); ctx.arc(x, y, 6, 0, 2 * Math.PI); ctx.stroke();
  }
  ctx.fillStyle = "#444"; ctx.fillText(`${m.db_lo.toFixed(0)} .. ${m.db_hi.toFixed(0)} dB`, cv.width - 110, 22);
}

// ---- metrics over time --------------------------------------------------
function drawMetrics() {
  const cv = $("metrics"), ctx = cv.getContext("2d");
  ctx.clearRect(0, 0, cv.width, cv.height);
  cv.dataset.rows = String(history.length);
  cv.dataset.lastCpi = history.length ? String(history[history.length - 1].cpi) : "";
  if (!history.length) return;
  const t0 = history[0].t, t1 = Math.max(history[history.length - 1].t, t0 + 1e-3);
  const top = { x: 0, y: 0, w: cv.width, h: cv.height * 0.55 }, bot = { x: 0, y: cv.height * 0.55, w: cv.width, h: cv.height * 0.45 };
  const panel = (box, series, ymax) => {
    const l = 46, r = 130, t = box.y + 8, h = box.h - 26, w = box.w - l - r;
    ctx.strokeStyle = "#999"; ctx.strokeRect(l, t, w, h);
    ctx.fillStyle = "#444"; ctx.font = "11px sans-serif";
    ctx.textAlign = "right";
    for (const [v, txt] of ticks(0, ymax, 3)) ctx.fillText(txt, l - 4, t + h - v / ymax * h + 4);
    ctx.textAlign = "center";
    for (const [v, txt] of ticks(t0, t1, 6)) ctx.fillText(`${txt} s`, l + (v - t0) / (t1 - t0) * w, t + h + 12);
    ctx.textAlign = "left";
    series.forEach(([name, col, get, scale], i) => {
      ctx.strokeStyle = col; ctx.lineWidth = 1.5; ctx.beginPath();
      let pen = false;
      for (const row of history) {
        const v = get(row);
        if (v === null || v === undefined || !isFinite(v)) { pen = false; continue; }
        const x = l + (row.t - t0) / (t1 - t0) * w, y = t + h - Math.min(v * (scale || 1) / ymax, 1) * h;
        pen ? ctx.lineTo(x, y) : ctx.moveTo(x, y); pen = true;
      }
      ctx.stroke();
      ctx.fillStyle = col; ctx.fillText(name, l + w + 8, t + 12 + 13 * i);
    });
  };
  const gmax = Math.max(1, ...history.map((r) => r.gospa_m));
  panel(top, [["GOSPA", "#000", (r) => r.gospa_m], ["localisation", "#1f77b4", (r) => r.localisation_m],
              ["missed", "#d62728", (r) => r.missed_m], ["false", "#ff7f0e", (r) => r.false_m]], gmax);
  const cmax = Math.max(1, ...history.map((r) => Math.max(r.truths, r.live_tracks, r.confirmed_tracks)));
  panel(bot, [["truths", "#5a5a5a", (r) => r.truths], ["live tracks", "#9467bd", (r) => r.live_tracks],
              ["confirmed", "#1f77b4", (r) => r.confirmed_tracks],
              [`coverage (x${cmax})`, "#2ca02c", (r) => r.coverage, cmax]], cmax);
}

// ---- tables -------------------------------------------------------------
function cell(text, cls) { const td = document.createElement("td"); td.textContent = text; if (cls) td.className = cls; return td; }

function drawTables() {
  const tb = $("tracks").querySelector("tbody");
  tb.replaceChildren();
  let confirmed = 0;
  for (const t of frame.tracks) {
    const tr = document.createElement("tr");
    tr.className = "track"; tr.dataset.id = t.id; tr.dataset.status = t.status;
    const id = cell(""), sw = document.createElement("span");
    sw.className = "swatch"; sw.style.background = colour(t.id); id.append(sw, String(t.id));
    tr.append(id, cell(t.status, "l"), cell(t.coasted ? "yes" : "no"), cell(t.altitude_source, "l"),
              cell(t.confidence === null ? "-" : t.confidence.toFixed(2)), cell(t.snr_db.toFixed(1)),
              cell(t.object_id ? "…" + t.object_id.slice(-8) : "-", "l"));
    if (t.object_id) tr.lastChild.title = t.object_id;
    tb.append(tr);
    if (t.status === "confirmed") confirmed++;
  }
  $("confirmed-count").textContent = String(confirmed);
  $("seen-count").textContent = String(seen.size);
  const sp = $("sapient").querySelector("tbody");
  if (frame.sapient) {
    sp.replaceChildren();
    for (const k of ["registrations", "detection_reports", "status_reports", "errors", "object_ids", "dropped", "reconnects"]) {
      const tr = document.createElement("tr"); tr.dataset.key = k;
      tr.append(cell(k.replace("_", " "), "l"), cell(String(frame.sapient[k])));
      sp.append(tr);
    }
  }
  $("summary").textContent = frame.summary_line || $("summary").textContent;
}

function render() {
  if (frame) {
    // CPIs are 0-based everywhere, as in the run's files.
    $("cpi").textContent = `CPI ${frame.cpi} of 0-${frame.total - 1}, t = ${frame.t_s.toFixed(2)} s${frame.done ? " (run complete)" : ""}`;
    drawTables();
  }
  drawPlan(); drawAlt(); drawRd(); drawMetrics();
}

let pending = false;
let maxConfirmed = 0;
function onFrame(f) {
  frame = f;
  const confirmed = f.tracks.filter((t) => t.status === "confirmed");
  for (const t of confirmed) seen.add(t.id);
  if (confirmed.length > maxConfirmed) {
    maxConfirmed = confirmed.length;
    $("max-confirmed").textContent = String(maxConfirmed);
    $("max-confirmed").dataset.cpi = String(f.cpi);
  }
  if (!f.trails) {
    for (const t of f.tracks) {
      if (t.status !== "confirmed") continue;
      if (!trails.has(t.id)) trails.set(t.id, []);
      const a = trails.get(t.id);
      a.push(t.pos_m);
      if (a.length > MAX_TRAIL) a.shift();
    }
    // Forget trails of tracks gone for good (bounded memory on long runs).
    if (trails.size > 64) {
      const live = new Set(f.tracks.map((t) => t.id));
      for (const k of trails.keys()) if (!live.has(k)) { trails.delete(k); if (trails.size <= 64) break; }
    }
  }
  // Every frame's row joins the history, the last one (which carries the
  // trails) included; a frame already in the history adds nothing.
  if (f.metrics && (!history.length || f.metrics.cpi > history[history.length - 1].cpi)) {
    history.push(f.metrics);
    if (history.length > MAX_HISTORY) history.shift();
  }
  if (f.rd) lastMap = f.rd;
  if (f.rd_absent) lastRdAbsent = f.rd_absent;
  if (!pending) { pending = true; requestAnimationFrame(() => { pending = false; render(); }); }
}

// ---- a finished run: CPI slider -----------------------------------------
let playing = null;
async function showCpi(k) {
  const r = await fetch(`/api/frame/${k}`);
  if (!r.ok) { status(`frame ${k}: ${await r.text()}`, false); return; }
  $("slidercpi").textContent = `CPI ${k}`;
  onFrame(await r.json());
}
function setupView() {
  const s = $("slider");
  $("viewctl").hidden = false;
  s.max = String(scene.cpi_count - 1);
  s.value = String(scene.cpi_count - 1);
  s.oninput = () => showCpi(Number(s.value));
  $("play").onclick = () => {
    if (playing) { clearInterval(playing); playing = null; $("play").textContent = "play"; return; }
    $("play").textContent = "pause";
    if (Number(s.value) >= scene.cpi_count - 1) s.value = "0";
    playing = setInterval(() => {
      const k = Number(s.value) + 1;
      if (k >= scene.cpi_count) { clearInterval(playing); playing = null; $("play").textContent = "play"; return; }
      s.value = String(k); showCpi(k);
    }, 200);
  };
}

// ---- wiring -------------------------------------------------------------
async function hubStats() {
  try {
    const r = await fetch("/api/stats");
    if (!r.ok) return;
    const s = await r.json(), tb = $("hubstats").querySelector("tbody");
    tb.replaceChildren();
    // A page is a client while its event stream is open; a finished run
    // ends the streams once each page has everything.
    const rows = [["streams_open", "clients (event stream open)"], ["subscribed", "pages connected, ever"],
                  ["dropped_slow", "dropped (too slow)"], ["published", "events published"]];
    for (const [k, label] of rows) {
      const tr = document.createElement("tr"); tr.dataset.key = k;
      tr.append(cell(label, "l"), cell(String(s[k]))); tb.append(tr);
    }
  } catch (_) { /* the server is gone; the event stream says so */ }
}

function connect() {
  const es = new EventSource("/events");
  es.addEventListener("open", () => { status("connected", true); hubStats(); });
  es.addEventListener("error", () => status("disconnected (retrying)", false));
  es.addEventListener("scene", (e) => {
    scene = JSON.parse(e.data);
    $("title").textContent = `isac-uav: ${scene.name}`;
    $("mode").textContent = { view: "finished run", live: "live run", batch: "batch run" }[scene.mode] || scene.mode;
    if (scene.mode === "view") setupView();
    render();
  });
  es.addEventListener("history", (e) => { history = JSON.parse(e.data).slice(-MAX_HISTORY); render(); });
  es.addEventListener("frame", (e) => onFrame(JSON.parse(e.data)));
  // The run is over: the server ends the stream; closing it here keeps the
  // browser from reconnecting (and a headless one from waiting on it).
  es.addEventListener("done", (e) => {
    es.close();
    const d = JSON.parse(e.data);
    // Draw the final frame now: a render still waiting for an animation
    // frame (which a busy or headless browser may not grant before the page
    // is read) would leave the last CPI's row off the metrics.
    render();
    status(d.error ? `run failed: ${d.error}` : "run complete", !d.error);
    if (scene && scene.mode !== "view") $("mode").textContent = `${scene.mode} run, finished`;
    hubStats();
  });
}

connect();
setInterval(hubStats, 2000);
