#!/usr/bin/python3
"""Convergence status maps: how Ipopt ended on each case of a grid.

For each grid and each pair of its swept axes (fields zipped together count as one axis), one
figure: a map over the two axes, one cell per case, coloured by Ipopt's return status (cases the
runner could not finish and cases not yet solved have their own colours) and labelled with the
iteration count. A grid with more axes gets one panel per combination of the remaining axes; a
grid with a single axis gets a one-row strip. A case the runner could not finish is labelled
with a letter, and the legend gives that letter's reason (cases.reason, e.g. a timeout). A sampled
grid (`kind = "sample"` or a points file) is drawn as points, one scatter plot per pair of fields.

    /usr/bin/python3 analysis/plot_status.py results/friction.sqlite [--out DIR] [--study NAME]
"""
import itertools
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

import motopt_results as mr  # noqa: E402

FAILED = "runner failure"  # cases.status = 'failed': the category names its reason
NOT_SOLVED = "not solved yet"
# Ipopt's ApplicationReturnStatus names: greens for converged, warm colours for stopped by a
# limit, reds and purples for failures.
STATUS_COLOURS = {
    "Solve_Succeeded": "#1a9641",
    "Solved_To_Acceptable_Level": "#a6d96a",
    "Feasible_Point_Found": "#d9ef8b",
    "Maximum_Iterations_Exceeded": "#fdae61",
    "Maximum_CpuTime_Exceeded": "#f46d43",
    "Search_Direction_Becomes_Too_Small": "#fee08b",
    "Diverging_Iterates": "#9e0142",
    "Restoration_Failed": "#d73027",
    "Error_In_Step_Computation": "#762a83",
    "Infeasible_Problem_Detected": "#5e3c99",
    "Invalid_Number_Detected": "#40004b",
    "User_Requested_Stop": "#bababa",
    FAILED: "#000000",
    NOT_SOLVED: "#e0e0e0",
}
EXTRA_COLOURS = plt.get_cmap("tab20").colors
MAX_PANELS = 12          # combinations of the remaining axes drawn per figure
MAX_LABELLED_CELLS = 400  # above this, no iteration counts in the cells
MIN_WIDTH = 6.5           # in: room for the legend


FAILED_COLOURS = ("#000000", "#8c510a", "#543005", "#4d4d4d", "#01665e", "#003c30")


NUMBER = re.compile(r"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?")


def reason_text(reason):
    """The first line of a runner's failure reason."""
    lines = (reason or "").strip().splitlines()
    return lines[0] if lines else "no reason recorded"


def reason_groups(reasons):
    """{reason: its legend text}: reasons that differ only in their numbers ('timeout after 0.21s
    (limit 0.01s)', '… 0.22s …') share one text, where a number that differs among them is '…'
    and one they share is kept ('timeout after …s (limit 0.01s)')."""
    groups = {}
    for r in set(reasons):
        groups.setdefault(NUMBER.sub("#", reason_text(r)), []).append(r)
    out = {}
    for members in groups.values():
        parts = NUMBER.split(reason_text(members[0]))
        numbers = [NUMBER.findall(reason_text(r)) for r in members]
        text = parts[0]
        for k, rest in enumerate(parts[1:]):
            values = {n[k] for n in numbers}
            text += (values.pop() if len(values) == 1 else "…") + rest
        for r in members:
            out[r] = text
    return out


def categories(cases):
    """{case id: category}: Ipopt's return status for a done case, 'runner failure: REASON' for a
    failed one (its cases.reason, reasons that differ only in numbers merged by reason_groups),
    'not solved yet' for a pending or running one."""
    texts = reason_groups(c["reason"] for c in cases if c["status"] == "failed")
    out = {}
    for c in cases:
        if c["status"] == "done":
            out[c["id"]] = c["ipopt_status"] or "unknown"
        elif c["status"] == "failed":
            out[c["id"]] = f"{FAILED}: {texts[c['reason']]}"
        else:
            out[c["id"]] = NOT_SOLVED
    return out


def is_failure(cat):
    return cat.startswith(FAILED + ":")


def order_categories(cats):
    known = list(STATUS_COLOURS)

    def key(s):
        if is_failure(s):
            return (known.index(FAILED), s)
        return (known.index(s) if s in known else len(known), s)
    return sorted(set(cats), key=key)


def failure_letters(cats):
    """{failure category: 'a', 'b', …}, in the order of `cats`."""
    fails = [c for c in cats if is_failure(c)]
    return {c: chr(ord("a") + k) if k < 26 else str(k) for k, c in enumerate(fails)}


def legend_labels(cats):
    """The legend's text of each category: a failure's with its letter, '(a) runner failure: …'."""
    letters = failure_letters(cats)
    return [f"({letters[c]}) {c}" if c in letters else c for c in cats]


