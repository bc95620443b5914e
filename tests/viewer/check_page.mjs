// node tests/viewer/check_page.mjs HTML_FILE [--out-dir DIR] [--chromium PATH]
//
// Opens a page written by `motopt view` in headless Chromium (Debian's /usr/bin/chromium, driven
// by playwright-core from src/viewer/web/node_modules) and checks it works offline and draws:
//   - no console error, page error, failed request, and no request but the file and data: URLs;
//   - window.motoptViewer.ready; seek() and time() agree;
//   - at 0.25·tf and 0.75·tf of case 0: the robot is drawn (non-background pixels in the box from
//     the support link to the waist link), the free foot's region differs between the two
//     screenshots while the support foot's region barely does, the chart cursors follow the
//     clock, and every chart canvas has something drawn.
// Prints what it measured; exit 0 when all holds, 1 on a failed check, 2 on bad usage.
// Screenshots (scene_t025.png, scene_t075.png, page.png) go to --out-dir when given.
import { createRequire } from 'node:module';
import { mkdtempSync, mkdirSync, rmSync, writeFileSync, existsSync, statSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const web = join(here, '..', '..', 'src', 'viewer', 'web');
const require = createRequire(join(web, 'package.json'));   // the packages of src/viewer/web (npm ci there)

function usage(msg) {
  console.error(`check_page: ${msg}\nusage: node tests/viewer/check_page.mjs HTML_FILE [--out-dir DIR] [--chromium PATH]`);
  process.exit(2);
}
const args = process.argv.slice(2);
let file = null, outDir = null, chromiumPath = process.env.CHROMIUM || '/usr/bin/chromium';
for (let i = 0; i < args.length; ++i) {
  if (args[i] === '--out-dir') outDir = args[++i] ?? usage('--out-dir needs a folder');
  else if (args[i] === '--chromium') chromiumPath = args[++i] ?? usage('--chromium needs a path');
  else if (args[i].startsWith('--')) usage(`unknown option ${args[i]}`);
  else if (file === null) file = args[i];
  else usage(`one HTML file, got a second: ${args[i]}`);
}
if (!file) usage('give the HTML file');
if (!existsSync(file) || !statSync(file).isFile()) usage(`${file}: no such file`);
if (!existsSync(chromiumPath)) usage(`${chromiumPath}: no Chromium there (apt-get install chromium, or --chromium PATH)`);
let chromium, PNG;
try {
  ({ chromium } = require('playwright-core'));
  ({ PNG } = require('pngjs'));
} catch (e) {
  usage(`playwright-core and pngjs not found: run npm ci in ${web} (${e.message})`);
}

const failures = [];
function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures.push(what);
  return ok;
}

const BG_DIFF = 60;    // sum of |ΔR| + |ΔG| + |ΔB| above which a pixel is "not background" / "changed"

function pixelAt(img, x, y) { const k = 4 * (y * img.width + x); return [img.data[k], img.data[k + 1], img.data[k + 2]]; }
function dist(a, b) { return Math.abs(a[0] - b[0]) + Math.abs(a[1] - b[1]) + Math.abs(a[2] - b[2]); }
function clampBox(b, img) {
  const x0 = Math.max(0, Math.floor(b.x0)), y0 = Math.max(0, Math.floor(b.y0));
  const x1 = Math.min(img.width, Math.ceil(b.x1)), y1 = Math.min(img.height, Math.ceil(b.y1));
  return { x0, y0, x1: Math.max(x0, x1), y1: Math.max(y0, y1) };
}
function area(b) { return (b.x1 - b.x0) * (b.y1 - b.y0); }
function boxText(b) { return `[${b.x0},${b.x1})×[${b.y0},${b.y1})`; }
function around(points, pad) {
  return { x0: Math.min(...points.map((p) => p.x)) - pad, x1: Math.max(...points.map((p) => p.x)) + pad,
    y0: Math.min(...points.map((p) => p.y)) - pad, y1: Math.max(...points.map((p) => p.y)) + pad };
}
function overlap(a, b) { return a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1; }
function countIn(box, pred) {
  let n = 0;
  for (let y = box.y0; y < box.y1; ++y) for (let x = box.x0; x < box.x1; ++x) if (pred(x, y)) ++n;
  return n;
}

