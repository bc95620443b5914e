#!/usr/bin/python3
"""Ipopt iterations and total solve time against the discretization fields of a study.

For each grid sweeping motion.npj, discretization.constraint_instants or
discretization.integration_points (alone or zipped with other fields), one figure with two
panels: iterations and time_total of the done cases against that field, one curve per
combination of the grid's other axes. Filled markers: optimal; hollow: not.

    /usr/bin/python3 analysis/plot_discretization.py results/discretization.sqlite [--out DIR] [--study NAME]
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import motopt_results as mr  # noqa: E402

DISCRETIZATION_FIELDS = ("motion.npj", "discretization.constraint_instants",
                         "discretization.integration_points")


def main():
    conn, out, study = mr.open_from_arguments(__doc__)
    written = 0
    for grid in mr.load_grids(conn, study):
        groups = grid.groups()
        done = [c for c in grid.cases if c["status"] == "done"]
        for group in groups:
            if not any(f in DISCRETIZATION_FIELDS for f in group) or not done:
                continue
            # The discretization field names the x axis even when zipped after another field.
            x_field = next(f for f in group if f in DISCRETIZATION_FIELDS)
            xgroup = [x_field] + [f for f in group if f != x_field]
            sampled = mr.grid_kind(conn, grid) == "sample"  # its points, not joined
            others = [] if sampled else [g for g in groups if g is not group]
            fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
            all_x = [c["fields"].get(x_field) for c in done]
            mr.plot_metric(axes[0], grid, xgroup, "iterations", others, "Ipopt iterations", all_x, lines=not sampled)
            mr.plot_metric(axes[1], grid, xgroup, "time_total", others, "total time (s)", all_x, legend=False,
                           lines=not sampled)
            fig.suptitle(f"{grid.title()}: iterations and time against {x_field}", fontsize=10)
            fig.tight_layout()
            mr.save(fig, out, mr.figure_name("discretization", grid, x_field))
            plt.close(fig)
            written += 1
    if written == 0:
        print("no grid sweeps " + ", ".join(DISCRETIZATION_FIELDS) + " with a done case: nothing to plot")


if __name__ == "__main__":
    main()