def colour_of(cat, extra):
    if cat in STATUS_COLOURS:
        return STATUS_COLOURS[cat]
    if is_failure(cat):
        n = sum(1 for k in extra if is_failure(k)) if cat not in extra else None
        if cat not in extra:
            extra[cat] = FAILED_COLOURS[n % len(FAILED_COLOURS)]
        return extra[cat]
    if cat not in extra:
        extra[cat] = EXTRA_COLOURS[sum(1 for k in extra if not is_failure(k)) % len(EXTRA_COLOURS)]
    return extra[cat]


def draw_map(ax, cases, xg, yg, cats, cat_of, labelled):
    """One panel: cells over (xg, yg) (yg None: a strip), labelled with the iteration count, or a
    failed case's letter. Returns (x values, y values, the category index of each cell); missing
    cells are NaN (white)."""
    xs = mr.sort_values([c["fields"].get(xg[0]) for c in cases])
    ys = mr.sort_values([c["fields"].get(yg[0]) for c in cases]) if yg else [None]
    xi = {mr._key(v): i for i, v in enumerate(xs)}
    yi = {mr._key(v): i for i, v in enumerate(ys)}
    letters = failure_letters(cats)
    grid = np.full((len(ys), len(xs)), np.nan)
    for c in cases:
        i = yi[mr._key(c["fields"].get(yg[0]))] if yg else 0
        j = xi[mr._key(c["fields"].get(xg[0]))]
        cat = cat_of[c["id"]]
        grid[i, j] = cats.index(cat)
        text = letters.get(cat) or (str(c["iterations"]) if c["status"] == "done" and c["iterations"] is not None
                                    else None)
        if labelled and text:
            dark = cat == "Solve_Succeeded" or is_failure(cat) or cat in ("Diverging_Iterates", "Invalid_Number_Detected",
                                                                           "Error_In_Step_Computation",
                                                                           "Infeasible_Problem_Detected")
            ax.text(j, i, text, ha="center", va="center", fontsize=7, color="white" if dark else "black")
    return xs, ys, grid


def draw_points(ax, cases, xg, yg, cats, cat_of, extra):
    """One panel of a sampled grid: each case a point at its values of (xg, yg) (yg None: on a
    line), coloured by its category; a failed case is a cross."""
    xs = [c["fields"].get(xg[0]) for c in cases]
    categorical = not mr.numeric(xs)
    positions = {mr._key(v): i for i, v in enumerate(mr.sort_values(xs))}
    for cat in cats:
        sel = [c for c in cases if cat_of[c["id"]] == cat]
        if not sel:
            continue
        x = [positions[mr._key(c["fields"].get(xg[0]))] if categorical else c["fields"].get(xg[0]) for c in sel]
        y = [c["fields"].get(yg[0]) for c in sel] if yg else [0.0] * len(sel)
        ax.scatter(x, y, s=28, marker="X" if is_failure(cat) else "o", color=colour_of(cat, extra),
                   edgecolors="0.3", linewidths=0.5, zorder=3)
    if categorical:
        order = mr.sort_values(xs)
        ax.set_xticks(range(len(order)))
        ax.set_xticklabels([mr.value_text(v) for v in order], rotation=30, ha="right", fontsize=8)
    elif mr.use_log_scale(xs):
        ax.set_xscale("log")
    if yg and mr.numeric([c["fields"].get(yg[0]) for c in cases]) and \
            mr.use_log_scale([c["fields"].get(yg[0]) for c in cases]):
        ax.set_yscale("log")
    ax.tick_params(labelsize=8)
    ax.grid(True, alpha=0.3)


