// OctoFleet dashboard's 3D view: the merged map's occupied voxels coloured by height, with the robots, their
// trails and goals, and the boundary. Drag to orbit, wheel to zoom, right-drag to pan, double-click to frame
// everything again. Loaded by app.js on the first click on "3D"; it reads the page's /ws snapshots from
// window.dashboard.state and the voxels from GET /api/map/voxels (float32 x, y, z triples, root frame).
// Frames are drawn on demand (a change of camera, snapshot or voxels), never in a loop.
import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";

// Height colour map (viridis, 10 bands from the lowest voxel to the highest) and each face's shade: the
// material is unlit, so a voxel's pixels are exactly round(band colour × shade of the face).
export const HEIGHT_COLOURS = [
  "#440154", "#482878", "#3e4989", "#31688e", "#26828e", "#1f9e89", "#35b779", "#6ece58", "#b5de2b", "#fde725",
];
export const SHADES = { top: 1.0, x: 0.8, y: 0.65, bottom: 0.45 };
const BACKGROUND = "#0d0f12";
const BOUNDARY = "#fcc419";
const GRID = ["#2c333d", "#1c2128"];
const ROBOT_RADIUS_M = 0.18, ROBOT_HEIGHT_M = 0.3, GOAL_RADIUS_M = 0.1, TRAIL_Z_M = 0.06;
const MIN_MARKER_PX = 7; // a robot far away is drawn larger than life, at least this radius on screen
const VOXELS_PERIOD_MS = 3000;
const SNAP_POLL_MS = 250;
const FOV_DEG = 45;

// Exposed faces: outward normal n, tangents u, v with u × v = n (so the quads wind counter-clockwise seen
// from outside), and the face's shade.
const FACES = [
  { n: [1, 0, 0], u: [0, 1, 0], v: [0, 0, 1], shade: SHADES.x },
  { n: [-1, 0, 0], u: [0, 0, 1], v: [0, 1, 0], shade: SHADES.x },
  { n: [0, 1, 0], u: [0, 0, 1], v: [1, 0, 0], shade: SHADES.y },
  { n: [0, -1, 0], u: [1, 0, 0], v: [0, 0, 1], shade: SHADES.y },
  { n: [0, 0, 1], u: [1, 0, 0], v: [0, 1, 0], shade: SHADES.top },
  { n: [0, 0, -1], u: [0, 1, 0], v: [1, 0, 0], shade: SHADES.bottom },
];
const CORNERS = [[-1, -1], [1, -1], [1, 1], [-1, 1]];

THREE.ColorManagement.enabled = false; // colours pass through unconverted: what is set is what is drawn

const BANDS = HEIGHT_COLOURS.map((hex) => new THREE.Color(hex));

const view = {
  on: false,
  renderer: null, scene: null, camera: null, controls: null,
  voxels: null,        // THREE.Mesh of the exposed voxel faces, or null
  robots: null,        // THREE.Group of markers, goals and trails
  snap: null,          // the snapshot they show
  drawn: [],           // the markers of the last frame drawn: name, canvas CSS pixels, radius there
  boundary: null,      // THREE.LineSegments
  grid: null,
  heights: null,       // [z of the lowest voxel centre, of the highest]
  framed: false,       // the camera was fitted to the content once
  snapshots: -1,       // window.dashboard.state.snapshots last drawn
  fetching: false,
  timers: [],
  pending: false,
  els: {},
};

// What the tests and the console read.
const stats = { frames: 0, voxels: 0, faces: 0, resolution: null, status: null, loads: 0, error: null };

function colourOf(name) {
  return window.dashboard.colourOf(name);
}

// --- setup -------------------------------------------------------------------------------------------

