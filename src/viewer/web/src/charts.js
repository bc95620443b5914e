// The time-series charts under the scene (uPlot), one line per case in the case's colour, and
// the solver's convergence log. Time charts show the clock as a cursor line and seek on click/drag.
import uPlot from 'uplot';
import { caseColor } from './data.js';

const DEG = 180 / Math.PI;
const DASH = [undefined, [7, 4], [2, 3]];   // x, y, z components of the base wrench

/// Ticks at powers of ten (at most ~6) for a log axis.
function decades(u, axis, min, max) {
  const a = Math.floor(Math.log10(min) + 1e-9), b = Math.ceil(Math.log10(max) - 1e-9);
  const every = Math.max(1, Math.ceil((b - a) / 6)), out = [];
  for (let e = a; e <= b; e += every) out.push(10 ** e);
  return out;
}

function sci(v) { if (v === null || v === undefined) return ''; return v >= 0.01 && v < 1e4 ? String(+v.toPrecision(3)) : v.toExponential(0).replace('e+', 'e'); }

/// Series from several cases on one x axis: the sorted union of their x values, gaps as null.
function align(xs, ys) {
  const keys = new Map();
  xs.forEach((x) => x.forEach((v) => keys.set(Math.round(v * 1e9), v)));
  const x = [...keys.values()].sort((a, b) => a - b);
  const at = new Map(x.map((v, i) => [Math.round(v * 1e9), i]));
  const out = ys.map((y, s) => {
    const col = new Array(x.length).fill(null);
    const xi = xs[s];
    for (let i = 0; i < y.length; ++i) col[at.get(Math.round(xi[i] * 1e9))] = y[i];
    return col;
  });
  return [x, ...out];
}

function el(tag, text, cls) {
  const e = document.createElement(tag);
  e.textContent = text;
  if (cls) e.className = cls;
  return e;
}

export class Charts {
  /// onSeek(t) is called when the user clicks or drags on a time chart.
  constructor(container, view, onSeek) {
    this.view = view; this.onSeek = onSeek; this.container = container;
    this.plots = [];   // {u, time: bool, cursor: div}
    this.t = 0;
    const cases = view.cases;
    const joints = [...new Set(cases.flatMap((c) => c.joints))];
    this.joint = joints.length ? this.defaultJoint(cases[0]) : null;

    const picker = document.createElement('select');
    picker.className = 'mv-joint';
    picker.title = 'the joint shown in the q and u charts';
    for (const j of joints) picker.add(new Option(j, j, false, j === this.joint));
    picker.addEventListener('change', () => { this.joint = picker.value; this.refreshJoint(); });
    this.picker = picker;

    const ts = cases.map((c) => c.frames.t);
    const jointCol = (rows, c, scale) => {
      const k = c.joints.indexOf(this.joint);
      return rows.map((r) => (k < 0 ? null : r[k] * scale));
    };
    this.jointData = {
      q: () => align(ts, cases.map((c) => jointCol(c.series.q, c, DEG))),
      u: () => align(ts, cases.map((c) => jointCol(c.series.u, c, 1))),
    };
    if (joints.length) {
      this.qPlot = this.timeChart('q (deg)', this.jointData.q(), this.caseSeries(), picker);
      this.uPlot = this.timeChart('u (N·m)', this.jointData.u(), this.caseSeries(), '(the same joint)');
    }

    // No CoP where f_z = 0: leave those gaps open when every case samples the same times
    // (otherwise the union of their times puts gaps between any two cases' samples).
    const longest = ts.reduce((a, b) => (b.length > a.length ? b : a));
    const shared = ts.every((x) => x.every((v, i) => Math.abs(v - longest[i]) < 1e-9));
    for (const [axis, name] of [[0, 'x'], [1, 'y']]) {   // CoP against each case's sole bounds
      const xs = [...ts], ys = cases.map((c) => c.series.cop.map((r) => r[axis]));
      const series = this.caseSeries().map((s) => ({ ...s, spanGaps: !shared }));
      cases.forEach((c, i) => {
        if (!c.sole) return;
        for (const v of name === 'x' ? c.sole.x : c.sole.y) {
          xs.push(c.frames.t); ys.push(c.frames.t.map(() => v));
          series.push({ label: `sole ${name} bound · case ${c.key}`, stroke: caseColor(i), dash: [4, 4], width: 1, points: { show: false } });
        }
      });
      this.timeChart(`CoP ${name} (m) and the sole's bounds (dashed)`, align(xs, ys), series);
    }

    for (const [off, title] of [[3, 'base force (N): x solid, y dashed, z dotted'], [0, 'base moment at the support-frame origin (N·m): x solid, y dashed, z dotted']]) {
      const xs = [], ys = [], series = [];
      cases.forEach((c, i) => {
        for (let k = 0; k < 3; ++k) {
          xs.push(c.frames.t); ys.push(c.series.base_wrench.map((r) => r[off + k]));
          series.push({ label: `${'xyz'[k]} · case ${c.key}`, stroke: caseColor(i), dash: DASH[k], width: 1.5, points: { show: false } });
        }
      });
      this.timeChart(title, align(xs, ys), series);
    }

    const withPower = cases.map((c, i) => [c, i]).filter(([c]) => Array.isArray(c.series.power));
    if (withPower.length) {
      this.timeChart('energy rate φ (W)', align(withPower.map(([c]) => c.frames.t), withPower.map(([c]) => c.series.power)),
        withPower.map(([c, i]) => this.oneSeries(c, i)));
    }

    const conv = cases.map((c) => c.convergence).filter((v) => v && Array.isArray(v.iter) && v.iter.length);
    if (conv.length) {
      const withConv = cases.map((c, i) => [c, i]).filter(([c]) => c.convergence && c.convergence.iter && c.convergence.iter.length);
      for (const key of ['objective', 'inf_pr', 'inf_du', 'mu']) {
        const ys = withConv.map(([c]) => c.convergence[key]);
        const positive = ys.every((y) => y.every((v) => v === null || v > 0));
        const log = key !== 'objective' || positive;
        const data = align(withConv.map(([c]) => c.convergence.iter), ys.map((y) => y.map((v) => (log && !(v > 0) ? null : v))));
        this.iterChart(`${key} against the Ipopt iteration${log ? ' (log)' : ''}`, data,
          withConv.map(([c, i]) => this.oneSeries(c, i)), log);
      }
    }
  }

