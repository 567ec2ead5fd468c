// One interaction: the object coloured by part or by contactness, the hand (toggle), orbit
// controls, metrics and provenance beside it; a transfer's source grasp beside it and a slider
// through Tink's interpolation path with the contact carried along; a handover's two hands.
import { ApiError, getJSON, getMesh, url } from './api.js';
import { fmt, h, hashLink, metricLabel } from './dom.js';
import { giverSkin, heat, heatColors, linear, partColors, skin } from './colors.js';
import { Viewer } from './viewer3d.js';

function pointColors(contactness) {
  const out = new Float32Array(contactness.length * 3);
  contactness.forEach((c, i) => out.set(linear(heat(0.35 + 0.65 * c)), 3 * i));
  return out;
}

function metricsTable(x) {
  const rows = Object.entries(x.metrics || {}).map(([name, v]) =>
    h('tr', {}, h('td', {}, metricLabel(name, x.metric_units[name])), h('td', { class: 'num' }, fmt(v, name === 'in_contact' ? 0 : 3))));
  return rows.length ? h('table', { class: 'metrics' }, rows) : h('p', { class: 'note' }, 'No metrics measured (oakink ink metrics).');
}

function provenance(x) {
  const p = x.record.provenance;
  const items = [h('div', {}, h('b', {}, 'provenance '), x.provenance)];
  if (x.source) items.push(h('div', {}, 'source grasp ', h('a', { href: hashLink('i', x.source.id) }, x.source.id)));
  const refine = p.settings && p.settings.refine;
  if (refine)
    items.push(h('div', {}, `refinement: ${refine.iterations} iterations, ${refine.termination}; contact error ` +
      `${fmt(refine.contact_error_mm_before, 1)} → ${fmt(refine.contact_error_mm_after, 1)} mm, penetration ` +
      `${fmt(refine.penetration_mm_before, 1)} → ${fmt(refine.penetration_mm_after, 1)} mm`));
  if (p.path) items.push(h('div', {}, `imported from ${p.path}`));
  if (p.source_sequence) items.push(h('div', {}, `sequence ${p.source_sequence}`));
  if (x.transfers.length) items.push(h('div', {}, `${x.transfers.length} transfers of it: `,
    x.transfers.slice(0, 8).map((t, i) => [i ? ', ' : '', h('a', { href: hashLink('i', t) }, t.split('/').pop())])));
  if (x.handover) items.push(h('div', {}, `handover pair with `, h('a', { href: hashLink('i', x.handover.id) }, x.handover.id),
    ` (${x.handover.intent}); the giver's hand is blue, the receiver's skin-coloured`));
  items.push(h('div', {}, h('b', {}, 'review '), x.review,
    x.review_votes.length ? ` · votes: ${x.review_votes.map((v) => `${v.reviewer} ${v.accept ? '✓' : '✗'}`).join(', ')}` : ''));
  if (x.survey_ratings.length)
    items.push(h('div', {}, `survey: ${x.survey_ratings.map((r) => `${r.reviewer} ${r.score}`).join(', ')}`));
  return h('div', { class: 'provenance' }, items);
}

