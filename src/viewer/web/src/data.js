// The MOTOPT_VIEW object (src/viewer/README.md, format "motopt-view" v1): checks its shape once,
// so the drawing code can trust it, and samples a case at any time of the shared clock.

export const PALETTE = ['#1f6fb4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#17becf', '#8c564b', '#e377c2'];

export function caseColor(i) { return PALETTE[i % PALETTE.length]; }

function fail(path, problem) { throw new Error(`MOTOPT_VIEW: ${path}: ${problem}`); }

function isNum(x) { return typeof x === 'number' && Number.isFinite(x); }

function checkRows(path, rows, n, width, nullable = false) {
  if (!Array.isArray(rows) || rows.length !== n) fail(path, `expected ${n} rows`);
  for (let i = 0; i < n; ++i) {
    const r = rows[i];
    if (!Array.isArray(r) || r.length !== width) fail(`${path}[${i}]`, `expected ${width} numbers`);
    for (let k = 0; k < width; ++k) {
      if (!isNum(r[k]) && !(nullable && r[k] === null)) fail(`${path}[${i}][${k}]`, 'not a finite number');
    }
  }
}

/// Throws an Error naming the first key that breaks the contract.
export function validate(view) {
  if (!view || typeof view !== 'object') fail('', 'missing (no window.MOTOPT_VIEW)');
  if (view.format !== 'motopt-view') fail('format', `expected "motopt-view", got ${JSON.stringify(view.format)}`);
  if (view.version !== 1) fail('version', `expected 1, got ${JSON.stringify(view.version)} (this page reads version 1)`);
  if (!Array.isArray(view.cases) || view.cases.length === 0) fail('cases', 'expected at least one case');
  view.cases.forEach((c, ci) => {
    const p = `cases[${ci}]`;
    if (!isNum(c.tf) || c.tf < 0) fail(`${p}.tf`, 'not a finite duration');
    if (!Array.isArray(c.joints)) fail(`${p}.joints`, 'not an array');
    if (!Array.isArray(c.links) || c.links.length === 0) fail(`${p}.links`, 'expected at least one link');
    c.links.forEach((l, li) => {
      if (typeof l.name !== 'string') fail(`${p}.links[${li}].name`, 'not a string');
      if (!Array.isArray(l.visuals)) fail(`${p}.links[${li}].visuals`, 'not an array');
    });
    const f = c.frames;
    if (!f || !Array.isArray(f.t) || f.t.length === 0) fail(`${p}.frames.t`, 'expected at least one sample');
    const n = f.t.length;
    for (let i = 0; i < n; ++i) {
      if (!isNum(f.t[i]) || (i > 0 && !(f.t[i] > f.t[i - 1]))) fail(`${p}.frames.t[${i}]`, 'not finite and increasing');
    }
    checkRows(`${p}.frames.link_poses`, f.link_poses, n, 7 * c.links.length);
    const s = c.series || fail(`${p}.series`, 'missing');
    const nj = c.joints.length;
    checkRows(`${p}.series.q`, s.q, n, nj);
    checkRows(`${p}.series.qd`, s.qd, n, nj);
    checkRows(`${p}.series.u`, s.u, n, nj);
    checkRows(`${p}.series.base_wrench`, s.base_wrench, n, 6);
    checkRows(`${p}.series.cop`, s.cop, n, 2, true);   // no CoP where f_z = 0
    if (s.power !== null && (!Array.isArray(s.power) || s.power.length !== n)) fail(`${p}.series.power`, `expected ${n} values or null`);
    for (const ft of c.feet || []) checkRows(`${p}.feet[${ft.link}].path`, ft.path, n, 3);
  });
}

/// Index i and weight w with t ≈ (1 − w)·t[i] + w·t[i+1]; times past the last sample hold it.
export function locate(ts, t) {
  const n = ts.length;
  if (!(t > ts[0])) return [0, 0];
  if (t >= ts[n - 1]) return [n - 1, 0];
  let lo = 0, hi = n - 1;
  while (hi - lo > 1) { const m = (lo + hi) >> 1; if (ts[m] <= t) lo = m; else hi = m; }
  return [lo, (t - ts[lo]) / (ts[hi] - ts[lo])];
}

/// A row of a per-sample table at time t, linearly interpolated (null stays null).
export function sampleRow(ts, rows, t) {
  const [i, w] = locate(ts, t);
  const a = rows[i];
  if (w === 0) return a;
  const b = rows[i + 1];
  return a.map((v, k) => (v === null || b[k] === null ? null : v + w * (b[k] - v)));
}

/// The local time of a case on the shared clock: a case whose tf is shorter holds its last pose.
export function caseTime(c, t) { return Math.min(Math.max(t, 0), c.tf); }
