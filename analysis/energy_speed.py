#!/usr/bin/python3
"""The energy–speed trade-off: energy against the lower bound on a point's speed.

For each grid of the database that sweeps the lower bound `constraints.foot_speed[N].min` (m/s),
one figure: the energy of eq. (20) (results.energy, J) of the cases Ipopt solved
(Solve_Succeeded: filled markers; Solved_To_Acceptable_Level: hollow) against that bound, joined
by a line; cases that did not converge or failed in the runner are marked with a red cross at
their bound (at their iterate's energy when it has one, else on the bottom axis). A table of every
case is printed: bound, status, iterations, energy, tf and the speed reached at the bound's
instant, measured on the stored motion (motopt export --links at 10 kHz: central differences of
the link origin's path, interpolated to s = at; only for a point at the link's origin).

    /usr/bin/python3 analysis/energy_speed.py results/kick_speed.sqlite [--out DIR] [--study NAME]
        [--field constraints.foot_speed[0].min] [--motopt build/motopt] [--no-speed]
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import tomllib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.transforms as mtransforms  # noqa: E402
import numpy as np  # noqa: E402

import motopt_results as mr  # noqa: E402

DEFAULT_MOTOPT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "build", "motopt")
BOUND_FIELD = re.compile(r"^constraints\.foot_speed\[(\d+)\]\.min$")
CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
SPEED_RATE = 10000.0  # Hz: central differences with h = 0.1 ms, error ≈ h²·|d³p/dt³| / 24


def measured_speed(motopt, db, case_id, bound, tf):
    """d·ṗ of the bound's point at s = at on the stored motion, or None (point off the origin)."""
    if any(abs(c) > 0.0 for c in bound.get("point", [0.0, 0.0, 0.0])):
        return None
    with tempfile.TemporaryDirectory(prefix="motopt_energy_speed_") as tmp:
        path = os.path.join(tmp, "links.csv")
        run = subprocess.run([motopt, "export", db, str(case_id), "--links", path, "--rate", str(SPEED_RATE)],
                             capture_output=True, text=True)
        if run.returncode != 0:
            sys.stderr.write(run.stderr)
            mr.fail(f"motopt export {db} {case_id} failed (status {run.returncode})")
        with open(path) as f:
            header = f.readline().strip().split(",")
        column = header.index(bound["link"] + "_x")
        data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=(0, column, column + 1, column + 2), ndmin=2)
    t, p = data[:, 0], data[:, 1:]
    # ṗ at the midpoints of the samples, then linearly to t = at·tf (both errors O(h²)).
    v = np.diff(p, axis=0) / np.diff(t)[:, None]
    mid = 0.5 * (t[1:] + t[:-1])
    t_star = bound["at"] * tf
    v_star = np.array([np.interp(t_star, mid, v[:, k]) for k in range(3)])
    d = np.asarray(bound["direction"], dtype=float)
    return float(d.dot(v_star) / np.linalg.norm(d))


