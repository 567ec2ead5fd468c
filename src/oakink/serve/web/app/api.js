// The server's API (docs/serve.md): JSON, the OAKM mesh binary, and posting reviews.

export class ApiError extends Error {
  constructor(status, message) {
    super(message);
    this.status = status;
  }
}

export function url(path, params = {}) {
  const q = new URLSearchParams();
  for (const [k, v] of Object.entries(params)) if (v !== undefined && v !== null && v !== '') q.set(k, v);
  const s = q.toString();
  return s ? `${path}?${s}` : path;
}

async function check(response) {
  if (response.ok) return response;
  let message = `${response.status} ${response.statusText}`;
  try {
    message = (await response.json()).error || message;
  } catch (_) { /* not JSON */ }
  throw new ApiError(response.status, message);
}

export async function getJSON(path, params) {
  return (await check(await fetch(url(path, params)))).json();
}

export async function postJSON(path, params, body) {
  const response = await fetch(url(path, params), {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify(body),
  });
  return (await check(response)).json();
}

// "OAKM", vertex count, face count, flags (bit 0: labels); float32 xyz, uint32 faces, int32 labels.
export function parseMesh(buffer) {
  const view = new DataView(buffer);
  const magic = String.fromCharCode(view.getUint8(0), view.getUint8(1), view.getUint8(2), view.getUint8(3));
  if (magic !== 'OAKM') throw new Error('not an OAKM mesh');
  const nv = view.getUint32(4, true), nf = view.getUint32(8, true), flags = view.getUint32(12, true);
  let offset = 16;
  const positions = new Float32Array(buffer, offset, nv * 3);
  offset += nv * 12;
  const index = new Uint32Array(buffer, offset, nf * 3);
  offset += nf * 12;
  const labels = flags & 1 ? new Int32Array(buffer, offset, nv) : null;
  return { positions, index, labels, vertexCount: nv, faceCount: nf };
}

export async function getMesh(path, params) {
  const response = await check(await fetch(url(path, params)));
  return parseMesh(await response.arrayBuffer());
}
