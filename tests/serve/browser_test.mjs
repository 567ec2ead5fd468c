// The viewer in a real browser: Debian's chromium, headless, driven by puppeteer-core (from
// the web app's npm packages; it drives the installed browser and downloads nothing).
//   node tests/serve/browser_test.mjs --oakink build/oakink [--repo R] [--out DIR]
// Without --repo it builds a quick repository in a temporary folder (removed when the test
// passes). It starts `oakink serve --review browser-test` on a free port and checks: the app
// loads every view without console errors; the WebGL canvas draws the object and the hand
// (pixels read back: hiding the hand changes them, the object alone covers the view); the
// filters change the list; a transfer's path slider steps to the target; a rating and a vote
// posted from the keyboard land in the store, and a second tab sees them. Screenshots of
// each view go to --out (default <build>/screenshots/serve). Exit 77: chromium or the npm
// packages are missing (scripts/setup.sh installs both).
import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const webSrc = path.resolve(here, '../../src/oakink/serve/web');
const args = Object.fromEntries(process.argv.slice(2).reduce((acc, a, i, all) => {
  if (a.startsWith('--')) acc.push([a.slice(2), all[i + 1]]);
  return acc;
}, []));
const oakink = path.resolve(args.oakink || 'build/oakink');
const out = path.resolve(args.out || path.join(path.dirname(oakink), 'screenshots', 'serve'));
const chromium = args.chromium || '/usr/bin/chromium';

function skip(why) {
  console.log(`SKIP: ${why}`);
  process.exit(77);
}
if (!fs.existsSync(chromium)) skip(`${chromium} is not installed (scripts/setup.sh installs Debian's chromium)`);
let puppeteer;
try {
  puppeteer = createRequire(path.join(webSrc, 'package.json'))('puppeteer-core');
} catch (e) {
  skip(`puppeteer-core is not installed in ${webSrc}/node_modules (scripts/setup.sh runs npm ci there)`);
}
if (!fs.existsSync(path.join(path.dirname(oakink), 'web', 'vendor', 'three.module.js')))
  skip('the web app was built without three.js (run scripts/setup.sh, then cmake again)');

let failures = 0;
function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures++;
}

const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'oakink-browser-'));
let server = null;
let browser = null;