def bound_field(grid, wanted):
    """The grid's swept speed bound (or `wanted`), or None."""
    for g in grid.groups():
        for f in g:
            if (wanted and f == wanted) or (not wanted and BOUND_FIELD.match(f)):
                return f
    return None


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("db", help="results database (.sqlite)")
    p.add_argument("--out", help="output directory (default: <db dir>/<db stem>_figures)")
    p.add_argument("--study", help="only this study (by name)")
    p.add_argument("--field", help="the swept bound (default: the grid's constraints.foot_speed[N].min)")
    p.add_argument("--motopt", default=DEFAULT_MOTOPT, help=f"the motopt binary (default {DEFAULT_MOTOPT})")
    p.add_argument("--no-speed", action="store_true", help="do not measure the speeds reached (no motopt export)")
    a = p.parse_args()
    conn = mr.connect(a.db)
    out = a.out or mr.default_out_dir(a.db)
    measure = not a.no_speed
    if measure and not os.access(a.motopt, os.X_OK):
        mr.fail(f"{a.motopt}: no motopt binary there (build it, give --motopt, or --no-speed)")
    written = 0
    for grid in mr.load_grids(conn, a.study):
        field = bound_field(grid, a.field)
        if field is None:
            continue
        index = int(BOUND_FIELD.match(field).group(1)) if BOUND_FIELD.match(field) else 0
        print(f"{grid.title()}: energy against {field}")
        print(f"  {'min m/s':>8}  {'status':<30} {'iter':>5}  {'energy J':>10}  {'tf s':>7}  {'speed m/s':>9}")
        good, bad = [], []
        for c in sorted(grid.cases, key=lambda c: mr.order_key(c["fields"].get(field))):
            x = c["fields"].get(field)
            status = c["ipopt_status"] if c["status"] == "done" else f"{c['status']} (runner)"
            speed = None
            if measure and c["status"] == "done":
                row = conn.execute("SELECT case_toml FROM cases WHERE id = ?", (c["id"],)).fetchone()
                bounds = tomllib.loads(row["case_toml"]).get("constraints", {}).get("foot_speed", [])
                if index < len(bounds):
                    speed = measured_speed(a.motopt, a.db, c["id"], bounds[index], c["tf"])
            energy = c["energy"] if mr.finite(c["energy"]) else None
            print(f"  {mr.value_text(x):>8}  {status:<30} {c['iterations'] if c['iterations'] is not None else '—':>5}  "
                  f"{energy if energy is not None else float('nan'):>10.4f}  "
                  f"{c['tf'] if c['tf'] is not None else float('nan'):>7.4f}  "
                  f"{speed if speed is not None else float('nan'):>9.4f}")
            if c["status"] == "done" and c["ipopt_status"] in CONVERGED and energy is not None:
                good.append((x, energy, c["ipopt_status"] == "Solve_Succeeded"))
            else:
                bad.append((x, energy, status))

        fig, ax = plt.subplots(figsize=(7, 4.5))
        if good:
            ax.plot([g[0] for g in good], [g[1] for g in good], "-", color="C0", lw=1.2)
            for x, y, optimal in good:
                ax.plot([x], [y], "o", ms=6, color="C0", mfc="C0" if optimal else "white")
        bottom = mtransforms.blended_transform_factory(ax.transData, ax.transAxes)
        for x, y, status in bad:
            if y is not None:
                ax.plot([x], [y], "x", ms=9, mew=2, color="C3")
            else:
                ax.plot([x], [0.03], "x", ms=9, mew=2, color="C3", transform=bottom, clip_on=False)
        from matplotlib.lines import Line2D
        handles = [Line2D([], [], ls="", marker="o", ms=6, color="C0", label="Optimal"),
                   Line2D([], [], ls="", marker="o", ms=6, color="C0", mfc="white", label="acceptable level")]
        if bad:
            handles.append(Line2D([], [], ls="", marker="x", ms=9, mew=2, color="C3",
                                  label="not converged / failed (" + ", ".join(sorted({b[2] for b in bad})) + ")"))
        ax.legend(handles=handles, fontsize=8, loc="upper left")
        xs = mr.sort_values([c["fields"].get(field) for c in grid.cases])
        if len(xs) <= mr.MAX_TICKS and mr.numeric(xs):
            ax.set_xticks(xs)
            ax.set_xticklabels([mr.value_text(v) for v in xs])
        ax.set_xlabel(f"speed bound {field} (m/s)")
        ax.set_ylabel("energy (J)")
        ax.grid(True, alpha=0.3)
        ax.set_title(f"{grid.title()}: energy against the speed bound "
                     f"({len(good)} converged, {len(bad)} not)", fontsize=10)
        fig.tight_layout()
        mr.save(fig, out, mr.figure_name("energy_speed", grid, field))
        plt.close(fig)
        written += 1
    if written == 0:
        mr.fail("no grid sweeps a speed bound constraints.foot_speed[N].min (or --field)")


if __name__ == "__main__":
    main()
