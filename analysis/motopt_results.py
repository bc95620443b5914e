"""Reading a motopt results database (src/store/schema.md) for the plotting scripts.

Only the Python standard library, numpy and matplotlib (Debian's python3-numpy and
python3-matplotlib), run with /usr/bin/python3.
"""
import argparse
import json
import math
import os
import re
import sqlite3
import sys
import urllib.parse
from collections import OrderedDict

SCHEMA_VERSION = 2  # src/store/schema.md; version 2 added table sensitivities, which these scripts do not read
MAX_TICKS = 15  # an axis with at most this many values has a tick at each
MAX_LEGEND_CURVES = 12  # more curves than this and the legend would hide the plot

# A case's results as the scripts use them (columns of table results, plus the case status).
RESULT_COLUMNS = ("ipopt_status", "optimal", "energy", "iterations", "time_total", "time_ipopt",
                  "time_evaluations", "violation_dense", "tf")


def fail(message):
    """One line on stderr, exit status 2 (as the motopt binary does for bad input)."""
    prog = os.path.basename(sys.argv[0])
    sys.stderr.write(f"{prog}: error: {message}\n")
    sys.exit(2)


def connect(path):
    """Opens a results database read-only; exits with a one-line error if it is not one."""
    if not os.path.isfile(path):
        fail(f"{path}: no such results database")
    try:
        uri = "file:" + urllib.parse.quote(os.path.abspath(path)) + "?mode=ro"
        conn = sqlite3.connect(uri, uri=True, timeout=5.0)
        conn.row_factory = sqlite3.Row
        meta = dict(conn.execute("SELECT key, value FROM meta").fetchall())
    except sqlite3.DatabaseError as e:
        fail(f"{path}: not a motopt results database ({e})")
    if meta.get("application") != "motopt":
        fail(f"{path}: not a motopt results database")
    if meta.get("schema_version") != str(SCHEMA_VERSION):
        fail(f"{path}: schema version {meta.get('schema_version')}, this script reads {SCHEMA_VERSION}")
    return conn


class Grid:
    """The cases of one grid of one study (re-runs of the study merged, each case once).

    axes: the grid's swept fields in study order; cases: dicts with 'fields' (path → value),
    'id', 'hash', 'status' and the RESULT_COLUMNS (None when the case has no result)."""

    def __init__(self, study, name):
        self.study = study
        self.name = name
        self.axes = []
        self.cases = []

    def title(self):
        return f"{self.study} / {self.name}"

    def groups(self):
        """The grid's axes as groups of fields that vary together (a [[grid.zip]] gives one group
        of several fields); fields with a single value are left out. Each group is a list of
        field paths, the first one used for the plot axis."""
        varying = [a for a in self.axes if len({_key(c["fields"].get(a)) for c in self.cases}) > 1]
        groups = []
        for a in varying:
            for g in groups:
                if _zipped(self.cases, g[0], a):
                    g.append(a)
                    break
            else:
                groups.append([a])
        return groups


def open_from_arguments(doc):
    """The command line every grid plot shares: DB [--out DIR] [--study NAME].
    Returns (connection, output directory, study name or None)."""
    p = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    p.add_argument("db", help="results database (.sqlite)")
    p.add_argument("--out", help="output directory (default: <db dir>/<db stem>_figures)")
    p.add_argument("--study", help="only this study (by name)")
    a = p.parse_args()
    return connect(a.db), a.out or default_out_dir(a.db), a.study


def _key(v):
    """A hashable, order-stable version of a field value."""
    return json.dumps(v, sort_keys=True) if isinstance(v, (list, dict)) else v


def _zipped(cases, a, b):
    """True when fields a and b determine each other over the cases (a one-to-one map)."""
    ab, ba = {}, {}
    for c in cases:
        va, vb = _key(c["fields"].get(a)), _key(c["fields"].get(b))
        if ab.setdefault(va, vb) != vb or ba.setdefault(vb, va) != va:
            return False
    return True


def load_grids(conn, study=None):
    """Every (study name, grid) with its cases, in the order the studies were first run."""
    sql = ("SELECT s.name AS study, sc.grid AS grid, sc.fields AS fields, c.id AS id, c.hash AS hash, "
           "c.status AS status, " + ", ".join(f"r.{k} AS {k}" for k in RESULT_COLUMNS) + " "
           "FROM study_cases sc JOIN studies s ON s.id = sc.study_id JOIN cases c ON c.id = sc.case_id "
           "LEFT JOIN results r ON r.case_id = c.id ")
    params = ()
    if study is not None:
        sql += "WHERE s.name = ? "
        params = (study,)
    sql += "ORDER BY s.id, sc.study_index"
    grids = OrderedDict()
    seen = set()
    for row in conn.execute(sql, params):
        key = (row["study"], row["grid"])
        g = grids.get(key)
        if g is None:
            g = grids[key] = Grid(*key)
        if (key, row["id"]) in seen:
            continue
        seen.add((key, row["id"]))
        fields = json.loads(row["fields"], object_pairs_hook=OrderedDict)
        for f in fields:
            if f not in g.axes:
                g.axes.append(f)
        case = {"fields": fields, "id": row["id"], "hash": row["hash"], "status": row["status"]}
        for k in RESULT_COLUMNS:
            case[k] = row[k]
        g.cases.append(case)
    if study is not None and not grids:
        names = [r[0] for r in conn.execute("SELECT DISTINCT name FROM studies ORDER BY id")]
        fail(f"no study named '{study}' (the database has: {', '.join(names) or 'none'})")
    return list(grids.values())


