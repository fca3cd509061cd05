// SPDX-License-Identifier: GPL-3.0-or-later
// The page of `coseg label DIR`: paint parts on a family of meshes, run the
// guided co-segmentation, correct and run again (README.md here). This module
// holds the state and the behaviour; HTTP is in api.js, three.js rendering
// and picking in view.js, stateless widgets in ui.js.
import { getJson, getBinary, postJson, putJson, fetchData } from "./api.js";
import { buildShape, disposeShape, colourFaces, makeColours, faceHex, brushFaces, PaintView, GridView } from "./view.js";
import { showError, clearError, renderParts as drawParts, showRun } from "./ui.js";

const PAGE = 24;              // shapes per grid page
const MAX_LOADS = 12;         // shapes fetched at once (the browser queues their requests)
const KEEP = PAGE;            // geometries kept in memory beyond the page's
const LOG = 10000;            // entries kept in hooks.strokeMs / dabMs

const $ = (id) => document.getElementById(id);
const body = document.body;

// Asked first, so that the server works while three.js sets up its WebGL contexts.
const familyPromise = getJson("/api/family");
familyPromise.catch(() => {});  // handled in start()

// ---------------------------------------------------------------- state

const app = {
  parts: [],           // part names; id = index
  palette: [],         // hex strings
  shapes: [],          // family entries
  recs: [],            // per shape: {data, geo, view, loading, stale, used}
  version: -1,         // the family version this page holds
  page: 0,
  current: -1,
  part: 0,             // selected part id
  eraser: false,
  brush: 5,            // radius, % of the bounding-box diagonal
  confidence: false,
  run: { state: "idle" },
  undo: [], redo: [],  // actions {shape, faces, before, after}
};

// Test hooks (see README.md).
const hooks = {
  loadMs: null,
  strokeMs: [],        // per stroke: the slowest of its dabs, event -> frame showing it
  dabMs: [],           // per painting event
  savedVersion: null,
  get current() { return app.current; },
  get pageShapes() { return [...drawnOnPage].sort((a, b) => a - b); },
  get runState() { return app.run.state; },
  get page() { return app.page; },
  get version() { return app.version; },
  get pendingSaves() { return dirty.size + failed.size + (saving ? 1 : 0); },
  screenPoint: (shape, face) => screenPoint(shape, face),
  faceColour: (shape, face) => faceColourShown(shape, face),
  setCurrent: (index) => setCurrent(index),
  whenSaved: () => flushSaves(),
};
window.cosegLabel = hooks;

window.addEventListener("unhandledrejection", (e) => showError((e.reason && e.reason.message) || e.reason));

// ---------------------------------------------------------------- colours

let colours = makeColours(["#1f77b4"]);

function setPalette(palette) {
  app.palette = palette.length ? palette : ["#1f77b4"];
  colours = makeColours(app.palette);
}
const partHex = (id) => app.palette[id % app.palette.length];

/** The colour of face f of record r: stroke, else (lightened) label, else grey. */
function faceColour(r, f) {
  const d = r.data, n = app.palette.length;
  const p = d.strokes[f];
  if (p >= 0) return colours.full[p % n];
  const l = d.labels ? d.labels[f] : -1;
  if (l < 0) return colours.grey;
  if (app.confidence && d.conf) return colours.conf[l % n][Math.round(Math.min(1, Math.max(0, d.conf[f] || 0)) * 32)];
  return colours.light[l % n];
}

function recolour(r, faces = null) {
  if (!r.geo || !r.data) return;
  colourFaces(r.geo, faces, (f) => faceColour(r, f));
  if (paint.geo === r.geo) faces === null ? paint.markFull() : paint.addFaces(faces);
}

// ---------------------------------------------------------------- loading

function makeRec() { return { data: null, geo: null, view: {}, loading: null, stale: false, used: 0, edits: 0, saves: 0 }; }

/** Whether shape i has strokes the server may not hold yet. */
const unsaved = (i) => dirty.has(i) || failed.has(i) || inFlight === i || (stroke !== null && stroke.shape === i);

