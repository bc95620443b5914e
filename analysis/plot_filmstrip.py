#!/usr/bin/python3
"""A filmstrip of one stored case's motion, like Fig. 2 of the paper: the robot as a stick figure
(each link origin joined to its URDF parent's) at a few instants, seen from the side (x–z) and
from the front (y–z), in the world frame of the case (its support link's frame).

The link positions come from the motopt binary, which rebuilds the case from the database and
samples its optimal motion:  motopt export DB CASE --links FILE --rate HZ  (FILE.parents.json
holds each link's parent).

    /usr/bin/python3 analysis/plot_filmstrip.py results/kick.sqlite 1 [--frames 6] [--trace LLEG_LINK5]
        [--motopt build/motopt] [--out FILE]
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import textwrap
import tomllib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import motopt_results as mr  # noqa: E402

DEFAULT_MOTOPT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "build", "motopt")
MARGIN = 0.05  # m around the robot in every view


def export_links(motopt, db, case, rate, tmp):
    """Runs motopt export; returns (t, names, P[sample, link, xyz], parents)."""
    path = os.path.join(tmp, "links.csv")
    run = subprocess.run([motopt, "export", db, case, "--links", path, "--rate", str(rate)],
                         capture_output=True, text=True)
    if run.returncode != 0:
        sys.stderr.write(run.stderr)
        sys.exit(run.returncode)
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    names = [h[:-2] for h in header[1::3]]
    P = data[:, 1:].reshape(data.shape[0], len(names), 3)
    with open(path + ".parents.json") as f:
        parents = json.load(f)
    return data[:, 0], names, P, parents


def chain_of(link):
    """Links of one limb share a colour: the name up to its first '_' (RLEG_LINK3 → RLEG)."""
    return re.split(r"[_\d]", link, maxsplit=1)[0] or link


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("db", help="results database (.sqlite)")
    p.add_argument("case", help="case id, or at least 6 hex digits of its hash")
    p.add_argument("--frames", type=int, default=6,
                   help="instants drawn, evenly spaced over [0, tf] (default 6)")
    p.add_argument("--rate", type=float, default=50.0, help="export sample rate, Hz (default 50)")
    p.add_argument("--trace", action="append", default=[], metavar="LINK",
                   help="draw the whole path of this link's origin in every frame (repeatable)")
    p.add_argument("--motopt", default=DEFAULT_MOTOPT, help=f"the motopt binary (default {DEFAULT_MOTOPT})")
    p.add_argument("--out", help="PNG file (default: <db dir>/<db stem>_figures/filmstrip_<case>.png)")
    a = p.parse_args()
    if a.frames < 1:
        mr.fail("--frames: must be ≥ 1")
    conn = mr.connect(a.db)
    if not os.access(a.motopt, os.X_OK):
        mr.fail(f"{a.motopt}: no motopt binary there (build it, or give --motopt)")
    with tempfile.TemporaryDirectory(prefix="motopt_filmstrip_") as tmp:
        t, names, P, parents = export_links(a.motopt, a.db, a.case, a.rate, tmp)
    for link in a.trace:
        if link not in names:
            mr.fail(f"--trace {link}: no such link (links: {', '.join(names)})")
    row = mr.find_case(conn, a.case, a.db)
    case = tomllib.loads(row["case_toml"])
    contact = case.get("contact", {})
    z_floor = -contact.get("z_surf", 0.0) if contact.get("enabled", True) else None

    index = {n: k for k, n in enumerate(names)}
    segments = [(index[parents[n]], index[n]) for n in names if parents.get(n) in index]
    chains = []
    for n in names:
        if chain_of(n) not in chains:
            chains.append(chain_of(n))
    colours = {c: plt.get_cmap("tab10").colors[k % 10] for k, c in enumerate(chains)}
    frames = sorted({int(round(k)) for k in np.linspace(0, len(t) - 1, a.frames)})

    views = [("side view", 0, "x (m)"), ("front view", 1, "y (m)")]
    lo = P.reshape(-1, 3).min(axis=0) - MARGIN
    hi = P.reshape(-1, 3).max(axis=0) + MARGIN
    if z_floor is not None:
        lo[2] = min(lo[2], z_floor - MARGIN)
    height = hi[2] - lo[2]
    width = max(hi[0] - lo[0], hi[1] - lo[1])
    panel_w = 2.2 * width / height + 0.3
    fig, axes = plt.subplots(2, len(frames), figsize=(max(6.0, panel_w * len(frames)), 2 * 2.6 + 0.8),
                             squeeze=False, sharey=True)
    for r, (view, h, hlabel) in enumerate(views):
        for col, k in enumerate(frames):
            ax = axes[r][col]
            for i, j in segments:
                ax.plot([P[k, i, h], P[k, j, h]], [P[k, i, 2], P[k, j, 2]], "-", lw=2.0,
                        color=colours[chain_of(names[j])], solid_capstyle="round")
            ax.plot(P[k, :, h], P[k, :, 2], "o", ms=2.2, color="0.2")
            for link in a.trace:
                ax.plot(P[:, index[link], h], P[:, index[link], 2], "--", lw=0.8, color="0.5")
                ax.plot([P[k, index[link], h]], [P[k, index[link], 2]], "o", ms=4, mfc="white", color="0.3")
            if z_floor is not None:
                ax.axhline(z_floor, color="0.4", lw=1.0)
            ax.set_xlim(lo[h], hi[h])
            ax.set_ylim(lo[2], hi[2])
            ax.set_aspect("equal")
            ax.tick_params(labelsize=7)
            if r == 0:
                ax.set_title(f"t = {t[k]:.2f} s", fontsize=9)
            if r == 1 or len(frames) == 1:
                ax.set_xlabel(hlabel, fontsize=8)
            if col == 0:
                ax.set_ylabel(f"{view}\nz (m)", fontsize=8)
    fields = json.loads(row["fields"])
    desc = ", ".join(f"{k} = {mr.value_text(v)}" for k, v in fields.items())
    energy = f", energy {row['energy']:.4g} J" if mr.finite(row["energy"]) else ""
    title = (f"case {row['id']} ({row['hash'][:12]}), grid {row['grid']}{': ' + desc if desc else ''}\n"
             f"{row['ipopt_status']}{energy}, tf {t[-1]:.3f} s")
    chars = int(fig.get_figwidth() * 13)  # ≈ characters per line at fontsize 9
    fig.suptitle("\n".join(textwrap.fill(line, chars) for line in title.split("\n")), fontsize=9)
    fig.tight_layout()
    mr.save_as(fig, a.out or os.path.join(mr.default_out_dir(a.db), f"filmstrip_{row['id']}.png"), dpi=130)


if __name__ == "__main__":
    main()
