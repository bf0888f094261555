// OctoFleet dashboard page: live map, explored-% chart and robots table, fed by the /ws snapshots.
// All coordinates are metres in the root robot's frame; the map is drawn +x right, +y up.
"use strict";

const COLOURS = ["#4dabf7", "#ff922b", "#51cf66", "#cc5de8", "#ffd43b", "#f06595", "#20c997", "#a9e34b"];
const TOKEN_KEY = "octofleet-token";
const DRAG_PX = 6;
const MAP_PERIOD_MS = 2000;

const state = {
  snap: null,          // the last snapshot from /ws
  snapshots: 0,        // how many arrived
  selected: null,      // robot name that clicks send goals to
  map: null,           // {bitmap, origin: [x, y], res, nx, ny}
  frame: null,         // world -> canvas transform {minx, maxy, s, ox, oy}
  press: null,         // pointer down position (canvas px)
  drag: null,          // current drag rectangle (canvas px)
};

const $ = (id) => document.getElementById(id);
const mapCanvas = $("map");
const chartCanvas = $("chart");

function colourOf(name) {
  const names = (state.snap?.robots || []).map((r) => r.name);
  const i = Math.max(0, names.indexOf(name));
  return COLOURS[i % COLOURS.length];
}

function fmt(v, digits = 2) {
  return typeof v === "number" && Number.isFinite(v) ? v.toFixed(digits) : "–";
}

function toast(text, ok) {
  const el = $("toast");
  el.textContent = text;
  el.className = ok ? "ok" : "bad";
}

// --- canvas geometry -------------------------------------------------------------------------------

function fitCanvas(canvas) {
  const dpr = window.devicePixelRatio || 1;
  const w = canvas.clientWidth, h = canvas.clientHeight;
  if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(h * dpr)) {
    canvas.width = Math.round(w * dpr);
    canvas.height = Math.round(h * dpr);
  }
  const ctx = canvas.getContext("2d");
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  return { ctx, w, h };
}

function worldBounds() {
  const xs = [], ys = [];
  const add = (x, y) => { xs.push(x); ys.push(y); };
  const b = state.snap?.boundary;
  if (b) b.corners.forEach(([x, y]) => add(x, y));
  if (state.map) {
    const m = state.map;
    add(m.origin[0], m.origin[1]);
    add(m.origin[0] + m.nx * m.res, m.origin[1] + m.ny * m.res);
  }
  (state.snap?.robots || []).forEach((r) => add(r.pose.x, r.pose.y));
  if (!xs.length) return { minx: -5, maxx: 5, miny: -5, maxy: 5 };
  const pad = 0.5;
  return {
    minx: Math.min(...xs) - pad, maxx: Math.max(...xs) + pad,
    miny: Math.min(...ys) - pad, maxy: Math.max(...ys) + pad,
  };
}

function computeFrame(w, h) {
  const b = worldBounds();
  const s = Math.min(w / (b.maxx - b.minx), h / (b.maxy - b.miny));
  return {
    minx: b.minx, maxy: b.maxy, s,
    ox: (w - (b.maxx - b.minx) * s) / 2, oy: (h - (b.maxy - b.miny) * s) / 2,
  };
}

function toCanvas(x, y) {
  const f = state.frame;
  return [f.ox + (x - f.minx) * f.s, f.oy + (f.maxy - y) * f.s];
}

function toWorld(px, py) {
  const f = state.frame;
  return [f.minx + (px - f.ox) / f.s, f.maxy - (py - f.oy) / f.s];
}

// --- drawing -----------------------------------------------------------------------------------------

function drawMap() {
  const { ctx, w, h } = fitCanvas(mapCanvas);
  if (!state.drag) state.frame = computeFrame(w, h);
  ctx.fillStyle = "#0d0f12";
  ctx.fillRect(0, 0, w, h);
  drawOccupancy(ctx);
  drawGrid(ctx, w, h);
  drawBoundary(ctx);
  (state.snap?.robots || []).forEach((r) => drawRobot(ctx, r));
  drawDrag(ctx);
}

function drawOccupancy(ctx) {
  const m = state.map;
  if (!m) return;
  const [x0, y0] = toCanvas(m.origin[0], m.origin[1] + m.ny * m.res);
  const s = state.frame.s * m.res;
  ctx.imageSmoothingEnabled = false;
  ctx.drawImage(m.bitmap, x0, y0, m.nx * s, m.ny * s);
}