function create(els) {
  view.els = els;
  const renderer = new THREE.WebGLRenderer({ canvas: els.canvas, antialias: false, preserveDrawingBuffer: true });
  renderer.outputColorSpace = THREE.LinearSRGBColorSpace;
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setClearColor(BACKGROUND, 1);
  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(FOV_DEG, 1, 0.05, 1000);
  camera.up.set(0, 0, 1); // z is up in the map frame
  camera.position.set(-6, -8, 9);
  const controls = new OrbitControls(camera, els.canvas);
  controls.screenSpacePanning = false; // pan across the floor plane
  controls.addEventListener("change", requestRender);
  els.canvas.addEventListener("dblclick", () => { view.framed = false; frameContent(); requestRender(); });
  view.robots = new THREE.Group();
  scene.add(view.robots);
  Object.assign(view, { renderer, scene, camera, controls });
}

// --- voxels ------------------------------------------------------------------------------------------

function band(z) {
  const [lo, hi] = view.heights;
  const t = (z - lo) / (hi - lo || 1);
  return Math.min(BANDS.length - 1, Math.max(0, Math.floor(t * BANDS.length)));
}

// One mesh of the voxels' exposed faces (a face between two occupied voxels is never seen).
function voxelGeometry(c, res) {
  const n = c.length / 3;
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < n; i++) {
    for (let a = 0; a < 3; a++) {
      lo[a] = Math.min(lo[a], c[3 * i + a]);
      hi[a] = Math.max(hi[a], c[3 * i + a]);
    }
  }
  // Integer cells from the lowest centre, one cell of padding so that neighbours never wrap.
  const span = [0, 1, 2].map((a) => Math.round((hi[a] - lo[a]) / res) + 3);
  const cell = (i, a) => Math.round((c[3 * i + a] - lo[a]) / res) + 1;
  const keys = new Float64Array(n);
  const occupied = new Set();
  for (let i = 0; i < n; i++) {
    keys[i] = (cell(i, 0) * span[1] + cell(i, 1)) * span[2] + cell(i, 2);
    occupied.add(keys[i]);
  }
  const step = [span[1] * span[2], span[2], 1];
  const neighbour = FACES.map((f) => f.n[0] * step[0] + f.n[1] * step[1] + f.n[2] * step[2]);
  let faces = 0;
  for (let i = 0; i < n; i++) for (let f = 0; f < 6; f++) if (!occupied.has(keys[i] + neighbour[f])) faces++;
  const pos = new Float32Array(faces * 12), col = new Uint8Array(faces * 12), idx = new Uint32Array(faces * 6);
  const h = res / 2;
  let q = 0;
  view.heights = [lo[2], hi[2]];
  for (let i = 0; i < n; i++) {
    const x = c[3 * i], y = c[3 * i + 1], z = c[3 * i + 2], b = BANDS[band(z)];
    for (let f = 0; f < 6; f++) {
      if (occupied.has(keys[i] + neighbour[f])) continue;
      const { n: nn, u, v, shade } = FACES[f];
      const rgb = [b.r, b.g, b.b].map((k) => Math.round(k * shade * 255));
      CORNERS.forEach(([su, sv], k) => {
        const o = (q * 4 + k) * 3;
        pos[o] = x + h * (nn[0] + su * u[0] + sv * v[0]);
        pos[o + 1] = y + h * (nn[1] + su * u[1] + sv * v[1]);
        pos[o + 2] = z + h * (nn[2] + su * u[2] + sv * v[2]);
        col.set(rgb, o);
      });
      idx.set([q * 4, q * 4 + 1, q * 4 + 2, q * 4, q * 4 + 2, q * 4 + 3], q * 6);
      q++;
    }
  }
  const g = new THREE.BufferGeometry();
  g.setAttribute("position", new THREE.BufferAttribute(pos, 3));
  g.setAttribute("color", new THREE.BufferAttribute(col, 3, true));
  g.setIndex(new THREE.BufferAttribute(idx, 1));
  g.computeBoundingSphere();
  g.computeBoundingBox();
  return { geometry: g, faces };
}

function setVoxels(centres, res) {
  if (view.voxels) {
    view.scene.remove(view.voxels);
    view.voxels.geometry.dispose();
    view.voxels.material.dispose();
    view.voxels = null;
  }
  stats.voxels = centres ? centres.length / 3 : 0;
  stats.faces = 0;
  stats.resolution = centres ? res : null;
  if (centres && centres.length) {
    const { geometry, faces } = voxelGeometry(centres, res);
    const material = new THREE.MeshBasicMaterial({ vertexColors: true });
    view.voxels = new THREE.Mesh(geometry, material);
    view.scene.add(view.voxels);
    stats.faces = faces;
  } else {
    view.heights = null;
  }
  renderLegend();
  setGrid();
  if (!view.framed) frameContent();
  requestRender();
}

