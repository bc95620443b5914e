"""Reading a motopt results database (src/store/schema.md) for the plotting scripts.

Only the Python standard library, numpy and matplotlib (Debian's python3-numpy and
python3-matplotlib), run with /usr/bin/python3; load_frame alone needs pandas (python3-pandas).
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

SCHEMA_VERSION = 2  # the newest schema these scripts know
# Versions read: 2 adds the table `sensitivities` to 1 and changes nothing these scripts read.
READABLE_SCHEMA_VERSIONS = ("1", "2")
MAX_TICKS = 15  # an axis with at most this many values has a tick at each
MAX_LEGEND_CURVES = 12  # more curves than this and the legend would hide the plot

# A case's results as the scripts use them (columns of table results, plus the case status).
RESULT_COLUMNS = ("ipopt_status", "optimal", "energy", "objective", "iterations", "time_total",
                  "time_ipopt", "time_evaluations", "violation_dense", "tf")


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
    if meta.get("schema_version") not in READABLE_SCHEMA_VERSIONS:
        fail(f"{path}: schema version {meta.get('schema_version')}, this script reads "
             + " or ".join(READABLE_SCHEMA_VERSIONS))
    return conn


class Grid:
    """The cases of one grid of one study (re-runs of the study merged, each case once).

    axes: the grid's swept fields in study order; cases: dicts with 'fields' (path → value),
    'id', 'hash', 'status', 'reason' (cases.reason) and the RESULT_COLUMNS (None when the case has no result)."""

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
           "c.status AS status, c.reason AS reason, " + ", ".join(f"r.{k} AS {k}" for k in RESULT_COLUMNS) + " "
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
        case = {"fields": fields, "id": row["id"], "hash": row["hash"], "status": row["status"],
                "reason": row["reason"]}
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
    return save_as(fig, os.path.join(out_dir, name))


def save_as(fig, path, dpi=120):
    """Writes fig to path (its folder made when missing) and says so."""
    if os.path.dirname(path):
        os.makedirs(os.path.dirname(path), exist_ok=True)
    fig.savefig(path, dpi=dpi)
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


def plot_metric(ax, grid, group, metric, others, ylabel, all_x, legend=True, lines=True):
    """Draws `metric` against `group` on ax: one line per combination of the other groups;
    filled markers are optimal solutions, hollow ones not (the legend says so, and names the
    curves when there are 2 to MAX_LEGEND_CURVES). With lines=False (a sampled grid: pass
    others=[]) the points alone, not joined. Returns the number of curves."""
    import matplotlib.pyplot as plt  # noqa: F401  (backend chosen by the caller)
    cs = curves(grid, group, metric, others)
    categorical = not numeric(all_x)
    positions = {(_key(v)): i for i, v in enumerate(sort_values(all_x))}
    for label, pts in cs.items():
        xs = [positions[_key(p[0])] if categorical else p[0] for p in pts]
        ys = [p[1] for p in pts]
        line, = ax.plot(xs, ys, ls="-" if lines else "none", lw=1.2, label=label)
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
        if len(order) <= MAX_TICKS and lines:  # the swept values themselves as ticks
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


# --- One run of one grid, in design order (sampled grids, gsa.py) ---------------------------------

def latest_grid_runs(conn, study=None):
    """Every (study name, grid name) with the latest study run that lists it: a list of dicts
    {study, grid, study_id, cases, runs}, in the order the studies were first run. A study run
    again after its cases changed (edited design, new motopt version) has a new `studies` row; its
    grids are then those of the newest row."""
    sql = ("SELECT s.id AS study_id, s.name AS study, sc.grid AS grid, COUNT(*) AS n "
           "FROM study_cases sc JOIN studies s ON s.id = sc.study_id ")
    params = ()
    if study is not None:
        sql += "WHERE s.name = ? "
        params = (study,)
    sql += "GROUP BY s.id, sc.grid ORDER BY s.id, MIN(sc.study_index)"
    runs = OrderedDict()
    for row in conn.execute(sql, params):
        key = (row["study"], row["grid"])
        r = runs.setdefault(key, {"study": row["study"], "grid": row["grid"], "runs": 0})
        r["study_id"], r["cases"] = row["study_id"], row["n"]
        r["runs"] += 1
    if study is not None and not runs:
        names = [r[0] for r in conn.execute("SELECT DISTINCT name FROM studies ORDER BY id")]
        fail(f"no study named '{study}' (the database has: {', '.join(names) or 'none'})")
    return list(runs.values())


def pick_grid_run(conn, grid=None, study=None):
    """The run (from latest_grid_runs) of grid `grid` (the only grid of the database, or of
    `study`, when None); exits with a one-line error naming the choices when that is not one."""
    runs = latest_grid_runs(conn, study)
    names = ", ".join(f"{r['study']}/{r['grid']}" for r in runs) or "none"
    matches = [r for r in runs if grid is None or r["grid"] == grid]
    if not matches:
        fail(f"no grid named '{grid}' (grids: {names})")
    if len(matches) > 1:
        what = "several grids" if grid is None else f"grid '{grid}' is in several studies"
        fail(f"{what} ({', '.join(r['study'] + '/' + r['grid'] for r in matches)}): "
             + ("choose one with --grid" if grid is None else "choose one with --study"))
    return matches[0]


def load_grid_run(conn, run):
    """The cases of one grid run (from latest_grid_runs or pick_grid_run) as a Grid, in
    study_index order and with every index: a case the design lists twice (two sample points
    equal, so one hash) is there twice. Each case dict also holds its 'study_index'; the Grid has
    the study's `text` and `file` (as given to motopt run) as study_text, study_file."""
    sql = ("SELECT sc.study_index AS study_index, sc.fields AS fields, c.id AS id, c.hash AS hash, "
           "c.status AS status, c.reason AS reason, "
           + ", ".join(f"r.{k} AS {k}" for k in RESULT_COLUMNS) + " "
           "FROM study_cases sc JOIN cases c ON c.id = sc.case_id LEFT JOIN results r ON r.case_id = c.id "
           "WHERE sc.study_id = ? AND sc.grid = ? ORDER BY sc.study_index")
    g = Grid(run["study"], run["grid"])
    s = conn.execute("SELECT text, file FROM studies WHERE id = ?", (run["study_id"],)).fetchone()
    g.study_text, g.study_file = s["text"], s["file"]
    for row in conn.execute(sql, (run["study_id"], run["grid"])):
        fields = json.loads(row["fields"], object_pairs_hook=OrderedDict)
        for f in fields:
            if f not in g.axes:
                g.axes.append(f)
        case = {"fields": fields, "id": row["id"], "hash": row["hash"], "status": row["status"],
                "reason": row["reason"], "study_index": row["study_index"]}
        for k in RESULT_COLUMNS:
            case[k] = row[k]
        g.cases.append(case)
    return g


