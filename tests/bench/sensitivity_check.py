#!/usr/bin/python3
"""dJ*/dθ of the HRP-2 kick from the Lagrangian (motopt solve --sensitivity) against re-solved optima.

    tests/bench/sensitivity_check.py [--build build] [--case studies/kick.toml] [--set KEY=VALUE ...]

Solves the centre once with `motopt solve CASE --threads 1 --sensitivity F ...` (the envelope
theorem's value for each field F, src/problem/README.md §14). Then, per field, re-solves at
θ ± Δ and θ ± Δ/2, each warm-started from the centre's optimum: four one-axis studies [θ, θ + s]
run with `motopt run --jobs 1 --threads 1 --warm-start` into one temporary database per field (the
centre is done by the first, so each other case starts from it), energies read with `motopt
query`. Prints per field: θ, Δ, dJ*/dθ (Lagrangian), (J+ − J−) / 2Δ of the re-solves, that
difference extrapolated with the one at Δ/2 ((4 D(Δ/2) − D(Δ)) / 3, no O(Δ²) error), their relative
difference, what it amounts to over the step (|diff|·Δ, in J), the regular flag and the note; and
the time the sensitivities took. --set KEY=VALUE changes the case
for every solve (e.g. --set solver.tol=1e-10). Standard library only; takes minutes.
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# (field, Δ): 1% of the value, 0.5° for the knee limit (20°).
FIELDS = [("friction.ud_scale", 0.01), ("friction.uv_scale", 0.01), ("friction.cr", 0.5),
          ("constraints.joint_limits.lower_deg.RLEG_JOINT3", 0.5), ("contact.mu", 0.007)]


def run(cmd, ok=(0,)):
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if p.returncode not in ok:
        sys.exit(f"{' '.join(cmd)}: exit {p.returncode}: {p.stderr.strip()}")
    return p.stdout


def toml_value(text):
    """A --set value as it goes into a study's `set` table (TOML text, a bare word as a string)."""
    return text if re.fullmatch(r"[-+0-9.eE]+|true|false|\".*\"|\[.*\]", text) else json.dumps(text)