/** Fresh data of shape i, but keeping local strokes that were edited or saved while it was fetched, or not saved. */
async function fetchFresh(i) {
  const r = app.recs[i], edits = r.edits, saves = r.saves, was = unsaved(i);
  const data = await fetchData(i, app.shapes[i].faces);
  if (r.data && (was || unsaved(i) || r.edits !== edits || r.saves !== saves)) data.strokes = r.data.strokes;
  return data;
}

const queue = [];   // shapes waiting for a fetch slot
let loadsActive = 0;

/** The record of shape i with its data and geometry, fetched if needed (null if the load was dropped). */
function load(i) {
  const r = app.recs[i];
  r.used = performance.now();
  if (r.geo && r.data && !r.stale) return Promise.resolve(r);
  if (!r.loading) {
    let resolve, reject;
    const promise = new Promise((a, b) => { resolve = a; reject = b; });
    r.loading = { promise, resolve, reject };
    queue.push(i);
    pump();
  }
  return r.loading.promise;
}

function pump() {
  while (loadsActive < MAX_LOADS && queue.length) {
    const i = queue.shift(), r = app.recs[i];
    ++loadsActive;
    fetchShape(i).then(() => r.loading.resolve(r), (e) => r.loading.reject(e)).finally(() => {
      r.loading = null;
      --loadsActive;
      pump();
    });
  }
}

async function fetchShape(i) {
  const r = app.recs[i], F = app.shapes[i].faces;
  const [mesh, data] = await Promise.all([r.geo ? null : getBinary(`/api/mesh/${i}`), fetchFresh(i)]);
  if (!r.geo) {
    r.geo = buildShape(mesh);
    if (r.geo.F !== F) throw new Error(`mesh ${i}: ${r.geo.F} faces, the family says ${F}`);
  }
  r.data = data;
  r.stale = false;
  recolour(r);
}

/** Drops queued loads of shapes no longer wanted, and geometries beyond KEEP. */
function trimLoads() {
  const want = wanted();
  for (let k = queue.length - 1; k >= 0; --k) {
    const i = queue[k];
    if (want.has(i)) continue;
    queue.splice(k, 1);
    app.recs[i].loading.resolve(null);
    app.recs[i].loading = null;
  }
  const held = app.recs.map((r, i) => i).filter((i) => app.recs[i].geo && !want.has(i));
  held.sort((a, b) => app.recs[b].used - app.recs[a].used);
  for (const i of held.slice(KEEP)) {
    const r = app.recs[i];
    if (unsaved(i) || r.loading) continue;
    disposeShape(r.geo);
    r.geo = null;
    r.data = null;
  }
}

/** Shapes shown: the page's and the current one. */
function wanted() {
  const s = new Set(pageIndices());
  if (app.current >= 0) s.add(app.current);
  return s;
}

// ---------------------------------------------------------------- grid

const gridEl = $("grid");
const grid = new GridView($("grid-canvas"));
const paint = new PaintView($("paint-canvas"));
// Shaders compile in the background while the shapes download.
Promise.all([grid.warm(), paint.warm()]).catch(() => {});
const drawnOnPage = new Set();
const gridDirty = new Set();
let gridFrame = 0;

const pageCount = () => Math.max(1, Math.ceil(app.shapes.length / PAGE));
const pageIndices = () => {
  const a = [];
  for (let i = app.page * PAGE; i < Math.min(app.shapes.length, (app.page + 1) * PAGE); ++i) a.push(i);
  return a;
};
const cellOf = (i) => gridEl.querySelector(`[data-shape="${i}"]`);