function drawGrid(ctx, w, h) {
  const [wx0, wy1] = toWorld(0, 0), [wx1, wy0] = toWorld(w, h);
  ctx.strokeStyle = "rgba(255,255,255,0.06)";
  ctx.lineWidth = 1;
  ctx.beginPath();
  for (let x = Math.ceil(wx0); x <= wx1; x++) {
    const [px] = toCanvas(x, 0);
    ctx.moveTo(px, 0); ctx.lineTo(px, h);
  }
  for (let y = Math.ceil(wy0); y <= wy1; y++) {
    const [, py] = toCanvas(0, y);
    ctx.moveTo(0, py); ctx.lineTo(w, py);
  }
  ctx.stroke();
}

function drawBoundary(ctx) {
  const b = state.snap?.boundary;
  if (!b) return;
  ctx.save();
  ctx.strokeStyle = "#fcc419";
  ctx.lineWidth = 2;
  ctx.setLineDash([8, 5]);
  ctx.beginPath();
  b.corners.forEach(([x, y], i) => {
    const [px, py] = toCanvas(x, y);
    if (i === 0) ctx.moveTo(px, py); else ctx.lineTo(px, py);
  });
  ctx.closePath();
  ctx.stroke();
  ctx.restore();
}

function drawRobot(ctx, r) {
  const c = colourOf(r.name);
  const [px, py] = toCanvas(r.pose.x, r.pose.y);
  drawTrail(ctx, r.trail || [], c);
  if (r.goal) drawGoal(ctx, r, c, px, py);
  const radius = Math.max(5, 0.18 * state.frame.s);
  ctx.fillStyle = c;
  ctx.strokeStyle = r.name === state.selected ? "#ffffff" : "#0d0f12";
  ctx.lineWidth = r.name === state.selected ? 3 : 1.5;
  ctx.beginPath();
  ctx.arc(px, py, radius, 0, 2 * Math.PI);
  ctx.fill();
  ctx.stroke();
  ctx.strokeStyle = "#0d0f12";
  ctx.lineWidth = 3;
  ctx.beginPath();
  ctx.moveTo(px, py);
  ctx.lineTo(px + Math.cos(r.pose.yaw) * radius * 1.6, py - Math.sin(r.pose.yaw) * radius * 1.6);
  ctx.stroke();
  ctx.fillStyle = "#ffffff";
  ctx.font = "12px system-ui, sans-serif";
  ctx.fillText(r.name, px + radius + 3, py - radius - 2);
}

function drawTrail(ctx, trail, colour) {
  if (trail.length < 2) return;
  ctx.strokeStyle = colour;
  ctx.globalAlpha = 0.6;
  ctx.lineWidth = 2;
  ctx.beginPath();
  trail.forEach(([x, y], i) => {
    const [px, py] = toCanvas(x, y);
    if (i === 0) ctx.moveTo(px, py); else ctx.lineTo(px, py);
  });
  ctx.stroke();
  ctx.globalAlpha = 1;
}

function drawGoal(ctx, r, colour, px, py) {
  const [gx, gy] = toCanvas(r.goal.x, r.goal.y);
  ctx.save();
  ctx.strokeStyle = colour;
  ctx.setLineDash([3, 4]);
  ctx.lineWidth = 1.5;
  ctx.beginPath();
  ctx.moveTo(px, py); ctx.lineTo(gx, gy);
  ctx.stroke();
  ctx.setLineDash([]);
  ctx.lineWidth = r.manual ? 3 : 2;
  const k = r.manual ? 8 : 6;
  ctx.beginPath();
  ctx.moveTo(gx - k, gy - k); ctx.lineTo(gx + k, gy + k);
  ctx.moveTo(gx - k, gy + k); ctx.lineTo(gx + k, gy - k);
  ctx.stroke();
  ctx.restore();
}

function drawDrag(ctx) {
  const d = state.drag;
  if (!d) return;
  ctx.save();
  ctx.strokeStyle = "#fcc419";
  ctx.fillStyle = "rgba(252,196,25,0.12)";
  ctx.lineWidth = 2;
  ctx.fillRect(d.x0, d.y0, d.x1 - d.x0, d.y1 - d.y0);
  ctx.strokeRect(d.x0, d.y0, d.x1 - d.x0, d.y1 - d.y0);
  ctx.restore();
}