def figures(conn, grid):
    """The status figures of one grid: for each pair of its axes (or its one axis) a
    (figure, file name, categories in legend order, {case id: category}) tuple."""
    groups = grid.groups()
    if not groups:
        return []
    sampled = mr.grid_kind(conn, grid) == "sample"
    cat_of = categories(grid.cases)
    pairs = list(itertools.combinations(groups, 2)) if len(groups) >= 2 else [(groups[0], None)]
    if sampled and len(groups) > 2:  # every pair of sampled fields, but a sample has no "other axes" panels
        pairs = pairs[:MAX_PANELS]
    out = []
    for xg, yg in pairs:
        rest = [] if sampled else [g for g in groups if g is not xg and g is not yg]
        # Panels: one per combination of the remaining axes' values.
        panels = {}
        for c in grid.cases:
            k = tuple(mr._key(c["fields"].get(g[0])) for g in rest)
            panels.setdefault(k, []).append(c)
        keys = sorted(panels, key=lambda k: [mr.order_key(v) for v in k])
        if len(keys) > MAX_PANELS:
            print(f"{grid.title()}: {len(keys)} combinations of the other axes, "
                  f"drawing the first {MAX_PANELS}")
            keys = keys[:MAX_PANELS]
        cats = order_categories(cat_of[c["id"]] for k in keys for c in panels[k])
        extra = {}
        cmap = ListedColormap([colour_of(s, extra) for s in cats])
        cols = min(len(keys), 3)
        rows = (len(keys) + cols - 1) // cols
        nx = len(mr.sort_values([c["fields"].get(xg[0]) for c in grid.cases]))
        ny = len(mr.sort_values([c["fields"].get(yg[0]) for c in grid.cases])) if yg else 1
        if sampled:
            w, h = 5.0, (4.0 if yg else 1.6)
        else:
            w = min(5.5, 1.2 + 0.45 * nx)
            h = min(5.0, 1.2 + 0.4 * ny)
        labels = legend_labels(cats)
        ncol = 1 if max(len(t) for t in labels) > 45 else min(2, len(labels))
        legend_rows = (len(cats) + ncol - 1) // ncol
        size = (max(MIN_WIDTH, w * cols + 0.5), h * rows + 0.9 + 0.2 * legend_rows)
        fig, axes = plt.subplots(rows, cols, figsize=size, squeeze=False)
        labelled = nx * ny <= MAX_LABELLED_CELLS
        names = mr.short_names([g[0] for g in rest])
        for n, k in enumerate(keys):
            ax = axes[n // cols][n % cols]
            if sampled:
                draw_points(ax, panels[k], xg, yg, cats, cat_of, extra)
            else:
                xs, ys, m = draw_map(ax, panels[k], xg, yg, cats, cat_of, labelled)
                ax.imshow(np.ma.masked_invalid(m), cmap=cmap, vmin=-0.5, vmax=len(cats) - 0.5, origin="lower",
                          aspect="auto", interpolation="nearest")
                ax.set_xticks(range(len(xs)))
                ax.set_xticklabels([mr.value_text(v) for v in xs], rotation=45 if len(xs) > 6 else 0,
                                   fontsize=8)
                for b in np.arange(0.5, len(xs) - 1):  # white lines between the cells
                    ax.axvline(b, color="white", lw=1.0)
                for b in np.arange(0.5, len(ys) - 1):
                    ax.axhline(b, color="white", lw=1.0)
            ax.set_xlabel(mr.field_label(xg[0]) if len(xg) == 1 else mr.group_label(xg), fontsize=8)
            if yg:
                if not sampled:
                    ax.set_yticks(range(len(ys)))
                    ax.set_yticklabels([mr.value_text(v) for v in ys], fontsize=8)
                ax.set_ylabel(mr.field_label(yg[0]) if len(yg) == 1 else mr.group_label(yg), fontsize=8)
            else:
                ax.set_yticks([])
            if rest:
                ax.set_title(", ".join(f"{names[g[0]]} = {mr.value_text(v)}" for g, v in zip(rest, k)),
                             fontsize=8)
        for n in range(len(keys), rows * cols):
            axes[n // cols][n % cols].axis("off")
        counts = {c: sum(1 for k in keys for x in panels[k] if cat_of[x["id"]] == c) for c in cats}
        handles = [Patch(facecolor=colour_of(s, extra), edgecolor="0.5", label=f"{t} ({counts[s]})")
                   for s, t in zip(cats, labels)]
        fig.legend(handles=handles, loc="lower center", ncol=ncol, fontsize=7, frameon=False)
        what = ("sampled points, coloured by Ipopt status" if sampled else
                "Ipopt status" + ((" (cells: iterations" + ("; letters: runner failures)" if failure_letters(cats)
                                                             else ")")) if labelled else ""))
        fig.suptitle(f"{grid.title()}: {what}", fontsize=10)
        fig.tight_layout(rect=(0, (0.2 * legend_rows + 0.1) / fig.get_figheight(), 1, 1))
        out.append((fig, mr.figure_name("status", grid, xg[0], *([yg[0]] if yg else [])), cats, cat_of))
    return out


def main():
    conn, out, study = mr.open_from_arguments(__doc__)
    written = 0
    for grid in mr.load_grids(conn, study):
        for fig, name, cats, cat_of in figures(conn, grid):
            mr.save(fig, out, name)
            plt.close(fig)
            written += 1
        cat_of = categories(grid.cases)
        letters = failure_letters(order_categories(cat_of.values()))
        for c in grid.cases:
            if cat_of[c["id"]] in letters:  # each failed case with its own reason
                print(f"{grid.title()}: case {c['id']} ({letters[cat_of[c['id']]]}) {FAILED}: {reason_text(c['reason'])}")
    if written == 0:
        print("no grid with a swept axis: nothing to plot")


if __name__ == "__main__":
    main()
