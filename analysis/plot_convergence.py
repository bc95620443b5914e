#!/usr/bin/python3
"""Ipopt's convergence from the stored iteration log (table `iterations`).

With CASE arguments: the objective, the primal and dual infeasibilities, the barrier parameter mu
and the primal step alpha_pr against the iteration, one colour per case, restoration-phase
iterations marked. Without: a study-wide view, the distribution of the iteration count by Ipopt
status and the primal infeasibility of every case against the iteration.

    /usr/bin/python3 analysis/plot_convergence.py results/knee.sqlite [CASE ...] [--study NAME] [--out FILE]
"""
import argparse
import json
import os
import tomllib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

import motopt_results as mr  # noqa: E402

COLUMNS = ("iter", "restoration", "objective", "inf_pr", "inf_du", "mu", "alpha_pr", "wall")
# (column, axis label, log scale); the objective's unit is the case's criterion's.
PANELS = (("objective", "objective ({unit})", None),
          ("inf_pr", "inf_pr: constraint violation\n(unscaled, max norm)", True),
          ("inf_du", "inf_du: dual infeasibility\n(scaled, max norm, —)", True),
          ("mu", "mu: barrier parameter (—)", True),
          ("alpha_pr", "alpha_pr: primal step (—)", True))
STATUS_ORDER = ("Solve_Succeeded", "Solved_To_Acceptable_Level", "Feasible_Point_Found",
                "Maximum_Iterations_Exceeded", "Maximum_CpuTime_Exceeded")


def iteration_frame(conn, case_id):
    """The iteration log of one case as a DataFrame (columns COLUMNS, in iteration order)."""
    import pandas as pd
    return pd.read_sql_query(f"SELECT {', '.join(COLUMNS)} FROM iterations WHERE case_id = ? ORDER BY iter",
                             conn, params=(case_id,))


def criterion_unit(case_toml):
    try:
        kind = tomllib.loads(case_toml or "").get("criterion", {}).get("type", "energy")
    except tomllib.TOMLDecodeError:
        return "unit unknown"
    return mr.CRITERION_UNITS.get(kind, "unit unknown")


def positive(values):
    v = np.asarray(values, dtype=float)
    return v.size > 0 and np.all(v[np.isfinite(v)] > 0)


def drawn(values, log):
    """The values drawn on a panel: on a log axis a value ≤ 0 (alpha_pr = 0 at iteration 0, an
    inf_pr of exactly 0) is left out (NaN), not drawn at the bottom edge."""
    return values.where(values > 0) if log else values


def draw_cases(conn, db, keys):
    """Five panels against the iteration, one colour per case; returns (figure, {case id: frame})."""
    rows = [mr.find_case(conn, k, db) for k in keys]
    names = mr.label_names(list(dict.fromkeys(f for r in rows for f in json.loads(r["fields"] or "{}"))))
    frames = {}
    for r in rows:
        if r["status"] != "done":
            mr.fail(f"{db}: case {r['id']} ({r['hash'][:12]}) is {r['status']}: it has no iteration log")
        frames[r["id"]] = iteration_frame(conn, r["id"])
    units = sorted({criterion_unit(r["case_toml"]) for r in rows})
    colours = plt.get_cmap("tab10").colors
    fig, axes = plt.subplots(len(PANELS), 1, figsize=(8, 11), sharex=True)
    restoration_seen = False
    logs = [log or (log is None and positive(np.concatenate([f[column].to_numpy(dtype=float)
                                                              for f in frames.values()])))
            for column, _, log in PANELS]
    for n, r in enumerate(rows):
        df = frames[r["id"]]
        col = colours[n % len(colours)]
        restoration_seen |= bool((df.restoration == 1).any())
        for ax, (column, _, _), log in zip(axes, PANELS, logs):
            y = drawn(df[column], log)
            ax.plot(df["iter"], y, "-", color=col, lw=1.1,
                    label=f"{mr.case_label(r, names)}: {r['ipopt_status']}, {r['iterations']} iterations")
            rest = df.restoration == 1
            if rest.any():
                ax.plot(df["iter"][rest], y[rest], "s", ms=3.5, mfc="none", color=col)
    for ax, (column, label, _), log in zip(axes, PANELS, logs):
        if log:
            ax.set_yscale("log")
        ax.set_ylabel(label.format(unit=" or ".join(units)), fontsize=8)
        ax.grid(True, alpha=0.3, which="both" if ax.get_yscale() == "log" else "major")
        ax.tick_params(labelsize=7)
    axes[-1].set_xlabel("Ipopt iteration (values ≤ 0, e.g. alpha_pr = 0 at iteration 0, are not drawn on the log axes)",
                        fontsize=8)
    handles, labels = axes[0].get_legend_handles_labels()
    if restoration_seen:
        handles.append(plt.Line2D([], [], ls="", marker="s", ms=3.5, mfc="none", color="0.3"))
        labels.append("restoration phase")
    axes[0].legend(handles, labels, fontsize=7)
    axes[0].set_title(f"{os.path.basename(db)}: Ipopt iterations"
                      + ("" if restoration_seen else " (no restoration-phase iteration)"), fontsize=10)
    fig.tight_layout()
    return fig, frames


