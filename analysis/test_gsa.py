#!/usr/bin/python3
"""Tests of analysis/gsa.py and motopt_results.load_frame against closed forms, on synthetic
results databases made here with sqlite3 (the tables and columns of src/store/schema.md that the
scripts read, no solve).

    /usr/bin/python3 analysis/test_gsa.py [-v]
"""
import contextlib
import csv
import io
import json
import math
import os
import sqlite3
import sys
import tempfile
import unittest

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gsa  # noqa: E402
import motopt_results as mr  # noqa: E402

RESULT_COLUMNS = ("ipopt_status", "optimal", "energy", "objective", "iterations", "time_total", "time_ipopt",
                  "time_evaluations", "violation_dense", "tf")
CASE_TOML = '[criterion]\ntype = "energy"\n'


def make_db(path, grids, study="s", study_text="", sensitivities=(), schema_version=2, extra_fields=None):
    """A results database with one study run holding `grids`: {grid name: [case, …]} in study
    order, each case a dict with 'fields' and optionally 'status' (default done), 'energy',
    'objective' (default: the energy), 'optimal' (default 1), 'ipopt_status'. Equal fields make one
    case (one hash), listed at each index, as motopt does. `extra_fields` {path: value} are columns
    of every case not swept by its grid (as a base value). sensitivities: (case id, field, value,
    method, regular, note). Returns {(grid, position in grid): case id}."""
    conn = sqlite3.connect(path)
    fields_all = []
    for cases in grids.values():
        for c in cases:
            fields_all += [f for f in c["fields"] if f not in fields_all]
    fields_all += [f for f in (extra_fields or {}) if f not in fields_all]
    conn.executescript(f"""
        CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
        CREATE TABLE studies (id INTEGER PRIMARY KEY, name TEXT, file TEXT, text TEXT);
        CREATE TABLE cases (id INTEGER PRIMARY KEY, hash TEXT UNIQUE, grid TEXT, study_index INTEGER,
                            fields TEXT, case_toml TEXT, status TEXT, reason TEXT
                            {''.join(f', "{f}"' for f in fields_all)});
        CREATE TABLE study_cases (study_id INTEGER, case_id INTEGER, grid TEXT, study_index INTEGER,
                                  fields TEXT, PRIMARY KEY (study_id, study_index));
        CREATE TABLE results (case_id INTEGER PRIMARY KEY, {', '.join(RESULT_COLUMNS)});
        CREATE TABLE sensitivities (case_id INTEGER, field TEXT, value REAL, method TEXT, regular INTEGER,
                                    note TEXT);
        CREATE VIEW case_results AS SELECT * FROM cases LEFT JOIN results ON results.case_id = cases.id;
    """)
    conn.execute("INSERT INTO meta VALUES ('application', 'motopt'), ('schema_version', ?)", (str(schema_version),))
    conn.execute("INSERT INTO studies (id, name, file, text) VALUES (1, ?, 'study.toml', ?)", (study, study_text))
    ids, index = {}, 0
    for grid, cases in grids.items():
        for k, c in enumerate(cases):
            fields = json.dumps(c["fields"])
            row = conn.execute("SELECT id FROM cases WHERE hash = ?", (fields,)).fetchone()
            if row is None:
                values = dict(extra_fields or {}, **c["fields"])
                cols = ", ".join(f'"{f}"' for f in values)
                status = c.get("status", "done")
                cur = conn.execute(
                    f"INSERT INTO cases (hash, grid, study_index, fields, case_toml, status, reason, {cols}) "
                    f"VALUES (?, ?, ?, ?, ?, ?, ?{', ?' * len(values)})",
                    (fields, grid, index, fields, CASE_TOML, status,
                     "worker died" if status == "failed" else None, *values.values()))
                case_id = cur.lastrowid
                if status == "done":
                    energy = c.get("energy")
                    optimal = c.get("optimal", 1)
                    conn.execute(f"INSERT INTO results (case_id, {', '.join(RESULT_COLUMNS)}) VALUES (?{', ?' * 10})",
                                 (case_id, c.get("ipopt_status", "Solve_Succeeded" if optimal else
                                                 "Maximum_Iterations_Exceeded"), optimal, energy,
                                  c.get("objective", energy), 10, 1.0, 0.5, 0.5, 0.0, 1.5))
            else:
                case_id = row[0]
            conn.execute("INSERT INTO study_cases VALUES (1, ?, ?, ?, ?)", (case_id, grid, index, fields))
            ids[(grid, k)] = case_id
            index += 1
    conn.executemany("INSERT INTO sensitivities VALUES (?, ?, ?, ?, ?, ?)", sensitivities)
    conn.commit()
    conn.close()
    return ids


