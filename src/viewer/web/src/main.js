// motopt view's page: reads window.MOTOPT_VIEW (src/viewer/README.md), builds the scene, the
// controls and the charts in document.body, and exposes the test hooks as window.motoptViewer.
import './style.css';
import { validate, caseColor } from './data.js';
import { SceneView } from './scene.js';
import { Charts } from './charts.js';

const hooks = {
  ready: false, errors: [],
  seek: () => 0, play: () => {}, pause: () => {}, time: () => 0, project: () => null,
};
window.motoptViewer = hooks;

// Every console error and uncaught exception, as text (the headless test fails on any).
const consoleError = console.error.bind(console);
console.error = (...args) => { hooks.errors.push(args.map(String).join(' ')); consoleError(...args); };
window.addEventListener('error', (e) => hooks.errors.push(`uncaught: ${e.message} (${e.filename}:${e.lineno})`));
window.addEventListener('unhandledrejection', (e) => hooks.errors.push(`unhandled rejection: ${e.reason}`));

function el(tag, props = {}, ...children) {
  const e = document.createElement(tag);
  Object.assign(e, props);
  e.append(...children);
  return e;
}

function fmt(x, digits) { return x === null || x === undefined ? '–' : Number(x).toFixed(digits); }

function start() {
  const view = window.MOTOPT_VIEW;
  validate(view);
  const cases = view.cases;
  const tmax = Math.max(...cases.map((c) => c.tf));
  const t0 = cases[0].frames.t;
  const step = t0.length > 1 ? t0[1] - t0[0] : (cases[0].frames.rate ? 1 / cases[0].frames.rate : tmax / 100);

  const root = el('div', { id: 'motopt-view' });
  document.body.append(root);
  if (view.title) document.title = `motopt view · ${view.title}`;
  root.append(el('h1', {}, view.title || 'motopt view'));

  const legend = el('div', { className: 'mv-legend' });
  cases.forEach((c, i) => {
    const meta = `${c.status || ''}${c.ipopt_status ? ' (' + c.ipopt_status + ')' : ''} · energy ${fmt(c.energy, 3)} J · `
      + `objective ${fmt(c.objective, 4)} · ${c.iterations ?? '–'} iterations · tf ${fmt(c.tf, 3)} s`;
    legend.append(el('span', { className: 'mv-case' },
      el('span', { className: 'mv-swatch', style: `background:${caseColor(i)}` }),
      el('span', {}, c.label || `case ${c.key}`), el('span', { className: 'mv-meta' }, meta)));
  });
  root.append(legend);

  const stage = el('div', { className: 'mv-stage' });
  root.append(stage);
  const scene = new SceneView(stage, view);
  stage.append(el('div', { className: 'mv-help' },
    'space play/pause · ←/→ step · Home/End · drag: orbit, wheel: zoom, right-drag: pan · click a chart to seek'));
  stage.append(el('div', { className: 'mv-overlay-key' },
    `${cases.length > 1 ? `case ${cases[0].key} solid, the others ghosted in their colour · ` : ''}`
    + 'sole: grey rectangle, CoP: line on it · foot path: dashed, dots at the constraint instants · targets: orange'));

  // Controls: play/pause, time, slider with the constraint instants as ticks, speed, layout.
  const play = el('button', { className: 'mv-play', type: 'button', textContent: '▶ play' });
  const time = el('span', { className: 'mv-time' });
  const slider = el('input', { type: 'range', min: 0, max: tmax, step: 'any', value: 0 });
  slider.setAttribute('aria-label', 'time');
  const ticks = el('div', { className: 'mv-ticks' });
  const row = 8 / cases.length;   // one row of ticks per case, in its colour
  cases.forEach((c, i) => {
    for (const ti of c.instants || []) {
      ticks.append(el('span', { style: `left:${(100 * ti) / (tmax || 1)}%;top:${i * row}px;height:${Math.max(row, 2)}px;`
        + `background:${caseColor(i)}`, title: `case ${c.key}: constraint instant t = ${ti.toFixed(3)} s` }));
    }
  });
  const speed = el('select', { title: 'playback speed' });
  for (const s of [0.1, 0.25, 0.5, 1, 2]) speed.add(new Option(`${s}×`, s, false, s === 1));
  const controls = el('div', { className: 'mv-controls' }, play, time, el('div', { className: 'mv-slider' }, slider, ticks),
    el('label', {}, 'speed ', speed));
  let layoutButton = null;
  if (cases.length > 1) {
    layoutButton = el('button', { type: 'button', textContent: 'side by side' });
    layoutButton.addEventListener('click', () => {
      scene.layout(scene.mode === 'overlay' ? 'side' : 'overlay');
      layoutButton.textContent = scene.mode === 'overlay' ? 'side by side' : 'overlay';
      layoutButton.blur();
      scene.render();
    });
    controls.append(layoutButton);
  }
  root.append(controls);

  const chartBox = el('div', { className: 'mv-charts', id: 'motopt-charts' });
  root.append(chartBox);

  let t = 0, playing = false, last = null;
  const charts = new Charts(chartBox, view, (tt) => seek(tt));

  function show() {
    scene.setTime(t);
    scene.render();
    charts.setTime(t);
    slider.value = t;
    const held = cases.filter((c) => t > c.tf).map((c) => c.key);
    time.textContent = `t = ${t.toFixed(3)} s / ${tmax.toFixed(3)} s${held.length ? ` (case ${held.join(', ')} held)` : ''}`;
  }
  function seek(tt) {
    t = Math.min(Math.max(Number(tt) || 0, 0), tmax);
    show();
    return t;
  }
  function tick(now) {
    if (!playing) return;
    if (last !== null) {
      t += ((now - last) / 1000) * Number(speed.value);
      if (t > tmax) t = 0;   // loop
    }
    last = now;
    show();
    requestAnimationFrame(tick);
  }
  function setPlaying(on) {
    if (on === playing) return;
    playing = on;
    play.textContent = on ? '❚❚ pause' : '▶ play';
    if (on) { if (t >= tmax) t = 0; last = null; requestAnimationFrame(tick); }
  }

  play.addEventListener('click', () => { setPlaying(!playing); play.blur(); });
  slider.addEventListener('input', () => { setPlaying(false); seek(slider.value); });
  speed.addEventListener('change', () => speed.blur());
  document.addEventListener('keydown', (e) => {
    if (e.target instanceof HTMLSelectElement || e.ctrlKey || e.metaKey || e.altKey) return;
    const k = e.key;
    if (k === ' ') setPlaying(!playing);
    else if (k === 'ArrowRight' || k === 'ArrowLeft') { setPlaying(false); seek(Math.round(t / step + (k === 'ArrowRight' ? 1 : -1)) * step); }
    else if (k === 'Home') { setPlaying(false); seek(0); }
    else if (k === 'End') { setPlaying(false); seek(tmax); }
    else return;
    e.preventDefault();
  });

  Object.assign(hooks, {
    seek, time: () => t,
    play: () => setPlaying(true), pause: () => setPlaying(false),
    project: (ci, link) => scene.project(ci, link),
  });
  show();
  requestAnimationFrame(() => requestAnimationFrame(() => { hooks.ready = true; }));
}

try {
  start();
} catch (err) {
  console.error(String(err && err.message ? err.message : err));
  document.body.append(el('div', { className: 'mv-error' }, `motopt view: ${err && err.message ? err.message : err}`));
}
