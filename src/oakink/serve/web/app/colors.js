// Colours of the views. They are the server's (GET /api/info "colours": the part palette,
// the hands' skins and the contact colour map of the report's pictures), set once by main.js,
// so a 3D view and a picture of the same grasp look alike. Values are sRGB in 0..1; the
// *Colors() arrays are linear, as three.js expects of vertex colours.

export const BACKGROUND = 0xf4f4f2;
let scheme = {
  parts: [[0.12, 0.47, 0.71]], no_part: [0.6, 0.6, 0.6], skin: [0.93, 0.76, 0.64], giver_skin: [0.55, 0.66, 0.85],
  contact: [[0.8, 0.8, 0.8], [0.6, 0, 0.05]],
};

export function setColours(colours) {
  if (colours) scheme = colours;
}

export const skin = () => scheme.skin;
export const giverSkin = () => scheme.giver_skin;

export function partColor(label) {
  return label < 0 ? scheme.no_part : scheme.parts[label % scheme.parts.length];
}

// 0 -> light grey (never touched) ... 1 -> dark red (always touched), the report's colour map.
export function heat(t) {
  const stops = scheme.contact;
  const x = Math.max(0, Math.min(1, Number(t) || 0)) * (stops.length - 1);
  const k = Math.min(stops.length - 2, Math.floor(x));
  const u = x - k;
  return [0, 1, 2].map((i) => stops[k][i] + u * (stops[k + 1][i] - stops[k][i]));
}

export function linear(c) {
  return c.map((v) => (v <= 0.04045 ? v / 12.92 : ((v + 0.055) / 1.055) ** 2.4));
}

export function partColors(labels, count) {
  const out = new Float32Array(count * 3);
  const cache = new Map();
  for (let i = 0; i < count; i++) {
    const l = labels ? labels[i] : -1;
    if (!cache.has(l)) cache.set(l, linear(partColor(l)));
    out.set(cache.get(l), 3 * i);
  }
  return out;
}

export function heatColors(values, count) {
  const out = new Float32Array(count * 3);
  for (let i = 0; i < count; i++) out.set(linear(heat(values ? values[i] || 0 : 0)), 3 * i);
  return out;
}

export function cssColor(c) {
  return `rgb(${c.map((x) => Math.round(255 * x)).join(',')})`;
}