def run_cli(*argv):
    """gsa.main(argv) with its stdout captured; (output, exit status)."""
    out, err = io.StringIO(), io.StringIO()
    status = 0
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            gsa.main(list(argv))
        except SystemExit as e:
            status = e.code
    return out.getvalue() + err.getvalue(), status


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) for v in r] for r in rows[1:]]


class Temp(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="test_gsa_")
        self.dir = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def path(self, name):
        return os.path.join(self.dir, name)


# --- Morris design ----------------------------------------------------------------------------------

class MorrisDesign(Temp):
    def test_steps_are_one_coordinate_by_plus_or_minus_delta(self):
        for d, levels in ((1, 2), (3, 4), (5, 6), (4, 8)):
            U = gsa.morris_unit_design(d, 7, levels, np.random.default_rng(3))
            delta = levels / (2 * (levels - 1))
            self.assertEqual(U.shape, (7 * (d + 1), d))
            T = U.reshape(7, d + 1, d)
            for r in range(7):
                diffs = np.diff(T[r], axis=0)
                changed = [np.flatnonzero(np.abs(s) > 1e-12) for s in diffs]
                self.assertTrue(all(len(c) == 1 for c in changed), (d, levels, diffs))
                self.assertEqual(sorted(c[0] for c in changed), list(range(d)))  # each coordinate once
                for s, c in zip(diffs, changed):
                    self.assertAlmostEqual(abs(s[c[0]]), delta, places=14)
            # on the p-level grid of [0, 1]
            grid = U * (levels - 1)
            self.assertTrue(np.allclose(grid, np.round(grid), atol=1e-12))
            self.assertGreaterEqual(U.min(), 0.0)
            self.assertLessEqual(U.max(), 1.0)

    def test_both_directions_and_every_start_level_occur(self):
        U = gsa.morris_unit_design(3, 200, 4, np.random.default_rng(0))
        diffs = np.diff(U.reshape(200, 4, 3), axis=1).sum(axis=2)
        self.assertTrue((diffs > 0).any() and (diffs < 0).any())
        starts = U.reshape(200, 4, 3)[:, 0, :] * 3
        self.assertEqual(sorted(set(np.round(starts).astype(int).ravel())), [0, 1, 2, 3])

    def test_deterministic_for_a_seed(self):
        a = gsa.morris_unit_design(4, 10, 4, np.random.default_rng(42))
        b = gsa.morris_unit_design(4, 10, 4, np.random.default_rng(42))
        c = gsa.morris_unit_design(4, 10, 4, np.random.default_rng(43))
        self.assertTrue(np.array_equal(a, b))
        self.assertFalse(np.array_equal(a, c))
        args = ["morris-design", "--axis", "friction.ud_scale=uniform:0:4", "--axis", "friction.cr=log_uniform:10:1000",
                "--trajectories", "6", "--levels", "4", "--seed", "7", "--out"]
        for name in ("a.csv", "b.csv"):
            out, status = run_cli(*args, self.path(name))
            self.assertEqual(status, 0, out)
        with open(self.path("a.csv")) as fa, open(self.path("b.csv")) as fb:
            self.assertEqual(fa.read(), fb.read())

    def test_csv_maps_to_the_axes_and_reads_back_exactly(self):
        out, status = run_cli("morris-design", "--axis", "x=uniform:-2:40", "--axis", "y=log_uniform:10:1000",
                              "--trajectories", "5", "--levels", "4", "--seed", "1", "--out", self.path("d.csv"))
        self.assertEqual(status, 0, out)
        header, rows = read_csv(self.path("d.csv"))
        self.assertEqual(header, ["x", "y"])
        U = gsa.morris_unit_design(2, 5, 4, np.random.default_rng(1))
        ax = [gsa.Axis("x", "uniform", -2.0, 40.0), gsa.Axis("y", "log_uniform", 10.0, 1000.0)]
        expected = [[a.value(u) for a, u in zip(ax, row)] for row in U]
        self.assertEqual(rows, expected)  # bit for bit: repr reads back exactly
        flat = np.array(rows)
        for j, a in enumerate(ax):  # the levels are lo … hi (log spaced for y), the ends exact
            levels = sorted(set(flat[:, j]))
            self.assertTrue(set(levels) <= {a.value(k / 3) for k in range(4)})
        self.assertEqual(gsa.Axis("y", "log_uniform", 10.0, 1000.0).value(1.0), 1000.0)
        with open(self.path("d.csv.design.json")) as f:
            meta = json.load(f)
        self.assertEqual((meta["method"], meta["levels"], meta["trajectories"]), ("morris", 4, 5))

    def test_odd_levels_and_integer_axes_are_refused(self):
        with self.assertRaises(ValueError):
            gsa.morris_unit_design(2, 3, 5, np.random.default_rng(0))
        out, status = run_cli("morris-design", "--axis", "motion.npj=integer:6:12", "--trajectories", "2",
                              "--levels", "4", "--seed", "1", "--out", self.path("x.csv"))
        self.assertEqual(status, 2)
        self.assertIn("continuous", out)