def load_frame(db, grid=None, study=None, case_toml=False):
    """A pandas DataFrame of the view case_results: one row per case, the result columns (NULL →
    NaN/None where a case has none) and one column per swept field, named by its dotted path.

    With `grid` (and `study` when several studies have a grid of that name), the rows are that
    grid's cases as its latest study run lists them (study_index order, repeats kept, as
    load_grid_run), with columns study, grid, study_index in front (those of study_cases, not of
    the first run that registered the case) and df.attrs["fields"] the grid's swept fields.
    `db` is a path or a connection from connect(); cases.case_toml is left out unless asked."""
    import pandas as pd
    conn = db if isinstance(db, sqlite3.Connection) else connect(db)
    columns = [r[1] for r in conn.execute("PRAGMA table_info(case_results)")]
    drop = {"case_id"} | (set() if case_toml else {"case_toml"})
    if grid is None and study is None:
        keep = [c for c in columns if c not in drop]
        sql = "SELECT " + ", ".join(f'cr."{c}"' for c in keep) + " FROM case_results cr ORDER BY cr.id"
        params = ()
    else:
        run = pick_grid_run(conn, grid, study)
        keep = [c for c in columns if c not in drop | {"grid", "study_index"}]
        sql = ("SELECT s.name AS study, sc.grid AS grid, sc.study_index AS study_index, "
               + ", ".join(f'cr."{c}"' for c in keep) + " "
               "FROM study_cases sc JOIN studies s ON s.id = sc.study_id JOIN case_results cr ON cr.id = sc.case_id "
               "WHERE sc.study_id = ? AND sc.grid = ? ORDER BY sc.study_index")
        params = (run["study_id"], run["grid"])
    cur = conn.execute(sql, params)
    names = [d[0] for d in cur.description]
    df = pd.DataFrame([tuple(r) for r in cur.fetchall()], columns=names)
    if grid is not None or study is not None:
        fields = []
        for (text,) in conn.execute("SELECT fields FROM study_cases WHERE study_id = ? AND grid = ?", params):
            fields += [f for f in json.loads(text, object_pairs_hook=OrderedDict) if f not in fields]
        df.attrs["fields"] = fields
    return df