async function refreshVoxels() {
  if (view.fetching || !view.on) return;
  view.fetching = true;
  try {
    const r = await fetch("/api/map/voxels", { cache: "no-store" });
    stats.status = r.status;
    if (r.ok) {
      const res = Number(r.headers.get("X-Voxel-Resolution"));
      setVoxels(new Float32Array(await r.arrayBuffer()), res);
    } else if (r.status === 404) {
      setVoxels(null, null); // an empty map: nothing to draw
    }
    stats.error = r.ok || r.status === 404 ? null : `${r.status}`;
  } catch (err) {
    stats.error = String(err);
  } finally {
    stats.loads += 1;
    view.fetching = false;
    renderLegend();
  }
}

function renderLegend() {
  const el = view.els.legend;
  if (!el) return;
  const parts = [];
  if (view.heights) {
    const [lo, hi] = view.heights.map((z) => `${z.toFixed(2)} m`);
    const bands = HEIGHT_COLOURS.map((c) => {
      const s = document.createElement("span");
      s.className = "band";
      s.style.background = c;
      return s;
    });
    const voxel = `${(stats.resolution * 100).toFixed(0)} cm`;
    parts.push("height ", lo, ...bands, hi, ` · ${stats.voxels.toLocaleString()} voxels of ${voxel}`);
  } else {
    parts.push(stats.status === 404 ? "no occupied voxels in the merged map yet" : "loading the map…");
  }
  if (stats.error) parts.push(` · map not refreshed (${stats.error})`);
  el.replaceChildren(...parts);
}

// --- robots, goals, trails, boundary -----------------------------------------------------------------

function onTop(material) {
  material.depthTest = false; // robots and goals stay visible behind walls
  material.depthWrite = false;
  return material;
}

function robotMarker(r, colour) {
  const g = new THREE.Group();
  const body = new THREE.Mesh(
    new THREE.CylinderGeometry(ROBOT_RADIUS_M, ROBOT_RADIUS_M, ROBOT_HEIGHT_M, 24).rotateX(Math.PI / 2),
    onTop(new THREE.MeshBasicMaterial({ color: colour })),
  );
  body.position.z = ROBOT_HEIGHT_M / 2;
  body.renderOrder = 10;
  const nose = new THREE.Mesh( // the heading, on top, from near the middle to the rim
    new THREE.BoxGeometry(ROBOT_RADIUS_M * 0.75, 0.06, 0.04),
    onTop(new THREE.MeshBasicMaterial({ color: BACKGROUND })),
  );
  nose.position.set(ROBOT_RADIUS_M * 0.6, 0, ROBOT_HEIGHT_M + 0.02);
  nose.renderOrder = 11;
  g.add(body, nose);
  g.position.set(r.pose.x, r.pose.y, 0);
  g.rotation.z = r.pose.yaw;
  g.userData.marker = true;
  g.userData.name = r.name;
  return g;
}

function line(points, material) {
  const g = new THREE.BufferGeometry().setFromPoints(points.map(([x, y, z]) => new THREE.Vector3(x, y, z)));
  const l = new THREE.Line(g, material);
  if (material.isLineDashedMaterial) l.computeLineDistances();
  return l;
}