const userDir = mkdtempSync(join(tmpdir(), 'motopt-view-check-'));
const url = pathToFileURL(resolve(file)).href;
const watchdog = setTimeout(() => { console.error('check_page: FAIL: no answer within 60 s'); process.exit(1); }, 60000);
let context = null;
try {
  context = await chromium.launchPersistentContext(userDir, {
    executablePath: chromiumPath, headless: true,
    viewport: { width: 1280, height: 900 }, deviceScaleFactor: 1,
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
      '--disable-component-update', '--disable-sync', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
  });
  const problems = [], requests = [];
  context.on('request', (r) => requests.push(r.url()));
  context.on('requestfailed', (r) => problems.push(`request failed: ${r.url()} (${r.failure()?.errorText})`));
  const page = context.pages()[0] || await context.newPage();
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console error: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));

  const started = Date.now();
  await page.goto(url, { waitUntil: 'load' });
  const ready = await page.waitForFunction(() => window.motoptViewer && (window.motoptViewer.ready || window.motoptViewer.errors.length),
    null, { timeout: 15000 }).then(() => page.evaluate(() => window.motoptViewer.ready), () => false);
  const pageErrors = await page.evaluate(() => (window.motoptViewer ? window.motoptViewer.errors : ['no window.motoptViewer']));
  check(ready, `motoptViewer.ready (${Date.now() - started} ms after opening)`);
  if (!ready) throw new Error(`the page never became ready: ${[...pageErrors, ...problems].join('; ') || 'no error reported'}`);

  const info = await page.evaluate(() => {
    const c = window.MOTOPT_VIEW.cases[0];
    const root = c.links.find((l) => l.parent === null);
    const cs = window.MOTOPT_VIEW.cases;
    const charts = (c.joints.length ? 2 : 0) + 4 + (cs.some((k) => Array.isArray(k.series.power)) ? 1 : 0)
      + (cs.some((k) => k.convergence && k.convergence.iter && k.convergence.iter.length) ? 4 : 0);
    return { tf: c.tf, n: cs.length, charts, support: c.sole ? c.sole.link : null,
      waist: root ? root.name : null, foot: c.feet && c.feet.length ? c.feet[0].link : null };
  });
  console.log(`case 0: tf ${info.tf} s, ${info.n} case(s), support link ${info.support}, waist ${info.waist}, free foot ${info.foot}`);
  if (!info.support || !info.waist || !info.foot) throw new Error('case 0 needs a sole, a root link and a constrained foot for these checks');

  const canvas = await page.$('#motopt-scene');
  if (!canvas) throw new Error('no #motopt-scene canvas');
  const shots = [];
  for (const frac of [0.25, 0.75]) {
    const want = frac * info.tf;
    const got = await page.evaluate((t) => { const v = window.motoptViewer; v.pause(); v.seek(t); return v.time(); }, want);
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
    check(Math.abs(got - want) < 1e-9, `seek(${want.toFixed(4)}) → time() ${got.toFixed(4)}`);
    const at = await page.evaluate(({ s, w, f }) => {
      const v = window.motoptViewer;
      const cur = document.querySelector('.mv-cursor');
      return { support: v.project(0, s), waist: v.project(0, w), foot: v.project(0, f), cursor: cur ? parseFloat(cur.style.left) : NaN };
    }, { s: info.support, w: info.waist, f: info.foot });
    const png = await canvas.screenshot();
    if (outDir) { mkdirSync(outDir, { recursive: true }); writeFileSync(join(outDir, `scene_t${String(frac * 100).padStart(3, '0')}.png`), png); }
    shots.push({ t: want, at, img: PNG.sync.read(png) });
    console.log(`t = ${want.toFixed(3)} s: support (${at.support.x.toFixed(0)}, ${at.support.y.toFixed(0)}) px, waist (${at.waist.x.toFixed(0)}, ${at.waist.y.toFixed(0)}), foot (${at.foot.x.toFixed(0)}, ${at.foot.y.toFixed(0)}), chart cursor ${at.cursor.toFixed(1)} px`);
  }
  const [A, B] = shots;
  const img = A.img;
  const corners = [[0, 0], [img.width - 1, 0], [0, img.height - 1], [img.width - 1, img.height - 1]].map(([x, y]) => pixelAt(img, x, y));
  const bg = corners.find((c) => corners.filter((d) => dist(c, d) < 10).length >= 3) || corners[0];
  console.log(`canvas ${img.width}×${img.height} px, background rgb(${bg.join(', ')})`);

  // Regions scale with the leg as drawn: L = the support link's origin to the waist's, in px.
  const L = Math.hypot(A.at.waist.x - A.at.support.x, A.at.waist.y - A.at.support.y);
  console.log(`leg on screen L = ${L.toFixed(0)} px`);
  check(L >= 80, `the robot is large enough on screen to judge (L = ${L.toFixed(0)} px, need ≥ 80)`);
  for (const s of shots) {   // the robot is drawn: from the support foot up to the waist
    const box = clampBox(around([s.at.support, s.at.waist], 0.1 * L), s.img);
    const n = countIn(box, (x, y) => dist(pixelAt(s.img, x, y), bg) > BG_DIFF);
    check(area(box) > 0 && n >= 1500 && n / area(box) >= 0.15,
      `robot drawn at t = ${s.t.toFixed(3)} s: ${n} of ${area(box)} px (${(100 * n / Math.max(area(box), 1)).toFixed(1)}%) in ${boxText(box)} are not background (need ≥ 1500 and ≥ 15%)`);
  }
  const changed = (x, y) => dist(pixelAt(A.img, x, y), pixelAt(B.img, x, y)) > BG_DIFF;
  // The free foot's origin at both instants (seen from the side at 0.25·tf it is near the support
  // shin, which stays: "a lot" is relative to the support foot's region, with a floor); the support
  // ankle down to its sole (screen y grows downwards).
  const footBox = clampBox(around([A.at.foot, B.at.foot], 0.12 * L), img);
  const sp = A.at.support;
  const supportBox = clampBox({ x0: sp.x - 0.12 * L, x1: sp.x + 0.12 * L, y0: sp.y - 0.04 * L, y1: sp.y + 0.2 * L }, img);
  check(!overlap(footBox, supportBox), `free-foot region ${boxText(footBox)} and support-foot region ${boxText(supportBox)} do not overlap`);
  const nf = countIn(footBox, changed), ns = countIn(supportBox, changed);
  const ff = nf / Math.max(area(footBox), 1), fs = ns / Math.max(area(supportBox), 1);
  const robotAtSupport = countIn(supportBox, (x, y) => dist(pixelAt(A.img, x, y), bg) > BG_DIFF);
  check(robotAtSupport / Math.max(area(supportBox), 1) >= 0.2,
    `the support foot is drawn: ${robotAtSupport} of ${area(supportBox)} px not background (need ≥ 20%)`);
  check(ns / Math.max(area(supportBox), 1) <= 0.05,
    `the support foot stays: ${ns} of ${area(supportBox)} px (${(100 * fs).toFixed(1)}%) changed around it (need ≤ 5%)`);
  check(nf >= 300 && ff >= 0.05 && ff >= 10 * fs,
    `the free foot moves: ${nf} of ${area(footBox)} px (${(100 * ff).toFixed(1)}%) changed around it (need ≥ 300 px, ≥ 5% and ≥ 10× the support foot's ${(100 * fs).toFixed(1)}%)`);
  check(B.at.cursor > A.at.cursor + 5, `the chart cursor follows the clock: ${A.at.cursor.toFixed(1)} → ${B.at.cursor.toFixed(1)} px`);

  // A chart is drawn when its canvas holds pixels of the case colours (the legend's swatches),
  // not only the axes and grid.
  const charts = await page.evaluate(() => {
    const colours = [...document.querySelectorAll('.mv-legend .mv-swatch')]
      .map((e) => getComputedStyle(e).backgroundColor.match(/\d+/g).slice(0, 3).map(Number));
    return [...document.querySelectorAll('#motopt-charts .mv-chart')].map((div) => {
      const cv = div.querySelector('canvas');
      const title = div.querySelector('h2')?.firstChild?.textContent || '?';
      if (!cv || !cv.width) return { title, drawn: 0, total: 0 };
      const d = cv.getContext('2d').getImageData(0, 0, cv.width, cv.height).data;
      let drawn = 0;
      for (let k = 0; k < d.length; k += 4) {
        if (d[k + 3] > 128 && colours.some((c) => Math.abs(d[k] - c[0]) + Math.abs(d[k + 1] - c[1]) + Math.abs(d[k + 2] - c[2]) < 40)) ++drawn;
      }
      return { title, drawn, total: cv.width * cv.height };
    });
  });
  check(charts.length === info.charts, `${charts.length} charts, expected ${info.charts} (q, u, CoP x, CoP y, force, moment; power; objective, inf_pr, inf_du, mu)`);
  for (const c of charts) check(c.drawn >= 300, `chart "${c.title}": ${c.drawn} of ${c.total} canvas px in the case colours (need ≥ 300)`);

  if (outDir) {
    writeFileSync(join(outDir, 'page.png'), await page.screenshot({ fullPage: true }));
    console.log(`screenshots in ${outDir}`);
  }
  const errs = await page.evaluate(() => window.motoptViewer.errors);
  const others = requests.filter((r) => r !== url && !r.startsWith('data:'));
  check(others.length === 0, `requests: ${requests.length} (the file and ${requests.length - 1 - others.length} data: URLs)${others.length ? '; others: ' + others.join(', ') : ''}`);
  check(problems.length === 0 && errs.length === 0, `console/page errors and failed requests: ${problems.length + errs.length}${[...problems, ...errs].map((p) => '\n       ' + p).join('')}`);
} catch (e) {
  check(false, e.message);
} finally {
  if (context) await context.close().catch(() => {});
  rmSync(userDir, { recursive: true, force: true });
  clearTimeout(watchdog);
}
if (failures.length) {
  console.error(`check_page: FAIL: ${failures.length} check(s) failed: ${failures[0]}${failures.length > 1 ? ' …' : ''}`);
  process.exit(1);
}
console.log('check_page: all checks passed');
