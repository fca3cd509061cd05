// SPDX-License-Identifier: GPL-3.0-or-later
#include "render/report_assets.hpp"

namespace coseg::detail {

const char* const kReportCss = R"CSS(
body { font: 14px/1.45 system-ui, sans-serif; color: #222; margin: 0 auto; max-width: 1100px; padding: 0 16px 32px; }
h1 { font-size: 22px; margin: 18px 0 4px; }
h2 { font-size: 17px; margin: 26px 0 8px; border-bottom: 1px solid #ddd; padding-bottom: 3px; }
.summary { color: #555; margin: 0; }
img.sheet { max-width: 100%; border: 1px solid #ddd; }
table { border-collapse: collapse; }
th, td { padding: 3px 8px; border-bottom: 1px solid #eee; text-align: left; vertical-align: middle; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
td.zero { color: #bbb; }
.sw { display: inline-block; width: 14px; height: 14px; border-radius: 2px; vertical-align: -2px; border: 1px solid rgba(0,0,0,.2); }
.bar { display: inline-block; height: 10px; vertical-align: 0; }
img.thumb { width: 72px; height: 72px; object-fit: contain; }
.charts { display: flex; flex-wrap: wrap; gap: 12px; }
svg.chart { border: 1px solid #eee; background: #fff; }
svg.chart .ax { stroke: #888; stroke-width: 1; }
svg.chart text { font: 11px system-ui, sans-serif; fill: #444; }
svg.chart .ct { font-size: 12px; font-weight: 600; }
svg.chart .yt { text-anchor: end; }
svg.chart .xt { text-anchor: middle; }
.vbar { display: flex; gap: 6px; align-items: center; margin-bottom: 6px; }
#vinfo { color: #666; font-size: 12px; }
#viewer { width: 100%; height: 520px; border: 1px solid #ddd; position: relative; overflow: hidden; background: #fff; }
#viewer canvas { display: block; width: 100%; height: 100%; touch-action: none; cursor: grab; }
#viewer .msg { margin: 16px; color: #666; }
.small { font-size: 12px; font-weight: normal; color: #666; }
#exitfull { display: none; }
pre { background: #f6f6f6; padding: 8px; overflow: auto; font-size: 12px; }
footer { margin-top: 30px; color: #999; font-size: 12px; }
html.viewer-only body { max-width: none; padding: 0; }
html.viewer-only body > *:not(#viewer-section) { display: none; }
html.viewer-only #viewer-section > h2, html.viewer-only #viewer-section > p.small { display: none; }
html.viewer-only .vbar { margin: 0; padding: 4px 8px; height: 28px; }
html.viewer-only #exitfull { display: inline; margin-left: auto; }
html.viewer-only #viewer { height: calc(100vh - 38px); border: 0; }
)CSS";

const char* const kReportBootJs = R"JS(
(function () {
  "use strict";
  function applyMode() {
    document.documentElement.classList.toggle("viewer-only", location.hash === "#viewer");
  }
  applyMode();
  window.addEventListener("hashchange", applyMode);
  // Capture phase also sees failed loads (e.g. of the inlined three.js module).
  window.addEventListener("error", function (event) {
    var body = document.body;
    if (!body || body.dataset.viewer !== "loading") return;
    body.dataset.viewer = "error";
    var box = document.getElementById("viewer");
    if (box) {
      box.textContent = "";
      var p = document.createElement("p");
      p.className = "msg";
      p.textContent = "The 3D viewer failed to start: " + (event.message || "a script did not load");
      box.appendChild(p);
    }
  }, true);
})();
)JS";

const char* const kReportViewerJs = R"JS(
import * as THREE from "three";

const body = document.body;
const box = document.getElementById("viewer");
const data = JSON.parse(document.getElementById("coseg-data").textContent);

function bytesOf(b64) {
  const s = atob(b64);
  const out = new Uint8Array(s.length);
  for (let i = 0; i < s.length; ++i) out[i] = s.charCodeAt(i);
  return out;
}
// The palette is sRGB; three.js shades in linear space and converts back on output.
const srgb = (c) => new THREE.Color().setRGB(c[0] / 255, c[1] / 255, c[2] / 255, THREE.SRGBColorSpace);
const palette = data.palette.map(srgb);
const unlabeled = srgb(data.unlabeled);

// One flat-shaded, per-face coloured geometry per shape, built on first view:
// corners are not shared, so each triangle keeps its own normal and colour.
const geometries = new Map();
function geometryOf(index) {
  if (geometries.has(index)) return geometries.get(index);
  const s = data.shapes[index];
  const q = new Uint16Array(bytesOf(s.positions).buffer);
  const raw = bytesOf(s.indices).buffer;
  const tri = s.indexBytes === 4 ? new Uint32Array(raw) : new Uint16Array(raw);
  const labels = new Int16Array(bytesOf(s.labels).buffer);
  const T = labels.length;
  const pos = new Float32Array(T * 9), col = new Float32Array(T * 9);
  const c = [0, 1, 2].map((k) => s.min[k] + 0.5 * s.size[k]);  // turn about the box centre
  for (let t = 0; t < T; ++t) {
    const colour = labels[t] >= 0 ? palette[labels[t] % palette.length] : unlabeled;
    for (let k = 0; k < 3; ++k) {
      const v = tri[3 * t + k], o = 9 * t + 3 * k;
      for (let j = 0; j < 3; ++j) pos[o + j] = s.min[j] + (q[3 * v + j] / 65535) * s.size[j] - c[j];
      col[o] = colour.r; col[o + 1] = colour.g; col[o + 2] = colour.b;
    }
  }
  const g = new THREE.BufferGeometry();
  g.setAttribute("position", new THREE.BufferAttribute(pos, 3));
  g.setAttribute("color", new THREE.BufferAttribute(col, 3));
  g.computeVertexNormals();
  const radius = 0.5 * Math.hypot(s.size[0], s.size[1], s.size[2]);
  const entry = { geometry: g, radius: radius > 0 ? radius : 1 };
  geometries.set(index, entry);
  return entry;
}

const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
box.textContent = "";
box.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xffffff);
const camera = new THREE.OrthographicCamera(-1, 1, 1, -1, 0.01, 100);
scene.add(camera);
scene.add(new THREE.AmbientLight(0xffffff, 1.1));
// A head light raised above and to the right, as in the PNG renders.
const light = new THREE.DirectionalLight(0xffffff, 2.4);
light.position.set(0.35, 0.5, 1.0);
camera.add(light);
camera.add(light.target);  // target at the camera's origin: light direction fixed in view space
const holder = new THREE.Group();
scene.add(holder);
const material = new THREE.MeshLambertMaterial({ vertexColors: true, side: THREE.DoubleSide });
let current = -1, mesh = null, radius = 1, frame = 0;

function fitCamera() {
  const w = Math.max(1, box.clientWidth), h = Math.max(1, box.clientHeight);
  renderer.setSize(w, h, false);
  const half = 1.08 * radius, aspect = w / h;
  camera.left = -half * Math.max(aspect, 1); camera.right = half * Math.max(aspect, 1);
  camera.top = half / Math.min(aspect, 1); camera.bottom = -half / Math.min(aspect, 1);
  camera.near = 0.01 * radius; camera.far = 10 * radius;
  camera.updateProjectionMatrix();
}
function draw() { frame = 0; renderer.render(scene, camera); }
function requestDraw() { if (!frame) frame = requestAnimationFrame(draw); }

function resetView() {
  const v = data.shapes[current].view;
  holder.quaternion.identity();
  camera.position.set(v.toViewer[0], v.toViewer[1], v.toViewer[2]).multiplyScalar(3 * radius);
  camera.up.set(v.up[0], v.up[1], v.up[2]);
  camera.lookAt(0, 0, 0);
  camera.zoom = 1;
  fitCamera();
}

const pick = document.getElementById("pick"), info = document.getElementById("vinfo");
data.shapes.forEach((s, i) => pick.add(new Option(s.name, String(i))));
function show(index) {
  current = (index + data.shapes.length) % data.shapes.length;
  pick.value = String(current);
  const entry = geometryOf(current);
  if (mesh) holder.remove(mesh);
  mesh = new THREE.Mesh(entry.geometry, material);
  holder.add(mesh);
  radius = entry.radius;
  const s = data.shapes[current];
  info.textContent = s.triangles + " triangles" +
      (s.simplified ? " (simplified from " + s.fullTriangles + " for the viewer)" : "");
  resetView();
  draw();
}
pick.addEventListener("change", () => show(Number(pick.value)));
document.getElementById("prev").addEventListener("click", () => show(current - 1));
document.getElementById("next").addEventListener("click", () => show(current + 1));

// Drag turns the shape about the screen axes; wheel zooms; double-click resets.
const canvas = renderer.domElement;
let dragging = null;
canvas.addEventListener("pointerdown", (e) => { dragging = { x: e.clientX, y: e.clientY }; canvas.setPointerCapture(e.pointerId); });
canvas.addEventListener("pointerup", () => { dragging = null; });
canvas.addEventListener("pointermove", (e) => {
  if (!dragging) return;
  const dx = e.clientX - dragging.x, dy = e.clientY - dragging.y;
  dragging = { x: e.clientX, y: e.clientY };
  const speed = 2 * Math.PI / Math.max(200, Math.min(box.clientWidth, box.clientHeight));
  const up = new THREE.Vector3(0, 1, 0).applyQuaternion(camera.quaternion);
  const right = new THREE.Vector3(1, 0, 0).applyQuaternion(camera.quaternion);
  holder.quaternion.premultiply(new THREE.Quaternion().setFromAxisAngle(up, dx * speed));
  holder.quaternion.premultiply(new THREE.Quaternion().setFromAxisAngle(right, dy * speed));
  requestDraw();
});
canvas.addEventListener("wheel", (e) => {
  e.preventDefault();
  camera.zoom = Math.min(50, Math.max(0.2, camera.zoom * Math.exp(-e.deltaY * 0.001)));
  camera.updateProjectionMatrix();
  requestDraw();
}, { passive: false });
canvas.addEventListener("dblclick", () => { resetView(); requestDraw(); });
new ResizeObserver(() => { if (current >= 0) { fitCamera(); requestDraw(); } }).observe(box);

show(0);
body.dataset.viewer = "ready";
)JS";

}  // namespace coseg::detail