function showPage(page) {
  app.page = Math.min(pageCount() - 1, Math.max(0, page));
  gridEl.textContent = "";
  drawnOnPage.clear();
  gridDirty.clear();
  for (const i of pageIndices()) {
    const s = app.shapes[i];
    const cell = document.createElement("div");
    cell.className = "cell loading";
    cell.dataset.shape = String(i);
    cell.title = `${s.file} — ${s.faces} faces`;
    cell.innerHTML = `<span class="name"></span><span class="badge"></span><span class="run" title="labeled by the last run">●</span>`;
    cell.querySelector(".name").textContent = s.id;
    cell.addEventListener("click", () => setCurrent(i));
    gridEl.appendChild(cell);
    updateCell(i);
  }
  $("page-info").textContent = app.shapes.length
    ? `${app.page * PAGE + 1}–${Math.min(app.shapes.length, (app.page + 1) * PAGE)} of ${app.shapes.length}`
    : "no shapes";
  $("prev-page").disabled = app.page === 0;
  $("next-page").disabled = app.page >= pageCount() - 1;
  grid.resize();
  grid.clear();
  trimLoads();
  // This page's shapes first in the queue.
  const mine = pageIndices();
  for (const i of mine.slice().reverse()) {
    const k = queue.indexOf(i);
    if (k > 0) { queue.splice(k, 1); queue.unshift(i); }
  }
  return Promise.all(mine.map((i) => load(i).then((r) => { if (r) drawCell(i); }, (e) => {
    showError(`shape ${app.shapes[i].id}: ${e.message}`);
    const cell = cellOf(i);
    if (cell) cell.classList.replace("loading", "failed");
    throw e;
  })));
}

/** Badge (painted faces), current and labeled marks of a cell. */
function updateCell(i) {
  const cell = cellOf(i);
  if (!cell) return;
  const r = app.recs[i], s = app.shapes[i];
  const painted = r.data ? countPainted(r.data.strokes) : s.painted;
  const badge = cell.querySelector(".badge");
  badge.textContent = painted ? String(painted) : "";
  badge.title = `${painted} painted faces`;
  cell.classList.toggle("painted", painted > 0);
  cell.classList.toggle("labeled", !!s.labeled);
  cell.classList.toggle("current", i === app.current);
}

function countPainted(strokes) {
  let n = 0;
  for (let f = 0; f < strokes.length; ++f) if (strokes[f] >= 0) ++n;
  return n;
}

function drawCell(i) {
  gridDirty.add(i);
  if (!gridFrame) gridFrame = requestAnimationFrame(flushGrid);
}

function flushGrid() {
  gridFrame = 0;
  if (!started) return;
  if (grid.resize()) for (const i of pageIndices()) gridDirty.add(i);
  for (const i of gridDirty) {
    const cell = cellOf(i), r = app.recs[i];
    if (!cell || !r.geo || !r.data) continue;
    grid.draw(cell, r.geo);
    cell.classList.remove("loading");
    drawnOnPage.add(i);
  }
  gridDirty.clear();
  checkReady();
}

new ResizeObserver(() => {
  for (const i of pageIndices()) gridDirty.add(i);
  if (!gridFrame) gridFrame = requestAnimationFrame(flushGrid);
  requestPaint();
}).observe($("grid-box"));

// ---------------------------------------------------------------- big view

let paintFrame = 0;
let paintShown = -1;         // shape drawn in the big view
const frameWaiters = [];     // resolved after the next paint frame

function requestPaint() {
  if (!paintFrame) paintFrame = requestAnimationFrame(flushPaint);
}
const nextPaint = () => new Promise((resolve) => { frameWaiters.push(resolve); requestPaint(); });

function flushPaint() {
  paintFrame = 0;
  if (!started) { for (const w of frameWaiters.splice(0)) w(); return; }
  paint.render();
  const now = performance.now();
  noteDabs(now);
  for (const w of frameWaiters.splice(0)) w();
  checkReady();
}

/** Makes shape i current (loads it if needed); resolves once it is drawn in the big view. */
async function setCurrent(i) {
  if (!(i >= 0 && i < app.shapes.length)) throw new Error(`no shape ${i}`);
  if (stroke) endStroke();
  const previous = app.current;
  app.current = i;
  updateCell(previous);
  updateCell(i);
  const s = app.shapes[i];
  $("shape-info").textContent = `${s.id} (${s.file}) — ${s.faces} faces`;
  const r = await load(i);
  if (!r || app.current !== i) return;
  paint.show(r.geo, r.view);
  paintShown = i;
  updateShapeInfo();
  await nextPaint();
}