def study_summary(conn, study=None):
    """One row per case of the study (or of the database): id, status, ipopt_status (the runner's
    'failed' or 'pending' where there is no result) and iterations."""
    import pandas as pd
    sql = ("SELECT DISTINCT c.id AS id, c.status AS status, r.ipopt_status AS ipopt_status, r.iterations AS iterations "
           "FROM cases c LEFT JOIN results r ON r.case_id = c.id")
    params = ()
    if study is not None:
        sql += (" JOIN study_cases sc ON sc.case_id = c.id JOIN studies s ON s.id = sc.study_id WHERE s.name = ?")
        params = (study,)
    df = pd.read_sql_query(sql + " ORDER BY c.id", conn, params=params)
    if study is not None and df.empty:
        names = [r[0] for r in conn.execute("SELECT DISTINCT name FROM studies ORDER BY id")]
        mr.fail(f"no study named '{study}' (the database has: {', '.join(names) or 'none'})")
    df["outcome"] = df.ipopt_status.where(df.status == "done", df.status)
    return df


def draw_study(conn, db, study=None):
    """Histogram of the iteration count by Ipopt status, and inf_pr of every solved case."""
    df = study_summary(conn, study)
    solved = df[df.status == "done"]
    order = sorted(solved.outcome.unique(), key=lambda s: (STATUS_ORDER.index(s) if s in STATUS_ORDER
                                                             else len(STATUS_ORDER), s))
    colours = dict(zip(order, plt.get_cmap("tab10").colors))
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
    if len(solved):
        its = solved.iterations.to_numpy(dtype=float)
        bins = np.histogram_bin_edges(its, bins=min(30, max(5, len(its))))
        ax1.hist([solved[solved.outcome == s].iterations for s in order], bins=bins, stacked=True,
                 color=[colours[s] for s in order], label=[f"{s} ({(solved.outcome == s).sum()})" for s in order])
        ax1.legend(fontsize=7)
        for s in order:
            for case_id in solved[solved.outcome == s].id:
                it = iteration_frame(conn, int(case_id))
                ax2.plot(it["iter"], drawn(it["inf_pr"], True), "-", lw=0.7, alpha=0.7, color=colours[s])
        ax2.set_yscale("log")
    ax1.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax1.set_xlabel("Ipopt iterations of a case")
    ax1.set_ylabel("cases")
    ax2.set_xlabel("Ipopt iteration")
    ax2.set_ylabel("inf_pr: constraint violation (unscaled, max norm)", fontsize=8)
    ax2.set_title("each solved case, coloured by its status", fontsize=9)
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
    other = df[df.status != "done"].outcome.value_counts()
    note = "; ".join(f"{n} {s}" for s, n in other.items())
    fig.suptitle(f"{os.path.basename(db)}{' / ' + study if study else ''}: {len(solved)} solved case(s)"
                 + (f", not drawn: {note}" if note else ""), fontsize=10)
    fig.tight_layout()
    return fig, df


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("db", help="results database (.sqlite)")
    p.add_argument("case", nargs="*", help="case id, or a prefix of its hash (none: the whole study)")
    p.add_argument("--study", help="without CASE: only this study's cases (by name)")
    p.add_argument("--out", help="PNG file (default: <db dir>/<db stem>_figures/convergence_<cases or study>.png)")
    a = p.parse_args()
    conn = mr.connect(a.db)
    if a.case:
        fig, frames = draw_cases(conn, a.db, a.case)
        stem = "convergence_" + "_".join(str(i) for i in frames)
    else:
        fig, df = draw_study(conn, a.db, a.study)
        stem = "convergence_" + mr.safe_name(a.study or os.path.splitext(os.path.basename(a.db))[0])
        for s, n in df.outcome.value_counts().items():
            print(f"{s}: {n} case(s)")
    mr.save_as(fig, a.out or os.path.join(mr.default_out_dir(a.db), stem + ".png"))


if __name__ == "__main__":
    main()