async function main() {
  fs.mkdirSync(out, { recursive: true });
  let repo = args.repo;
  if (!repo) {
    repo = path.join(tmp, 'repo');
    const t0 = Date.now();
    const b = spawnSync(oakink, ['build-repo', '--quick', '--repo', repo], { encoding: 'utf8' });
    if (b.status !== 0) throw new Error(`build-repo --quick failed: ${b.stderr}`);
    console.log(`built a quick repository in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
  }

  server = spawn(oakink, ['serve', '--repo', repo, '--port', '0', '--review', 'browser-test'], { stdio: ['ignore', 'pipe', 'pipe'] });
  let serverErr = '';
  server.stderr.on('data', (d) => { serverErr += d; });
  const base = await new Promise((resolve, reject) => {
    let text = '';
    const timer = setTimeout(() => reject(new Error(`the server did not start: ${text}${serverErr}`)), 20000);
    server.stdout.on('data', (d) => {
      text += d;
      const m = text.match(/oakink serve: (http:\/\/[^/\s]+\/)/);
      if (m) { clearTimeout(timer); resolve(m[1]); }
    });
    server.on('exit', (code) => reject(new Error(`the server exited (${code}): ${serverErr}`)));
  });
  console.log(`server at ${base}`);
  const api = async (p) => (await fetch(base + p.replace(/^\//, ''))).json();

  browser = await puppeteer.launch({
    executablePath: chromium, headless: true,
    args: ['--no-sandbox', '--disable-dev-shm-usage', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--window-size=1280,1000'],
  });
  const errors = [];
  const open = async () => {
    const page = await browser.newPage();
    await page.setViewport({ width: 1280, height: 1000 });
    page.on('console', (m) => { if (m.type() === 'error') errors.push(`${m.text()} (${page.url()})`); });
    page.on('pageerror', (e) => errors.push(`${e.message} (${page.url()})`));
    page.on('requestfailed', (r) => errors.push(`request failed: ${r.url()}`));
    return page;
  };
  const page = await open();
  const go = async (hash) => {
    await page.evaluate(() => { document.body.dataset.ready = '0'; });
    await page.goto(base + hash, { waitUntil: 'load' });
    await page.waitForFunction(() => document.body.dataset.ready === '1', { timeout: 60000 });
  };
  const shot = async (name, p = page) => {
    await new Promise((r) => setTimeout(r, 300));
    await p.screenshot({ path: path.join(out, name), fullPage: true });
  };
  // Pixels of a canvas: how many differ from the background, and the RGBA bytes.
  const pixels = (selector) => page.$eval(selector, (canvas) => {
    const c = document.createElement('canvas');
    c.width = canvas.width;
    c.height = canvas.height;
    const g = c.getContext('2d');
    g.drawImage(canvas, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let foreground = 0;
    for (let i = 0; i < d.length; i += 4)
      if (Math.abs(d[i] - 0xf4) + Math.abs(d[i + 1] - 0xf4) + Math.abs(d[i + 2] - 0xf2) > 30) foreground++;
    return { foreground, total: d.length / 4, bytes: Array.from(d) };
  });
  const changed = (a, b) => {
    let n = 0;
    for (let i = 0; i < a.bytes.length; i += 4)
      if (Math.abs(a.bytes[i] - b.bytes[i]) + Math.abs(a.bytes[i + 1] - b.bytes[i + 1]) + Math.abs(a.bytes[i + 2] - b.bytes[i + 2]) > 30) n++;
    return n;
  };

  // ---- browse: categories, all interactions, filters
  await go('#/');
  const cards = await page.$$eval('.card', (c) => c.length);
  const total = Number(await page.$eval('section.list', (s) => s.dataset.total));
  const info = await api('/api/info');
  check(cards > 0 && total === info.interactions, `browse lists every interaction (${total} of ${info.interactions}, ${cards} cards on the page)`);
  await page.waitForFunction(() => [...document.querySelectorAll('.card img')].slice(0, 6).every((i) => i.complete && i.naturalWidth > 0), { timeout: 60000 });
  await shot('browse.png');
  await page.select('select[name=intent]', 'use');
  await page.waitForFunction((t) => { const s = document.querySelector('section.list'); return s.dataset.loading === '0' && Number(s.dataset.total) < t; }, { timeout: 20000 }, total);
  const intents = await page.$$eval('.card .title b', (b) => b.map((x) => x.textContent));
  const useTotal = Number(await page.$eval('section.list', (s) => s.dataset.total));
  check(intents.length > 0 && intents.every((t) => t === 'use') && useTotal === info.intents.use,
    `the intent filter changes the list (${useTotal} 'use' of ${total})`);
  await page.select('select[name=provenance]', 'transferred');
  await page.waitForFunction((t) => { const s = document.querySelector('section.list'); return s.dataset.loading === '0' && Number(s.dataset.total) < t; }, { timeout: 20000 }, useTotal);
  const both = Number(await page.$eval('section.list', (s) => s.dataset.total));
  const expectBoth = (await api('/api/interactions?intent=use&provenance=transferred&limit=1')).total;
  check(both === expectBoth && both > 0, `intent and provenance filters together (${both})`);
  await shot('browse-filtered.png');

  // ---- category and object
  const category = (await api('/api/categories'))[0].name;
  await go(`#/category/${encodeURIComponent(category)}`);
  check((await page.$$eval('.cat', (c) => c.length)) > 0, `category ${category} lists its objects`);
  await shot('category.png');
  const object = (await api(`/api/objects?category=${encodeURIComponent(category)}`))[0];
  await go(`#/object/${encodeURIComponent(object.id)}`);
  const objectPixels = await pixels('.view3d canvas');
  check(objectPixels.foreground > 0.01 * objectPixels.total, `the object view draws the object (${objectPixels.foreground} of ${objectPixels.total} px)`);
  await shot('object.png');

  // ---- one interaction: object + hand, the hand toggle, colour by contactness
  const synth = (await api('/api/interactions?provenance=synthesised&intent=use&limit=1')).items[0];
  await go(`#/i/${encodeURIComponent(synth.id)}`);
  const withHand = await pixels('#main-view canvas');
  await page.click('#show-hand');
  const withoutHand = await pixels('#main-view canvas');
  check(withoutHand.foreground > 0.05 * withHand.total, `the object is drawn (${withoutHand.foreground} px without the hand)`);
  check(changed(withHand, withoutHand) > 0.01 * withHand.total,
    `the hand is drawn: hiding it changes ${changed(withHand, withoutHand)} px`);
  await page.click('#show-hand');
  // Orbit: dragging turns the view.
  const box = await (await page.$('#main-view canvas')).boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  await page.mouse.move(box.x + box.width / 2 + 140, box.y + box.height / 2 + 30, { steps: 8 });
  await page.mouse.up();
  const turned = await pixels('#main-view canvas');
  check(changed(withHand, turned) > 0.02 * withHand.total, `dragging turns the view (${changed(withHand, turned)} px change)`);
  await shot('interaction-turned.png');
  await page.select('#color-by', 'contact');
  await new Promise((r) => setTimeout(r, 500));
  const byContact = await pixels('#main-view canvas');
  check(changed(turned, byContact) > 0.01 * withHand.total, `colour by contactness repaints the object (${changed(turned, byContact)} px)`);
  await shot('interaction.png');

  // ---- a transfer: source beside it, the path slider to the target
  const transfer = (await api('/api/interactions?provenance=transferred&limit=1')).items[0];
  await go(`#/i/${encodeURIComponent(transfer.id)}`);
  await page.waitForFunction(() => document.querySelector('#path-view')?.dataset.step === '0', { timeout: 60000 });
  const last = Number(await page.$eval('#path-step', (s) => s.max));
  await page.$eval('#path-step', (s, v) => { s.value = String(v); s.dispatchEvent(new Event('input')); }, Math.floor(last / 2));
  await page.waitForFunction((v) => document.querySelector('#path-view').dataset.step === String(v), { timeout: 60000 }, Math.floor(last / 2));
  const middle = await pixels('#path-view canvas');
  check(middle.foreground > 0.03 * middle.total, `a path shape is drawn with its contact (${middle.foreground} px)`);
  await shot('transfer-path-middle.png');
  await page.$eval('#path-step', (s, v) => { s.value = String(v); s.dispatchEvent(new Event('input')); }, last);
  await page.waitForFunction((v) => document.querySelector('#path-view').dataset.step === String(v), { timeout: 60000 }, last);
  const label = await page.$eval('#path-label', (l) => l.textContent);
  check(/target/.test(label), `the slider reaches the target (${label})`);
  const source = await pixels('#source-view canvas');
  check(source.foreground > 0.03 * source.total, `the source grasp is drawn beside it (${source.foreground} px)`);
  await shot('transfer.png');

  // ---- a handover pair: both hands
  const pairs = await api('/api/handover-pairs');
  if (pairs.length) {
    await go(`#/i/${encodeURIComponent(pairs[0].giver)}`);
    const two = await pixels('#main-view canvas');
    await page.click('#show-hand');
    const none = await pixels('#main-view canvas');
    check(changed(two, none) > 0.01 * two.total, `a handover shows its hands (${changed(two, none)} px are hands)`);
    await page.click('#show-hand');
    await shot('handover.png');
  }

  // ---- heat maps
  await go('#/heat');
  check((await page.$$eval('.heat-category', (s) => s.length)) > 0, 'heat maps per category');
  await page.waitForFunction(() => [...document.querySelectorAll('.heat-category img')].every((i) => i.complete && i.naturalWidth > 0), { timeout: 60000 });
  await shot('heatmaps.png');
  await go(`#/heat/${encodeURIComponent(synth.object_id)}`);
  const heatPixels = await pixels('#heat-view canvas');
  check(heatPixels.foreground > 0.05 * heatPixels.total, `the interactive heat map draws (${heatPixels.foreground} px)`);
  await page.select('#heat-intent', 'use');
  await page.waitForFunction(() => /interactions with contact/.test(document.querySelector('#heat-note').textContent), { timeout: 20000 });
  await shot('heatmap-object.png');

  // ---- review: answer 4 and accept from the keyboard; a second tab sees both
  await go('#/review');
  const reviewed = await page.evaluate(() => document.body.dataset.reviewId);
  check(!!reviewed, `the review shows a grasp (${reviewed})`);
  await page.waitForFunction(() => document.querySelector('#review-views').complete, { timeout: 60000 });
  await new Promise((r) => setTimeout(r, 800));
  const reviewPixels = await pixels('#review-view canvas');
  check(reviewPixels.foreground > 0.05 * reviewPixels.total, `the review's 3D view draws (${reviewPixels.foreground} px)`);
  await shot('review.png');
  await page.keyboard.press('a');
  await page.waitForFunction(() => /accepted/.test(document.querySelector('#review-message').textContent), { timeout: 20000 });
  await page.keyboard.press('4');
  await page.waitForFunction((id) => document.body.dataset.reviewId !== id, { timeout: 20000 }, reviewed);
  const stored = await api(`/api/interaction?id=${encodeURIComponent(reviewed)}`);
  check(stored.survey_ratings.some((r) => r.reviewer === 'browser-test' && r.score === 4), 'the rating 4 is stored in the repository');
  check(stored.review_votes.some((v) => v.reviewer === 'browser-test' && v.accept), 'the accept vote is stored in the repository');
  await shot('review-after-vote.png');
  const tab = await open();
  await tab.setViewport({ width: 1280, height: 1000 });
  await tab.goto(`${base}#/i/${encodeURIComponent(reviewed)}`, { waitUntil: 'load' });
  await tab.waitForFunction(() => document.body.dataset.ready === '1', { timeout: 60000 });
  const seen = await tab.$eval('.provenance', (p) => p.textContent);
  check(/browser-test 4/.test(seen) && /browser-test ✓/.test(seen), 'a second tab sees the rating and the vote');
  await tab.goto(`${base}#/review`, { waitUntil: 'load' });
  await tab.waitForFunction(() => document.body.dataset.ready === '1', { timeout: 60000 });
  const summary = await tab.$eval('#review-summary', (t) => t.textContent);
  check(/4\.00/.test(summary), `the second tab's summary counts it (${summary.replace(/\s+/g, ' ').slice(0, 120)})`);
  await shot('review-second-tab.png', tab);

  check(errors.length === 0, `no console errors${errors.length ? ': ' + errors.join(' | ') : ''}`);
}

let code = 0;
try {
  await main();
  code = failures ? 1 : 0;
} catch (e) {
  console.log(`FAIL ${e.stack || e}`);
  code = 1;
}
if (browser) await browser.close();
if (server) server.kill('SIGTERM');
if (code === 0) fs.rmSync(tmp, { recursive: true, force: true });
else console.log(`kept ${tmp}`);
console.log(code === 0 ? `passed; screenshots in ${out}` : `${failures} check(s) failed; screenshots in ${out}`);
process.exit(code);