def study_text(name, case, field, values, sets):
    set_line = ", ".join(f'"{k}" = {toml_value(v)}' for k, v in sets)
    return (f'name = "{name}"\nbase = {json.dumps(case)}\n' + (f"set = {{ {set_line} }}\n" if sets else "") +
            f'[[grid]]\nname = "pm"\n[grid.axes]\n"{field}" = [{", ".join(repr(v) for v in values)}]\n')


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--case", default=os.path.join(ROOT, "studies", "kick.toml"))
    ap.add_argument("--set", action="append", default=[], help="KEY=VALUE for every solve")
    a = ap.parse_args()
    motopt = os.path.join(os.path.abspath(a.build), "motopt")
    case = os.path.abspath(a.case)
    sets = [tuple(s.split("=", 1)) for s in a.set]

    with tempfile.TemporaryDirectory() as tmp:
        cmd = [motopt, "solve", case, "--threads", "1", "--quiet", "--out", os.path.join(tmp, "centre")]
        for s in a.set:
            cmd += ["--set", s]
        for f, _ in FIELDS:
            cmd += ["--sensitivity", f]
        out = run(cmd, ok=(0, 4))
        took = re.search(r"\((\d+) fields? in ([0-9.]+) s\)", out)
        with open(os.path.join(tmp, "centre", "result.json")) as fh:
            doc = json.load(fh)
        centre = doc["result"]
        lagrangian = {s["field"]: s for s in centre["sensitivities"]}
        print(f"centre: {centre['status']}, {centre['iterations']} iterations, J* = {centre['objective']:.9f}, "
              f"solve {centre['time']['total']:.2f} s; {len(FIELDS)} sensitivities in "
              f"{took.group(2) if took else '?'} s", flush=True)

        rows = []
        for k, (field, delta) in enumerate(FIELDS):
            db = os.path.join(tmp, f"sens_{k}.sqlite")  # one per field: its centre and its two neighbours
            theta = resolved_value(doc["case"], field)
            steps = {"m1": -delta, "m2": -delta / 2, "p2": delta / 2, "p1": delta}
            for side, step in steps.items():
                path = os.path.join(tmp, f"sens_{k}_{side}.toml")
                with open(path, "w") as fh:
                    fh.write(study_text(f"sens_{k}_{side}", case, field, [theta, theta + step], sets))
                run([motopt, "run", path, "--jobs", "1", "--threads", "1", "--warm-start", "--db", db, "--quiet"],
                    ok=(0, 4))
            q = json.loads(run([motopt, "query", db, f'SELECT c."{field}" AS theta, r.objective, r.ipopt_status, '
                                f'c.warm_start_from, c.hash FROM cases c JOIN results r ON r.case_id = c.id '
                                f'WHERE c."{field}" IS NOT NULL', "--format", "json"]))
            by_value = {row["theta"]: row for row in q}
            centre_row = by_value[theta]
            j = {side: by_value[theta + step] for side, step in steps.items()}
            for r in j.values():
                if r["warm_start_from"] != centre_row["hash"]:
                    print(f"  note: {field} = {r['theta']} did not start from the centre", flush=True)
            d1 = (j["p1"]["objective"] - j["m1"]["objective"]) / (2 * delta)
            d2 = (j["p2"]["objective"] - j["m2"]["objective"]) / delta
            extrapolated = (4 * d2 - d1) / 3  # the O(Δ²) error of the central differences removed
            s = lagrangian[field]
            rows.append((field, theta, delta, s["value"], d1, extrapolated, s["regular"], s["note"]))
            print(f"  {field}: J(θ + s) for s = −Δ, −Δ/2, Δ/2, Δ: " +
                  ", ".join(f"{j[k]['objective']:.9f}" for k in steps) + " (" +
                  ", ".join(sorted({j[k]["ipopt_status"] for k in steps})) +
                  f"); the centre in the study {centre_row['objective']:.9f}", flush=True)

    print()
    # rel. diff against the extrapolated re-solves; |diff|·Δ: what the difference of the two
    # derivatives amounts to in J over the step, against the objective's own accuracy.
    print(f"{'field':48s} {'θ':>6s} {'Δ':>6s} {'dJ*/dθ Lagrangian':>18s} {'(J+ − J−)/2Δ':>14s} {'extrapolated':>14s} "
          f"{'rel. diff':>9s} {'|diff|·Δ':>8s}  regular")
    for field, theta, delta, lag, d1, ex, regular, note in rows:
        if lag is None:
            rel, over_step = "no value", float("nan")
        elif lag == 0.0 and ex == 0.0:
            rel, over_step = "0 = 0", 0.0
        else:
            rel, over_step = f"{abs(lag - ex) / max(abs(ex), abs(lag)):.1e}", abs(lag - ex) * delta
        print(f"{field:48s} {theta:6.4g} {delta:6.3g} {lag if lag is not None else float('nan'):18.9e} {d1:14.6e} "
              f"{ex:14.6e} {rel:>9s} {over_step:8.1e}  {'yes' if regular else 'no'}{'  ' + note if note else ''}")


def resolved_value(case_text, field):
    """θ in the resolved case's TOML text (a dotted path of plain keys, a number)."""
    *tables, key = field.split(".")
    section = None
    for line in case_text.splitlines():
        line = line.strip()
        if line.startswith("["):
            section = line.strip("[]").strip()
            continue
        m = re.match(r"^([A-Za-z0-9_-]+)\s*=\s*([-+0-9.eE]+)\s*$", line)
        if m and section == ".".join(tables) and m.group(1) == key:
            return float(m.group(2))
    sys.exit(f"{field}: not a number in the resolved case")


if __name__ == "__main__":
    main()
