// Contact heat maps (the report's, interactive): per category its objects' maps, per object
// the map in 3D, for all interactions or one intent.
import { getJSON, getMesh, url } from './api.js';
import { h, hashLink } from './dom.js';
import { heat, heatColors, cssColor } from './colors.js';
import { Viewer } from './viewer3d.js';

const INTENTS = ['use', 'hold', 'lift-up', 'hand-out', 'receive'];

function intentSelect(id) {
  return h('select', { id }, h('option', { value: '' }, 'all intents'), INTENTS.map((i) => h('option', { value: i }, i)));
}

function legend() {
  const stops = [0, 0.25, 0.5, 0.75, 1];
  return h('div', { class: 'legend' }, 'never touched ',
    stops.map((t) => h('span', { class: 'swatch', style: `background:${cssColor(heat(t))}` })), ' always touched');
}

export async function heatView({ main }) {
  const cats = await getJSON('/api/categories');
  const intent = intentSelect('heat-intent');
  const body = h('div', {});
  const draw = async () => {
    const sections = [];
    for (const c of cats) {
      const objects = await getJSON('/api/objects', { category: c.name });
      sections.push(h('section', { class: 'heat-category' }, h('h2', {}, c.name),
        h('div', { class: 'cats' }, objects.map((o) => h('a', { class: 'cat', href: hashLink('heat', o.id), dataset: { object: o.id } },
          h('img', { src: url('/api/object/heatmap.png', { id: o.id, intent: intent.value, size: 128 }), height: 128, alt: o.id }),
          h('div', { class: 'sub' }, o.name))))));
    }
    body.replaceChildren(...sections);
  };
  intent.addEventListener('change', draw);
  main.replaceChildren(h('h1', {}, 'Contact heat maps'), h('p', {}, 'Share of an object\'s interactions touching each point. ',
    intent, ' ', legend()), body);
  await draw();
}

export async function objectHeatView({ main }, id) {
  const o = await getJSON('/api/object', { id });
  const view = h('div', { class: 'view3d', id: 'heat-view' });
  const intent = intentSelect('heat-intent');
  const note = h('p', { id: 'heat-note' });
  main.replaceChildren(
    h('p', { class: 'crumbs' }, h('a', { href: '#/heat' }, 'heat maps'), ' › ', o.category, ' › ', o.name),
    h('h1', {}, `Heat map of ${o.name}`), h('p', {}, intent, ' ', legend()), view, note);
  const viewer = new Viewer(view);
  const mesh = await getMesh('/api/object/mesh', { id });
  const draw = async () => {
    const m = await getJSON('/api/object/heatmap', { id, intent: intent.value });
    if (!viewer.object) viewer.setObject(mesh, heatColors(m.frequency, mesh.vertexCount));
    else viewer.recolorObject(heatColors(m.frequency, mesh.vertexCount));
    const max = m.frequency.length ? Math.max(...m.frequency) : 0;
    note.textContent = `${m.interactions} interactions with contact` +
      (m.interactions_without_contact ? `, ${m.interactions_without_contact} without` : '') +
      `; a point counts as touched from contactness ${m.touch_contactness}; the most touched point: ${Math.round(100 * max)} %`;
  };
  intent.addEventListener('change', draw);
  await draw();
  return () => viewer.dispose();
}
