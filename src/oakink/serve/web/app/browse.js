// Browse: categories -> objects -> interactions, as thumbnails with intent and metrics, with
// filters and pages.
import { getJSON, getMesh, url } from './api.js';
import { fmt, h, hashLink, metricLabel } from './dom.js';
import { partColor, partColors, cssColor } from './colors.js';
import { Viewer } from './viewer3d.js';

const INTENTS = ['use', 'hold', 'lift-up', 'hand-out', 'receive'];
const PROVENANCES = ['recorded', 'synthesised', 'transferred', 'imported', 'generated'];
const REVIEWS = ['pending', 'accepted', 'rejected'];
const PAGE = 24;

function select(name, label, options) {
  return h('label', {}, label, ' ',
    h('select', { name }, h('option', { value: '' }, 'any'), options.map((o) => h('option', { value: o }, o))));
}

function numberInput(name, label) {
  return h('label', {}, label, ' ', h('input', { name, type: 'number', step: 'any', min: '0', size: 5 }));
}

// A filtered, paged list of interaction cards. `fixed` holds filters of the page (category,
// object) that the bar does not show.
export function interactionList(info, fixed = {}) {
  const units = info.metric_units || {};
  const bar = h('form', { class: 'filters', onsubmit: (e) => e.preventDefault() },
    select('intent', 'intent', INTENTS),
    select('provenance', 'provenance', PROVENANCES),
    select('review', 'review', REVIEWS),
    'penetration_depth' in units ? numberInput('max_penetration_depth', `max ${metricLabel('penetration_depth', units.penetration_depth)}`) : null,
    'sim_displacement' in units ? numberInput('max_sim_displacement', `max ${metricLabel('sim_displacement', units.sim_displacement)}`) : null,
    h('label', {}, 'sort ', h('select', { name: 'sort' }, h('option', { value: '' }, 'as stored'),
      Object.keys(units).map((m) => h('option', { value: m }, metricLabel(m, units[m]))))));
  const total = h('span', { id: 'total' });
  const grid = h('div', { class: 'grid' });
  const prev = h('button', { type: 'button' }, '‹ previous');
  const next = h('button', { type: 'button' }, 'next ›');
  const root = h('section', { class: 'list' }, bar, h('div', { class: 'pager' }, prev, total, next), grid);
  let offset = 0;
  let token = 0;

  async function load() {
    const mine = ++token;
    const params = { ...fixed, offset, limit: PAGE };
    for (const el of bar.elements) if (el.name && el.value !== '') params[el.name] = el.value;
    root.dataset.loading = '1';
    let page;
    try {
      page = await getJSON('/api/interactions', params);
    } catch (e) {
      grid.replaceChildren(h('p', { class: 'error' }, e.message));
      root.dataset.loading = '0';
      return;
    }
    if (mine !== token) return;
    total.textContent = page.total === 0 ? 'no interactions' :
      `${page.offset + 1}–${page.offset + page.items.length} of ${page.total}`;
    root.dataset.total = page.total;
    prev.disabled = offset === 0;
    next.disabled = offset + PAGE >= page.total;
    grid.replaceChildren(...page.items.map((x) => card(x, units)));
    root.dataset.loading = '0';
    root.dispatchEvent(new Event('loaded'));
  }
  bar.addEventListener('change', () => { offset = 0; load(); });
  prev.addEventListener('click', () => { offset = Math.max(0, offset - PAGE); load(); });
  next.addEventListener('click', () => { offset += PAGE; load(); });
  root.ready = load();
  return root;
}

const SHORT = { penetration_depth: 'penetration', sim_displacement: 'displacement', intersection_volume: 'volume' };

function card(x, units) {
  const m = x.metrics || {};
  const line = (name) => (name in m ? h('div', {}, `${SHORT[name]} ${fmt(m[name])} ${(units[name] || '').replace('cm3', 'cm³')}`) : null);
  return h('a', { class: `card ${x.review}`, href: hashLink('i', x.id), dataset: { id: x.id } },
    h('img', { src: url('/api/interaction/thumb.png', { id: x.id, size: 160 }), width: 160, height: 160, loading: 'lazy', alt: x.id }),
    h('div', { class: 'title' }, h('b', {}, x.intent), ' · ', x.provenance),
    h('div', { class: 'sub' }, x.object_name || x.object_id),
    h('div', { class: 'metrics' }, line('penetration_depth'), line('sim_displacement'), line('intersection_volume')),
    h('div', { class: 'sub' }, `review: ${x.review}`, x.rating && x.rating.count ? ` · score ${fmt(x.rating.mean, 1)} (${x.rating.count})` : ''));
}