function updateShapeInfo() {
  const i = app.current;
  if (i < 0) return;
  const s = app.shapes[i], r = app.recs[i];
  const painted = r.data ? countPainted(r.data.strokes) : s.painted;
  $("shape-info").textContent = `${s.id} (${s.file}) — ${s.faces} faces, ${painted} painted` +
      (r.data && r.data.labels ? ", labeled" : "") + (r.data && r.data.conf ? " (with confidence)" : "");
}

/** Client {x, y, visible} of a face's centroid in the big view; null unless the shape is current and drawn. */
function screenPoint(shape, face) {
  return shape === app.current && paintShown === shape ? paint.screenPoint(face) : null;
}

/** "#rrggbb" (sRGB) of a face as drawn now, or null when the shape is not loaded. */
function faceColourShown(shape, face) {
  const r = app.recs[shape];
  return r && r.geo ? faceHex(r.geo, face) : null;
}

// ---------------------------------------------------------------- painting

const canvas = $("paint-canvas");
const cursor = $("brush-cursor");
let stroke = null;           // {shape, target, changes: Map face -> before, x, y, worst, pending}
let rotating = null;         // {x, y}
let pendingDabs = [];        // {timeStamp, stroke} of dabs not yet shown
const endedStrokes = [];     // strokes ended whose last dabs are not shown yet

/** One brush application at client (x, y): returns whether it hit the shape. */
function dab(x, y) {
  const r = app.recs[stroke.shape], g = r.geo;
  const hit = paint.pick(x, y);
  if (!hit) return false;
  const strokes = r.data.strokes, target = stroke.target, changed = [];
  brushFaces(g, hit, (app.brush / 100) * g.diag, (f) => {
    if (strokes[f] === target) return;
    if (!stroke.changes.has(f)) stroke.changes.set(f, strokes[f]);
    strokes[f] = target;
    changed.push(f);
  });
  if (changed.length) { ++r.edits; recolour(r, changed); }
  return true;
}

/** Dabs along the segment from the last point to (x, y), spaced by half the brush's screen radius. */
function dabTo(x, y, timeStamp) {
  const step = Math.max(2, 0.5 * brushPixels());
  const dist = Math.hypot(x - stroke.x, y - stroke.y);
  const n = Math.min(12, Math.max(1, Math.ceil(dist / step)));
  let hit = false;
  for (let k = 1; k <= n; ++k) hit = dab(stroke.x + ((x - stroke.x) * k) / n, stroke.y + ((y - stroke.y) * k) / n) || hit;
  stroke.x = x;
  stroke.y = y;
  if (hit) { pendingDabs.push({ timeStamp, stroke }); ++stroke.pending; requestPaint(); }
}

/** After a frame: latency of the dabs it shows, and strokes whose dabs are all shown. */
function noteDabs(now) {
  for (const d of pendingDabs) {
    const ms = now - d.timeStamp;
    if (hooks.dabMs.push(ms) > LOG) hooks.dabMs.shift();
    d.stroke.worst = Math.max(d.stroke.worst, ms);
    --d.stroke.pending;
  }
  pendingDabs = [];
  while (endedStrokes.length && endedStrokes[0].pending === 0) {
    const s = endedStrokes.shift();
    if (s.worst >= 0 && hooks.strokeMs.push(s.worst) > LOG) hooks.strokeMs.shift();
  }
}

function brushPixels() {
  const r = app.recs[app.current];
  return r && r.geo ? (app.brush / 100) * r.geo.diag * paint.pixelsPerUnit() : 0;
}

