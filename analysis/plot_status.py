#!/usr/bin/python3
"""Convergence status maps: how Ipopt ended on each case of a grid.

For each grid and each pair of its swept axes (fields zipped together count as one axis), one
figure: a map over the two axes, one cell per case, coloured by Ipopt's return status (cases the
runner could not finish and cases not yet solved have their own colours) and labelled with the
iteration count. A grid with more axes gets one panel per combination of the remaining axes; a
grid with a single axis gets a one-row strip.

    /usr/bin/python3 analysis/plot_status.py results/friction.sqlite [--out DIR] [--study NAME]
"""
import itertools

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

import motopt_results as mr  # noqa: E402

FAILED = "runner failure (see cases.reason)"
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


def category(case):
    if case["status"] == "done":
        return case["ipopt_status"] or "unknown"
    if case["status"] == "failed":
        return FAILED
    return NOT_SOLVED


def colour_of(cat, extra):
    if cat in STATUS_COLOURS:
        return STATUS_COLOURS[cat]
    if cat not in extra:
        extra[cat] = EXTRA_COLOURS[len(extra) % len(EXTRA_COLOURS)]
    return extra[cat]


def draw_map(ax, cases, xg, yg, cats, labelled):
    """One panel: cells over (xg, yg) (yg None: a strip). Returns nothing; missing cells are white."""
    xs = mr.sort_values([c["fields"].get(xg[0]) for c in cases])
    ys = mr.sort_values([c["fields"].get(yg[0]) for c in cases]) if yg else [None]
    xi = {mr._key(v): i for i, v in enumerate(xs)}
    yi = {mr._key(v): i for i, v in enumerate(ys)}
    grid = np.full((len(ys), len(xs)), np.nan)
    for c in cases:
        i = yi[mr._key(c["fields"].get(yg[0]))] if yg else 0
        j = xi[mr._key(c["fields"].get(xg[0]))]
        grid[i, j] = cats.index(category(c))
        if labelled and c["status"] == "done" and c["iterations"] is not None:
            ax.text(j, i, str(c["iterations"]), ha="center", va="center", fontsize=7,
                    color="white" if category(c) in ("Solve_Succeeded", FAILED) else "black")
    return xs, ys, grid


def main():
    conn, out, study = mr.open_from_arguments(__doc__)
    written = 0
    for grid in mr.load_grids(conn, study):
        groups = grid.groups()
        if not groups:
            continue
        pairs = list(itertools.combinations(groups, 2)) if len(groups) >= 2 else [(groups[0], None)]
        for xg, yg in pairs:
            rest = [g for g in groups if g is not xg and g is not yg]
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
            known = list(STATUS_COLOURS)
            cats = sorted({category(c) for k in keys for c in panels[k]},
                          key=lambda s: (known.index(s) if s in known else len(known), s))
            extra = {}
            cmap = ListedColormap([colour_of(s, extra) for s in cats])
            cols = min(len(keys), 3)
            rows = (len(keys) + cols - 1) // cols
            nx = len(mr.sort_values([c["fields"].get(xg[0]) for c in grid.cases]))
            ny = len(mr.sort_values([c["fields"].get(yg[0]) for c in grid.cases])) if yg else 1
            w = min(5.5, 1.2 + 0.45 * nx)
            h = min(5.0, 1.2 + 0.4 * ny)
            legend_rows = (len(cats) + 1) // 2
            size = (max(MIN_WIDTH, w * cols + 0.5), h * rows + 0.9 + 0.2 * legend_rows)
            fig, axes = plt.subplots(rows, cols, figsize=size, squeeze=False)
            labelled = nx * ny <= MAX_LABELLED_CELLS
            names = mr.short_names([g[0] for g in rest])
            for n, k in enumerate(keys):
                ax = axes[n // cols][n % cols]
                xs, ys, m = draw_map(ax, panels[k], xg, yg, cats, labelled)
                ax.imshow(np.ma.masked_invalid(m), cmap=cmap, vmin=-0.5, vmax=len(cats) - 0.5, origin="lower",
                          aspect="auto", interpolation="nearest")
                ax.set_xticks(range(len(xs)))
                ax.set_xticklabels([mr.value_text(v) for v in xs], rotation=45 if len(xs) > 6 else 0,
                                   fontsize=8)
                ax.set_xlabel(mr.group_label(xg), fontsize=8)
                if yg:
                    ax.set_yticks(range(len(ys)))
                    ax.set_yticklabels([mr.value_text(v) for v in ys], fontsize=8)
                    ax.set_ylabel(mr.group_label(yg), fontsize=8)
                else:
                    ax.set_yticks([])
                if rest:
                    ax.set_title(", ".join(f"{names[g[0]]} = {mr.value_text(v)}" for g, v in zip(rest, k)),
                                 fontsize=8)
            for n in range(len(keys), rows * cols):
                axes[n // cols][n % cols].axis("off")
            handles = [Patch(facecolor=colour_of(s, extra), edgecolor="0.5", label=s) for s in cats]
            fig.legend(handles=handles, loc="lower center", ncol=min(2, len(handles)), fontsize=7,
                       frameon=False)
            fig.suptitle(f"{grid.title()}: Ipopt status" + (" (cells: iterations)" if labelled else ""),
                         fontsize=10)
            fig.tight_layout(rect=(0, (0.2 * legend_rows + 0.1) / fig.get_figheight(), 1, 1))
            mr.save(fig, out, mr.figure_name("status", grid, xg[0], *([yg[0]] if yg else [])))
            plt.close(fig)
            written += 1
    if written == 0:
        print("no grid with a swept axis: nothing to plot")


if __name__ == "__main__":
    main()
