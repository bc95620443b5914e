#!/usr/bin/python3
"""Time series of one or several stored cases: joint angles q (deg) and torques u (N·m) of a few
joints, the centre of pressure in the sole against the sole's edges, and the power with its
integral, the energy, one colour per case.

The samples come from the motopt binary, which rebuilds each case from the database and samples
its optimal motion:  motopt export DB CASE --csv FILE --rate HZ  (read with pandas).

    /usr/bin/python3 analysis/plot_motion.py results/knee.sqlite 1 5 [--joints RLEG_JOINT3,LLEG_JOINT3]
        [--rate 200] [--motopt build/motopt] [--out FILE]
"""
import argparse
import json
import math
import os
import tempfile
import tomllib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import motopt_results as mr  # noqa: E402

DEFAULT_JOINTS = 4  # joints drawn without --joints: those whose angle spans the widest range
POWER = "power [W]"  # φ of eq. (20), when the export writes it
SOLE_COLOUR = "0.35"


def joint_names(df):
    """The joints of an export, in its column order (columns `q_<joint> [rad]`)."""
    return [c[2:-len(" [rad]")] for c in df.columns if c.startswith("q_") and c.endswith(" [rad]")]


def degrees(df, joint):
    """q of a joint in degrees: the column `q_<joint> [rad]` × 180/π."""
    return df[f"q_{joint} [rad]"] * (180.0 / math.pi)


def power(df):
    """(the power in W at each sample, whether it is φ of eq. (20)): the export's `power [W]`
    column when it has one (Joule losses R/Kem² u² + mechanical power u·q̇), else the mechanical
    power Σ_j u_j q̇_j alone, computed from the u and q̇ columns."""
    if POWER in df.columns:
        return df[POWER].to_numpy(dtype=float), True
    p = np.zeros(len(df))
    for j in joint_names(df):
        p += df[f"u_{j} [N.m]"].to_numpy(dtype=float) * df[f"qd_{j} [rad/s]"].to_numpy(dtype=float)
    return p, False


def integral(t, y):
    """∫ y dt by the trapezoidal rule over the samples."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def rule_energy(t, p, tf, points):
    """The criterion's own quadrature (src/problem/README.md M24): tf Σ_m w_m φ(s_m) over the
    `points` = M + 1 integration points s_m = m/M, w_0 = w_M = 1/(2M), else 1/M; φ(t_m) linearly
    interpolated between the samples (error O(Δt²) for a smooth φ)."""
    m = points - 1
    tm = tf * np.arange(points) / m
    w = np.full(points, 1.0 / m)
    w[0] = w[-1] = 0.5 / m
    return float(tf * np.sum(w * np.interp(tm, np.asarray(t, dtype=float), np.asarray(p, dtype=float))))


def pick_joints(frames, n=DEFAULT_JOINTS):
    """The n joints whose angle spans the widest range (max − min) in any of the frames, in the
    export's order."""
    names = joint_names(frames[0])
    span = {j: max(float(f[f"q_{j} [rad]"].max() - f[f"q_{j} [rad]"].min()) for f in frames) for j in names}
    chosen = set(sorted(names, key=lambda j: -span[j])[:n])
    return [j for j in names if j in chosen]


def sole_bounds(case):
    """(sole_x, sole_y) of a resolved case's [contact] table, m in the support frame ([min, max]
    each; the defaults of README.md when absent), or None when the contact is disabled."""
    contact = case.get("contact", {})
    if not contact.get("enabled", True):
        return None
    return tuple(contact.get(k, d) for k, d in (("sole_x", [-0.1, 0.1]), ("sole_y", [-0.05, 0.05])))


def integration_points(case):
    return int(case.get("discretization", {}).get("integration_points", 61))


def load_cases(conn, db, keys, motopt, rate):
    """For each key: {'row', 'case' (the parsed case TOML), 'df' (the export), 'label'}."""
    rows = [mr.find_case(conn, k, db) for k in keys]
    ids = [r["id"] for r in rows]
    for k, r in zip(keys, rows):
        if ids.count(r["id"]) > 1:
            mr.fail(f"case '{k}' is given twice (case {r['id']})")
        if r["status"] != "done":
            mr.fail(f"{db}: case {r['id']} ({r['hash'][:12]}) is {r['status']}: it has no stored motion")
    names = mr.label_names(list(dict.fromkeys(f for r in rows for f in json.loads(r["fields"]))))
    out = []
    with tempfile.TemporaryDirectory(prefix="motopt_motion_") as tmp:
        for k, r in zip(keys, rows):
            df = mr.export_csv(motopt, db, str(r["id"]), rate, tmp)
            out.append({"row": r, "case": tomllib.loads(r["case_toml"]), "df": df,
                        "label": mr.case_label(r, names)})
    return out