function beginStroke(e) {
  const i = app.current, r = app.recs[i];
  if (paintShown !== i || !r.geo || !r.data) return;
  if (!app.eraser && !(app.part >= 0 && app.part < app.parts.length)) {
    showError("Add a part first (the list on the left), then paint it.");
    return;
  }
  if (partsBusy) return;
  stroke = { shape: i, target: app.eraser ? -1 : app.part, changes: new Map(), x: e.clientX, y: e.clientY, worst: -1, pending: 0 };
  if (dab(e.clientX, e.clientY)) { pendingDabs.push({ timeStamp: e.timeStamp, stroke }); ++stroke.pending; requestPaint(); }
}

/** Ends the stroke: one undo step, and the shape's strokes are saved. */
function endStroke() {
  const s = stroke;
  stroke = null;
  endedStrokes.push(s);
  requestPaint();
  if (!s.changes.size) return;
  const faces = Int32Array.from(s.changes.keys());
  const before = Int32Array.from(s.changes.values());
  const after = new Int32Array(faces.length).fill(s.target);
  app.undo.push({ shape: s.shape, faces, before, after });
  app.redo = [];
  updateUndoButtons();
  afterEdit(s.shape);
}

/** After strokes of shape i changed: badge, info, save; its grid cell is drawn again once painting pauses. */
function afterEdit(i) {
  updateCell(i);
  updateShapeInfo();
  save(i);
  cellsLater.add(i);
  clearTimeout(cellsTimer);
  cellsTimer = setTimeout(drawCellsLater, 300);
}

// Cells drawn again a little after the last stroke (a full grid frame would delay the next dabs).
const cellsLater = new Set();
let cellsTimer = 0;
function drawCellsLater() {
  if (stroke) { cellsTimer = setTimeout(drawCellsLater, 300); return; }
  for (const i of cellsLater) if (cellOf(i)) drawCell(i);
  cellsLater.clear();
}

canvas.addEventListener("contextmenu", (e) => e.preventDefault());
canvas.addEventListener("pointerdown", (e) => {
  canvas.setPointerCapture(e.pointerId);
  if (e.button === 2 || e.button === 1 || (e.button === 0 && e.shiftKey)) {
    rotating = { x: e.clientX, y: e.clientY };
    canvas.classList.add("rotating");
  } else if (e.button === 0 && !stroke) {
    beginStroke(e);
  }
});
canvas.addEventListener("pointermove", (e) => {
  moveCursor(e);
  if (rotating) {
    paint.rotate(e.clientX - rotating.x, e.clientY - rotating.y);
    rotating = { x: e.clientX, y: e.clientY };
    requestPaint();
  } else if (stroke) {
    dabTo(e.clientX, e.clientY, e.timeStamp);
  }
});
const release = () => {
  if (stroke) endStroke();
  rotating = null;
  canvas.classList.remove("rotating");
};
canvas.addEventListener("pointerup", release);
canvas.addEventListener("pointercancel", release);
canvas.addEventListener("pointerleave", () => { cursor.hidden = true; });
canvas.addEventListener("wheel", (e) => {
  e.preventDefault();
  paint.zoomBy(Math.exp(-e.deltaY * 0.001));
  moveCursor(e);
  requestPaint();
}, { passive: false });

function moveCursor(e) {
  const px = brushPixels();
  if (!px) { cursor.hidden = true; return; }
  const box = canvas.getBoundingClientRect();
  cursor.hidden = false;
  cursor.style.width = cursor.style.height = `${2 * px}px`;
  cursor.style.left = `${e.clientX - box.left - px}px`;
  cursor.style.top = `${e.clientY - box.top - px}px`;
  cursor.classList.toggle("eraser", app.eraser);
}

// ---------------------------------------------------------------- undo

function updateUndoButtons() {
  $("undo").disabled = !app.undo.length;
  $("redo").disabled = !app.redo.length;
}

