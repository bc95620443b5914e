#!/usr/bin/python3
"""Where a cold solve's steps go: posture offsets or changes of the motion's shape.

    tests/bench/step_modes.py [--build build] [--set K=V]... [--every]

Solves studies/kick.toml once (`motopt solve --threads 1`, Ipopt's iterates written to a temporary
file by `solver.ipopt.file_print_level = 8`), takes the step x_{k+1} − x_k between successive
iterates and splits it per joint into its mean over the joint's spline parameters (a constant
offset of q_j(t): the posture) and the rest (the shape of q_j(t)). Prints, per barrier value μ,
the iterations and how many of them moved mostly (≥ 90% of |step|²) the posture, and the joints
whose offsets made up most of those steps (lg(μ) as Ipopt prints it); with --every, every step.
"""
import argparse
import collections
import os
import re
import tempfile

from cold_solves import ROOT, solve_kick  # this folder is on sys.path when a script of it runs
ITER_LINE = re.compile(r"^\s*(\d+)r?\s+\S+\s+\S+\s+\S+\s+(-?\d+\.\d)\s")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a case override, repeatable")
    ap.add_argument("--every", action="store_true", help="print every step")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as out:
        log = os.path.join(out, "ipopt.txt")
        r = solve_kick(a.build, out, [f'solver.ipopt.output_file="{log}"', "solver.ipopt.file_print_level=8"] + a.set)
        with open(log) as f:
            text = f.read()
    n = len(r["x"])
    joints = r["joints"]
    per_joint = n // len(joints)  # x: each joint's spline parameters, then tf when it is free
    block = re.compile(r'DenseVector "curr_x" with %d elements:\n((?:.*\n){%d})' % (n, n))
    xs = [[float(line.split("=")[-1]) for line in b.strip().split("\n")] for b in block.findall(text)]
    # The step from iterate k to k + 1 is taken at the μ printed on iteration k + 1's line.
    lg_mu_of = {int(m.group(1)): m.group(2) for line in text.split("\n") if (m := ITER_LINE.match(line))}
    if r["status"] != "Solve_Succeeded" or len(xs) < 2:
        print(f"status {r['status']}, {len(xs)} iterates read")
    print(f"{r['status']}, {r['iterations']} iterations, {r['energy']:.4f} J; {len(joints)} joints × {per_joint} "
          f"parameters{' + tf' if n > len(joints) * per_joint else ''}")
    phases = collections.OrderedDict()
    for k in range(len(xs) - 1):
        d = [b - a_ for a_, b in zip(xs[k], xs[k + 1])]
        total = sum(v * v for v in d) or 1e-300
        offsets = []
        for j, name in enumerate(joints):
            seg = d[j * per_joint:(j + 1) * per_joint]
            mean = sum(seg) / per_joint
            offsets.append((per_joint * mean * mean, name, mean))
        posture = sum(o[0] for o in offsets) / total
        top = sorted(offsets, reverse=True)[:2]
        ph = phases.setdefault(lg_mu_of.get(k + 1, "?"), {"steps": 0, "posture": 0, "joints": collections.Counter()})
        ph["steps"] += 1
        if posture >= 0.9:
            ph["posture"] += 1
            for share, name, _ in offsets:
                ph["joints"][name] += share / total
        if a.every:
            print(f"  step {k:3d} → {k + 1:3d}: |d| {total ** 0.5:.3g}, posture {posture:.2f}; "
                  + ", ".join(f"{name} {mean * 57.29577951308232:+.1f}°" for _, name, mean in top))
    print("lg(μ)  steps  mostly posture  joints of those steps (share of their |step|²)")
    for lg_mu, ph in phases.items():
        js = ", ".join(f"{name} {share / max(1, ph['posture']):.2f}" for name, share in ph["joints"].most_common(4))
        print(f"{lg_mu:6s} {ph['steps']:5d}  {ph['posture']:14d}  {js}")


if __name__ == "__main__":
    main()
