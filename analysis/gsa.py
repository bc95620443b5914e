#!/usr/bin/python3
"""Which parameter matters: global sensitivity analysis of a sampled study.

Subcommands (analysis/README.md describes each, with its math):

    morris-design    a Morris design (R trajectories of d+1 points) as a points CSV for a study
    morris DB        elementary effects of that design's grid: mu*, mu, sigma per parameter
    saltelli-design  a Saltelli design (blocks A, B, AB_1 … AB_d) as a points CSV
    sobol DB         first-order and total Sobol indices of that design's grid, bootstrap CIs
    tornado DB       stored local sensitivities × each parameter's range, as a tornado chart
    scatter DB       the criterion against each sampled parameter, one panel per parameter

    /usr/bin/python3 analysis/gsa.py morris-design --axis friction.ud_scale=uniform:0:4 \\
        --axis friction.cr=log_uniform:10:1000 --trajectories 10 --levels 4 --seed 1 --out studies/morris.csv
    /usr/bin/python3 analysis/gsa.py morris results/morris.sqlite --design studies/morris.csv --plot m.png

A design CSV (the `points = "FILE.csv"` of a study's [[grid]]) has a header of dotted case paths
and one row per point, floats as Python's repr (they read back exactly); beside it,
FILE.csv.design.json records the axes, the method and its sizes, which `morris` and `sobol` read.
Only numpy and matplotlib (Debian's python3-numpy, python3-matplotlib), with /usr/bin/python3.
"""
import argparse
import csv
import json
import math
import os
import tomllib

import numpy as np

import motopt_results as mr

AXIS_KINDS = ("uniform", "log_uniform", "integer")
CRITERIA = ("energy", "objective")


# --- Axes: a parameter's distribution and its map from the unit interval --------------------------

class Axis:
    """A sampled parameter: uniform or log-uniform on [lo, hi], or integer in lo … hi."""

    def __init__(self, path, kind, lo, hi):
        if kind not in AXIS_KINDS:
            raise ValueError(f"{path}: kind '{kind}' is not one of {', '.join(AXIS_KINDS)}")
        if not (math.isfinite(lo) and math.isfinite(hi)) or not lo < hi:
            raise ValueError(f"{path}: need finite lo < hi (got {lo!r}, {hi!r})")
        if kind == "log_uniform" and lo <= 0:
            raise ValueError(f"{path}: log_uniform needs 0 < lo (got {lo!r})")
        if kind == "integer" and (lo != int(lo) or hi != int(hi)):
            raise ValueError(f"{path}: integer bounds must be integers (got {lo!r}, {hi!r})")
        self.path, self.kind, self.lo, self.hi = path, kind, lo, hi

    def value(self, u):
        """The parameter at unit coordinate u ∈ [0, 1]: lo at 0 and hi at 1 exactly; linear in
        the value (uniform) or in its logarithm (log_uniform); integer: lo … hi in equal cells."""
        u = float(u)
        if self.kind == "integer":
            n = int(self.hi - self.lo)
            return int(self.lo) + min(int(math.floor(u * (n + 1))), n)
        if u == 0.0:
            return float(self.lo)
        if u == 1.0:
            return float(self.hi)
        if self.kind == "uniform":
            return self.lo + u * (self.hi - self.lo)
        return math.exp(math.log(self.lo) + u * (math.log(self.hi) - math.log(self.lo)))

    def unit(self, x):
        """The inverse of value (for a continuous axis)."""
        if self.kind == "log_uniform":
            return (math.log(x) - math.log(self.lo)) / (math.log(self.hi) - math.log(self.lo))
        return (x - self.lo) / (self.hi - self.lo)

    def spec(self):
        return {"path": self.path, "kind": self.kind, "lo": self.lo, "hi": self.hi}

    def text(self):
        return f"{self.kind} [{mr.value_text(self.lo)}, {mr.value_text(self.hi)}]"


def parse_axis(text):
    """PATH=KIND:LO:HI, e.g. friction.cr=log_uniform:10:1000."""
    path, eq, rest = text.rpartition("=")
    parts = rest.split(":")
    if not eq or not path or len(parts) != 3:
        raise argparse.ArgumentTypeError(f"'{text}': expected PATH=KIND:LO:HI (KIND one of {', '.join(AXIS_KINDS)})")
    try:
        return Axis(path, parts[0], float(parts[1]), float(parts[2]))
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e))


def parse_range(text):
    """PATH=LO:HI."""
    path, eq, rest = text.rpartition("=")
    parts = rest.split(":")
    try:
        lo, hi = float(parts[0]), float(parts[1])
    except (ValueError, IndexError):
        lo = hi = None
    if not eq or not path or len(parts) != 2 or lo is None or not lo < hi:
        raise argparse.ArgumentTypeError(f"'{text}': expected PATH=LO:HI with LO < HI")
    return path, (lo, hi)


def axes_from_spec(specs):
    return [Axis(s["path"], s["kind"], float(s["lo"]), float(s["hi"])) for s in specs]


def study_axes(grid):
    """{path: Axis} of a `kind = "sample"` grid's axes in its study's text ({ uniform = [lo, hi] },
    { log_uniform = … }, { integer = … }), or of a `points = "FILE.csv"` grid's FILE.csv.design.json
    when it is found (FILE relative to the study file as motopt run was given it, from the current
    directory); {} otherwise."""
    try:
        data = tomllib.loads(grid.study_text or "")
    except (tomllib.TOMLDecodeError, TypeError):
        return {}
    out = {}
    for g in data.get("grid", []) if isinstance(data.get("grid"), list) else []:
        if not isinstance(g, dict) or g.get("name") != grid.name:
            continue
        if isinstance(g.get("points"), str):  # its design's sidecar, when it is where the study said
            side = sidecar_path(os.path.join(os.path.dirname(grid.study_file or ""), g["points"]))
            try:
                with open(side) as f:
                    out.update({x.path: x for x in axes_from_spec(json.load(f).get("axes", []))})
            except (OSError, ValueError, KeyError, TypeError):
                pass
        for path, v in (g.get("axes") or {}).items():
            if isinstance(v, dict) and len(v) == 1:
                kind, bounds = next(iter(v.items()))
                if kind in AXIS_KINDS and isinstance(bounds, list) and len(bounds) == 2:
                    try:
                        out[path] = Axis(path, kind, float(bounds[0]), float(bounds[1]))
                    except (ValueError, TypeError):
                        pass
    return out


