// Small DOM helpers.

export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === undefined || v === null || v === false) continue;
    if (k.startsWith('on')) el.addEventListener(k.slice(2), v);
    else if (k === 'dataset') Object.assign(el.dataset, v);
    else el.setAttribute(k, v === true ? '' : v);
  }
  for (const c of children.flat(Infinity)) if (c !== null && c !== undefined) el.append(c instanceof Node ? c : String(c));
  return el;
}

export function fmt(value, digits = 2) {
  return value === null || value === undefined || Number.isNaN(value) ? '–' : Number(value).toFixed(digits);
}

// Metric name -> a short label with its unit.
export function metricLabel(name, unit) {
  const names = {
    penetration_depth: 'penetration', intersection_volume: 'volume', sim_displacement: 'sim. displacement',
    sim_rotation: 'sim. rotation', in_contact: 'in contact', min_distance: 'min. distance',
  };
  return `${names[name] || name.replace(/_/g, ' ')}${unit ? ` (${unit.replace('cm3', 'cm³')})` : ''}`;
}

export function hashLink(...parts) {
  return '#/' + parts.map((p) => encodeURIComponent(p)).join('/');
}