function updateRobots() {
  const snap = window.dashboard.state.snap;
  view.snap = snap;
  view.snapshots = window.dashboard.state.snapshots;
  view.robots.children.slice().forEach((c) => {
    view.robots.remove(c);
    c.traverse((o) => { o.geometry?.dispose(); o.material?.dispose(); });
  });
  for (const r of snap?.robots || []) {
    const colour = colourOf(r.name);
    const trail = (r.trail || []).map(([x, y]) => [x, y, TRAIL_Z_M]);
    if (trail.length > 1) {
      view.robots.add(line(trail, new THREE.LineBasicMaterial({ color: colour })));
    }
    if (r.goal) {
      const goal = new THREE.Mesh(
        new THREE.OctahedronGeometry(GOAL_RADIUS_M), onTop(new THREE.MeshBasicMaterial({ color: colour })),
      );
      goal.position.set(r.goal.x, r.goal.y, r.goal.z);
      goal.renderOrder = 12;
      const path = [[r.pose.x, r.pose.y, ROBOT_HEIGHT_M / 2], [r.goal.x, r.goal.y, r.goal.z]];
      const dashed = line(path, onTop(new THREE.LineDashedMaterial({ color: colour, dashSize: 0.1, gapSize: 0.08 })));
      dashed.renderOrder = 9;
      view.robots.add(goal, dashed);
    }
    view.robots.add(robotMarker(r, colour));
  }
  setBoundary(snap?.boundary);
  if (!view.framed) frameContent();
  requestRender();
}

function setBoundary(b) {
  if (view.boundary) {
    view.scene.remove(view.boundary);
    view.boundary.geometry.dispose();
    view.boundary = null;
  }
  if (!b) return;
  const [z0, z1] = [b.min[2], b.max[2]];
  const pts = [];
  b.corners.forEach(([x, y], i) => {
    const [nx, ny] = b.corners[(i + 1) % b.corners.length];
    pts.push([x, y, z0], [nx, ny, z0], [x, y, z1], [nx, ny, z1], [x, y, z0], [x, y, z1]);
  });
  const g = new THREE.BufferGeometry().setFromPoints(pts.map(([x, y, z]) => new THREE.Vector3(x, y, z)));
  view.boundary = new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: BOUNDARY }));
  view.scene.add(view.boundary);
}

function setGrid() {
  const box = contentBox();
  if (view.grid) {
    view.scene.remove(view.grid);
    view.grid.geometry.dispose();
  }
  const size = Math.max(4, Math.ceil(Math.max(box.max.x - box.min.x, box.max.y - box.min.y)) + 4);
  view.grid = new THREE.GridHelper(size, size, GRID[0], GRID[1]);
  view.grid.rotation.x = Math.PI / 2; // GridHelper lies in x-z; the map's floor is x-y
  const c = box.getCenter(new THREE.Vector3());
  view.grid.position.set(Math.round(c.x), Math.round(c.y), (view.heights ? view.heights[0] : 0) - 0.03);
  view.scene.add(view.grid);
}

// --- camera ------------------------------------------------------------------------------------------

function contentBox() {
  const box = new THREE.Box3();
  if (view.voxels) box.union(view.voxels.geometry.boundingBox);
  for (const r of window.dashboard.state.snap?.robots || []) {
    box.expandByPoint(new THREE.Vector3(r.pose.x, r.pose.y, 0));
  }
  const b = window.dashboard.state.snap?.boundary;
  if (b) b.corners.forEach(([x, y]) => box.expandByPoint(new THREE.Vector3(x, y, b.min[2])));
  if (box.isEmpty()) box.set(new THREE.Vector3(-5, -5, 0), new THREE.Vector3(5, 5, 1));
  return box;
}

// Look at everything from the south-west, above; once there are voxels, this is done (until a double-click).
function frameContent() {
  const box = contentBox();
  const centre = box.getCenter(new THREE.Vector3());
  const radius = Math.max(1, box.getSize(new THREE.Vector3()).length() / 2);
  const dist = (radius / Math.sin(THREE.MathUtils.degToRad(FOV_DEG) / 2)) * 0.85;
  const dir = new THREE.Vector3(-0.35, -0.75, 0.85).normalize();
  view.controls.target.copy(centre);
  view.camera.position.copy(centre).addScaledVector(dir, dist);
  view.camera.near = dist / 200;
  view.camera.far = dist * 10;
  view.camera.updateProjectionMatrix();
  view.controls.update();
  view.framed = Boolean(view.voxels);
}

// --- drawing -----------------------------------------------------------------------------------------