# --- Design files ---------------------------------------------------------------------------------

def number_text(v):
    """A number as text that reads back to the same value (Python's repr of a float)."""
    return str(v) if isinstance(v, int) and not isinstance(v, bool) else repr(float(v))


def sidecar_path(csv_path):
    return csv_path + ".design.json"


def write_design(path, axes, points, meta):
    """points: rows of parameter values, one column per axis; meta goes to the sidecar JSON."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow([a.path for a in axes])
        for row in points:
            w.writerow([number_text(v) for v in row])
    meta = dict(meta, axes=[a.spec() for a in axes], rows=len(points))
    with open(sidecar_path(path), "w") as f:
        json.dump(meta, f, indent=1)
        f.write("\n")
    print(f"wrote {path} ({len(points)} points, {len(axes)} parameters) and {sidecar_path(path)}")


def read_design(path):
    """(header, rows as floats, sidecar dict or None)."""
    try:
        with open(path, newline="") as f:
            table = [r for r in csv.reader(f) if r]
    except OSError as e:
        mr.fail(f"{path}: {e.strerror}")
    if len(table) < 2:
        mr.fail(f"{path}: a design needs a header row and at least one point")
    header = [h.strip() for h in table[0]]
    if len(set(header)) != len(header):
        mr.fail(f"{path}: a path appears twice in the header")
    rows = []
    for n, r in enumerate(table[1:], start=2):
        if len(r) != len(header):
            mr.fail(f"{path}:{n}: {len(r)} values for {len(header)} columns")
        try:
            rows.append([float(v) for v in r])
        except ValueError:
            mr.fail(f"{path}:{n}: not a number in {r}")
    meta = None
    if os.path.isfile(sidecar_path(path)):
        with open(sidecar_path(path)) as f:
            meta = json.load(f)
        if [a["path"] for a in meta.get("axes", [])] != header:
            mr.fail(f"{sidecar_path(path)}: its axes are not the columns of {path}")
    return header, np.array(rows, dtype=float), meta


# --- Morris ---------------------------------------------------------------------------------------

def morris_delta(levels):
    return levels / (2.0 * (levels - 1))


def morris_unit_design(d, trajectories, levels, rng):
    """R trajectories of d+1 points of the unit cube on the grid {0, 1/(p−1), …, 1}, as an array
    (R·(d+1), d): each trajectory starts at a random grid point and moves each coordinate once,
    in a random order, by +Δ or −Δ (Δ = p / (2(p−1))), staying in the cube (Morris 1991). p must
    be even, so that Δ is a whole number (p/2) of grid steps."""
    if levels < 2 or levels % 2:
        raise ValueError(f"levels must be even and ≥ 2 (got {levels})")
    if d < 1 or trajectories < 1:
        raise ValueError("need at least one axis and one trajectory")
    half = levels // 2                       # Δ in grid steps
    points = np.empty((trajectories, d + 1, d), dtype=np.int64)
    for r in range(trajectories):
        low = rng.integers(0, levels - half, size=d)    # the lower of the two levels visited
        up = rng.integers(0, 2, size=d).astype(bool)    # True: this coordinate steps up (+Δ)
        order = rng.permutation(d)
        x = np.where(up, low, low + half)
        points[r, 0] = x
        for k, i in enumerate(order):
            x = x.copy()
            x[i] += half if up[i] else -half
            points[r, k + 1] = x
    return points.reshape(-1, d) / float(levels - 1)


def morris_steps(X, d):
    """For a design X (R·(d+1), d) in any coordinates increasing with the unit ones: the axis each
    step of each trajectory changes and the step's sign, as arrays (R, d). Raises ValueError
    unless every step changes exactly one coordinate and each trajectory changes each once."""
    if X.ndim != 2 or X.shape[1] != d or X.shape[0] % (d + 1):
        raise ValueError(f"{X.shape[0]} points are not trajectories of {d + 1} points of {d} parameters")
    R = X.shape[0] // (d + 1)
    T = X.reshape(R, d + 1, d)
    axis = np.empty((R, d), dtype=int)
    sign = np.empty((R, d))
    for r in range(R):
        for k in range(d):
            diff = T[r, k + 1] - T[r, k]
            changed = np.flatnonzero(diff != 0.0)
            if len(changed) != 1:
                raise ValueError(f"trajectory {r + 1}, step {k + 1} (rows {r * (d + 1) + k + 1} → "
                                 f"{r * (d + 1) + k + 2}) changes {len(changed)} parameters, not 1")
            axis[r, k], sign[r, k] = changed[0], np.sign(diff[changed[0]])
        if sorted(axis[r]) != list(range(d)):
            raise ValueError(f"trajectory {r + 1} does not change each parameter once")
    return axis, sign


def elementary_effects(X, y, delta):
    """EE (R, d): EE[r, i] = (y after the step of axis i − y before) / (±Δ), the step's sign taken
    from the design X (R·(d+1), d), Δ in unit-cube coordinates."""
    d = X.shape[1]
    axis, sign = morris_steps(X, d)
    Y = np.asarray(y, dtype=float).reshape(-1, d + 1)
    ee = np.empty(axis.shape)
    for r in range(axis.shape[0]):
        for k in range(d):
            ee[r, axis[r, k]] = (Y[r, k + 1] - Y[r, k]) / (sign[r, k] * delta)
    return ee


def morris_statistics(ee):
    """(mu*, mu, sigma) per column of EE (R, d): mean |EE|, mean EE, sample standard deviation
    (ddof = 1; NaN with one trajectory)."""
    ee = np.asarray(ee, dtype=float)
    sigma = ee.std(axis=0, ddof=1) if ee.shape[0] > 1 else np.full(ee.shape[1], np.nan)
    return np.abs(ee).mean(axis=0), ee.mean(axis=0), sigma


# --- Saltelli / Sobol -----------------------------------------------------------------------------

def saltelli_unit_design(d, n, rng):
    """Blocks A, B (n × d, independent uniform), then AB_1 … AB_d (A with column i from B), stacked:
    (n·(d+2), d)."""
    A, B = rng.random((n, d)), rng.random((n, d))
    blocks = [A, B]
    for i in range(d):
        AB = A.copy()
        AB[:, i] = B[:, i]
        blocks.append(AB)
    return np.vstack(blocks)


def saltelli_split(X, d):
    """(n, column-block slices) for a Saltelli design, or ValueError when X is not one: every AB_i
    equals A except its column i, which equals B's (on the design values themselves)."""
    if X.shape[0] % (d + 2):
        raise ValueError(f"{X.shape[0]} points are not n·(d+2) = n·{d + 2} rows of a Saltelli design")
    n = X.shape[0] // (d + 2)
    A, B = X[:n], X[n:2 * n]
    for i in range(d):
        AB = X[(2 + i) * n:(3 + i) * n]
        others = [k for k in range(d) if k != i]
        if not (np.array_equal(AB[:, others], A[:, others]) and np.array_equal(AB[:, i], B[:, i])):
            raise ValueError(f"block AB_{i + 1} (rows {(2 + i) * n + 2}…{(3 + i) * n + 1}) is not A with column "
                             f"{i + 1} from B")
    return n