# --- Morris statistics ------------------------------------------------------------------------------

def design(axes, R, levels, seed):
    U = gsa.morris_unit_design(len(axes), R, levels, np.random.default_rng(seed))
    return np.array([[a.value(u) for a, u in zip(axes, row)] for row in U])


class MorrisMath(unittest.TestCase):
    def test_linear_function(self):
        # y = Σ a_i x_i: every EE of x_i is a_i (hi_i − lo_i), so mu = a_i (hi − lo),
        # mu* = |a_i| (hi − lo), sigma = 0.
        axes = [gsa.Axis("a", "uniform", 0.0, 4.0), gsa.Axis("b", "uniform", -2.0, 40.0),
                gsa.Axis("c", "uniform", 0.5, 0.75), gsa.Axis("d", "uniform", 10.0, 1000.0)]
        a = np.array([1.5, -0.25, 8.0, 0.001])
        for levels in (2, 4, 6):
            X = design(axes, 9, levels, 5)
            ee = gsa.elementary_effects(X, X @ a, gsa.morris_delta(levels))
            mu_star, mu, sigma = gsa.morris_statistics(ee)
            span = np.array([x.hi - x.lo for x in axes])
            np.testing.assert_allclose(mu_star, np.abs(a) * span, rtol=1e-12)
            np.testing.assert_allclose(mu, a * span, rtol=1e-12)
            np.testing.assert_allclose(sigma, 0.0, atol=1e-12 * np.max(np.abs(a) * span))

    def test_log_uniform_axis_scales_by_the_log_range(self):
        # y = 3 ln(x) − 2 z with x log-uniform on [10, 1000]: EE of x = 3 ln(100) in unit coordinates.
        axes = [gsa.Axis("x", "log_uniform", 10.0, 1000.0), gsa.Axis("z", "uniform", 0.0, 1.0)]
        X = design(axes, 8, 4, 2)
        y = 3.0 * np.log(X[:, 0]) - 2.0 * X[:, 1]
        mu_star, mu, sigma = gsa.morris_statistics(gsa.elementary_effects(X, y, gsa.morris_delta(4)))
        np.testing.assert_allclose(mu_star, [3.0 * math.log(100.0), 2.0], rtol=1e-12)
        np.testing.assert_allclose(mu, [3.0 * math.log(100.0), -2.0], rtol=1e-12)

    def test_additive_function_with_an_inert_parameter(self):
        axes = [gsa.Axis(n, "uniform", -1.0, 1.0) for n in "pqr"]
        X = design(axes, 12, 4, 11)
        y = X[:, 0] ** 2 + np.sin(3 * X[:, 2])          # q inert
        mu_star, mu, sigma = gsa.morris_statistics(gsa.elementary_effects(X, y, gsa.morris_delta(4)))
        self.assertEqual(mu_star[1], 0.0)
        self.assertEqual(sigma[1], 0.0)
        self.assertGreater(mu_star[0], 0.1)
        self.assertGreater(mu_star[2], 0.1)
        # x² on [-1, 1] with 4 levels: EEs ±(x'² − x²)/Δ over the level pairs (±1, ∓1/3): |8/9 / (2/3)| = 4/3
        np.testing.assert_allclose(mu_star[0], 4.0 / 3.0, rtol=1e-12)

    def test_statistics_of_given_effects(self):
        ee = np.array([[1.0, -2.0, 0.0], [3.0, -4.0, 0.0], [-1.0, -6.0, 0.0]])
        mu_star, mu, sigma = gsa.morris_statistics(ee)
        np.testing.assert_allclose(mu_star, [5 / 3, 4.0, 0.0], rtol=1e-15)
        np.testing.assert_allclose(mu, [1.0, -4.0, 0.0], rtol=1e-15)
        np.testing.assert_allclose(sigma, [2.0, 2.0, 0.0], rtol=1e-15)   # sample std (ddof = 1)
        self.assertTrue(np.all(np.isnan(gsa.morris_statistics(ee[:1])[2])))

    def test_not_a_trajectory(self):
        X = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0]])
        with self.assertRaises(ValueError):
            gsa.morris_steps(X, 2)
        X = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]])  # changes the first twice
        with self.assertRaises(ValueError):
            gsa.morris_steps(X, 2)