# --- Units of case fields and criteria --------------------------------------------------------------

# The criterion's units (results.objective), by criterion.type (src/store/schema.md).
CRITERION_UNITS = {"energy": "J", "torque_squared": "N²·m²·s", "foot_speed": "m/s", "time": "s"}
# Used when the repository README (its `motopt keys` table) cannot be read.
FALLBACK_UNITS = {"friction.cr": "s/rad", "friction.uv": "N·m·s/rad", "friction.ud_scale": "",
                  "friction.uv_scale": "", "contact.mu": "", "contact.z_surf": "m", "contact.fz_min": "N",
                  "motion.tf": "s", "motion.tf_min": "s", "motion.tf_max": "s", "motion.npj": ""}
_KEY_UNITS = None


def key_units():
    """{case-file key: unit} from the table `motopt keys` writes into the repository's README.md
    ('' for dimensionless, written — there); FALLBACK_UNITS if that file cannot be read."""
    global _KEY_UNITS
    if _KEY_UNITS is None:
        readme = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "README.md")
        units = {}
        try:
            with open(readme, encoding="utf-8") as f:
                inside = False
                for line in f:
                    if "<!-- motopt keys: begin -->" in line:
                        inside = True
                    elif "<!-- motopt keys: end -->" in line:
                        break
                    elif inside and line.startswith("| `"):
                        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
                        if len(cells) >= 5:
                            units[cells[0].strip("`")] = "" if cells[4] == "—" else cells[4]
        except OSError:
            pass
        _KEY_UNITS = units or dict(FALLBACK_UNITS)
    return _KEY_UNITS


def field_unit(path):
    """The unit of a case field given by its dotted path ('' when dimensionless, None when
    unknown): `constraints.foot_speed[0].min` is the key `constraints.foot_speed[].min`,
    `constraints.joint_limits.lower_deg.RLEG_JOINT3` an entry of the table
    `constraints.joint_limits.lower_deg` (deg)."""
    units = key_units()
    generic = re.sub(r"\[\d+\]", "[]", path)
    for key in (path, generic, generic.rsplit(".", 1)[0]):
        if key in units:
            return units[key]
    if path in FALLBACK_UNITS:
        return FALLBACK_UNITS[path]
    return "deg" if re.search(r"_deg(\.|$)", path) else None


def field_label(path):
    """'path (unit)', 'path (dimensionless)' or 'path (unit unknown)'."""
    u = field_unit(path)
    return f"{path} ({u})" if u else f"{path} ({'dimensionless' if u == '' else 'unit unknown'})"


# --- One stored case, and its motion as motopt export samples it -----------------------------------

DEFAULT_MOTOPT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "build", "motopt")


