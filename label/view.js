// SPDX-License-Identifier: GPL-3.0-or-later
// Rendering for the labeling page: per-shape geometry (flat, per-face
// colours), the big paint view (orbit, zoom, picking) and the paged grid of
// shapes (ONE canvas, one scissor viewport per cell).
import * as THREE from "three";

// The fixed direction the camera looks from at a shape's first show
// (y up): slightly right of, above and in front of the shape.
const VIEW_FROM = new THREE.Vector3(0.55, 0.4, 1).normalize();
const FIT = 1.08;  // margin around the bounding sphere (radius 1 once normalised)
const BACKGROUND = 0xffffff;
const LIGHTEN = 0.45;               // run labels: mixed this much toward white
const GREY = "#d2d2d2";             // faces with neither stroke nor label
const DOUBT = [0.32, 0.02, 0.02];   // confidence 0 (sRGB); confidence 1 is the label colour

// The report viewer's lighting (ambient 1.1 plus a head light of 2.4 raised
// above and to the right, fixed in view space) on flat, per-face colours, as
// MeshLambertMaterial would shade it, but lit per vertex: with flat normals
// that is the same, and SwiftShader draws it about a third faster. Both
// sides are shaded (open meshes show their inside).
const material = new THREE.ShaderMaterial({
  side: THREE.DoubleSide,
  vertexColors: true,
  vertexShader: `
    varying vec3 vFront;
    varying vec3 vBack;
    void main() {
      vec3 n = normalize(normalMatrix * normal);
      float d = dot(n, normalize(vec3(0.35, 0.5, 1.0)));
      vFront = color * (1.1 + 2.4 * max(d, 0.0)) / 3.14159265;  // Lambert BRDF: albedo / pi
      vBack = color * (1.1 + 2.4 * max(-d, 0.0)) / 3.14159265;
      gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);
    }`,
  fragmentShader: `
    varying vec3 vFront;
    varying vec3 vBack;
    void main() {
      gl_FragColor = vec4(gl_FrontFacing ? vFront : vBack, 1.0);
      #include <colorspace_fragment>
    }`,
});

/**
 * Linear RGB face colours of a palette (sRGB hex strings): `full` for
 * strokes, `light` for run labels (mixed toward white, so strokes stand out),
 * `conf[id][q]` for a label of confidence q/32 (toward dark red as it falls),
 * and `grey` for faces with neither. The palette is sRGB; three.js shades in
 * linear space and converts back on output, so mixes are made in sRGB.
 */
export function makeColours(palette) {
  const srgb = (hex) => { const c = new THREE.Color(hex); c.convertLinearToSRGB(); return [c.r, c.g, c.b]; };
  const linear = (s) => { const c = new THREE.Color().setRGB(s[0], s[1], s[2], THREE.SRGBColorSpace); return [c.r, c.g, c.b]; };
  const mix = (a, b, w) => a.map((x, k) => x + (b[k] - x) * w);
  const s = palette.map(srgb);
  return {
    full: s.map(linear),
    light: s.map((c) => linear(mix(c, [1, 1, 1], LIGHTEN))),
    conf: s.map((c) => Array.from({ length: 33 }, (_, q) => linear(mix(DOUBT, c, q / 32)))),
    grey: linear(srgb(GREY)),
  };
}

// A scene of one mesh under a fixed orthographic camera; the holder turns the shape.
function makeScene() {
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(BACKGROUND);
  const camera = new THREE.OrthographicCamera(-1, 1, 1, -1, 0.01, 10);
  camera.position.copy(VIEW_FROM).multiplyScalar(3);
  camera.up.set(0, 1, 0);
  camera.lookAt(0, 0, 0);
  scene.add(camera);
  const holder = new THREE.Group();
  scene.add(holder);
  const mesh = new THREE.Mesh(new THREE.BufferGeometry(), material);
  mesh.frustumCulled = false;
  holder.add(mesh);
  return { scene, camera, holder, mesh };
}