def sobol_estimates(yA, yB, yAB):
    """First-order (Saltelli et al. 2010) and total (Jansen 1999) indices from f(A), f(B) (n,) and
    f(AB_i) (d, n): V = Var[f(A) ∪ f(B)], S_i = mean(f(B)·(f(AB_i) − f(A))) / V,
    ST_i = mean((f(A) − f(AB_i))²) / (2V). The outputs are first centred on the mean of
    f(A) ∪ f(B): the indices do not change when a constant is added to f, but S_i's estimator
    does (its variance grows with mean(f)², e.g. an energy of 9 ± 1.5 J). Works on stacks of
    resamples (leading axes)."""
    yA, yB, yAB = np.asarray(yA), np.asarray(yB), np.asarray(yAB)
    both = np.concatenate([yA, yB], axis=-1)
    m = both.mean(axis=-1, keepdims=True)
    yA, yB, yAB = yA - m, yB - m, yAB - m[..., None, :]
    V = both.var(axis=-1)
    S1 = np.mean(yB[..., None, :] * (yAB - yA[..., None, :]), axis=-1) / V[..., None]
    ST = 0.5 * np.mean((yA[..., None, :] - yAB) ** 2, axis=-1) / V[..., None]
    return S1, ST


def sobol_indices(yA, yB, yAB, bootstrap=1000, confidence=0.95, rng=None):
    """(S1, ST, S1 interval, ST interval): the estimates and percentile bootstrap intervals over
    resamples of the n rows (each row j keeps f(A)_j, f(B)_j and every f(AB_i)_j together)."""
    yA, yB, yAB = np.asarray(yA, float), np.asarray(yB, float), np.asarray(yAB, float)
    S1, ST = sobol_estimates(yA, yB, yAB)
    rng = rng or np.random.default_rng(0)
    n = len(yA)
    lo_q, hi_q = 50 * (1 - confidence), 50 * (1 + confidence)
    s1b, stb = [], []
    for start in range(0, bootstrap, 100):  # in chunks: memory (chunk × d × n)
        idx = rng.integers(0, n, size=(min(100, bootstrap - start), n))
        a, b = sobol_estimates(yA[idx], yB[idx], np.moveaxis(yAB[:, idx], 0, 1))
        s1b.append(a)
        stb.append(b)
    s1b, stb = np.concatenate(s1b), np.concatenate(stb)
    return (S1, ST, np.percentile(s1b, [lo_q, hi_q], axis=0).T, np.percentile(stb, [lo_q, hi_q], axis=0).T)


# --- Reading a design's grid from a database ------------------------------------------------------

def criterion_unit(conn, criterion, cases):
    """The unit of the criterion: J for energy; for objective that of the cases' criterion.type."""
    if criterion == "energy":
        return "J"
    types = set()
    for c in cases[:50]:
        row = conn.execute("SELECT case_toml FROM cases WHERE id = ?", (c["id"],)).fetchone()
        try:
            types.add(tomllib.loads(row["case_toml"]).get("criterion", {}).get("type", "energy"))
        except (tomllib.TOMLDecodeError, TypeError):
            types.add(None)
    return mr.CRITERION_UNITS.get(types.pop(), "objective units") if len(types) == 1 else "objective units"


def usable(case, criterion):
    """Why a case cannot be used ('' when it can): it must be done, optimal, with a finite value."""
    if case["status"] != "done":
        return case["status"] + (f" ({case['reason']})" if case.get("reason") else "")
    if not case["optimal"]:
        return case["ipopt_status"] or "not optimal"
    if not mr.finite(case[criterion]):
        return f"no {criterion}"
    return ""


def design_grid(conn, header, n_rows, grid_name, study, what):
    """The grid run whose cases are the design's points: --grid, or else the only grid with as
    many cases as the design has rows and every header path among its fields."""
    if grid_name is not None:
        return mr.pick_grid_run(conn, grid_name, study)
    runs = mr.latest_grid_runs(conn, study)
    fits = []
    for r in runs:
        if r["cases"] != n_rows:
            continue
        row = conn.execute("SELECT fields FROM study_cases WHERE study_id = ? AND grid = ? LIMIT 1",
                           (r["study_id"], r["grid"])).fetchone()
        if set(header) <= set(json.loads(row["fields"])):
            fits.append(r)
    if len(fits) != 1:
        listed = ", ".join(f"{r['study']}/{r['grid']} ({r['cases']} cases)" for r in (fits or runs)) or "none"
        mr.fail(f"{'several grids' if fits else 'no grid'} with the {n_rows} points of {what} ({listed}): "
                "name it with --grid")
    return fits[0]