def draw(cases, joints):
    """The figure: q and u of each joint (one column per joint), then CoP x, CoP y and the power."""
    colours = plt.get_cmap("tab10").colors
    nj = len(joints)
    cols = max(nj, 3)
    fig = plt.figure(figsize=(max(9.0, 2.6 * cols), 9.6))
    outer = fig.add_gridspec(2, 1, height_ratios=(2, 1), hspace=0.28)
    top = outer[0].subgridspec(2, nj, hspace=0.08, wspace=0.35)
    bottom = outer[1].subgridspec(1, 3, wspace=0.3)
    q_axes = [fig.add_subplot(top[0, k]) for k in range(nj)]
    u_axes = [fig.add_subplot(top[1, k], sharex=q_axes[k]) for k in range(nj)]
    cop_axes = [fig.add_subplot(bottom[0, k]) for k in range(2)]
    p_ax = fig.add_subplot(bottom[0, 2])
    all_phi = True
    same_sole = len({repr(sole_bounds(c["case"])) for c in cases}) == 1  # one grey edge, else each case's
    for n, c in enumerate(cases):
        col = colours[n % len(colours)]
        df = c["df"]
        t = df["t [s]"]
        for k, j in enumerate(joints):
            q_axes[k].plot(t, degrees(df, j), color=col, lw=1.3)
            u_axes[k].plot(t, df[f"u_{j} [N.m]"], color=col, lw=1.3)
        sole = sole_bounds(c["case"])
        for k, axis in enumerate("xy"):
            cop_axes[k].plot(t, df[f"cop_{axis} [m]"], color=col, lw=1.3)
            if sole is not None:
                for b in sole[k]:
                    cop_axes[k].axhline(b, color=SOLE_COLOUR if same_sole else col, ls="--", lw=0.9)
        p, is_phi = power(df)
        all_phi &= is_phi
        e = integral(t, p)
        stored = c["row"]["energy"]
        text = ("∫φ dt" if is_phi else "∫Σu·q̇ dt") + f" = {e:.4g} J" + (f" (stored {stored:.4g} J)" if is_phi and mr.finite(stored) else "")
        p_ax.plot(t, p, color=col, lw=1.3, label=text)
    for k, j in enumerate(joints):
        q_axes[k].set_title(j, fontsize=9)
        q_axes[k].tick_params(labelbottom=False)
        u_axes[k].set_xlabel("t (s)", fontsize=8)
    q_axes[0].set_ylabel("q (deg)")
    u_axes[0].set_ylabel("u (N·m)")
    for k, axis in enumerate("xy"):
        cop_axes[k].set_title(f"centre of pressure, {axis}" + ("; dashed: sole edges" if k == 0 else ""), fontsize=9)
        cop_axes[k].set_ylabel(f"CoP {axis} (m, support frame)", fontsize=8)
        cop_axes[k].set_xlabel("t (s)", fontsize=8)
    if all_phi:
        p_ax.set_title("power φ of eq. (20)", fontsize=9)
        p_ax.set_ylabel("φ (W)", fontsize=8)
    else:
        p_ax.set_title("mechanical power Σ u·q̇ (no Joule losses:\nthe export has no power column)", fontsize=8)
        p_ax.set_ylabel("Σ u·q̇ (W)", fontsize=8)
    p_ax.set_xlabel("t (s)", fontsize=8)
    p_ax.axhline(0.0, color="0.6", lw=0.6)
    p_ax.legend(fontsize=7, title="energy", title_fontsize=7, loc="upper left")
    for ax in q_axes + u_axes + cop_axes + [p_ax]:
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=7)
    handles = [plt.Line2D([], [], color=colours[n % len(colours)], lw=2) for n in range(len(cases))]
    labels = [f"{c['label']} — {c['row']['ipopt_status']}"
              + (f", energy {c['row']['energy']:.4g} J" if mr.finite(c["row"]["energy"]) else "") for c in cases]
    # One label per line: a case's label (its swept fields) can be as wide as the figure.
    fig.legend(handles, labels, loc="upper center", ncol=1, fontsize=8, frameon=False)
    top_margin = 0.02 * len(cases) + 0.035
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.06, top=1.0 - top_margin)
    return fig


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("db", help="results database (.sqlite)")
    p.add_argument("case", nargs="+", help="case id, or a prefix of its hash (as for motopt export)")
    p.add_argument("--joints", help=f"comma-separated joint names (default: the {DEFAULT_JOINTS} that move most)")
    p.add_argument("--rate", type=float, default=200.0, help="export sample rate, Hz (default 200)")
    p.add_argument("--motopt", default=mr.DEFAULT_MOTOPT, help=f"the motopt binary (default {mr.DEFAULT_MOTOPT})")
    p.add_argument("--out", help="PNG file (default: <db dir>/<db stem>_figures/motion_<case ids>.png)")
    a = p.parse_args()
    if not (math.isfinite(a.rate) and a.rate > 0):
        mr.fail(f"--rate {a.rate}: must be a positive number of Hz")
    conn = mr.connect(a.db)
    cases = load_cases(conn, a.db, a.case, a.motopt, a.rate)
    names = joint_names(cases[0]["df"])
    if a.joints:
        joints = [j.strip() for j in a.joints.split(",") if j.strip()]
        for j in joints:
            if j not in names:
                mr.fail(f"--joints {j}: no such joint (joints: {', '.join(names)})")
        if not joints:
            mr.fail("--joints: no joint named")
    else:
        joints = pick_joints([c["df"] for c in cases])
    fig = draw(cases, joints)
    ids = "_".join(str(c["row"]["id"]) for c in cases)
    mr.save_as(fig, a.out or os.path.join(mr.default_out_dir(a.db), f"motion_{ids}.png"))
    for c in cases:
        pw, is_phi = power(c["df"])
        e = integral(c["df"]["t [s]"], pw)
        what = "energy ∫φ dt" if is_phi else "mechanical work ∫Σu·q̇ dt"
        print(f"{c['label']}: {what} = {e:.6g} J over the samples, stored energy {c['row']['energy']} J")


if __name__ == "__main__":
    main()