// A triangle with the attributes of a shape, to compile the shader ahead of time.
function warmUp(renderer, scene, camera, mesh) {
  const g = new THREE.BufferGeometry();
  for (const name of ["position", "normal", "color"]) g.setAttribute(name, new THREE.BufferAttribute(new Float32Array(9), 3));
  const old = mesh.geometry;
  mesh.geometry = g;
  return renderer.compileAsync(scene, camera).finally(() => { mesh.geometry = old; g.dispose(); });
}

// Fits an orthographic camera to the unit bounding sphere in a w x h view.
function fit(camera, w, h, zoom) {
  const aspect = w / Math.max(1, h);
  camera.left = -FIT * Math.max(aspect, 1);
  camera.right = FIT * Math.max(aspect, 1);
  camera.top = FIT / Math.min(aspect, 1);
  camera.bottom = -FIT / Math.min(aspect, 1);
  camera.zoom = zoom;
  camera.updateProjectionMatrix();
}

/**
 * Builds a shape from a GET /api/mesh body: triangles centred on their
 * bounding box and scaled to a bounding sphere of radius 1, unshared corners
 * (3 vertices a triangle) with flat normals and a colour attribute, triangle
 * centroids (for the brush), and the triangles of each input face.
 * Two geometries share positions and normals but have their own colour
 * attribute over the same array: one for each renderer, so that the paint
 * view can upload only the changed range.
 */
export function buildShape(buffer) {
  if (buffer.byteLength < 12) throw new Error("mesh: truncated header");
  const [V, T, F] = new Uint32Array(buffer, 0, 3);
  const need = 12 + 12 * V + 16 * T;
  if (buffer.byteLength !== need) throw new Error(`mesh: ${buffer.byteLength} bytes, want ${need}`);
  const P = new Float32Array(buffer, 12, 3 * V);
  const I = new Uint32Array(buffer, 12 + 12 * V, 3 * T);
  const triFace = new Uint32Array(buffer, 12 + 12 * V + 12 * T, T);

  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (let v = 0; v < V; ++v)
    for (let c = 0; c < 3; ++c) {
      const x = P[3 * v + c];
      if (x < lo[c]) lo[c] = x;
      if (x > hi[c]) hi[c] = x;
    }
  const centre = V ? [0, 1, 2].map((c) => 0.5 * (lo[c] + hi[c])) : [0, 0, 0];
  let r2 = 0;
  for (let v = 0; v < V; ++v) {
    const dx = P[3 * v] - centre[0], dy = P[3 * v + 1] - centre[1], dz = P[3 * v + 2] - centre[2];
    r2 = Math.max(r2, dx * dx + dy * dy + dz * dz);
  }
  const scale = r2 > 0 ? 1 / Math.sqrt(r2) : 1;
  const diag = V ? scale * Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) : 1;

  const pos = new Float32Array(9 * T), nrm = new Float32Array(9 * T), col = new Float32Array(9 * T);
  const centroids = new Float32Array(3 * T);
  for (let t = 0; t < T; ++t) {
    if (triFace[t] >= F) throw new Error(`mesh: triangle ${t} names face ${triFace[t]} of ${F}`);
    for (let k = 0; k < 3; ++k) {
      const v = I[3 * t + k];
      if (v >= V) throw new Error(`mesh: triangle ${t} names vertex ${v} of ${V}`);
      for (let c = 0; c < 3; ++c) pos[9 * t + 3 * k + c] = (P[3 * v + c] - centre[c]) * scale;
    }
    const o = 9 * t;
    const ax = pos[o + 3] - pos[o], ay = pos[o + 4] - pos[o + 1], az = pos[o + 5] - pos[o + 2];
    const bx = pos[o + 6] - pos[o], by = pos[o + 7] - pos[o + 1], bz = pos[o + 8] - pos[o + 2];
    let nx = ay * bz - az * by, ny = az * bx - ax * bz, nz = ax * by - ay * bx;
    const n = Math.hypot(nx, ny, nz) || 1;
    nx /= n; ny /= n; nz /= n;
    for (let k = 0; k < 3; ++k) { nrm[o + 3 * k] = nx; nrm[o + 3 * k + 1] = ny; nrm[o + 3 * k + 2] = nz; }
    for (let c = 0; c < 3; ++c) centroids[3 * t + c] = (pos[o + c] + pos[o + 3 + c] + pos[o + 6 + c]) / 3;
  }
  // Triangles of each face, compressed rows: faceTris[faceStart[f] .. faceStart[f+1]).
  const faceStart = new Uint32Array(F + 1), faceTris = new Uint32Array(T);
  for (let t = 0; t < T; ++t) ++faceStart[triFace[t] + 1];
  for (let f = 0; f < F; ++f) faceStart[f + 1] += faceStart[f];
  const fill = faceStart.slice(0, F);
  for (let t = 0; t < T; ++t) faceTris[fill[triFace[t]]++] = t;

  const position = new THREE.BufferAttribute(pos, 3), normal = new THREE.BufferAttribute(nrm, 3);
  const geometry = (colour) => {
    const g = new THREE.BufferGeometry();
    g.setAttribute("position", position);
    g.setAttribute("normal", normal);
    g.setAttribute("color", colour);
    g.boundingSphere = new THREE.Sphere(new THREE.Vector3(), 1);
    return g;
  };
  const paintColour = new THREE.BufferAttribute(col, 3), gridColour = new THREE.BufferAttribute(col, 3);
  return {
    V, T, F, diag, pos, normals: nrm, colours: col, centroids, triFace: new Uint32Array(triFace), faceStart, faceTris,
    paintGeometry: geometry(paintColour), gridGeometry: geometry(gridColour), paintColour, gridColour,
    mark: new Uint32Array(F), stamp: 0,  // scratch for "face already seen in this dab"
  };
}