def short_names(fields):
    """The last component of each dotted path, or the whole path where that is ambiguous."""
    last = [f.rsplit(".", 1)[-1] for f in fields]
    return {f: (l if last.count(l) == 1 else f) for f, l in zip(fields, last)}


def value_text(v):
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def group_label(group):
    return group[0] if len(group) == 1 else f"{group[0]} (with {', '.join(group[1:])})"


def is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def order_key(v):
    """Sorts numbers by value before anything else by its text."""
    return (0, v) if is_number(v) else (1, str(v))


def sort_values(values):
    """The distinct values, numbers in increasing order, then anything else in text order."""
    return sorted({_key(v) for v in values}, key=order_key)


def numeric(values):
    return all(is_number(v) for v in values)


def use_log_scale(values):
    """Logarithmic axis for positive numbers spanning at least two decades (e.g. a logspace axis)."""
    return numeric(values) and len(values) > 1 and min(values) > 0 and max(values) / min(values) >= 100.0


def figure_name(kind, grid, *fields):
    """kind_<study>_<grid>_<field>[_<field>].png"""
    return "_".join([kind, safe_name(grid.study), safe_name(grid.name)] + [safe_name(f) for f in fields]) + ".png"


def safe_name(text):
    return re.sub(r"[^A-Za-z0-9.+-]+", "_", text).strip("_")


def default_out_dir(db_path):
    """<db dir>/<db stem>_figures."""
    d, f = os.path.split(os.path.abspath(db_path))
    return os.path.join(d, os.path.splitext(f)[0] + "_figures")


def save(fig, out_dir, name):
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, name)
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")
    return path


def curves(grid, group, metric, others):
    """For x-axis group `group`: {label: [(x, y, optimal), …]} with one curve per combination of
    the other groups' values, the points of done cases whose `metric` is not NULL, sorted by x.
    A label names every field of the other groups (zipped partners in parentheses)."""
    names = short_names([f for g in others for f in g])
    points = OrderedDict()
    first = {}
    for c in grid.cases:
        if c["status"] != "done" or c[metric] is None:
            continue
        k = tuple(_key(c["fields"].get(g[0])) for g in others)
        first.setdefault(k, c)
        points.setdefault(k, []).append((c["fields"].get(group[0]), c[metric], bool(c["optimal"])))

    def label(c):
        parts = []
        for g in others:
            text = f"{names[g[0]]} = {value_text(c['fields'].get(g[0]))}"
            if len(g) > 1:
                partners = (f"{names[f]} = {value_text(c['fields'].get(f))}" for f in g[1:])
                text += " (" + ", ".join(partners) + ")"
            parts.append(text)
        return ", ".join(parts) or grid.name

    ordered = OrderedDict()
    for k in sorted(points, key=lambda k: [order_key(x) for x in k]):
        ordered[label(first[k])] = sorted(points[k], key=lambda p: order_key(p[0]))
    return ordered


def plot_metric(ax, grid, group, metric, others, ylabel, all_x, legend=True):
    """Draws `metric` against `group` on ax: one line per combination of the other groups;
    filled markers are optimal solutions, hollow ones not (the legend says so, and names the
    curves when there are 2 to MAX_LEGEND_CURVES). Returns the number of curves."""
    import matplotlib.pyplot as plt  # noqa: F401  (backend chosen by the caller)
    cs = curves(grid, group, metric, others)
    categorical = not numeric(all_x)
    positions = {(_key(v)): i for i, v in enumerate(sort_values(all_x))}
    for label, pts in cs.items():
        xs = [positions[_key(p[0])] if categorical else p[0] for p in pts]
        ys = [p[1] for p in pts]
        line, = ax.plot(xs, ys, "-", lw=1.2, label=label)
        col = line.get_color()
        for x, y, opt in zip(xs, ys, [p[2] for p in pts]):
            ax.plot([x], [y], "o", ms=5, color=col, mfc=col if opt else "white")
    order = sort_values(all_x)
    if categorical:
        ax.set_xticks(range(len(order)))
        ax.set_xticklabels([value_text(v) for v in order], rotation=30, ha="right")
    else:
        if use_log_scale(all_x):
            ax.set_xscale("log")
        if len(order) <= MAX_TICKS:  # the swept values themselves as ticks
            ax.set_xticks(order)
            ax.set_xticklabels([value_text(v) for v in order])
            ax.minorticks_off()
    if legend:
        from matplotlib.lines import Line2D
        handles, _ = ax.get_legend_handles_labels()
        if len(cs) <= 1 or len(cs) > MAX_LEGEND_CURVES:
            handles = []
        handles += [Line2D([], [], ls="", marker="o", ms=5, color="0.3", label="optimal"),
                    Line2D([], [], ls="", marker="o", ms=5, color="0.3", mfc="white", label="not optimal")]
        ax.legend(handles=handles, fontsize=7)
    ax.set_xlabel(group_label(group))
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    return len(cs)


def finite(v):
    return v is not None and isinstance(v, (int, float)) and math.isfinite(v)