/** Undoes (back) or redoes the last action, on whatever shape it was, and shows that shape. */
async function step(back) {
  if (stroke || partsBusy) return;
  const from = back ? app.undo : app.redo, to = back ? app.redo : app.undo;
  const a = from.pop();
  if (!a) return;
  to.push(a);
  updateUndoButtons();
  const r = await load(a.shape);
  if (!r) { from.push(to.pop()); updateUndoButtons(); return; }  // load dropped: nothing done
  const values = back ? a.before : a.after;
  for (let k = 0; k < a.faces.length; ++k) r.data.strokes[a.faces[k]] = values[k];
  ++r.edits;
  recolour(r, a.faces);
  afterEdit(a.shape);
  if (app.current !== a.shape) await setCurrent(a.shape);
  else await nextPaint();
}
$("undo").addEventListener("click", () => step(true));
$("redo").addEventListener("click", () => step(false));

// ---------------------------------------------------------------- saving

const dirty = new Set();     // shapes whose strokes are to be PUT
const failed = new Set();    // shapes whose PUT failed in a way worth retrying
let saving = null;           // the running flush
let inFlight = -1;           // the shape being PUT
let mutating = 0, mutations = 0;  // own writes in flight / started (to tell own version bumps)

function save(i) { dirty.add(i); return flushSaves(); }

/** PUTs every dirty shape's whole strokes array, one at a time; resolves when none is left. */
function flushSaves() {
  if (saving) return saving;
  if (!dirty.size) return Promise.resolve();
  saving = (async () => {
    while (dirty.size) {
      const i = dirty.values().next().value;
      dirty.delete(i);
      const r = app.recs[i];
      if (!r.data) continue;
      inFlight = i;
      try {
        const reply = await mutate(() => putJson(`/api/strokes/${i}`, r.data.strokes.slice()));
        app.shapes[i].painted = countPainted(r.data.strokes);
        ++r.saves;
        failed.delete(i);
        hooks.savedVersion = reply.version;
      } catch (e) {
        showError(`Shape ${app.shapes[i].id} not saved: ${e.message}`);
        // Retried by the state poll, unless the server refused the body itself.
        if (e.status === 0 || e.status === 409 || e.status >= 500) failed.add(i);
      } finally {
        inFlight = -1;
      }
    }
  })().finally(() => { saving = null; });
  return saving;
}

/** Runs an own write (PUT) whose JSON reply holds `version`; a reply of exactly one more than ours is ours. */
async function mutate(send) {
  ++mutating;
  ++mutations;
  try {
    const reply = await send();
    if (typeof reply.version === "number") {
      if (reply.version !== app.version + 1) refreshSoon();  // someone else wrote in between
      app.version = reply.version;
    }
    return reply;
  } finally {
    --mutating;
  }
}

window.addEventListener("beforeunload", (e) => {
  if (dirty.size || failed.size || saving) { e.preventDefault(); e.returnValue = ""; }
});

// ---------------------------------------------------------------- parts

const partsEl = $("parts");
let partsBusy = false;

function renderParts() {
  drawParts(partsEl, app.parts, app.eraser ? -1 : app.part, partHex, {
    select: selectPart,
    rename: (id, name) => changeParts(app.parts.map((n, k) => (k === id ? name : n)), app.parts.map((_, k) => k)),
    remove: (id) => {
      const keep = app.parts.map((_, k) => k).filter((k) => k !== id);
      changeParts(keep.map((k) => app.parts[k]), keep);
    },
  });
  $("no-parts").hidden = app.parts.length > 0;
}

function selectPart(id) {
  app.part = id;
  setEraser(false);
}

function addPart() {
  const input = $("part-name");
  let name = input.value.trim();
  for (let n = app.parts.length + 1; !name || app.parts.includes(name); ++n) {
    if (name && app.parts.includes(name)) { showError(`There is a part '${name}' already.`); return; }
    name = `part ${n}`;
    if (app.parts.includes(name)) name = "";
  }
  input.value = "";
  changeParts([...app.parts, name], [...app.parts.map((_, k) => k), -1], app.parts.length);
}
$("add-part").addEventListener("click", (e) => { e.preventDefault(); addPart(); });
$("part-name").addEventListener("keydown", (e) => { if (e.key === "Enter") { e.preventDefault(); addPart(); } });