function requestRender() {
  if (view.pending || !view.on) return;
  view.pending = true;
  requestAnimationFrame(draw);
}

function draw() {
  view.pending = false;
  if (!view.on) return;
  const canvas = view.els.canvas;
  const w = canvas.clientWidth, h = canvas.clientHeight;
  const size = view.renderer.getSize(new THREE.Vector2());
  if (size.x !== w || size.y !== h) {
    view.renderer.setSize(w, h, false);
    view.camera.aspect = w / Math.max(1, h);
    view.camera.updateProjectionMatrix();
  }
  scaleMarkers(h);
  view.renderer.render(view.scene, view.camera);
  view.drawn = drawnMarkers(h);
  placeLabels(w, h);
  stats.frames += 1;
}

// On-screen radius in CSS pixels of a ``radius_m`` sphere at ``p``, for a canvas ``h`` pixels high.
function pixelRadius(p, radius_m, h) {
  const focal = h / 2 / Math.tan(THREE.MathUtils.degToRad(view.camera.fov) / 2);
  return (radius_m * focal) / Math.max(1e-6, view.camera.position.distanceTo(p));
}

function scaleMarkers(h) {
  for (const g of view.robots.children) {
    if (!g.userData.marker) continue;
    g.scale.setScalar(1);
    const px = pixelRadius(g.position, ROBOT_RADIUS_M, h);
    g.scale.setScalar(Math.max(1, MIN_MARKER_PX / px));
  }
}

// Where the frame just drawn shows each robot: the middle of its marker (canvas CSS pixels), its radius there.
function drawnMarkers(h) {
  return view.robots.children.filter((g) => g.userData.marker).map((g) => {
    const mid = new THREE.Vector3(g.position.x, g.position.y, (ROBOT_HEIGHT_M / 2) * g.scale.z);
    const radius = ROBOT_RADIUS_M * g.scale.x;
    return { name: g.userData.name, at: project(mid.x, mid.y, mid.z), radius_px: pixelRadius(mid, radius, h) };
  });
}

// The robots' names as HTML beside their markers.
function placeLabels(w, h) {
  const el = view.els.labels;
  const robots = view.snap?.robots || [];
  el.replaceChildren(...robots.map((r) => {
    const [px, py] = project(r.pose.x, r.pose.y, ROBOT_HEIGHT_M);
    const span = document.createElement("span");
    span.textContent = r.name;
    span.style.left = `${Math.round(px + 10)}px`;
    span.style.top = `${Math.round(py - 18)}px`;
    span.hidden = px < 0 || py < 0 || px > w || py > h;
    return span;
  }));
}

// Canvas CSS pixels of a root-frame point.
function project(x, y, z) {
  const v = new THREE.Vector3(x, y, z).project(view.camera);
  const canvas = view.els.canvas;
  return [((v.x + 1) / 2) * canvas.clientWidth, ((1 - v.y) / 2) * canvas.clientHeight];
}

// --- the page's switch -------------------------------------------------------------------------------

function tick() {
  if (view.on && window.dashboard.state.snapshots !== view.snapshots) updateRobots();
}

export function show(els) {
  if (!view.renderer) create(els);
  if (!view.grid) setGrid();
  if (view.on) return; // already shown: its timers run
  view.on = true;
  view.timers = [setInterval(tick, SNAP_POLL_MS), setInterval(refreshVoxels, VOXELS_PERIOD_MS)];
  updateRobots();
  refreshVoxels();
  requestRender();
}

export function hide() {
  view.on = false;
  view.timers.forEach(clearInterval);
  view.timers = [];
}

window.dashboard3d = {
  stats,
  palette: HEIGHT_COLOURS,
  shades: SHADES,
  project,
  robots: () => view.drawn.map((m) => ({ ...m })),
  refresh: refreshVoxels,
  render: requestRender,
  frame: () => { view.framed = false; frameContent(); requestRender(); },
  camera: () => ({
    distance: view.controls.getDistance(),
    azimuth: view.controls.getAzimuthalAngle(),
    polar: view.controls.getPolarAngle(),
  }),
};