export function disposeShape(geo) {
  geo.paintGeometry.dispose();
  geo.gridGeometry.dispose();
}

/**
 * Writes the colour of the faces `faces` (an iterable of face ids, or null
 * for all) as colourOf(f) -> [r, g, b] (linear) into every triangle of the
 * face, and marks the colour attributes for upload (the paint view's by the
 * changed range only).
 */
export function colourFaces(geo, faces, colourOf) {
  const col = geo.colours, start = geo.faceStart, tris = geo.faceTris;
  let lo = Infinity, hi = -1;
  const one = (f) => {
    const c = colourOf(f);
    for (let k = start[f]; k < start[f + 1]; ++k) {
      const t = tris[k], o = 9 * t;
      col[o] = col[o + 3] = col[o + 6] = c[0];
      col[o + 1] = col[o + 4] = col[o + 7] = c[1];
      col[o + 2] = col[o + 5] = col[o + 8] = c[2];
      if (t < lo) lo = t;
      if (t > hi) hi = t;
    }
  };
  if (faces === null) {
    for (let f = 0; f < geo.F; ++f) one(f);
    geo.paintColour.clearUpdateRanges();
  } else {
    for (const f of faces) one(f);
    if (hi < 0) return;
    geo.paintColour.addUpdateRange(9 * lo, 9 * (hi - lo + 1));
  }
  geo.paintColour.needsUpdate = true;
  geo.gridColour.needsUpdate = true;
}

/**
 * Calls visit(f) once for each face under a brush of `radius` (shape frame)
 * at `hit` ({tri, point} of PaintView.pick): the face hit, and the faces of
 * every triangle whose centroid lies within the radius of the point.
 */
export function brushFaces(geo, hit, radius, visit) {
  const c = geo.centroids, triFace = geo.triFace, mark = geo.mark, r2 = radius * radius;
  const hx = hit.point.x, hy = hit.point.y, hz = hit.point.z;
  const stamp = ++geo.stamp;
  const once = (f) => { if (mark[f] !== stamp) { mark[f] = stamp; visit(f); } };
  once(triFace[hit.tri]);
  for (let t = 0, o = 0; t < geo.T; ++t, o += 3) {
    const dx = c[o] - hx, dy = c[o + 1] - hy, dz = c[o + 2] - hz;
    if (dx * dx + dy * dy + dz * dz <= r2) once(triFace[t]);
  }
}