/**
 * PUT /api/parts (after saving pending strokes; no painting meanwhile). The
 * server renumbers the strokes of every shape; so do the loaded strokes, the
 * undo history and the selected part (or `select`, a new id).
 */
async function changeParts(names, from, select = -1) {
  for (const n of names) {
    if (!n || /[\r\n]/.test(n)) { showError("A part's name must be one non-empty line."); renderParts(); return false; }
  }
  if (new Set(names).size !== names.length) { showError("Part names must differ."); renderParts(); return false; }
  partsBusy = true;
  try {
    await flushSaves();
    const family = await mutate(() => putJson("/api/parts", { parts: names, from }));
    hooks.savedVersion = family.version;
    const to = new Map(from.map((old, k) => [old, k]));  // old id -> new id
    const map = (p) => (p < 0 ? -1 : to.has(p) ? to.get(p) : -1);
    const renumbered = app.parts.some((_, old) => map(old) !== old);
    if (renumbered) {
      for (const r of app.recs) if (r.data) r.data.strokes = r.data.strokes.map(map);
      for (const list of [app.undo, app.redo])
        for (const a of list) { a.before = a.before.map(map); a.after = a.after.map(map); }
    }
    app.part = Math.max(0, map(app.part));
    applyFamily(family, true);
    if (select >= 0) selectPart(select);
    if (renumbered) recolourShown();
    return true;
  } catch (e) {
    showError(e.message);
    renderParts();
    return false;
  } finally {
    partsBusy = false;
  }
}

// ---------------------------------------------------------------- tools

function setEraser(on) {
  app.eraser = on;
  $("eraser").setAttribute("aria-pressed", String(on));
  $("eraser").classList.toggle("on", on);
  renderParts();
}
$("eraser").addEventListener("click", () => setEraser(!app.eraser));

function setBrush(pct) {
  app.brush = Math.min(25, Math.max(1, Math.round(pct)));
  $("brush").value = String(app.brush);
  $("brush-value").textContent = `${app.brush}%`;
}
$("brush").addEventListener("input", () => setBrush(Number($("brush").value)));

function setConfidence(on) {
  app.confidence = on;
  $("confidence").setAttribute("aria-pressed", String(on));
  $("confidence").classList.toggle("on", on);
  $("conf-legend").hidden = !on;
  recolourShown();
}

/** Recolours every loaded shape (the grid's and the big view's drawn again). */
function recolourShown() {
  app.recs.forEach((r, i) => {
    if (!r.geo || !r.data) return;
    recolour(r);
    if (cellOf(i)) drawCell(i);
  });
  requestPaint();
}
$("confidence").addEventListener("click", () => setConfidence(!app.confidence));
$("reset-view").addEventListener("click", () => { paint.resetView(); requestPaint(); });
$("prev-page").addEventListener("click", () => showPage(app.page - 1).catch(() => {}));
$("next-page").addEventListener("click", () => showPage(app.page + 1).catch(() => {}));

document.addEventListener("keydown", (e) => {
  if (e.target.closest && e.target.closest("input, textarea")) return;
  const k = e.key.toLowerCase();
  if ((e.ctrlKey || e.metaKey) && k === "z") { e.preventDefault(); step(!e.shiftKey); }
  else if ((e.ctrlKey || e.metaKey) && k === "y") { e.preventDefault(); step(false); }
  else if (e.ctrlKey || e.metaKey || e.altKey) return;
  else if (k === "e") setEraser(!app.eraser);
  else if (k === "[" || k === "]") setBrush(app.brush + (k === "]" ? 1 : -1));
  else if (/^[1-9]$/.test(k) && Number(k) <= app.parts.length) selectPart(Number(k) - 1);
});

// ---------------------------------------------------------------- run

$("run").addEventListener("click", async () => {
  try {
    clearError();
    await flushSaves();
    applyRun(await postJson("/api/run"));
    pollSoon();
  } catch (e) { showError(e.message); }
});
$("cancel").addEventListener("click", async () => {
  try { applyRun(await postJson("/api/run/cancel")); } catch (e) { showError(e.message); }
});

