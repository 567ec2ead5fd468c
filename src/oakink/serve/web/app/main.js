// The viewer's router: #/ browse, #/category/C, #/object/ID, #/i/ID one interaction,
// #/heat and #/heat/ID heat maps, #/review the perceptual review. Each view marks
// document.body.dataset.view and sets dataset.ready = "1" when it has drawn (the browser
// tests wait for it).
import { getJSON } from './api.js';
import { setColours } from './colors.js';
import { h } from './dom.js';
import { browseView, categoryView, objectView } from './browse.js';
import { interactionView } from './interaction.js';
import { heatView, objectHeatView } from './heatmaps.js';
import { reviewView } from './review.js';

const main = document.getElementById('main');
let info = null;
let cleanup = null;

async function route() {
  if (cleanup) cleanup();
  cleanup = null;
  document.body.dataset.ready = '0';
  const parts = location.hash.replace(/^#\/?/, '').split('/').filter((p) => p !== '').map(decodeURIComponent);
  const [page, ...rest] = parts;
  const arg = rest.join('/');
  const view = !page ? 'browse' : page;
  document.body.dataset.view = view;
  for (const a of document.querySelectorAll('nav a'))
    a.classList.toggle('active', a.dataset.nav === (view === 'i' || view === 'category' || view === 'object' ? 'browse' : view));
  main.replaceChildren(h('p', { class: 'note' }, 'Loading…'));
  try {
    if (!info) info = await getJSON('/api/info');
    const ctx = { main, info };
    if (view === 'browse') cleanup = await browseView(ctx);
    else if (view === 'category') cleanup = await categoryView(ctx, arg);
    else if (view === 'object') cleanup = await objectView(ctx, arg);
    else if (view === 'i') cleanup = await interactionView(ctx, arg);
    else if (view === 'heat') cleanup = arg ? await objectHeatView(ctx, arg) : await heatView(ctx);
    else if (view === 'review') cleanup = await reviewView(ctx, arg);
    else main.replaceChildren(h('p', { class: 'error' }, `No page '${view}'.`));
  } catch (e) {
    console.warn(e);
    main.replaceChildren(h('p', { class: 'error' }, e.message));
  }
  document.body.dataset.ready = '1';
}

async function start() {
  try {
    info = await getJSON('/api/info');
    setColours(info.colours);
    const status = document.getElementById('status');
    status.textContent = `${info.interactions} interactions on ${info.objects} objects · hand ${info.model} · ` +
      (info.read_only ? 'read-only' : `reviewing as ${info.reviewer}`);
  } catch (e) {
    main.replaceChildren(h('p', { class: 'error' }, `The server does not answer: ${e.message}`));
    return;
  }
  window.addEventListener('hashchange', route);
  route();
}

start();