function drawChart() {
  const { ctx, w, h } = fitCanvas(chartCanvas);
  const hist = state.snap?.history || [];
  const L = 42, R = 12, T = 10, B = 26;
  const tmax = Math.max(10, ...hist.map((p) => p[0]));
  const X = (t) => L + (t / tmax) * (w - L - R);
  const Y = (p) => T + (1 - p / 100) * (h - T - B);
  ctx.clearRect(0, 0, w, h);
  ctx.strokeStyle = "rgba(255,255,255,0.1)";
  ctx.fillStyle = "#8b96a3";
  ctx.font = "11px system-ui, sans-serif";
  ctx.lineWidth = 1;
  for (let p = 0; p <= 100; p += 25) {
    ctx.beginPath(); ctx.moveTo(L, Y(p)); ctx.lineTo(w - R, Y(p)); ctx.stroke();
    ctx.fillText(`${p}%`, 6, Y(p) + 4);
  }
  const step = niceStep(tmax / 6);
  for (let t = 0; t <= tmax; t += step) {
    ctx.fillText(`${Math.round(t)}s`, X(t) - 8, h - 8);
  }
  if (hist.length < 1) return;
  ctx.strokeStyle = "#4dabf7";
  ctx.lineWidth = 2;
  ctx.beginPath();
  hist.forEach(([t, p], i) => (i === 0 ? ctx.moveTo(X(t), Y(p)) : ctx.lineTo(X(t), Y(p))));
  ctx.stroke();
}

function niceStep(raw) {
  const p = Math.pow(10, Math.floor(Math.log10(Math.max(raw, 1e-9))));
  const n = raw / p;
  return (n < 1.5 ? 1 : n < 3.5 ? 2 : n < 7.5 ? 5 : 10) * p;
}

function renderTable() {
  const robots = state.snap?.robots || [];
  const body = $("robots").querySelector("tbody");
  body.replaceChildren(...robots.map(robotRow));
  $("selected").textContent = state.selected || "–";
}

function robotRow(r) {
  const tr = document.createElement("tr");
  tr.dataset.robot = r.name;
  if (r.name === state.selected) tr.classList.add("selected");
  if (!r.alive) tr.classList.add("gone");
  const m = r.measures || {};
  const goal = r.goal ? `${fmt(r.goal.x)}, ${fmt(r.goal.y)}${r.manual ? " (manual)" : ""}` : "–";
  const cells = [
    "", r.name, r.state, fmt(r.pose.x), fmt(r.pose.y), fmt((r.pose.yaw * 180) / Math.PI, 0), goal,
    fmt(m.path_length_m), fmt(m.lateral_stress), fmt(m.tangential_stress), m.collisions ?? "–",
    r.merge || "known",
  ];
  cells.forEach((text, i) => {
    const td = document.createElement("td");
    if (i === 0) {
      const sw = document.createElement("span");
      sw.className = "swatch";
      sw.style.background = colourOf(r.name);
      td.append(sw);
    } else {
      td.textContent = String(text);
    }
    tr.append(td);
  });
  tr.addEventListener("click", () => { state.selected = r.name; render(); });
  return tr;
}

function renderHeader() {
  const s = state.snap || {};
  $("sim-s").textContent = fmt(s.sim_s, 1);
  $("explored").textContent = fmt(s.explored_percent, 1);
  const done = $("done");  // the evaluator says no goals are left
  done.hidden = !s.fleet_done;
  done.textContent = s.fleet_done ? `done at ${fmt(s.done_at_s ?? s.sim_s, 1)} s` : "";
  $("server").textContent = s.alive ? (s.alive.server ? "alive" : "gone") : "–";
  $("root").textContent = s.root || "–";
}

function render() {
  const names = (state.snap?.robots || []).map((r) => r.name);
  if (!names.includes(state.selected)) state.selected = names[0] || null;
  renderHeader();
  renderTable();
  drawMap();
  drawChart();
}

// --- data in -----------------------------------------------------------------------------------------

function connect() {
  const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
  ws.onopen = () => { $("conn").textContent = "live"; $("conn").className = "badge on"; };
  ws.onmessage = (event) => {
    state.snap = JSON.parse(event.data);
    state.snapshots += 1;
    render();
  };
  ws.onclose = () => {
    $("conn").textContent = "reconnecting…";
    $("conn").className = "badge off";
    setTimeout(connect, 1000);
  };
}

async function refreshMap() {
  try {
    const r = await fetch("/api/map.png?scale=1", { cache: "no-store" });
    if (r.ok) {
      const origin = r.headers.get("X-Map-Origin").split(",").map(Number);
      const [nx, ny] = r.headers.get("X-Map-Cells").split(",").map(Number);
      const res = Number(r.headers.get("X-Map-Resolution"));
      const bitmap = await createImageBitmap(await r.blob());
      state.map = { bitmap, origin, res, nx, ny };
      drawMap();
    }
  } catch (err) {
    console.warn("map refresh failed", err);
  } finally {
    setTimeout(refreshMap, MAP_PERIOD_MS);
  }
}