// The repository's grasp generator (the gen stage), when it has one.
function generation(gen) {
  if (!gen.stage && !gen.models.length && !gen.generated_interactions) return null;
  const c = (gen.stage && gen.stage.counts) || {};
  return h('p', { id: 'generation' }, h('b', {}, 'Grasp generation: '),
    gen.models.length ? `model folders ${gen.models.join(', ')}` : 'no model folder',
    c.train_grasps ? ` · trained on ${c.train_grasps} grasps for ${c.epochs} epochs` : '',
    'generated_penetration_cm' in c ? ` · on held-out objects: penetration ${fmt(c.generated_penetration_cm)} cm, ` +
      `volume ${fmt(c.generated_volume_cm3)} cm³, displacement ${fmt(c.generated_sim_displacement_cm)} cm (the report has the Table 6 rows)` : '',
    gen.generated_interactions ? ` · ${gen.generated_interactions} generated grasps stored (filter provenance: generated)` : '');
}

export async function browseView({ main, info }) {
  const [cats, gen] = await Promise.all([getJSON('/api/categories'), getJSON('/api/generation')]);
  const list = interactionList(info);
  main.replaceChildren(
    h('h1', {}, 'Categories'),
    h('div', { class: 'cats' }, cats.map((c) => h('a', { class: 'cat', href: hashLink('category', c.name), dataset: { category: c.name } },
      h('b', {}, c.name), h('div', { class: 'sub' }, `${c.objects} objects · ${c.interactions} interactions`),
      h('div', { class: 'sub' }, c.top_class)))),
    generation(gen),
    h('h2', {}, 'All interactions'), list);
  await list.ready;
}

export async function categoryView({ main, info }, name) {
  const objects = await getJSON('/api/objects', { category: name });
  const list = interactionList(info, { category: name });
  main.replaceChildren(
    h('p', { class: 'crumbs' }, h('a', { href: '#/' }, 'categories'), ' › ', name),
    h('h1', {}, name),
    h('div', { class: 'cats' }, objects.map((o) => h('a', { class: 'cat', href: hashLink('object', o.id), dataset: { object: o.id } },
      h('img', { src: url('/api/object/heatmap.png', { id: o.id, size: 96 }), height: 96, alt: '' }),
      h('b', {}, o.name), h('div', { class: 'sub' }, `${o.source} · ${o.interactions} interactions`),
      h('div', { class: 'parts' }, o.parts.map((p) => h('span', { class: 'part', style: `background:${cssColor(partColor(p.index))}` }, p.name)))))),
    h('h2', {}, `Interactions on ${name}`), list);
  await list.ready;
}

export async function objectView({ main, info }, id) {
  const o = await getJSON('/api/object', { id });
  const view = h('div', { class: 'view3d' });
  const list = interactionList(info, { object: id });
  main.replaceChildren(
    h('p', { class: 'crumbs' }, h('a', { href: '#/' }, 'categories'), ' › ', h('a', { href: hashLink('category', o.category) }, o.category), ' › ', o.name),
    h('h1', {}, o.name),
    h('div', { class: 'split' }, view,
      h('div', { class: 'side' },
        h('table', {}, h('tr', {}, h('th', {}, 'part'), h('th', {}, 'attributes')),
          o.parts.map((p) => h('tr', {}, h('td', {}, h('span', { class: 'part', style: `background:${cssColor(partColor(p.index))}` }, p.name)),
            h('td', {}, p.phrases.join(', '))))),
        h('p', {}, `${o.vertices} vertices · ${o.faces} faces · source ${o.source}`),
        h('p', {}, 'Intents: ', Object.entries(o.intents).map(([k, v]) => `${k} ${v}`).join(', ') || 'none'),
        h('p', {}, 'Most similar by affordance: ', o.similar.map((s, i) => [i ? ', ' : '', h('a', { href: hashLink('object', s.id) }, s.id), ` (${fmt(s.similarity)})`])),
        h('p', {}, h('a', { href: hashLink('heat', id) }, 'contact heat map ›')))),
    h('h2', {}, 'Interactions'), list);
  const viewer = new Viewer(view);
  const mesh = await getMesh('/api/object/mesh', { id });
  viewer.setObject(mesh, partColors(mesh.labels, mesh.vertexCount));
  await list.ready;
  return () => viewer.dispose();
}
