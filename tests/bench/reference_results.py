#!/usr/bin/python3
"""Reference results: record the numbers motopt computes now, and check later that they are
bitwise the same (issue 10: a refactor of the problem layer must change no result).

Usage (from anywhere; paths are relative to the repository):

    /usr/bin/python3 tests/bench/reference_results.py record OUT.json  [--build build] [--jobs 2]
    /usr/bin/python3 tests/bench/reference_results.py compare REF.json [--build build] [--jobs 2]
    (either with --only kick,knee,... to run a subset; compare then checks only that subset)

What it runs, all into a temporary folder (never results/), removed afterwards:

- `BUILD/motopt solve studies/kick.toml --quiet --threads 1 --out TMP/kick`, and reads
  TMP/kick/result.json: the optimal variables x (151 doubles), the energy, the objective, the
  iteration count and Ipopt's status;
- `BUILD/motopt run studies/NAME.toml --db TMP/NAME.sqlite --jobs J --quiet` for the four sweeps
  knee, friction, regularization and discretization (38 distinct cases), cold starts (the runner's
  --warm-start is off by default and stays off, so no result depends on the order cases finish
  in), and reads each database with sqlite3: `cases` joined with `results` on the case id.

Per case it keeps a key, the study name + `cases.fields` (the swept fields, JSON with sorted
keys; not the case hash, which includes motopt's version and the robot files' bytes and so
changes legitimately), and the case status, Ipopt's status, the iteration count, the energy and
the objective as float.hex(), and the sha256 of the optimum x (`trajectories.x`). For the kick:
x as a list of float.hex() and its sha256 (of the hex strings joined by ","), energy, objective,
iterations, status. Every number is compared bitwise (the hex strings must be equal); times,
hashes and the host are recorded for information only and never compared.

`compare` prints every difference and a one-line summary ("kick x: equal; 38 cases: 38 equal"),
and exits 0 when everything is equal, 1 otherwise (2: a motopt run failed, or bad usage).

The comparison is meaningful on the same machine kind, with the same libraries (Debian 12's
Ipopt, MUMPS, OpenBLAS, libm): each solve runs on one thread and is deterministic for a given
binary and machine, but floating-point results, hence iteration counts and optima, may differ on
another CPU (other vector instructions in the libraries) or with other library builds. The
reference records the CPU model and motopt's version; compare warns when the CPU differs.
"""
import argparse
import hashlib
import json
import os
import platform
import shutil
import sqlite3
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SWEEPS = ["knee", "friction", "regularization", "discretization"]
ALL = ["kick"] + SWEEPS
CASE_FIELDS = ["case_status", "ipopt_status", "iterations", "energy", "objective", "x_sha256"]
KICK_FIELDS = ["status", "iterations", "energy", "objective", "x_sha256"]
FORMAT = 1


def fhex(v):
    """A double as float.hex(), None for NULL/null (SQLite and JSON have no NaN)."""
    return None if v is None else float(v).hex()


def x_hexes(xs):
    return [fhex(v) for v in xs]


def sha(hexes):
    return hashlib.sha256(",".join("null" if h is None else h for h in hexes).encode()).hexdigest()


def fail(msg):
    print("reference_results: error: " + msg, file=sys.stderr)
    sys.exit(2)


