// SPDX-License-Identifier: GPL-3.0-or-later
// The HTTP API of `coseg label` as the labeling page uses it: every request
// carries the token (X-Coseg-Token), errors become HttpError with the
// server's one-line `error`, and the binary bodies are parsed here (the
// mesh's in view.js).

/** The token, from the page's own URL (?token=...). */
export const TOKEN = new URLSearchParams(location.search).get("token") || "";

export class HttpError extends Error {
  constructor(message, status) { super(message); this.status = status; }  // status 0: no answer
}

/** fetch with the token; JSON or binary `payload`; throws HttpError on no answer or a non-2xx status. */
export async function request(method, path, payload) {
  const init = { method, headers: { "X-Coseg-Token": TOKEN }, cache: "no-store" };
  if (payload !== undefined) {
    const binary = payload instanceof ArrayBuffer || ArrayBuffer.isView(payload);
    init.body = binary ? payload : JSON.stringify(payload);
    init.headers["Content-Type"] = binary ? "application/octet-stream" : "application/json";
  }
  let res;
  try {
    res = await fetch(path, init);
  } catch {
    throw new HttpError(`${method} ${path}: the server does not answer`, 0);
  }
  if (!res.ok) {
    let msg = `${res.status} ${res.statusText}`;
    try { msg = (await res.json()).error || msg; } catch { /* not JSON */ }
    throw new HttpError(`${msg} (${method} ${path})`, res.status);
  }
  return res;
}

export const getJson = async (path) => (await request("GET", path)).json();
export const getBinary = async (path) => (await request("GET", path)).arrayBuffer();
export const postJson = async (path) => (await request("POST", path)).json();
export const putJson = async (path, payload) => (await request("PUT", path, payload)).json();

/**
 * GET /api/strokes/i and /api/labels/i of a shape of F faces:
 * {strokes: Int32Array (-1 free), labels: Int32Array | null, conf: Float32Array | null}.
 */
export async function fetchData(i, F) {
  const [s, l] = await Promise.all([getBinary(`/api/strokes/${i}`), getBinary(`/api/labels/${i}`)]);
  if (s.byteLength !== 4 * F) throw new Error(`strokes of shape ${i}: ${s.byteLength} bytes for ${F} faces`);
  if (l.byteLength < 12) throw new Error(`labels of shape ${i}: truncated header`);
  const [LF, hasLabels, hasConf] = new Uint32Array(l, 0, 3);
  const need = 12 + 4 * F + (hasConf ? 4 * F : 0);
  if (LF !== F || l.byteLength !== need) throw new Error(`labels of shape ${i}: ${l.byteLength} bytes for ${F} faces`);
  return {
    strokes: new Int32Array(s),
    labels: hasLabels ? new Int32Array(l, 12, F) : null,
    conf: hasConf ? new Float32Array(l, 12 + 4 * F, F) : null,
  };
}