def check_design(grid, header, X, what):
    """Each case's stored values of the design's paths equal its row of the design (in study_index
    order); exits naming the first difference otherwise."""
    if len(grid.cases) != len(X):
        mr.fail(f"grid {grid.title()} has {len(grid.cases)} cases, {what} {len(X)} points")
    for n, (case, row) in enumerate(zip(grid.cases, X)):
        for path, v in zip(header, row):
            stored = case["fields"].get(path)
            if not mr.is_number(stored) or float(stored) != v:
                mr.fail(f"case {case['id']} (study index {case['study_index']}) has {path} = {stored!r}, "
                        f"row {n + 2} of {what} {number_text(v)}: the grid is not this design")


def criterion_values(grid, criterion):
    y = np.array([c[criterion] if not usable(c, criterion) else np.nan for c in grid.cases], dtype=float)
    why = [usable(c, criterion) for c in grid.cases]
    return y, why


def open_db(a):
    return mr.connect(a.db)


# --- Commands ---------------------------------------------------------------------------------------

def cmd_morris_design(a):
    axes = a.axis
    if len({x.path for x in axes}) != len(axes):
        mr.fail("an axis is given twice")
    if any(x.kind == "integer" for x in axes):
        mr.fail("Morris steps of ±Δ need continuous axes (uniform or log_uniform)")
    try:
        U = morris_unit_design(len(axes), a.trajectories, a.levels, np.random.default_rng(a.seed))
    except ValueError as e:
        mr.fail(str(e))
    points = [[ax.value(u) for ax, u in zip(axes, row)] for row in U]
    write_design(a.out, axes, points, {"method": "morris", "trajectories": a.trajectories, "levels": a.levels,
                                       "delta": morris_delta(a.levels), "seed": a.seed})


def cmd_saltelli_design(a):
    axes = a.axis
    if len({x.path for x in axes}) != len(axes):
        mr.fail("an axis is given twice")
    if a.samples < 2:
        mr.fail("--samples must be at least 2")
    U = saltelli_unit_design(len(axes), a.samples, np.random.default_rng(a.seed))
    points = [[ax.value(u) for ax, u in zip(axes, row)] for row in U]
    blocks = ["A", "B"] + [f"AB_{i + 1}" for i in range(len(axes))]
    write_design(a.out, axes, points, {"method": "saltelli", "samples": a.samples, "seed": a.seed, "blocks": blocks})


def morris_result(conn, a):
    """Everything cmd_morris prints (a dict), for the tests too."""
    header, X, meta = read_design(a.design)
    d = len(header)
    if meta is not None and meta.get("method") != "morris":
        mr.fail(f"{sidecar_path(a.design)}: a {meta.get('method')} design, not a Morris one")
    levels = a.levels or (meta or {}).get("levels")
    if not levels:
        mr.fail(f"no {sidecar_path(a.design)}: give the design's --levels")
    delta = morris_delta(levels)
    axes = axes_from_spec(meta["axes"]) if meta else None
    try:
        morris_steps(X, d)
        if axes:  # the steps are ±Δ in unit coordinates (to the rounding of the axis map)
            U = np.array([[ax.unit(v) for ax, v in zip(axes, row)] for row in X])
            steps = np.abs(np.diff(U.reshape(-1, d + 1, d), axis=1)).sum(axis=2)
            if np.max(np.abs(steps - delta)) > 1e-9:
                raise ValueError(f"a step is not Δ = {delta:g} in unit coordinates for {levels} levels")
    except ValueError as e:
        mr.fail(f"{a.design}: not a Morris design: {e}")
    run = design_grid(conn, header, len(X), a.grid, a.study, a.design)
    grid = mr.load_grid_run(conn, run)
    check_design(grid, header, X, a.design)
    y, why = criterion_values(grid, a.criterion)
    R = len(X) // (d + 1)
    good, dropped = [], []
    for r in range(R):
        bad = [(grid.cases[k], why[k]) for k in range(r * (d + 1), (r + 1) * (d + 1)) if why[k]]
        (dropped if bad else good).append((r, bad))
    keep = [r for r, _ in good]
    if not keep:
        mr.fail(f"no trajectory of {grid.title()} has every case done and optimal "
                f"({sum(1 for w in why if w)} of {len(why)} cases are not)")
    rows = np.concatenate([np.arange(r * (d + 1), (r + 1) * (d + 1)) for r in keep])
    ee = elementary_effects(X[rows], y[rows], delta)
    mu_star, mu, sigma = morris_statistics(ee)
    return {"grid": grid, "header": header, "axes": axes, "levels": levels, "delta": delta, "R": R,
            "used": len(keep), "dropped": dropped, "ee": ee, "mu_star": mu_star, "mu": mu, "sigma": sigma,
            "unit": criterion_unit(conn, a.criterion, grid.cases)}


def cmd_morris(a):
    conn = open_db(a)
    res = morris_result(conn, a)
    grid, header, unit, d = res["grid"], res["header"], res["unit"], len(res["header"])
    print(f"{grid.title()}: {len(grid.cases)} cases, {res['R']} trajectories of {d + 1} points, {d} parameters, "
          f"{res['levels']} levels, Δ = {res['delta']:.6g}")
    print(f"criterion: {a.criterion} ({unit}); elementary effects EE = Δy / (±Δ) in {unit} per whole range "
          "of the parameter (unit-cube coordinates; log-uniform parameters: per range of the logarithm)")
    print(f"trajectories used: {res['used']} of {res['R']}"
          + (f" ({len(res['dropped'])} dropped: a case not done, not optimal or without an {a.criterion})"
             if res["dropped"] else ""))
    for r, bad in res["dropped"]:
        print(f"  dropped trajectory {r + 1}: " + "; ".join(f"case {c['id']} {w}" for c, w in bad))
    order = np.argsort(-res["mu_star"], kind="stable")
    width = max(len("parameter"), *(len(h) for h in header))
    print(f"{'rank':>4}  {'parameter':<{width}}  {'axis':<28} {'mu*':>11} {'mu':>11} {'sigma':>11}")
    for rank, i in enumerate(order, start=1):
        ax = res["axes"][i].text() if res["axes"] else "—"
        print(f"{rank:>4}  {header[i]:<{width}}  {ax:<28} {res['mu_star'][i]:>11.5g} {res['mu'][i]:>11.5g} "
              f"{res['sigma'][i]:>11.5g}")
    if a.plot:
        plot_morris(res, a.criterion, a.plot)


