#!/usr/bin/python3
"""Cold solves of the HRP-2 kick from five initial durations, knee bent >= 20 deg and free.

    tests/bench/cold_solves.py [--build build] [--against OTHER_BUILD] [--tf 1.3,1.4,1.5,1.6,1.7] [--set K=V]...

Runs `motopt solve studies/kick.toml --threads 1` once per (knee, initial tf) with each build
(interleaved, so both see the same machine), and prints per solve and per build: status,
iterations, energy, wall time split into Ipopt / Hessian / other evaluations, ms per iteration,
the worst dense-check violation, then medians and spreads (min-max) over the 10 solves.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
KNEES = {"bent": 20.0, "free": -2.0}  # constraints.joint_limits.lower_deg.RLEG_JOINT3


def solve_kick(build, out, sets):
    """`motopt solve studies/kick.toml --quiet --threads 1 --out OUT` with `--set` each of SETS;
    result.json's result (exits naming the command when motopt exits other than 0 or 4)."""
    cmd = [os.path.join(build, "motopt"), "solve", os.path.join(ROOT, "studies", "kick.toml"), "--quiet",
           "--threads", "1", "--out", out]
    for kv in sets:
        cmd += ["--set", kv]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode not in (0, 4):
        sys.exit(f"{' '.join(cmd)}: exit {p.returncode}: {p.stderr.strip()}")
    with open(os.path.join(out, "result.json")) as f:
        return json.load(f)["result"]


def solve(build, knee, tf, extra):
    with tempfile.TemporaryDirectory() as out:
        r = solve_kick(build, out, [f"motion.tf={tf}", f"constraints.joint_limits.lower_deg.RLEG_JOINT3={KNEES[knee]}"]
                       + extra)
    t = r["time"]
    hess = t.get("hessian", float("nan"))
    return {
        "knee": knee, "tf0": tf, "status": r["status"], "iterations": r["iterations"], "energy": r["energy"],
        "total": t["total"], "ipopt": t["ipopt"], "hessian": hess, "other": t["evaluations"] - hess,
        "ms_per_iter": 1e3 * t["ipopt"] / max(1, r["iterations"]),
        "hess_ms": 1e3 * hess / max(1, t.get("hessian_calls", 0)) if t.get("hessian_calls") else float("nan"),
        "dense": r["violation"]["dense"],
    }


def spread(values):
    return f"{statistics.median(values):.3f} [{min(values):.3f}, {max(values):.3f}]"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--against", help="a second build (e.g. of the previous main), run interleaved")
    ap.add_argument("--tf", default="1.3,1.4,1.5,1.6,1.7")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a case override for every solve of --build (a lever to measure), repeatable")
    a = ap.parse_args()
    # (label, build, overrides): the --set levers apply to --build only, so --against build measures them.
    builds = [("lever" if a.set and a.against else "build", a.build, a.set)]
    if a.against:
        builds.append(("against", a.against, []))
    runs = {label: [] for label, _, _ in builds}
    for knee in KNEES:
        for tf in [float(v) for v in a.tf.split(",")]:
            for label, b, extra in builds:
                r = solve(b, knee, tf, extra)
                runs[label].append(r)
                print(f"{label:8s} knee {knee:4s} tf0 {tf:.1f}: {r['status']:22s} "
                      f"{r['iterations']:4d} it  {r['energy']:.4f} J  {r['total']:.2f} s = Ipopt {r['ipopt']:.2f} + "
                      f"Hessian {r['hessian']:.2f} + other {r['other']:.2f}  ({r['ms_per_iter']:.1f} ms/it Ipopt, "
                      f"{r['hess_ms']:.1f} ms/Hessian)  dense {r['dense']:.1e}", flush=True)
    for label, b, extra in builds:
        rs = runs[label]
        print(f"\n{label} ({b}{', ' + ' '.join(extra) if extra else ''}): medians [min, max] over {len(rs)} cold solves")
        for key, unit in [("total", "s"), ("iterations", ""), ("ipopt", "s"), ("hessian", "s"), ("other", "s"),
                          ("ms_per_iter", "ms Ipopt per iteration"), ("hess_ms", "ms per Hessian")]:
            print(f"  {key:12s} {spread([r[key] for r in rs])} {unit}")
        for knee in KNEES:
            e = [r["energy"] for r in rs if r["knee"] == knee]
            print(f"  energy {knee:4s} {spread(e)} J")
        print(f"  worst dense violation {max(r['dense'] for r in rs):.2e}")


if __name__ == "__main__":
    main()