/** Takes a run status; when a run has just ended `done`, reloads the labels of the shapes shown. */
function applyRun(run) {
  const before = app.run.state;
  app.run = run;
  showRun(run);
  if (before === "running" && run.state === "done") refreshSoon();
}

// ---------------------------------------------------------------- second tab

let pollTimer = 0;
let refreshing = null, refreshAgain = false;

function pollSoon() { clearTimeout(pollTimer); pollTimer = setTimeout(poll, 0); }

/** GET /api/state about once a second (300 ms during a run); a version that is not ours means a refresh. */
async function poll() {
  clearTimeout(pollTimer);
  const writes = mutations;
  try {
    const state = await getJson("/api/state");
    applyRun(state.run);
    // Only a version seen with no own write in flight or started meanwhile tells another writer.
    if (!mutating && writes === mutations && state.version !== app.version) refreshSoon();
    for (const i of failed) { failed.delete(i); dirty.add(i); }
    flushSaves();
  } catch (e) {
    showError(e.message);
  } finally {
    pollTimer = setTimeout(poll, app.run.state === "running" ? 300 : 1000);
  }
}

function refreshSoon() {
  if (refreshing) { refreshAgain = true; return; }
  refreshing = (async () => {
    do {
      refreshAgain = false;
      try {
        applyFamily(await getJson("/api/family"), false);
        await refreshShapes();
      } catch (e) { showError(e.message); }
    } while (refreshAgain);
  })().finally(() => { refreshing = null; });
}

/** Takes a family JSON: parts, palette, shapes' counts, version. */
function applyFamily(family, own) {
  const names = family.parts.map((p) => p.name);
  if (!own && (names.length !== app.parts.length || names.some((n, k) => n !== app.parts[k]))) {
    // Parts changed in another tab: ids of the undo history may be wrong.
    app.undo = [];
    app.redo = [];
    updateUndoButtons();
  }
  const resized = family.shapes.length !== app.shapes.length;
  app.parts = names;
  setPalette(family.palette || []);
  app.shapes = family.shapes;
  app.version = family.version;
  while (app.recs.length < app.shapes.length) app.recs.push(makeRec());
  if (app.part >= app.parts.length) app.part = Math.max(0, app.parts.length - 1);
  document.title = `${family.title || "coseg"} — coseg label`;
  $("title").textContent = family.title || "coseg label";
  renderParts();
  if (family.run) applyRun(family.run);
  if (resized && body.dataset.state === "ready") showPage(app.page).catch(() => {});
  for (const i of pageIndices()) updateCell(i);
}

/** Refetches strokes and labels of the shapes shown; the others are refetched when next shown. */
async function refreshShapes() {
  const want = wanted();
  app.recs.forEach((r, i) => { if (r.data && !want.has(i)) r.stale = true; });
  await Promise.all([...want].map(async (i) => {
    const r = app.recs[i];
    if (!r.geo || !r.data) return;
    r.data = await fetchFresh(i);
    recolour(r);
    updateCell(i);
    if (cellOf(i)) drawCell(i);
  }));
  updateShapeInfo();
  requestPaint();
}

// ---------------------------------------------------------------- start

function checkReady() {
  if (body.dataset.state !== "loading" || !started) return;
  const page = pageIndices();
  if (page.some((i) => !drawnOnPage.has(i))) return;
  if (app.current >= 0 && paintShown !== app.current) return;
  hooks.loadMs = performance.now();
  body.dataset.state = "ready";
}

let started = false;  // the family is in

async function start() {
  setBrush(app.brush);
  updateUndoButtons();
  applyFamily(await familyPromise, true);
  started = true;
  const first = showPage(0);
  if (app.shapes.length) setCurrent(0).catch(() => {});
  await first;
  await nextPaint();
  checkReady();
  pollTimer = setTimeout(poll, 1000);
}

start().catch((e) => {
  body.dataset.state = "error";
  showError(`The page could not start: ${e.message}`);
});