def plot_morris(res, criterion, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 5))
    names = mr.short_names(res["header"])
    sigma = np.nan_to_num(res["sigma"])
    ax.plot(res["mu_star"], sigma, "o", ls="", color="C0")
    for i, h in enumerate(res["header"]):
        ax.annotate(names[h], (res["mu_star"][i], sigma[i]), textcoords="offset points", xytext=(5, 4), fontsize=8)
    top = max(float(np.max(res["mu_star"])), float(np.max(sigma)), 1e-300) * 1.15
    ax.plot([0, top], [0, top], ls=":", color="0.5", lw=1, label="σ = μ*")
    ax.set_xlim(-0.03 * top, top)  # room for a point at 0 (an inert parameter)
    ax.set_ylim(-0.03 * top, top)
    unit = res["unit"]
    ax.set_xlabel(f"μ* = mean |EE| ({unit} per parameter range)")
    ax.set_ylabel(f"σ = std EE ({unit} per parameter range)")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(True, alpha=0.3)
    ax.set_title(f"{res['grid'].title()}: Morris screening of the {criterion}\n"
                 f"{res['used']} of {res['R']} trajectories, {res['levels']} levels", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def sobol_result(conn, a):
    header, X, meta = read_design(a.design)
    d = len(header)
    if meta is not None and meta.get("method") != "saltelli":
        mr.fail(f"{sidecar_path(a.design)}: a {meta.get('method')} design, not a Saltelli one")
    try:
        n = saltelli_split(X, d)
    except ValueError as e:
        mr.fail(f"{a.design}: not a Saltelli design: {e}")
    run = design_grid(conn, header, len(X), a.grid, a.study, a.design)
    grid = mr.load_grid_run(conn, run)
    check_design(grid, header, X, a.design)
    y, why = criterion_values(grid, a.criterion)
    Y = y.reshape(d + 2, n)
    ok = np.all(np.isfinite(Y), axis=0)
    if ok.sum() < 2:
        mr.fail(f"fewer than 2 complete rows (A, B and every AB_i done and optimal) in {grid.title()}")
    S1, ST, S1_ci, ST_ci = sobol_indices(Y[0, ok], Y[1, ok], Y[2:, ok], bootstrap=a.bootstrap,
                                         rng=np.random.default_rng(a.seed))
    return {"grid": grid, "header": header, "n": n, "used": int(ok.sum()), "S1": S1, "ST": ST,
            "S1_ci": S1_ci, "ST_ci": ST_ci, "unit": criterion_unit(conn, a.criterion, grid.cases),
            "var": float(np.concatenate([Y[0, ok], Y[1, ok]]).var())}


def cmd_sobol(a):
    conn = open_db(a)
    res = sobol_result(conn, a)
    header, d = res["header"], len(res["header"])
    print(f"{res['grid'].title()}: Saltelli design, n = {res['n']} rows × {d + 2} blocks = {res['n'] * (d + 2)} cases")
    print(f"criterion: {a.criterion} ({res['unit']}), variance {res['var']:.6g} {res['unit']}²; "
          f"rows used: {res['used']} of {res['n']} (a row is dropped when any of its {d + 2} cases is not done "
          f"and optimal); 95% percentile bootstrap intervals over {a.bootstrap} resamples of the rows")
    width = max(len("parameter"), *(len(h) for h in header))
    print(f"{'parameter':<{width}}  {'S1':>8}  {'S1 95% CI':<19}  {'ST':>8}  {'ST 95% CI':<19}")
    for i in np.argsort(-res["ST"], kind="stable"):
        print(f"{header[i]:<{width}}  {res['S1'][i]:>8.4f}  [{res['S1_ci'][i][0]:>7.4f}, {res['S1_ci'][i][1]:>7.4f}]  "
              f"{res['ST'][i]:>8.4f}  [{res['ST_ci'][i][0]:>7.4f}, {res['ST_ci'][i][1]:>7.4f}]")
    print(f"sum of S1: {np.sum(res['S1']):.4f} (1 for an additive model; 1 − sum is the share of interactions)")
    if a.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(8, 1.8 + 0.6 * d))
        pos = np.arange(d)[::-1]
        for off, key, lab, col in ((0.18, "S1", "first order S1", "C0"), (-0.18, "ST", "total ST", "C1")):
            v, ci = res[key], res[key + "_ci"]
            ax.barh(pos + off, v, height=0.34, color=col, label=lab)
            ax.errorbar(v, pos + off, xerr=[v - ci[:, 0], ci[:, 1] - v], fmt="none", ecolor="k", capsize=3, lw=1)
        ax.set_yticks(pos)
        ax.set_yticklabels(header, fontsize=8)
        ax.axvline(0, color="k", lw=0.8)
        ax.set_xlabel(f"Sobol index (share of the variance of the {a.criterion}); whiskers: 95% bootstrap interval",
                      fontsize=8)
        ax.legend(fontsize=8)
        ax.grid(True, axis="x", alpha=0.3)
        ax.set_title(f"{res['grid'].title()}: Sobol indices of the {a.criterion} ({res['used']} rows)", fontsize=10)
        fig.tight_layout()
        save_figure(fig, a.plot)
        plt.close(fig)