  defaultJoint(c) {   // the joint that moves most in case 0
    let best = c.joints[0], range = -1;
    c.joints.forEach((j, k) => {
      let lo = Infinity, hi = -Infinity;
      for (const r of c.series.q) { lo = Math.min(lo, r[k]); hi = Math.max(hi, r[k]); }
      if (hi - lo > range) { range = hi - lo; best = j; }
    });
    return best;
  }

  oneSeries(c, i) { return { label: `case ${c.key}`, stroke: caseColor(i), width: 1.5, points: { show: false } }; }

  caseSeries() { return this.view.cases.map((c, i) => this.oneSeries(c, i)); }

  frame(title, extra, cls) {
    const div = document.createElement('div');
    div.className = 'mv-chart' + (cls ? ' ' + cls : '');
    const h = document.createElement('h2');
    h.append(el('span', title));
    if (extra) h.append(typeof extra === 'string' ? el('span', extra, 'mv-note') : extra);
    div.append(h);
    this.container.append(div);
    return div;
  }

  make(div, data, series, scales, axes) {
    const width = Math.max(div.clientWidth - 12, 200);
    const u = new uPlot({
      width, height: 170, series: [{}, ...series.map((s) => ({ spanGaps: true, ...s }))],   // gaps: the union of several cases' x
      scales, axes, legend: { show: false },
      cursor: { drag: { x: false, y: false, setScale: false }, points: { show: false } },
    }, data, div);
    new ResizeObserver(() => {
      const w = Math.max(div.clientWidth - 12, 200);
      if (Math.abs(w - u.width) > 1) { u.setSize({ width: w, height: 170 }); this.placeCursors(); }
    }).observe(div);
    return u;
  }

  timeChart(title, data, series, extra) {
    const div = this.frame(title, extra);
    const u = this.make(div, data, series, { x: { time: false } },
      [{ label: 't (s)', size: 34, labelSize: 14 }, { size: 56 }]);
    const cursor = document.createElement('div');
    cursor.className = 'mv-cursor';
    u.over.append(cursor);
    let dragging = false;
    const seek = (e) => {
      const r = u.over.getBoundingClientRect();
      this.onSeek(u.posToVal(Math.min(Math.max(e.clientX - r.left, 0), r.width), 'x'));
    };
    u.over.addEventListener('mousedown', (e) => { dragging = true; seek(e); e.preventDefault(); });
    window.addEventListener('mousemove', (e) => { if (dragging) seek(e); });
    window.addEventListener('mouseup', () => { dragging = false; });
    const p = { u, cursor, time: true };
    this.plots.push(p);
    this.placeCursor(p);
    return u;
  }

  iterChart(title, data, series, log) {
    const div = this.frame(title, null, 'mv-iter');
    const yAxis = log ? { size: 56, splits: decades, values: (u, vs) => vs.map(sci) } : { size: 56 };
    const u = this.make(div, data, series, { x: { time: false }, y: log ? { distr: 3, log: 10 } : {} },
      [{ label: 'iteration', size: 34, labelSize: 14 }, yAxis]);
    this.plots.push({ u, time: false });
  }

  refreshJoint() {
    this.qPlot.setData(this.jointData.q());
    this.uPlot.setData(this.jointData.u());
  }

  placeCursor(p) {
    const x = p.u.valToPos(this.t, 'x');
    p.cursor.style.left = `${x}px`;
    p.cursor.style.display = Number.isFinite(x) ? '' : 'none';
  }

  placeCursors() { for (const p of this.plots) if (p.time) this.placeCursor(p); }

  setTime(t) { this.t = t; this.placeCursors(); }
}