/** "#rrggbb" (sRGB) of face f as coloured now (its first triangle), or null. */
export function faceHex(geo, f) {
  if (!(f >= 0 && f < geo.F) || geo.faceStart[f] === geo.faceStart[f + 1]) return null;
  const o = 9 * geo.faceTris[geo.faceStart[f]], c = geo.colours;
  return "#" + new THREE.Color(c[o], c[o + 1], c[o + 2]).getHexString();
}

/**
 * Nearest triangle hit by the ray (o, d) in the shape's frame, or -1:
 * Moeller-Trumbore over all triangles, both sides. Returns [triangle, t].
 */
function intersect(geo, o, d) {
  const pos = geo.pos, T = geo.T;
  const ox = o.x, oy = o.y, oz = o.z, dx = d.x, dy = d.y, dz = d.z;
  let best = Infinity, bestTri = -1;
  for (let t = 0, i = 0; t < T; ++t, i += 9) {
    const ax = pos[i], ay = pos[i + 1], az = pos[i + 2];
    const e1x = pos[i + 3] - ax, e1y = pos[i + 4] - ay, e1z = pos[i + 5] - az;
    const e2x = pos[i + 6] - ax, e2y = pos[i + 7] - ay, e2z = pos[i + 8] - az;
    const px = dy * e2z - dz * e2y, py = dz * e2x - dx * e2z, pz = dx * e2y - dy * e2x;
    const det = e1x * px + e1y * py + e1z * pz;
    if (det > -1e-14 && det < 1e-14) continue;
    const inv = 1 / det;
    const sx = ox - ax, sy = oy - ay, sz = oz - az;
    const u = (sx * px + sy * py + sz * pz) * inv;
    if (u < 0 || u > 1) continue;
    const qx = sy * e1z - sz * e1y, qy = sz * e1x - sx * e1z, qz = sx * e1y - sy * e1x;
    const v = (dx * qx + dy * qy + dz * qz) * inv;
    if (v < 0 || u + v > 1) continue;
    const dist = (e2x * qx + e2y * qy + e2z * qz) * inv;
    if (dist > 0 && dist < best) { best = dist; bestTri = t; }
  }
  return [bestTri, best];
}

/**
 * The large view of the current shape, where painting happens. The shape
 * turns (the camera and its head light stay put); each shape keeps its own
 * turn and zoom in the `view` object given to show().
 *
 * When only some faces changed colour (a brush dab) and the view did not
 * move, render() draws just their triangles over the preserved drawing
 * buffer: same vertices, same program, so the same depths, and the default
 * less-or-equal depth test lets exactly the visible ones through. A software
 * renderer (SwiftShader, headless tests) then keeps up with the pointer.
 * Without antialiasing, for the same reason.
 */

/** Sizes a view's renderer to its canvas's CSS size; true when it changed. */
function fitCanvas(view) {
  const w = Math.max(1, view.canvas.clientWidth), h = Math.max(1, view.canvas.clientHeight);
  if (w === view.width && h === view.height) return false;
  view.width = w;
  view.height = h;
  view.renderer.setSize(w, h, false);
  return true;
}

export class PaintView {
  constructor(canvas) {
    this.canvas = canvas;
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    Object.assign(this, makeScene());
    this.geo = null;
    this.view = null;
    this.raycaster = new THREE.Raycaster();
    this.width = this.height = 0;
    this.full = true;     // the next render draws everything
    this.patch = [];      // triangles to draw over the last frame otherwise
    this.patchScene = new THREE.Scene();  // no background: nothing cleared
    this.patchHolder = new THREE.Group();
    this.patchMesh = new THREE.Mesh(new THREE.BufferGeometry(), this.mesh.material);
    this.patchMesh.frustumCulled = false;
    this.patchHolder.add(this.patchMesh);
    this.patchScene.add(this.patchHolder);
  }

  /** The whole view is to be drawn again (view moved, many colours changed). */
  markFull() { this.full = true; this.patch = []; }

  /** Faces of the shown shape whose colour changed (drawn alone at the next render unless it is full). */
  addFaces(faces) {
    if (this.full || !this.geo) return;
    const g = this.geo;
    for (const f of faces) for (let k = g.faceStart[f]; k < g.faceStart[f + 1]; ++k) this.patch.push(g.faceTris[k]);
    if (this.patch.length > g.T / 4) this.markFull();
  }