class MorrisDatabase(Temp):
    AXES = ("friction.ud_scale=uniform:0:4", "friction.cr=log_uniform:10:1000",
            "constraints.joint_limits.lower_deg.RLEG_JOINT3=uniform:-2:40")
    A = (0.9, -1.2, 0.05)  # y = 0.9 ud − 1.2 ln(cr) + 0.05 knee

    def make(self, R=6, levels=4, seed=3, mutate=None):
        args = ["morris-design"] + [x for a in self.AXES for x in ("--axis", a)]
        out, status = run_cli(*args, "--trajectories", str(R), "--levels", str(levels), "--seed", str(seed),
                              "--out", self.path("m.csv"))
        self.assertEqual(status, 0, out)
        header, rows = read_csv(self.path("m.csv"))
        cases = []
        for r in rows:
            y = self.A[0] * r[0] + self.A[1] * math.log(r[1]) + self.A[2] * r[2]
            cases.append({"fields": dict(zip(header, r)), "energy": y})
        if mutate:
            mutate(cases)
        study = '[[grid]]\nname = "morris"\npoints = "m.csv"\n'
        make_db(self.path("m.sqlite"), {"base": [{"fields": {"friction.cr": 50.0}, "energy": 1.0}], "morris": cases},
                study_text=study)
        return header, rows

    def result(self, *extra):
        a = gsa.parser().parse_args(["morris", self.path("m.sqlite"), "--design", self.path("m.csv"), *extra])
        return gsa.morris_result(mr.connect(a.db), a)

    def test_linear_function_through_the_database(self):
        self.make()
        res = self.result()
        spans = [4.0, math.log(100.0), 42.0]
        np.testing.assert_allclose(res["mu_star"], np.abs(self.A) * spans, rtol=1e-12)
        np.testing.assert_allclose(res["sigma"], 0.0, atol=1e-12)
        self.assertEqual((res["used"], res["R"]), (6, 6))
        out, status = run_cli("morris", self.path("m.sqlite"), "--design", self.path("m.csv"), "--plot",
                              self.path("m.png"))
        self.assertEqual(status, 0, out)
        lines = out.splitlines()
        ranks = [l.split()[1] for l in lines if l.strip()[:1].isdigit()]
        self.assertEqual(ranks, ["friction.cr", "friction.ud_scale", "constraints.joint_limits.lower_deg.RLEG_JOINT3"])
        self.assertIn("trajectories used: 6 of 6", out)
        self.assertTrue(os.path.getsize(self.path("m.png")) > 0)

    def test_repeated_points_are_one_case_at_two_indices(self):
        # 2 levels, 3 axes: 8 corners for 40 points, so many repeats (one hash, one case row).
        self.make(R=10, levels=2)
        conn = sqlite3.connect(self.path("m.sqlite"))
        n_cases = conn.execute("SELECT COUNT(*) FROM cases WHERE grid = 'morris'").fetchone()[0]
        self.assertLess(n_cases, 40)
        res = self.result()
        np.testing.assert_allclose(res["mu_star"], np.abs(self.A) * [4.0, math.log(100.0), 42.0], rtol=1e-12)
        self.assertEqual(res["used"], 10)

    def test_a_trajectory_with_a_bad_case_is_dropped(self):
        def spoil(cases):
            cases[5].update(optimal=0)           # trajectory 2 (rows 4–7)
            cases[13].update(status="failed")    # trajectory 4 (rows 12–15)
        self.make(mutate=spoil)
        res = self.result()
        self.assertEqual((res["used"], [r for r, _ in res["dropped"]]), (4, [1, 3]))
        out, status = run_cli("morris", self.path("m.sqlite"), "--design", self.path("m.csv"))
        self.assertEqual(status, 0)
        self.assertIn("trajectories used: 4 of 6 (2 dropped", out)
        self.assertIn("Maximum_Iterations_Exceeded", out)
        self.assertIn("failed (worker died)", out)

    def test_stored_values_must_equal_the_design(self):
        def nudge(cases):
            cases[7]["fields"]["friction.cr"] = math.nextafter(cases[7]["fields"]["friction.cr"], 1e9)
        self.make(mutate=nudge)
        out, status = run_cli("morris", self.path("m.sqlite"), "--design", self.path("m.csv"), "--grid", "morris")
        self.assertEqual(status, 2)
        self.assertIn("row 9 of", out)
        self.assertIn("friction.cr", out)

    def test_order_must_be_the_design_order(self):
        def swap(cases):
            cases[0], cases[1] = cases[1], cases[0]
        self.make(mutate=swap)
        out, status = run_cli("morris", self.path("m.sqlite"), "--design", self.path("m.csv"))
        self.assertEqual(status, 2)
        self.assertIn("not this design", out)