def tornado_rows(conn, case_ids, ranges, method=None, log_fields=()):
    """Per field of the table sensitivities for these cases: the implied change of the criterion
    over the field's range, value × (hi − lo), or for a field in `log_fields` (sampled log-uniform)
    the linearization in ln θ, θ · value × ln(hi / lo), over the cases with regular = 1 that are done and
    optimal (a sensitivity at an iterate that is not an optimum means nothing: such rows count as
    irregular, note 'case not optimal'). `ranges` is {field: (lo, hi)}; a field without one is
    returned in `skipped`. Returns (rows, skipped), rows sorted by decreasing |median| with keys
    field, lo, hi, n, irregular, median_derivative, median, q25, q75, min, max, notes."""
    if not conn.execute("SELECT 1 FROM sqlite_master WHERE name = 'sensitivities'").fetchone():
        mr.fail("the database has no table sensitivities (schema version 1: written by motopt from schema 2)")
    ids = sorted(set(case_ids))
    data = {}
    for chunk in range(0, len(ids), 500):
        part = ids[chunk:chunk + 500]
        sql = ("SELECT s.case_id AS case_id, s.field AS field, s.value AS value, s.method AS method, "
               "CASE WHEN c.status = 'done' AND r.optimal = 1 THEN s.regular ELSE 0 END AS regular, "
               "CASE WHEN c.status = 'done' AND r.optimal = 1 THEN s.note ELSE 'case not optimal' END AS note "
               "FROM sensitivities s JOIN cases c ON c.id = s.case_id LEFT JOIN results r ON r.case_id = s.case_id "
               "WHERE s.case_id IN (" + ",".join("?" * len(part)) + ")")
        for row in conn.execute(sql, part):
            data.setdefault(row["field"], []).append(row)
    rows, skipped = [], []
    for field in sorted(data):
        entries = data[field]
        methods = sorted({e["method"] for e in entries})
        if method is not None:
            entries = [e for e in entries if e["method"] == method]
            if not entries:
                continue
        elif len(methods) > 1:
            mr.fail(f"{field}: sensitivities by several methods ({', '.join(methods)}): choose one with --method")
        if field not in ranges:
            skipped.append(field)
            continue
        lo, hi = ranges[field]
        regular = [e for e in entries if e["regular"] == 1 and mr.finite(e["value"])]
        irregular = [e for e in entries if not (e["regular"] == 1 and mr.finite(e["value"]))]
        notes = {}
        for e in irregular:
            notes[e["note"] or "—"] = notes.get(e["note"] or "—", 0) + 1
        row = {"field": field, "lo": lo, "hi": hi, "n": len(regular), "irregular": len(irregular),
               "method": entries[0]["method"], "notes": notes}
        if regular:
            der = np.array([e["value"] for e in regular], dtype=float)
            if field in log_fields and lo > 0:
                theta = np.array([case_value(conn, e["case_id"], field) for e in regular], dtype=float)
                change = theta * der * math.log(hi / lo)
            else:
                change = der * (hi - lo)
            q25, med, q75 = np.percentile(change, [25, 50, 75])
            row.update(median_derivative=float(np.median(der)), median=float(med), q25=float(q25),
                       q75=float(q75), min=float(change.min()), max=float(change.max()))
        else:
            row.update(median_derivative=math.nan, median=math.nan, q25=math.nan, q75=math.nan,
                       min=math.nan, max=math.nan)
        rows.append(row)
    rows.sort(key=lambda r: (-abs(r["median"]) if math.isfinite(r["median"]) else math.inf, r["field"]))
    return rows, skipped


def case_value(conn, case_id, field):
    """A case's value of a swept field (its column of cases), NaN when it has none."""
    row = conn.execute(f'SELECT "{field}" FROM cases WHERE id = ?', (case_id,)).fetchone()
    return float(row[0]) if row is not None and mr.is_number(row[0]) else math.nan


def selected_cases(conn, a):
    """(title, case ids, Grid or None): the grid's cases with --grid (or --study), or else the
    only grid of the database, or else every case."""
    runs = mr.latest_grid_runs(conn, a.study)
    if a.grid is None and a.study is None and len(runs) != 1:
        ids = [r["id"] for r in conn.execute("SELECT id FROM cases ORDER BY id")]
        return "every case", ids, None
    grid = mr.load_grid_run(conn, mr.pick_grid_run(conn, a.grid, a.study))
    return grid.title(), [c["id"] for c in grid.cases], grid


def field_ranges(conn, ids, fields, given):
    """{field: (lo, hi)}: given ones, else the smallest and largest value of column cases."field"
    over the cases (where that column exists and the values differ)."""
    columns = {r[1] for r in conn.execute("PRAGMA table_info(cases)")}
    ranges = dict(given)
    for f in fields:
        if f in ranges or f not in columns:
            continue
        values = []
        for chunk in range(0, len(ids), 500):
            part = ids[chunk:chunk + 500]
            values += [r[0] for r in conn.execute(
                f'SELECT "{f}" FROM cases WHERE id IN ({",".join("?" * len(part))})', part)]
        values = [v for v in values if mr.is_number(v)]
        if values and min(values) < max(values):
            ranges[f] = (min(values), max(values))
    return ranges