  /** Compiles the shader (in the background where the browser can). */
  warm() { return warmUp(this.renderer, this.scene, this.camera, this.mesh); }

  /** Shows `geo`; `view` ({} at first show: the fixed start view) keeps its turn and zoom. */
  show(geo, view) {
    if (!view.quaternion) { view.quaternion = new THREE.Quaternion(); view.zoom = 1; }
    this.geo = geo;
    this.view = view;
    this.mesh.geometry = geo ? geo.paintGeometry : new THREE.BufferGeometry();
    this.holder.quaternion.copy(view.quaternion);
    this.markFull();
  }

  resetView() {
    if (!this.view) return;
    this.view.quaternion.identity();
    this.view.zoom = 1;
    this.holder.quaternion.identity();
    this.markFull();
  }

  /** Follows the canvas's CSS size; true when it changed. */
  resize() { return fitCanvas(this); }

  render() {
    if (this.resize()) this.markFull();
    fit(this.camera, this.width, this.height, this.view ? this.view.zoom : 1);
    if (this.full) {
      this.renderer.render(this.scene, this.camera);
      this.full = false;
    } else if (this.patch.length) {
      const g = this.geo, n = this.patch.length;
      const pos = new Float32Array(9 * n), nrm = new Float32Array(9 * n), col = new Float32Array(9 * n);
      this.patch.forEach((t, k) => {
        pos.set(g.pos.subarray(9 * t, 9 * t + 9), 9 * k);
        nrm.set(g.normals.subarray(9 * t, 9 * t + 9), 9 * k);
        col.set(g.colours.subarray(9 * t, 9 * t + 9), 9 * k);
      });
      const patch = new THREE.BufferGeometry();
      patch.setAttribute("position", new THREE.BufferAttribute(pos, 3));
      patch.setAttribute("normal", new THREE.BufferAttribute(nrm, 3));
      patch.setAttribute("color", new THREE.BufferAttribute(col, 3));
      this.patchMesh.geometry = patch;
      this.patchHolder.quaternion.copy(this.holder.quaternion);
      this.renderer.autoClear = false;
      this.renderer.render(this.patchScene, this.camera);
      this.renderer.autoClear = true;
      patch.dispose();
    }
    this.patch = [];
  }

  /** Turns the shape by a drag of (dx, dy) CSS pixels about the screen axes. */
  rotate(dx, dy) {
    if (!this.view) return;
    const speed = (2 * Math.PI) / Math.max(200, Math.min(this.width, this.height));
    const up = new THREE.Vector3(0, 1, 0).applyQuaternion(this.camera.quaternion);
    const right = new THREE.Vector3(1, 0, 0).applyQuaternion(this.camera.quaternion);
    const q = this.view.quaternion;
    q.premultiply(new THREE.Quaternion().setFromAxisAngle(up, dx * speed));
    q.premultiply(new THREE.Quaternion().setFromAxisAngle(right, dy * speed));
    this.holder.quaternion.copy(q);
    this.markFull();
  }

  zoomBy(factor) {
    if (this.view) this.view.zoom = Math.min(50, Math.max(0.2, this.view.zoom * factor));
    this.markFull();
  }

  /** CSS pixels per unit of the shape's (normalised) frame. */
  pixelsPerUnit() {
    this.resize();
    fit(this.camera, this.width, this.height, this.view ? this.view.zoom : 1);
    return (this.height * this.camera.zoom) / (this.camera.top - this.camera.bottom);
  }

  /** The ray under client point (x, y) in the shape's frame. */
  rayAt(x, y) {
    const rect = this.canvas.getBoundingClientRect();
    const ndc = new THREE.Vector2(((x - rect.left) / rect.width) * 2 - 1, -((y - rect.top) / rect.height) * 2 + 1);
    fit(this.camera, this.width || 1, this.height || 1, this.view ? this.view.zoom : 1);
    this.scene.updateMatrixWorld();
    this.raycaster.setFromCamera(ndc, this.camera);
    return this.raycaster.ray.clone().applyMatrix4(this.holder.matrixWorld.clone().invert());
  }