# --- Sobol ------------------------------------------------------------------------------------------

def ishigami(U, a=7.0, b=0.1):
    x = -math.pi + 2 * math.pi * U
    return np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])


def ishigami_indices(a=7.0, b=0.1):
    """Closed forms: V1 = (1 + bπ⁴/5)²/2, V2 = a²/8, V13 = b²π⁸ (1/18 − 1/50), V3 = 0."""
    v1 = 0.5 * (1 + b * math.pi ** 4 / 5) ** 2
    v2 = a ** 2 / 8
    v13 = b ** 2 * math.pi ** 8 * (1 / 18 - 1 / 50)
    V = v1 + v2 + v13
    return np.array([v1, v2, 0.0]) / V, np.array([v1 + v13, v2, v13]) / V


class Sobol(Temp):
    def test_ishigami_closed_forms(self):
        S1_true, ST_true = ishigami_indices()
        np.testing.assert_allclose(S1_true, [0.3139, 0.4424, 0.0], atol=1e-4)
        np.testing.assert_allclose(ST_true, [0.5576, 0.4424, 0.2437], atol=1e-4)
        n = 16384
        X = gsa.saltelli_unit_design(3, n, np.random.default_rng(2024))
        Y = ishigami(X).reshape(5, n)
        S1, ST, S1_ci, ST_ci = gsa.sobol_indices(Y[0], Y[1], Y[2:], bootstrap=300, rng=np.random.default_rng(0))
        # Over 20 seeds at this n the largest error was 0.027: 0.04 is ~3 standard errors.
        np.testing.assert_allclose(S1, S1_true, atol=0.04)
        np.testing.assert_allclose(ST, ST_true, atol=0.04)
        for est, ci in ((S1, S1_ci), (ST, ST_ci)):
            self.assertTrue(np.all(ci[:, 0] <= est) and np.all(est <= ci[:, 1]))
            self.assertTrue(np.all(ci[:, 1] - ci[:, 0] < 0.1))

    def test_bootstrap_interval_matches_the_spread_over_replications(self):
        n, reps = 2048, 30
        est, half = [], []
        for seed in range(reps):
            X = gsa.saltelli_unit_design(3, n, np.random.default_rng(seed))
            Y = ishigami(X).reshape(5, n)
            S1, ST, S1_ci, ST_ci = gsa.sobol_indices(Y[0], Y[1], Y[2:], bootstrap=200,
                                                     rng=np.random.default_rng(seed))
            est.append(np.r_[S1, ST])
            half.append(np.r_[S1_ci[:, 1] - S1_ci[:, 0], ST_ci[:, 1] - ST_ci[:, 0]] / (2 * 1.96))
        ratio = np.mean(half, axis=0) / np.std(est, axis=0, ddof=1)
        # a standard deviation from 30 replications is within ±30% with high probability
        self.assertTrue(np.all((ratio > 0.65) & (ratio < 1.5)), ratio)

    def test_a_constant_added_to_f_changes_nothing(self):
        n = 4096
        X = gsa.saltelli_unit_design(3, n, np.random.default_rng(1))
        Y = ishigami(X).reshape(5, n)
        for a, b in zip(gsa.sobol_estimates(Y[0], Y[1], Y[2:]), gsa.sobol_estimates(Y[0] + 1e3, Y[1] + 1e3, Y[2:] + 1e3)):
            np.testing.assert_allclose(a, b, atol=1e-9)

    def test_additive_function(self):
        # y = x1 + 2 x2 on independent uniforms: S1 = ST = (1, 4) / 5 exactly in the limit
        n = 8192
        X = gsa.saltelli_unit_design(2, n, np.random.default_rng(5))
        Y = (X[:, 0] + 2 * X[:, 1]).reshape(4, n)
        S1, ST, _, _ = gsa.sobol_indices(Y[0], Y[1], Y[2:], bootstrap=50)
        np.testing.assert_allclose(S1, [0.2, 0.8], atol=0.03)
        np.testing.assert_allclose(ST, [0.2, 0.8], atol=0.03)

    def test_through_the_database(self):
        out, status = run_cli("saltelli-design", "--axis", "x1=uniform:-3.141592653589793:3.141592653589793",
                              "--axis", "x2=uniform:-3.141592653589793:3.141592653589793",
                              "--axis", "x3=uniform:-3.141592653589793:3.141592653589793",
                              "--samples", "256", "--seed", "9", "--out", self.path("s.csv"))
        self.assertEqual(status, 0, out)
        header, rows = read_csv(self.path("s.csv"))
        X = np.array(rows)
        self.assertEqual(X.shape, (256 * 5, 3))
        self.assertEqual(gsa.saltelli_split(X, 3), 256)
        U = (X + math.pi) / (2 * math.pi)
        y = ishigami(U)
        cases = [{"fields": dict(zip(header, r)), "energy": float(v)} for r, v in zip(rows, y)]
        cases[3]["optimal"] = 0                                     # row 3 of A: row 3 dropped
        cases[3 * 256 + 7]["status"] = "failed"                     # row 7 of AB_2: row 7 dropped
        make_db(self.path("s.sqlite"), {"sobol": cases})
        a = gsa.parser().parse_args(["sobol", self.path("s.sqlite"), "--design", self.path("s.csv"),
                                     "--bootstrap", "100"])
        res = gsa.sobol_result(mr.connect(a.db), a)
        self.assertEqual(res["used"], 254)
        keep = (np.arange(256) != 3) & (np.arange(256) != 7)
        Y = y.reshape(5, 256)[:, keep]
        S1, ST = gsa.sobol_estimates(Y[0], Y[1], Y[2:])
        np.testing.assert_allclose(res["S1"], S1, rtol=1e-12)
        np.testing.assert_allclose(res["ST"], ST, rtol=1e-12)
        out, status = run_cli("sobol", self.path("s.sqlite"), "--design", self.path("s.csv"), "--bootstrap", "100",
                              "--plot", self.path("s.png"))
        self.assertEqual(status, 0, out)
        self.assertIn("rows used: 254 of 256", out)

    def test_not_a_saltelli_design(self):
        X = gsa.saltelli_unit_design(2, 10, np.random.default_rng(0))
        X[25, 1] = 0.5                                               # AB_1 row 5, column 2: not A's
        with self.assertRaises(ValueError):
            gsa.saltelli_split(X, 2)


