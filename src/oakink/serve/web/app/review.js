// The perceptual review (paper supplementary D, Tink's review): four views and a rotatable 3D
// view of each grasp, the statement "the hand is interacting naturally with the object", a
// 1-5 Likert answer and accept / reject for Tink's filter. Keys: 1-5 answer, A accept,
// R reject, N or → skip, P or ← back.
import { ApiError, getJSON, getMesh, postJSON, url } from './api.js';
import { fmt, h, hashLink } from './dom.js';
import { giverSkin, partColors, skin } from './colors.js';
import { Viewer } from './viewer3d.js';

const PROVENANCES = ['recorded', 'synthesised', 'transferred', 'imported', 'generated'];

function summaryTable(summary) {
  const rows = summary.mean_score_by_provenance;
  if (!rows.length) return h('p', { class: 'note', id: 'review-summary' }, 'No survey answers yet.');
  return h('table', { id: 'review-summary', class: 'metrics' },
    h('tr', {}, h('th', {}, 'provenance'), h('th', {}, 'mean score (1-5)'), h('th', {}, 'answers'), h('th', {}, 'grasps'), h('th', {}, 'reviewers')),
    rows.map((r) => h('tr', { dataset: { provenance: r.provenance } }, h('td', {}, r.provenance), h('td', { class: 'num' }, fmt(r.mean_score, 2)),
      h('td', { class: 'num' }, r.ratings), h('td', { class: 'num' }, r.interactions), h('td', { class: 'num' }, r.reviewers))));
}

export async function reviewView({ main, info }) {
  let summary = await getJSON('/api/review');
  const readOnly = info.read_only;
  const provenance = h('select', { id: 'review-provenance' }, h('option', { value: '' }, 'every provenance'),
    PROVENANCES.filter((p) => info.provenances[p]).map((p) => h('option', { value: p }, p)));
  const pendingOnly = h('input', { type: 'checkbox', id: 'review-pending' });
  const summaryBox = h('div', {}, summaryTable(summary));
  const stage = h('div', { class: 'survey' });
  const message = h('p', { id: 'review-message', class: 'note' });
  main.replaceChildren(
    h('h1', {}, 'Review'),
    readOnly ? h('p', { class: 'error' }, 'Read-only: start the viewer with `oakink serve --review NAME` to answer and vote.')
      : h('p', {}, `Reviewing as `, h('b', {}, info.reviewer), ` · ${summary.rated_by_me} answered · accepting a transfer needs ` +
        `${summary.required_reviewers} reviewers and no rejection.`),
    h('p', { class: 'filters' }, provenance, ' ', h('label', {}, pendingOnly, ' pending review only'),
      ' · keys: 1-5 answer, A accept, R reject, N / → skip, P / ← back'),
    stage, message, h('h2', {}, 'Mean score per provenance (the paper\'s Table 6, last row)'), summaryBox);

  let viewer = null;
  let current = null;
  let skipped = 0;
  const history = [];

  async function show(x) {
    current = x;
    if (viewer) viewer.dispose();
    viewer = null;
    if (!x) {
      stage.replaceChildren(h('p', { class: 'note', id: 'review-done' }, 'Nothing left to answer with these filters.'));
      document.body.dataset.reviewId = '';
      return;
    }
    document.body.dataset.reviewId = x.id;
    const likert = h('div', { class: 'likert' }, [1, 2, 3, 4, 5].map((s) =>
      h('button', { type: 'button', dataset: { score: s }, disabled: readOnly, onclick: () => answer({ score: s }) },
        `${s}`, h('small', {}, ['strongly disagree', 'disagree', 'neutral', 'agree', 'strongly agree'][s - 1]))));
    const verdict = h('div', { class: 'verdict' },
      h('button', { type: 'button', id: 'accept', disabled: readOnly, onclick: () => answer({ verdict: 'accept' }) }, 'accept (A)'),
      h('button', { type: 'button', id: 'reject', disabled: readOnly, onclick: () => answer({ verdict: 'reject' }) }, 'reject (R)'),
      h('input', { id: 'review-comment', placeholder: 'comment (optional)', size: 30 }));
    const view3d = h('div', { class: 'view3d', id: 'review-view' });
    stage.replaceChildren(
      h('div', { class: 'caption' }, h('a', { href: hashLink('i', x.id) }, x.id), ` · ${x.intent} · ${x.provenance} · review ${x.review}`,
        ` (votes ✓${x.votes.accept} ✗${x.votes.reject})`),
      h('div', { class: 'row' },
        h('img', { src: url('/api/interaction/views.png', { id: x.id, size: 220 }), width: 442, height: 442, alt: 'four views', id: 'review-views' }),
        view3d),
      h('p', { class: 'statement' }, summary.statement), likert, verdict);
    viewer = new Viewer(view3d, { width: 442, height: 442 });
    const [object, hand] = await Promise.all([getMesh('/api/object/mesh', { id: x.object_id }), getMesh('/api/interaction/hand', { id: x.id })]);
    if (current !== x) return;
    viewer.setObject(object, partColors(object.labels, object.vertexCount));
    viewer.addHand(hand, x.intent === 'hand-out' ? giverSkin() : skin());
  }

  async function next() {
    const page = await getJSON('/api/review/queue', { offset: skipped, limit: 1, provenance: provenance.value,
      review: pendingOnly.checked ? 'pending' : '' });
    await show(page.items[0] || null);
  }

  async function answer(body) {
    if (readOnly || !current) return;
    const comment = document.getElementById('review-comment');
    if (comment && comment.value) body.comment = comment.value;
    try {
      const out = await postJSON('/api/interaction/review', { id: current.id }, body);
      message.textContent = `${current.id}: ` + (out.score ? `answered ${out.score}` : '') +
        (body.verdict ? `${out.score ? ', ' : ''}${body.verdict}ed; now ${out.vote.status} (${out.vote.accepts} accept, ${out.vote.rejects} reject of ${out.vote.required} needed)` : '');
      history.push(current);
      summary = await getJSON('/api/review');
      summaryBox.replaceChildren(summaryTable(summary));
      if (body.score) await next();  // answered: it leaves this reviewer's queue
    } catch (e) {
      message.textContent = e instanceof ApiError ? e.message : String(e);
    }
  }

  function onKey(e) {
    if (e.target instanceof HTMLInputElement) return;
    if (e.key >= '1' && e.key <= '5') answer({ score: Number(e.key) });
    else if (e.key === 'a' || e.key === 'A') answer({ verdict: 'accept' });
    else if (e.key === 'r' || e.key === 'R') answer({ verdict: 'reject' });
    else if (e.key === 'n' || e.key === 'N' || e.key === 'ArrowRight') { if (current) { history.push(current); skipped++; } next(); }
    else if (e.key === 'p' || e.key === 'P' || e.key === 'ArrowLeft') { const back = history.pop(); if (back) { skipped = Math.max(0, skipped - 1); show(back); } }
  }
  document.addEventListener('keydown', onKey);
  provenance.addEventListener('change', () => { skipped = 0; next(); });
  pendingOnly.addEventListener('change', () => { skipped = 0; next(); });
  await next();
  return () => {
    document.removeEventListener('keydown', onKey);
    if (viewer) viewer.dispose();
  };
}
