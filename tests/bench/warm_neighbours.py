#!/usr/bin/python3
"""Warm-started neighbours: studies/knee.toml (8 support-knee limits, -2 to 40 deg) with --warm-start.

    tests/bench/warm_neighbours.py [--build build] [--against OTHER_BUILD] [--study studies/knee.toml]

Runs `motopt run STUDY --warm-start --jobs 1 --threads 1` into a temporary database with each build
(one after the other), and prints per case: warm or cold, iterations, energy, solve time; then the
median and spread (min-max) of the warm-started cases' time and iterations.
"""
import argparse
import os
import sqlite3
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run(build, study):
    with tempfile.TemporaryDirectory() as tmp:
        db = os.path.join(tmp, "study.sqlite")
        cmd = [os.path.join(build, "motopt"), "run", study, "--warm-start", "--jobs", "1", "--threads", "1",
               "--db", db, "--quiet"]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode not in (0, 4):
            sys.exit(f"{' '.join(cmd)}: exit {p.returncode}: {p.stderr.strip()}")
        con = sqlite3.connect(db)
        rows = con.execute("SELECT c.id, c.warm_start_from IS NOT NULL, r.iterations, r.energy, r.time_total, "
                           "r.ipopt_status FROM cases c JOIN results r ON r.case_id = c.id ORDER BY c.id").fetchall()
        con.close()
    return rows


def spread(values):
    return f"{statistics.median(values):.3f} [{min(values):.3f}, {max(values):.3f}]"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--against", help="a second build (e.g. of the previous main)")
    ap.add_argument("--study", default=os.path.join(ROOT, "studies", "knee.toml"))
    a = ap.parse_args()
    for label, build in [("build", a.build)] + ([("against", a.against)] if a.against else []):
        rows = run(build, a.study)
        for cid, warm, it, energy, t, status in rows:
            print(f"{label:8s} case {cid}: {'warm' if warm else 'cold'} {status:22s} {it:4d} it  {energy:.4f} J  {t:.2f} s")
        warm = [r for r in rows if r[1]]
        if warm:
            print(f"{label} ({build}): {len(warm)} warm-started cases: time {spread([r[4] for r in warm])} s, "
                  f"iterations {spread([r[2] for r in warm])}\n", flush=True)


if __name__ == "__main__":
    main()