# --- Tornado ----------------------------------------------------------------------------------------

class Tornado(Temp):
    def make(self):
        a = [0.0, 0.5, 1.0, 2.0]              # range [0, 2]
        b = [1.0, 11.0, 6.0, 3.0]             # range [1, 11]
        cases = [{"fields": {"a": x, "b": y}, "energy": 1.0} for x, y in zip(a, b)]
        cases.append({"fields": {"a": 1.5, "b": 2.0}, "energy": 1.0, "optimal": 0})   # case 5
        other = [{"fields": {"a": 100.0, "b": -50.0}, "energy": 1.0}]                 # case 6
        ids = make_db(self.path("t.sqlite"), {"g": cases, "other": other},
                      extra_fields={"contact.mu": 0.7},
                      sensitivities=[
                          # a: regular values 1, 2, 3, 10 → changes × 2: 2, 4, 6, 20; and one irregular
                          (1, "a", 1.0, "envelope", 1, None), (2, "a", 2.0, "envelope", 1, None),
                          (3, "a", 3.0, "envelope", 1, None), (4, "a", 10.0, "envelope", 1, None),
                          (4, "a", 1000.0, "envelope", 0, "weakly active bound"),
                          # b: −0.1, −0.2, −0.3 → × 10: −1, −2, −3 (case 4 irregular)
                          (1, "b", -0.1, "envelope", 1, None), (2, "b", -0.2, "envelope", 1, None),
                          (3, "b", -0.3, "envelope", 1, None), (4, "b", 50.0, "envelope", 0, "degenerate"),
                          # contact.mu: one value over the grid: no range unless given
                          (1, "contact.mu", 10.0, "envelope", 1, None), (2, "contact.mu", 30.0, "envelope", 1, None),
                          # nor a case that is not optimal, even when marked regular
                          (5, "a", 1e6, "envelope", 1, None),
                          # the case outside the grid must not count
                          (6, "a", 1e6, "envelope", 1, None)])
        self.assertEqual([ids[("g", k)] for k in range(5)], [1, 2, 3, 4, 5])

    def test_median_quartiles_and_order(self):
        self.make()
        conn = mr.connect(self.path("t.sqlite"))
        ranges = gsa.field_ranges(conn, [1, 2, 3, 4, 5], ["a", "b", "contact.mu"], {})
        self.assertEqual(ranges, {"a": (0.0, 2.0), "b": (1.0, 11.0)})
        rows, skipped = gsa.tornado_rows(conn, [1, 2, 3, 4, 5], ranges)
        self.assertEqual([r["field"] for r in rows], ["a", "b"])
        self.assertEqual(skipped, ["contact.mu"])
        ra, rb = rows
        self.assertEqual((ra["n"], ra["irregular"]), (4, 2))
        self.assertAlmostEqual(ra["median"], 5.0)
        self.assertAlmostEqual(ra["q25"], 3.5)                      # numpy's linear quartiles of 2, 4, 6, 20
        self.assertAlmostEqual(ra["q75"], 9.5)
        self.assertEqual((ra["min"], ra["max"]), (2.0, 20.0))
        self.assertAlmostEqual(ra["median_derivative"], 2.5)
        self.assertEqual((rb["n"], rb["irregular"]), (3, 1))
        self.assertAlmostEqual(rb["median"], -2.0)
        self.assertAlmostEqual(rb["q25"], -2.5)
        self.assertAlmostEqual(rb["q75"], -1.5)
        self.assertEqual(ra["notes"], {"weakly active bound": 1, "case not optimal": 1})

    def test_log_uniform_fields_are_linearized_in_log_theta(self):
        # J = 3 ln θ: θ dJ*/dθ = 3 at every θ, so ΔJ over [lo, hi] is exactly 3 ln(hi / lo), where
        # the linear rule dJ*/dθ × (hi − lo) would give 3 (hi − lo)/θ, different at each case.
        thetas = [2.0, 5.0, 40.0]
        make_db(self.path("log.sqlite"), {"g": [{"fields": {"c": t}, "energy": 3 * math.log(t)} for t in thetas]},
                sensitivities=[(i + 1, "c", 3.0 / t, "envelope", 1, None) for i, t in enumerate(thetas)])
        conn = mr.connect(self.path("log.sqlite"))
        rows, _ = gsa.tornado_rows(conn, [1, 2, 3], {"c": (1.0, 100.0)}, log_fields={"c"})
        self.assertAlmostEqual(rows[0]["median"], 3 * math.log(100.0))
        self.assertAlmostEqual(rows[0]["q25"], rows[0]["q75"])
        rows, _ = gsa.tornado_rows(conn, [1, 2, 3], {"c": (1.0, 100.0)})
        self.assertAlmostEqual(rows[0]["median"], 3.0 / 5.0 * 99.0)

    def test_command_with_a_given_range(self):
        self.make()
        out, status = run_cli("tornado", self.path("t.sqlite"), "--grid", "g", "--range", "contact.mu=0.5:1.5",
                              "--plot", self.path("t.png"))
        self.assertEqual(status, 0, out)
        table = [l.split() for l in out.splitlines() if l.split() and l.split()[0] in ("a", "b", "contact.mu")]
        self.assertEqual([t[0] for t in table], ["contact.mu", "a", "b"])   # |20| > |5| > |−2|
        self.assertEqual(float(table[0][6]), 20.0)
        self.assertIn("2 case(s) left out (regular = 0, or not optimal): ", out)
        self.assertIn("weakly active bound (1)", out)
        self.assertTrue(os.path.getsize(self.path("t.png")) > 0)

    def test_schema_1_has_no_sensitivities(self):
        make_db(self.path("v1.sqlite"), {"g": [{"fields": {"a": 1.0}, "energy": 1.0}]}, schema_version=1)
        conn = sqlite3.connect(self.path("v1.sqlite"))
        conn.execute("DROP TABLE sensitivities")
        conn.commit()
        conn.close()
        out, status = run_cli("tornado", self.path("v1.sqlite"), "--plot", self.path("x.png"))
        self.assertEqual(status, 2)
        self.assertIn("no table sensitivities", out)


