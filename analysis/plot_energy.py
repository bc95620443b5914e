#!/usr/bin/python3
"""Energy against each swept axis of every grid of a results database.

For each grid and each axis it sweeps, one figure: the energy of eq. (20) of the done cases
against that axis, one curve per combination of the grid's other axes (fields zipped together
count as one axis); a sampled grid (`kind = "sample"`, a points file) as points, not joined,
one figure per field. Filled markers: Ipopt found an optimal solution; hollow: it stopped otherwise.

    /usr/bin/python3 analysis/plot_energy.py results/friction.sqlite [--out DIR] [--study NAME]
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import motopt_results as mr  # noqa: E402


def figures(conn, grid):
    """The energy figures of one grid: a (figure, file name) per swept axis; none without a done
    case with an energy."""
    groups = grid.groups()
    done = [c for c in grid.cases if c["status"] == "done" and c["energy"] is not None]
    if not groups or not done:
        return []
    sampled = mr.grid_kind(conn, grid) == "sample"
    out = []
    for group in groups:
        # A grid: one line per combination of the other axes; a sample: its points, not joined.
        others = [] if sampled else [g for g in groups if g is not group]
        fig, ax = plt.subplots(figsize=(7, 4.5))
        all_x = [c["fields"].get(group[0]) for c in done]
        mr.plot_metric(ax, grid, group, "energy", others, "energy (J)", all_x, lines=not sampled)
        ax.set_xlabel(mr.field_label(group[0]) if len(group) == 1 else mr.group_label(group))
        missing = len(grid.cases) - len(done)
        note = f"\n({missing} case(s) without a result not shown)" if missing else ""
        kind = " (sampled: points)" if sampled else ""
        ax.set_title(f"{grid.title()}{kind}: energy against {group[0]}{note}", fontsize=10)
        fig.tight_layout()
        out.append((fig, mr.figure_name("energy", grid, group[0])))
    return out


def main():
    conn, out, study = mr.open_from_arguments(__doc__)
    written = 0
    for grid in mr.load_grids(conn, study):
        for fig, name in figures(conn, grid):
            mr.save(fig, out, name)
            plt.close(fig)
            written += 1
    if written == 0:
        print("no grid with a swept axis and a done case with an energy: nothing to plot")


if __name__ == "__main__":
    main()