export async function interactionView({ main }, id) {
  const x = await getJSON('/api/interaction', { id });
  const viewers = [];
  const mainView = h('div', { class: 'view3d', id: 'main-view' });
  const handToggle = h('input', { type: 'checkbox', id: 'show-hand', checked: true });
  const colourBy = h('select', { id: 'color-by' }, h('option', { value: 'part' }, 'part'),
    h('option', { value: 'contact', disabled: !x.has_contact }, 'contactness'));
  const side = h('div', { class: 'side' }, metricsTable(x), provenance(x),
    h('p', {}, h('img', { src: url('/api/interaction/views.png', { id, size: 160 }), width: 322, alt: 'four views' })));
  const layout = h('div', { class: 'split' }, h('div', {}, h('div', { class: 'caption' }, `${x.intent} on ${x.object_name || x.object_id}`),
    mainView, h('div', { class: 'controls' }, h('label', {}, handToggle, ' show the hand'), ' · ', h('label', {}, 'colour the object by ', colourBy))), side);
  main.replaceChildren(
    h('p', { class: 'crumbs' }, h('a', { href: '#/' }, 'categories'), ' › ', h('a', { href: hashLink('category', x.category) }, x.category),
      ' › ', h('a', { href: hashLink('object', x.object_id) }, x.object_name || x.object_id), ' › ', x.id),
    h('h1', {}, `${x.intent} · ${x.provenance}`), layout);

  const viewer = new Viewer(mainView);
  viewers.push(viewer);
  const [objectMesh, hand] = await Promise.all([getMesh('/api/object/mesh', { id: x.object_id }), getMesh('/api/interaction/hand', { id })]);
  const byPart = partColors(objectMesh.labels, objectMesh.vertexCount);
  viewer.setObject(objectMesh, byPart);
  viewer.addHand(hand, x.intent === 'hand-out' ? giverSkin() : skin());
  if (x.handover) viewer.addHand(await getMesh('/api/interaction/hand', { id: x.handover.id }), x.handover.intent === 'hand-out' ? giverSkin() : skin());
  let contact = null;
  handToggle.addEventListener('change', () => viewer.setHandsVisible(handToggle.checked));
  colourBy.addEventListener('change', async () => {
    if (colourBy.value === 'contact') {
      if (!contact) contact = await getJSON('/api/interaction/contact', { id });
      viewer.recolorObject(heatColors(contact.contactness, objectMesh.vertexCount));
    } else viewer.recolorObject(byPart);
  });

  if (x.provenance === 'transferred' && x.source) {
    const sourceView = h('div', { class: 'view3d small', id: 'source-view' });
    const pathView = h('div', { class: 'view3d small', id: 'path-view' });
    const slider = h('input', { type: 'range', id: 'path-step', min: 0, max: 0, value: 0, disabled: true });
    const stepLabel = h('span', { id: 'path-label' }, 'loading the path…');
    main.append(h('h2', {}, 'Transfer'), h('div', { class: 'row' },
      h('div', {}, h('div', { class: 'caption' }, 'source grasp'), sourceView),
      h('div', {}, h('div', { class: 'caption' }, 'interpolation path with the contact carried along'), pathView,
        h('div', { class: 'controls' }, slider, ' ', stepLabel))));
    const sv = new Viewer(sourceView, { width: 360, height: 320 });
    const pv = new Viewer(pathView, { width: 360, height: 320 });
    viewers.push(sv, pv);
    const [srcObject, srcHand] = await Promise.all([getMesh('/api/object/mesh', { id: x.source.object_id }),
      getMesh('/api/interaction/hand', { id: x.source.id })]);
    sv.setObject(srcObject, partColors(srcObject.labels, srcObject.vertexCount));
    sv.addHand(srcHand);
    try {
      const path = await getJSON('/api/interaction/path', { id });
      slider.max = path.steps.length - 1;
      slider.disabled = false;
      const show = async (k) => {
        const step = path.steps[k];
        const [mesh, pts] = await Promise.all([getMesh('/api/interaction/path/mesh', { id, step: k }),
          getJSON('/api/interaction/path/contact', { id, step: k })]);
        if (Number(slider.value) !== k) return;
        pv.setObject(mesh, step.shape === 'path' ? partColors(null, mesh.vertexCount) : partColors(mesh.labels, mesh.vertexCount));
        pv.setPoints(pts.points_m, pointColors(pts.contactness));
        stepLabel.textContent = `step ${k} of ${path.steps.length - 1}: ${step.shape}` +
          (step.shape === 'path' ? ` (weight ${fmt(step.weight)})` : '') + `, ${pts.count} contact points`;
        pathView.dataset.step = k;
      };
      slider.addEventListener('input', () => show(Number(slider.value)));
      await show(0);
    } catch (e) {
      if (!(e instanceof ApiError)) throw e;
      stepLabel.textContent = e.message;
    }
  }
  return () => viewers.forEach((v) => v.dispose());
}