def cmd_tornado(a):
    conn = open_db(a)
    title, ids, grid = selected_cases(conn, a)
    fields = [r[0] for r in conn.execute("SELECT DISTINCT field FROM sensitivities")] \
        if conn.execute("SELECT 1 FROM sqlite_master WHERE name = 'sensitivities'").fetchone() else []
    # A sampled grid's ranges are its axes' (not the extremes drawn); log-uniform ones in ln θ.
    axes = study_axes(grid) if grid is not None else {}
    given = {p: (x.lo, x.hi) for p, x in axes.items() if p in fields}
    given.update(dict(a.range or []))
    ranges = field_ranges(conn, ids, fields, given)
    log_fields = {p for p, x in axes.items() if x.kind == "log_uniform"}
    rows, skipped = tornado_rows(conn, ids, ranges, a.method, log_fields)
    unit = criterion_unit(conn, "objective", [{"id": i} for i in ids[:50]])
    if not rows:
        mr.fail(f"no stored sensitivity of {title} with a range"
                + (f" (no range for {', '.join(skipped)}: give --range FIELD=LO:HI)" if skipped else ""))
    print(f"{title}: local sensitivities dJ*/dθ × (θ range) = the change of the criterion (objective, {unit}) "
          "that the linearization at each case implies over the range; medians and quartiles over the cases "
          "with regular = 1")
    width = max(len("field"), *(len(r["field"]) for r in rows))
    print(f"{'field':<{width}}  {'range':<26} {'n':>4} {'out':>4}  {'median dJ*/dθ':>14}  "
          f"{'median ΔJ':>11}  {'q25':>11}  {'q75':>11}")
    for r in rows:
        u = mr.field_unit(r["field"])
        rng_text = f"[{mr.value_text(r['lo'])}, {mr.value_text(r['hi'])}]" + (f" {u}" if u else "")
        print(f"{r['field']:<{width}}  {rng_text:<26} {r['n']:>4} {r['irregular']:>4}  {r['median_derivative']:>14.5g}  "
              f"{r['median']:>11.5g}  {r['q25']:>11.5g}  {r['q75']:>11.5g}")
    for r in rows:
        if r["irregular"]:
            notes = "; ".join(f"{k} ({v})" for k, v in sorted(r["notes"].items(), key=lambda kv: -kv[1]))
            print(f"  {r['field']}: {r['irregular']} case(s) left out (regular = 0, or not optimal): {notes}")
    for r in rows:
        if r["field"] in log_fields:
            print(f"  {r['field']}: log-uniform, so linearized in ln θ: ΔJ = θ · dJ*/dθ × ln(hi / lo)")
        elif r["field"] not in axes and r["lo"] > 0 and r["hi"] >= 10 * r["lo"]:
            print(f"  {r['field']}: the range spans {math.log10(r['hi'] / r['lo']):.1f} decades; a derivative at one "
                  "point extrapolated over it is a poor guide (see scatter, morris)")
    if skipped:
        print(f"  no range (a single value over these cases, or not a case column): {', '.join(skipped)}; "
              "give --range FIELD=LO:HI")
    path = a.plot or os.path.join(mr.default_out_dir(a.db), "tornado_" + mr.safe_name(title) + ".png")
    plot_tornado(rows, title, unit, path)