def find_case(conn, key, db_name="database"):
    """The cases row (with its results columns) that `motopt export DB KEY` resolves: a case id,
    else a prefix of at least 6 hex digits of its hash; exits with one line naming KEY when there
    is none."""
    sql = ("SELECT c.*, " + ", ".join(f"r.{k} AS {k}" for k in RESULT_COLUMNS) + " FROM cases c "
           "LEFT JOIN results r ON r.case_id = c.id WHERE ")
    row = None
    if key.isdigit():
        row = conn.execute(sql + "c.id = ?", (int(key),)).fetchone()
    if row is None and re.fullmatch(r"[0-9a-fA-F]{6,}", key):
        rows = conn.execute(sql + "substr(c.hash, 1, length(?1)) = ?1 LIMIT 2", (key.lower(),)).fetchall()
        if len(rows) > 1:
            fail(f"{db_name}: case '{key}': several cases have a hash starting so (give more digits)")
        row = rows[0] if rows else None
    if row is None:
        fail(f"{db_name}: no case with id or hash prefix '{key}'")
    return row


def label_names(fields):
    """Short names for case labels: the last two components of each dotted path
    (`lower_deg.RLEG_JOINT3`, `friction.cr`), the whole path where that is ambiguous."""
    last = [".".join(f.split(".")[-2:]) for f in fields]
    return {f: (l if last.count(l) == 1 else f) for f, l in zip(fields, last)}


def case_label(row, names=None):
    """'case ID (hash prefix): field = value, …' with the swept fields by their short names."""
    fields = json.loads(row["fields"] or "{}", object_pairs_hook=OrderedDict)
    names = names or label_names(list(fields))

    def unit(path):
        u = field_unit(path)
        return f" {u}" if u else ""
    desc = ", ".join(f"{names.get(k, k)} = {value_text(v)}{unit(k)}" for k, v in fields.items())
    return f"case {row['id']} ({row['hash'][:8]})" + (f": {desc}" if desc else "")


def export_csv(motopt, db, key, rate, tmp):
    """Runs `motopt export DB KEY --csv FILE --rate HZ` and reads FILE with pandas (one column per
    header entry, e.g. `q_RLEG_JOINT3 [rad]`; the CoP is NaN where f_z = 0). A failing export ends
    the script with motopt's own message and exit status."""
    import subprocess
    import pandas as pd
    if not os.access(motopt, os.X_OK):
        fail(f"{motopt}: no motopt binary there (build it, or give --motopt)")
    path = os.path.join(tmp, f"case_{safe_name(key)}.csv")
    run = subprocess.run([motopt, "export", db, key, "--csv", path, "--rate", repr(float(rate))],
                         capture_output=True, text=True)
    if run.returncode != 0:
        sys.stderr.write(run.stderr)
        sys.exit(run.returncode)
    return pd.read_csv(path)


# --- What kind of design a grid is ------------------------------------------------------------------

def grid_kind(conn, grid):
    """'grid' (a Cartesian product of axes, drawn with lines) or 'sample' (a `kind = "sample"` grid
    or a `points` file: points drawn as points), from the [[grid]] table of the study's newest run
    text; a grid whose text cannot be read counts as 'grid' when its cases form the product of its
    axes' values, else as 'sample'."""
    import tomllib
    row = conn.execute("SELECT text FROM studies WHERE name = ? ORDER BY id DESC LIMIT 1", (grid.study,)).fetchone()
    try:
        data = tomllib.loads(row["text"] if row else "")
        for g in data.get("grid", []) if isinstance(data.get("grid"), list) else []:
            if isinstance(g, dict) and g.get("name") == grid.name:
                if g.get("kind", "grid") == "sample" or "points" in g or g.get("kind") == "points":
                    return "sample"
                return "grid"
    except (tomllib.TOMLDecodeError, TypeError):
        pass
    groups = grid.groups()
    combos = {tuple(_key(c["fields"].get(g[0])) for g in groups) for c in grid.cases}
    product = 1
    for g in groups:
        product *= len({_key(c["fields"].get(g[0])) for c in grid.cases})
    return "grid" if len(combos) == product else "sample"