# --- Scatter ----------------------------------------------------------------------------------------

class Scatter(Temp):
    def test_points_only_markers_and_log_axis(self):
        study = ('[[grid]]\nname = "lhs"\nkind = "sample"\nmethod = "latin_hypercube"\nsamples = 6\nseed = 1\n'
                 '[grid.axes]\n"friction.cr" = { log_uniform = [10.0, 1000.0] }\n'
                 '"friction.ud_scale" = { uniform = [0.0, 4.0] }\n')
        cr = [12.0, 40.0, 90.0, 200.0, 500.0, 900.0]
        ud = [3.5, 0.2, 1.1, 2.2, 0.7, 3.0]
        cases = [{"fields": {"friction.cr": c, "friction.ud_scale": u}, "energy": 5 + u} for c, u in zip(cr, ud)]
        cases[2]["optimal"] = 0
        cases[4]["status"] = "failed"
        make_db(self.path("sc.sqlite"), {"lhs": cases}, study_text=study)
        conn = mr.connect(self.path("sc.sqlite"))
        grid = mr.load_grid_run(conn, mr.pick_grid_run(conn, "lhs"))
        fig, summary = gsa.scatter_figure(conn, grid, "energy", {})
        self.assertIn("4 optimal, 1 not optimal, 1 failed", summary)
        panels = [ax for ax in fig.axes if ax.get_visible()]
        self.assertEqual(panels[0].get_ylabel(), "energy (J)")
        self.assertEqual([ax.get_xlabel() for ax in panels],
                         ["friction.cr (s/rad)", "friction.ud_scale (dimensionless)"])
        self.assertEqual([ax.get_xscale() for ax in panels], ["log", "linear"])
        for ax in panels:
            for line in ax.get_lines():
                self.assertEqual(line.get_linestyle(), "None")       # never joined
            markers = [(l.get_marker(), l.get_markerfacecolor()) for l in ax.get_lines()]
            self.assertEqual(len(markers), 3)                         # optimal, not optimal, failed
            self.assertEqual(len({m for m in markers}), 3)
        import matplotlib.pyplot as plt
        plt.close(fig)
        out, status = run_cli("scatter", self.path("sc.sqlite"), "--plot", self.path("sc.png"))
        self.assertEqual(status, 0, out)
        self.assertTrue(os.path.getsize(self.path("sc.png")) > 0)