def plot_tornado(rows, title, unit, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = [r for r in rows if math.isfinite(r["median"])]
    fig, ax = plt.subplots(figsize=(8, 1.6 + 0.45 * len(rows)))
    pos = np.arange(len(rows))[::-1]
    med = np.array([r["median"] for r in rows])
    ax.barh(pos, med, height=0.6, color=["C3" if m > 0 else "C0" for m in med])
    ax.errorbar(med, pos, xerr=[med - np.array([r["q25"] for r in rows]), np.array([r["q75"] for r in rows]) - med],
                fmt="none", ecolor="k", capsize=3, lw=1)
    labels = []
    for r in rows:
        u = mr.field_unit(r["field"])
        labels.append(f"{r['field']}\n[{mr.value_text(r['lo'])}, {mr.value_text(r['hi'])}]"
                      + (f" {u}" if u else "") + f", n = {r['n']}")
    ax.set_yticks(pos)
    ax.set_yticklabels(labels, fontsize=7)
    ax.axvline(0, color="k", lw=0.8)
    ax.set_xlabel(f"ΔJ* = dJ*/dθ × (θ max − θ min)  ({unit}; bar: median over the regular cases, "
                  "whiskers: quartiles)", fontsize=8)
    ax.grid(True, axis="x", alpha=0.3)
    from matplotlib.patches import Patch
    ax.legend(handles=[Patch(color="C3", label="J* increases from θ min to θ max"),
                       Patch(color="C0", label="J* decreases")], fontsize=7, loc="best")
    ax.set_title(f"{title}: change of the criterion implied by the local sensitivities\n"
                 "(a linearization at each case: valid for small changes, and only where regular = 1)", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def cmd_scatter(a):
    conn = open_db(a)
    grid = mr.load_grid_run(conn, mr.pick_grid_run(conn, a.grid, a.study))
    fig, summary = scatter_figure(conn, grid, a.criterion, {x.path: x for x in (a.axis or [])})
    print(summary)
    path = a.plot or os.path.join(mr.default_out_dir(a.db), mr.figure_name("scatter", grid, a.criterion))
    save_figure(fig, path)
    import matplotlib.pyplot as plt
    plt.close(fig)


def scatter_figure(conn, grid, criterion, given_axes):
    """The figure (one panel per varying field of the grid) and a one-line summary."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.transforms as mtransforms
    from matplotlib.lines import Line2D
    axes_spec = dict(study_axes(grid), **given_axes)
    params = [f for f in grid.axes
              if mr.numeric([c["fields"].get(f) for c in grid.cases])
              and len({c["fields"].get(f) for c in grid.cases}) > 1]
    if not params:
        mr.fail(f"{grid.title()}: no numeric field takes more than one value")
    unit = criterion_unit(conn, criterion, grid.cases)
    ncol = min(3, len(params))
    nrow = -(-len(params) // ncol)
    fig, axs = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.4 * nrow + 0.6), squeeze=False, sharey=True)
    kinds = {"good": [], "stopped": [], "lost": [], "pending": []}
    for c in grid.cases:
        kinds[scatter_kind(c, criterion)].append(c)
    good, stopped, lost, pending = (kinds[k] for k in ("good", "stopped", "lost", "pending"))
    for k, f in enumerate(params):
        ax = axs[k // ncol][k % ncol]
        bottom = mtransforms.blended_transform_factory(ax.transData, ax.transAxes)
        ax.plot([c["fields"][f] for c in good], [c[criterion] for c in good], ls="", marker="o", ms=4,
                color="C0", alpha=0.8)
        if stopped:
            ax.plot([c["fields"][f] for c in stopped], [c[criterion] for c in stopped], ls="", marker="o", ms=5,
                    mfc="white", color="C1")
        if lost:
            ax.plot([c["fields"][f] for c in lost], [0.03] * len(lost), ls="", marker="x", ms=7, mew=1.5,
                    color="C3", transform=bottom, clip_on=False)
        spec = axes_spec.get(f)
        values = [c["fields"][f] for c in grid.cases]
        if (spec.kind == "log_uniform") if spec else mr.use_log_scale(values):
            ax.set_xscale("log")
        ax.set_xlabel(mr.field_label(f), fontsize=8)
        if k % ncol == 0:
            ax.set_ylabel(f"{criterion} ({unit})")
        ax.grid(True, alpha=0.3)
    for k in range(len(params), nrow * ncol):
        axs[k // ncol][k % ncol].set_visible(False)
    handles = [Line2D([], [], ls="", marker="o", ms=4, color="C0", label=f"optimal ({len(good)})")]
    if stopped:
        handles.append(Line2D([], [], ls="", marker="o", ms=5, mfc="white", color="C1",
                              label=f"not optimal: the iterate Ipopt stopped at ({len(stopped)})"))
    if lost:
        handles.append(Line2D([], [], ls="", marker="x", ms=7, mew=1.5, color="C3",
                              label=f"failed or no {criterion}, on the bottom axis ({len(lost)})"))
    fig.legend(handles=handles, loc="upper right", fontsize=7)
    fig.suptitle(f"{grid.title()}: {criterion} against each sampled parameter ({len(grid.cases)} cases"
                 + (f", {len(pending)} not solved yet" if pending else "") + ")", fontsize=10, x=0.02, ha="left")
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    summary = (f"{grid.title()}: {len(grid.cases)} cases, {len(params)} parameter(s) ({', '.join(params)}); "
               f"{len(good)} optimal, {len(stopped)} not optimal, {len(lost)} failed or without an {criterion}, "
               f"{len(pending)} not solved yet")
    return fig, summary


def scatter_kind(case, criterion):
    """good: done, optimal, with a value; stopped: done, not optimal, with the iterate's value;
    pending: not solved yet; lost: failed in the runner, or done without a value."""
    if case["status"] in ("pending", "running"):
        return "pending"
    if not usable(case, criterion):
        return "good"
    if case["status"] == "done" and not case["optimal"] and mr.finite(case[criterion]):
        return "stopped"
    return "lost"


def save_figure(fig, path):
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


# --- Command line ---------------------------------------------------------------------------------

def parser():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)

    def db_command(name, help_text):
        s = sub.add_parser(name, help=help_text, description=help_text)
        s.add_argument("db", help="results database (.sqlite)")
        s.add_argument("--grid", help="the grid (default: the only one that fits)")
        s.add_argument("--study", help="the study, when several have a grid of that name")
        return s

    s = sub.add_parser("morris-design", help="write a Morris design as a points CSV")
    s.add_argument("--axis", type=parse_axis, action="append", required=True,
                   help="PATH=uniform:LO:HI or PATH=log_uniform:LO:HI (repeat per parameter)")
    s.add_argument("--trajectories", type=int, required=True, help="R, the number of trajectories")
    s.add_argument("--levels", type=int, required=True, help="p, even: the grid {0, 1/(p−1), …, 1}")
    s.add_argument("--seed", type=int, required=True)
    s.add_argument("--out", required=True, help="FILE.csv (and FILE.csv.design.json)")
    s.set_defaults(run=cmd_morris_design)

    s = sub.add_parser("saltelli-design", help="write a Saltelli design (A, B, AB_i blocks) as a points CSV")
    s.add_argument("--axis", type=parse_axis, action="append", required=True,
                   help="PATH=uniform:LO:HI, PATH=log_uniform:LO:HI or PATH=integer:LO:HI")
    s.add_argument("--samples", type=int, required=True, help="n, the rows of A and B (n·(d+2) cases)")
    s.add_argument("--seed", type=int, required=True)
    s.add_argument("--out", required=True, help="FILE.csv (and FILE.csv.design.json)")
    s.set_defaults(run=cmd_saltelli_design)

    s = db_command("morris", "Morris elementary effects of a design's grid")
    s.add_argument("--design", required=True, help="the points CSV the grid was made from")
    s.add_argument("--levels", type=int, help="the design's levels, if it has no .design.json")
    s.add_argument("--criterion", choices=CRITERIA, default="energy")
    s.add_argument("--plot", help="FILE.png: mu* against sigma")
    s.set_defaults(run=cmd_morris)

    s = db_command("sobol", "Sobol indices of a Saltelli design's grid")
    s.add_argument("--design", required=True, help="the points CSV the grid was made from")
    s.add_argument("--criterion", choices=CRITERIA, default="energy")
    s.add_argument("--bootstrap", type=int, default=1000, help="resamples for the intervals (default 1000)")
    s.add_argument("--seed", type=int, default=0, help="of the bootstrap (default 0)")
    s.add_argument("--plot", help="FILE.png: S1 and ST with their intervals")
    s.set_defaults(run=cmd_sobol)

    s = db_command("tornado", "local sensitivities × range as a tornado chart")
    s.add_argument("--range", type=parse_range, action="append", help="FIELD=LO:HI (default: the sampled range)")
    s.add_argument("--method", help="only sensitivities of this method (needed when there are several)")
    s.add_argument("--plot", help="FILE.png (default <db dir>/<db stem>_figures/tornado_<study>_<grid>.png)")
    s.set_defaults(run=cmd_tornado)

    s = db_command("scatter", "the criterion against each sampled parameter")
    s.add_argument("--criterion", choices=CRITERIA, default="energy")
    s.add_argument("--axis", type=parse_axis, action="append",
                   help="PATH=KIND:LO:HI: the parameter's distribution, if the study does not give it "
                        "(log_uniform: log axis)")
    s.add_argument("--plot", help="FILE.png (default <db dir>/<db stem>_figures/scatter_<study>_<grid>_<criterion>.png)")
    s.set_defaults(run=cmd_scatter)
    return p


def main(argv=None):
    a = parser().parse_args(argv)
    a.run(a)


if __name__ == "__main__":
    main()