  /** The triangle under client point (x, y) and the hit point (shape frame), or null. */
  pick(x, y) {
    if (!this.geo) return null;
    const ray = this.rayAt(x, y);
    const [tri, t] = intersect(this.geo, ray.origin, ray.direction);
    return tri < 0 ? null : { tri, point: ray.at(t, new THREE.Vector3()) };
  }

  /**
   * Client {x, y, visible} of face f's centroid: of its largest triangle
   * that a pointer there would hit (visible), else of its largest one.
   */
  screenPoint(f) {
    const g = this.geo;
    if (!g || !(f >= 0 && f < g.F) || g.faceStart[f] === g.faceStart[f + 1]) return null;
    const tris = Array.from(g.faceTris.subarray(g.faceStart[f], g.faceStart[f + 1]));
    const area = (t) => {
      const p = g.pos, o = 9 * t;
      const ax = p[o + 3] - p[o], ay = p[o + 4] - p[o + 1], az = p[o + 5] - p[o + 2];
      const bx = p[o + 6] - p[o], by = p[o + 7] - p[o + 1], bz = p[o + 8] - p[o + 2];
      return Math.hypot(ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx);
    };
    tris.sort((a, b) => area(b) - area(a));
    let first = null;
    for (const t of tris) {
      const c = g.centroids;
      const p = this.project([c[3 * t], c[3 * t + 1], c[3 * t + 2]]);
      const hit = this.pick(p.x, p.y);
      const visible = !!hit && g.triFace[hit.tri] === f;
      if (visible) return { x: p.x, y: p.y, visible };
      if (!first) first = { x: p.x, y: p.y, visible };
    }
    return first;
  }

  /** Client coordinates of point p = [x, y, z] of the shape's frame. */
  project(p) {
    this.resize();
    fit(this.camera, this.width, this.height, this.view ? this.view.zoom : 1);
    this.scene.updateMatrixWorld();
    const v = new THREE.Vector3(p[0], p[1], p[2]).applyMatrix4(this.holder.matrixWorld).project(this.camera);
    const rect = this.canvas.getBoundingClientRect();
    return { x: rect.left + ((v.x + 1) / 2) * rect.width, y: rect.top + ((1 - v.y) / 2) * rect.height };
  }
}

/**
 * The grid of the page's shapes on one canvas laid under the cells (HTML
 * elements): each cell is drawn alone in its scissor rectangle, and the
 * drawing buffer is preserved so the others keep their pixels. No
 * antialiasing: it costs software renderers more than it gives thumbnails.
 */
export class GridView {
  constructor(canvas) {
    this.canvas = canvas;
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.renderer.autoClear = false;
    this.renderer.setClearColor(BACKGROUND, 1);
    Object.assign(this, makeScene());
    this.width = this.height = 0;
  }

  warm() { return warmUp(this.renderer, this.scene, this.camera, this.mesh); }

  /** Follows the canvas's CSS size (clearing it); true when it changed. */
  resize() {
    if (!fitCanvas(this)) return false;
    this.clear();
    return true;
  }

  clear() {
    this.renderer.setScissorTest(false);
    this.renderer.clear();
  }

  /** Draws `geo` (or nothing, when null) in the rectangle of element `cell`, at the fixed start view. */
  draw(cell, geo) {
    const box = this.canvas.getBoundingClientRect(), r = cell.getBoundingClientRect();
    const x = r.left - box.left, y = box.bottom - r.bottom;  // GL: from the bottom
    const w = r.width, h = r.height;
    if (w < 1 || h < 1) return;
    this.renderer.setViewport(x, y, w, h);
    this.renderer.setScissor(x, y, w, h);
    this.renderer.setScissorTest(true);
    this.renderer.clear();
    if (geo) {
      this.mesh.geometry = geo.gridGeometry;
      fit(this.camera, w, h, 1);
      this.renderer.render(this.scene, this.camera);
    }
    this.renderer.setScissorTest(false);
  }
}