# --- load_frame and the shared loader ---------------------------------------------------------------

class LoadFrame(Temp):
    def test_frame_of_the_database_and_of_a_grid(self):
        cases = [{"fields": {"friction.cr": 10.0 * (k + 1)}, "energy": float(k)} for k in range(4)]
        cases.append(dict(cases[1]))                                   # a repeated point
        make_db(self.path("f.sqlite"), {"a": [{"fields": {"motion.npj": 7}, "energy": 9.0}], "b": cases},
                extra_fields={"motion.npj": 9, "friction.cr": 50.0})
        df = mr.load_frame(self.path("f.sqlite"))
        self.assertEqual(len(df), 5)                                   # every case once
        self.assertNotIn("case_toml", df.columns)
        self.assertIn("friction.cr", df.columns)
        g = mr.load_frame(self.path("f.sqlite"), grid="b")
        self.assertEqual(list(g.columns[:3]), ["study", "grid", "study_index"])
        self.assertEqual(list(g["study_index"]), [1, 2, 3, 4, 5])
        self.assertEqual(list(g["friction.cr"]), [10.0, 20.0, 30.0, 40.0, 20.0])
        self.assertEqual(list(g["energy"]), [0.0, 1.0, 2.0, 3.0, 1.0])
        self.assertEqual(list(g["motion.npj"]), [9] * 5)
        self.assertEqual(g.attrs["fields"], ["friction.cr"])
        self.assertEqual(g.groupby("friction.cr")["energy"].min().to_dict(), {10.0: 0.0, 20.0: 1.0, 30.0: 2.0, 40.0: 3.0})

    def test_schema_versions(self):
        for v, ok in ((1, True), (2, True), (3, False)):
            make_db(self.path(f"v{v}.sqlite"), {"g": [{"fields": {"a": 1.0}, "energy": 1.0}]}, schema_version=v)
            if ok:
                mr.connect(self.path(f"v{v}.sqlite"))
            else:
                with self.assertRaises(SystemExit), contextlib.redirect_stderr(io.StringIO()):
                    mr.connect(self.path(f"v{v}.sqlite"))

    def test_units(self):
        self.assertEqual(mr.field_unit("friction.cr"), "s/rad")
        self.assertEqual(mr.field_unit("friction.uv"), "N·m·s/rad")
        self.assertEqual(mr.field_unit("constraints.joint_limits.lower_deg.RLEG_JOINT3"), "deg")
        self.assertEqual(mr.field_unit("contact.mu"), "")
        self.assertEqual(mr.field_unit("constraints.foot_speed[0].min"), "m/s")


if __name__ == "__main__":
    unittest.main()