def run(cmd, ok=(0,)):
    t0 = time.monotonic()
    p = subprocess.run(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    dt = time.monotonic() - t0
    if p.returncode not in ok:
        fail("%s: exit %d\n%s%s" % (" ".join(cmd), p.returncode, p.stdout, p.stderr))
    if p.returncode != 0:
        sys.stderr.write(p.stderr)
    return dt


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def solve_kick(motopt, tmp):
    out = os.path.join(tmp, "kick")
    dt = run([motopt, "solve", "studies/kick.toml", "--quiet", "--threads", "1", "--out", out])
    with open(os.path.join(out, "result.json")) as f:
        r = json.load(f)["result"]
    xs = x_hexes(r["x"])
    return {"status": r["status"], "iterations": r["iterations"], "energy": fhex(r["energy"]),
            "objective": fhex(r["objective"]), "x": xs, "x_sha256": sha(xs),
            "time_s": round(dt, 2)}


def run_sweep(motopt, tmp, name, jobs):
    study = os.path.join("studies", name + ".toml")
    if not os.path.isfile(os.path.join(ROOT, study)):
        fail("%s: no such study" % study)
    db = os.path.join(tmp, name + ".sqlite")
    # 3: a case has no result (it is recorded as failed, which is a result to compare too).
    dt = run([motopt, "run", study, "--db", db, "--jobs", str(jobs), "--quiet"], ok=(0, 3))
    con = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
    rows = con.execute(
        "SELECT c.fields, c.status, c.hash, c.wall_time, r.ipopt_status, r.iterations, r.energy,"
        " r.objective, t.x FROM cases c LEFT JOIN results r ON r.case_id = c.id"
        " LEFT JOIN trajectories t ON t.case_id = c.id ORDER BY c.id").fetchall()
    con.close()
    cases = {}
    for fields, status, chash, wall, ipopt, iters, energy, objective, x in rows:
        key = name + " " + json.dumps(json.loads(fields), sort_keys=True)
        if key in cases:
            fail("%s: two cases with the key %s" % (db, key))
        cases[key] = {"case_status": status, "ipopt_status": ipopt, "iterations": iters,
                      "energy": fhex(energy), "objective": fhex(objective),
                      "x_sha256": None if x is None else sha(x_hexes(json.loads(x))),
                      "energy_J": energy, "hash": chash, "wall_time_s": wall}
    return cases, dt


def measure(args):
    motopt = os.path.join(ROOT, args.build, "motopt")
    if not os.access(motopt, os.X_OK):
        fail("%s: not an executable (build it: cd build && make motopt)" % motopt)
    only = ALL if args.only is None else [s for s in args.only.split(",") if s]
    for s in only:
        if s not in ALL:
            fail("--only: unknown %r (one of %s)" % (s, ",".join(ALL)))
    version = subprocess.run([motopt, "--version"], stdout=subprocess.PIPE, text=True).stdout.strip()
    res = {"format": FORMAT, "motopt_version": version, "cpu": cpu_model(), "host": platform.node(),
           "jobs": args.jobs, "studies": [s for s in ALL if s in only], "kick": None, "cases": {},
           "times_s": {}}
    t0 = time.monotonic()
    tmp = tempfile.mkdtemp(prefix="motopt_reference_")
    try:
        if "kick" in only:
            res["kick"] = solve_kick(motopt, tmp)
            res["times_s"]["kick"] = res["kick"]["time_s"]
            print("kick: %s, %d iterations, %s J" % (res["kick"]["status"], res["kick"]["iterations"],
                                                       float.fromhex(res["kick"]["energy"])), flush=True)
        for s in SWEEPS:
            if s in only:
                cases, dt = run_sweep(motopt, tmp, s, args.jobs)
                res["cases"].update(cases)
                res["times_s"][s] = round(dt, 1)
                print("%s: %d cases, %.1f s" % (s, len(cases), dt), flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    res["times_s"]["total"] = round(time.monotonic() - t0, 1)
    return res


def cmd_record(args):
    res = measure(args)
    with open(args.file, "w") as f:
        json.dump(res, f, indent=1, sort_keys=True)
        f.write("\n")
    print("recorded %s: kick x (%s), %d cases, %.1f s" % (
        args.file, "%d values" % len(res["kick"]["x"]) if res["kick"] else "not run",
        len(res["cases"]), res["times_s"]["total"]))
    return 0


def cmd_compare(args):
    try:
        with open(args.file) as f:
            ref = json.load(f)
    except (OSError, ValueError) as e:
        fail("%s: %s" % (args.file, e))
    if ref.get("format") != FORMAT:
        fail("%s: format %r, this script reads %d" % (args.file, ref.get("format"), FORMAT))
    now = measure(args)
    if ref.get("cpu") != now["cpu"]:
        print("warning: the reference was recorded on %r, this is %r: floating-point results may "
              "legitimately differ" % (ref.get("cpu"), now["cpu"]))
    diffs = 0
    summary = []
    if "kick" in now["studies"]:
        rk, nk = ref.get("kick"), now["kick"]
        if rk is None:
            summary.append("kick: not in the reference")
            diffs += 1
        else:
            rx, nx = rk["x"], nk["x"]
            bad = [i for i in range(max(len(rx), len(nx)))
                   if i >= len(rx) or i >= len(nx) or rx[i] != nx[i]]
            for i in bad[:20]:
                print("kick x[%d]: %s -> %s" % (i, rx[i] if i < len(rx) else "(none)",
                                                 nx[i] if i < len(nx) else "(none)"))
            if len(bad) > 20:
                print("kick x: ... %d more" % (len(bad) - 20))
            if len(rx) != len(nx):
                print("kick x: %d values -> %d" % (len(rx), len(nx)))
            part = "kick x: equal" if not bad else "kick x: %d of %d differ" % (len(bad), len(rx))
            other = [k for k in KICK_FIELDS if k != "x_sha256" and rk.get(k) != nk.get(k)]
            for k in other:
                print("kick %s: %s -> %s" % (k, rk.get(k), nk.get(k)))
            if other:
                part += " (%s differ)" % ", ".join(other)
            diffs += len(bad) + len(other)
            summary.append(part)
    studies = [s for s in SWEEPS if s in now["studies"]]
    rc = {k: v for k, v in ref["cases"].items() if k.split(" ", 1)[0] in studies}
    nc = now["cases"]
    equal = differ = 0
    for key in sorted(set(rc) | set(nc)):
        if key not in nc:
            print("case %s: in the reference, not run now" % key)
            differ += 1
            continue
        if key not in rc:
            print("case %s: new, not in the reference" % key)
            differ += 1
            continue
        bad = [k for k in CASE_FIELDS if rc[key].get(k) != nc[key].get(k)]
        for k in bad:
            extra = ""
            if k in ("energy", "objective") and rc[key].get(k) and nc[key].get(k):
                a, b = float.fromhex(rc[key][k]), float.fromhex(nc[key][k])
                extra = "  (%.17g -> %.17g, %+.3g)" % (a, b, b - a)
            print("case %s: %s %s -> %s%s" % (key, k, rc[key].get(k), nc[key].get(k), extra))
        if bad:
            differ += 1
        else:
            equal += 1
    diffs += differ
    if studies:
        line = "%d cases: %d equal" % (len(set(rc) | set(nc)), equal)
        if differ:
            line += ", %d differ" % differ
        summary.append(line)
    print("; ".join(summary) + "  (%.1f s)" % now["times_s"]["total"])
    return 0 if diffs == 0 else 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("command", choices=["record", "compare"])
    ap.add_argument("file", help="record: the JSON to write; compare: the reference to read")
    ap.add_argument("--build", default="build", help="build folder, relative to the repository (default build)")
    ap.add_argument("--jobs", type=int, default=2, help="motopt run --jobs (default 2)")
    ap.add_argument("--only", help="comma-separated subset of " + ",".join(ALL))
    args = ap.parse_args()
    if args.jobs < 1:
        fail("--jobs must be ≥ 1")
    args.file = os.path.abspath(args.file)
    return cmd_record(args) if args.command == "record" else cmd_compare(args)


if __name__ == "__main__":
    sys.exit(main())