// --- writes ------------------------------------------------------------------------------------------

function token() {
  let t = sessionStorage.getItem(TOKEN_KEY);
  if (!t) {
    t = window.prompt("Write token (the fleet's OCTOFLEET_TOKEN):") || "";
    if (t) sessionStorage.setItem(TOKEN_KEY, t);
  }
  return t || null;
}

async function write(method, url, body) {
  const t = token();
  if (!t) { toast("no token given: nothing sent", false); return null; }
  const r = await fetch(url, {
    method,
    headers: { "Content-Type": "application/json", Authorization: `Bearer ${t}` },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const out = await r.json().catch(() => ({}));
  if (r.status === 401) sessionStorage.removeItem(TOKEN_KEY);
  if (!r.ok) toast(`${r.status}: ${out.detail || r.statusText}`, false);
  return r.ok ? out : null;
}

async function sendGoal(x, y) {
  if (!state.selected) { toast("no robot to send a goal to", false); return; }
  const out = await write("POST", `/api/robots/${encodeURIComponent(state.selected)}/goal`, { x, y });
  if (out) toast(`goal (${fmt(x)}, ${fmt(y)}) sent to ${out.robot}`, true);
}

async function sendBoundary(x0, y0, x1, y1) {
  const b = state.snap?.boundary;
  const zlo = b ? b.min[2] : 0.0, zhi = b ? b.max[2] : 0.5;
  const box = { min: [Math.min(x0, x1), Math.min(y0, y1), zlo], max: [Math.max(x0, x1), Math.max(y0, y1), zhi] };
  const out = await write("POST", "/api/boundary", box);
  if (out) toast(`boundary set: x ${fmt(box.min[0])}..${fmt(box.max[0])}, y ${fmt(box.min[1])}..${fmt(box.max[1])}`, true);
}

function canvasPoint(event) {
  const r = mapCanvas.getBoundingClientRect();
  return [event.clientX - r.left, event.clientY - r.top];
}

mapCanvas.addEventListener("pointerdown", (event) => {
  state.press = canvasPoint(event);
  mapCanvas.setPointerCapture(event.pointerId);
});

mapCanvas.addEventListener("pointermove", (event) => {
  if (!state.press) return;
  const [x, y] = canvasPoint(event);
  const [x0, y0] = state.press;
  if (state.drag || Math.hypot(x - x0, y - y0) > DRAG_PX) {
    state.drag = { x0, y0, x1: x, y1: y };
    drawMap();
  }
});

mapCanvas.addEventListener("pointerup", (event) => {
  if (!state.press || !state.frame) return;
  const [x, y] = canvasPoint(event);
  const drag = state.drag;
  state.press = null;
  state.drag = null;
  if (drag) {
    const [wx0, wy0] = toWorld(drag.x0, drag.y0);
    const [wx1, wy1] = toWorld(x, y);
    sendBoundary(wx0, wy0, wx1, wy1);
  } else {
    const [wx, wy] = toWorld(x, y);
    sendGoal(wx, wy);
  }
  drawMap();
});

$("forget-token").addEventListener("click", () => {
  sessionStorage.removeItem(TOKEN_KEY);
  toast("token forgotten", true);
});

window.addEventListener("resize", render);

// --- the 3D view (static/view3d.js and the vendored three.js, loaded on the first click on "3D") -----------

async function setView(three) {
  let view3d = null;
  if (three) {
    try {
      view3d = await import("/static/view3d.js");
    } catch (err) {
      toast(`the 3D view did not load: ${err.message}`, false);
      return;
    }
  }
  $("map-stack").classList.toggle("three", three);
  ["map3d", "labels3d", "legend3d", "hint3d"].forEach((id) => { $(id).hidden = !three; });
  $("hint2d").hidden = three;
  $("view-2d").setAttribute("aria-pressed", String(!three));
  $("view-3d").setAttribute("aria-pressed", String(three));
  if (three) {
    try {
      view3d.show({ canvas: $("map3d"), labels: $("labels3d"), legend: $("legend3d") });
    } catch (err) {
      toast(`no 3D view: ${err.message} (it needs WebGL)`, false);
      setView(false);
    }
  } else if (window.dashboard3d) {
    (await import("/static/view3d.js")).hide();
  }
}

$("view-2d").addEventListener("click", () => setView(false));
$("view-3d").addEventListener("click", () => setView(true));

// For tests and the console: the page's state and its world <-> canvas transforms.
window.dashboard = {
  state, toCanvas, toWorld, colourOf, select: (name) => { state.selected = name; render(); },
};

render();
connect();
refreshMap();
