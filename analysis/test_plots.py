#!/usr/bin/python3
"""Tests of analysis/plot_motion.py, plot_convergence.py, plot_status.py and plot_energy.py on a
small results database solved here by the real motopt binary (coarse kicks, about 5 solves):

- study "plots": grid "knee" (support-knee limit −2°, 20°), grid "iters" (solver.max_iter 3, so
  Maximum_Iterations_Exceeded, and the default 1000) and a sampled grid "lhs" (2 points over cr);
- study "plots_fail", run with --timeout 0.01: grid "mix", max_iter {3, 1000} × cr {50, 21}: the
  cr = 50 cases are "plots"' (done), the cr = 21 ones fail in the runner (timeout).

    /usr/bin/python3 analysis/test_plots.py [--motopt build/motopt] [-v]

The binary: --motopt, else $MOTOPT, else build/motopt of the repository.
"""
import math
import os
import shutil
import sqlite3
import subprocess
import sys
import tempfile
import tomllib
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import motopt_results as mr  # noqa: E402
import plot_convergence  # noqa: E402
import plot_energy  # noqa: E402
import plot_motion  # noqa: E402
import plot_status  # noqa: E402

MOTOPT = os.environ.get("MOTOPT", os.path.join(ROOT, "build", "motopt"))
KNEE = "constraints.joint_limits.lower_deg.RLEG_JOINT3"
COARSE = ('set = { "motion.npj" = 7, "discretization.constraint_instants" = 7, '
          '"discretization.integration_points" = 31 }\n')
STUDY = f"""name = "plots"
base = "{ROOT}/studies/kick.toml"
{COARSE}
[[grid]]
name = "knee"
[grid.axes]
"{KNEE}" = [-2.0, 20.0]

[[grid]]
name = "iters"
[grid.axes]
"solver.max_iter" = [3, 1000]

[[grid]]
name = "lhs"
kind = "sample"
method = "latin_hypercube"
samples = 2
seed = 3
[grid.axes]
"friction.cr" = {{ uniform = [20.0, 50.0] }}
"""
FAIL_STUDY = f"""name = "plots_fail"
base = "{ROOT}/studies/kick.toml"
{COARSE}
[[grid]]
name = "mix"
[grid.axes]
"solver.max_iter" = [3, 1000]
"friction.cr" = [50.0, 21.0]
"""
PNG_MIN_BYTES = 10000  # a figure with axes and curves; an empty canvas is a few kB


def run(*args, check=True):
    r = subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=ROOT)
    if check and r.returncode != 0:
        raise AssertionError(f"{' '.join(args)} exited {r.returncode}:\n{r.stdout}{r.stderr}")
    return r


class Plots(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not os.access(MOTOPT, os.X_OK):
            raise unittest.SkipTest(f"no motopt binary at {MOTOPT} (give --motopt or $MOTOPT)")
        cls.tmp = tempfile.mkdtemp(prefix="motopt_test_plots_")
        cls.db = os.path.join(cls.tmp, "plots.sqlite")
        for name, text, extra, codes in (("plots", STUDY, [], (0,)), ("plots_fail", FAIL_STUDY, ["--timeout", "0.01"], (3,))):
            path = os.path.join(cls.tmp, name + ".toml")
            with open(path, "w") as f:
                f.write(text)
            r = subprocess.run([MOTOPT, "run", path, "--db", cls.db, "--jobs", "1", "--quiet", *extra],
                               capture_output=True, text=True)
            if r.returncode not in codes:
                raise AssertionError(f"motopt run {name} exited {r.returncode}:\n{r.stdout}{r.stderr}")
        cls.conn = mr.connect(cls.db)

    @classmethod
    def tearDownClass(cls):
        if hasattr(cls, "conn"):
            cls.conn.close()
        if hasattr(cls, "tmp"):
            shutil.rmtree(cls.tmp, ignore_errors=True)

    def case_id(self, grid, **fields):
        """The id of the case of `grid` whose fields have these values (keys: short names)."""
        for g in mr.load_grids(self.conn):
            if g.name == grid:
                for c in g.cases:
                    short = {k.rsplit(".", 1)[-1]: v for k, v in c["fields"].items()}
                    if all(short.get(k) == v for k, v in fields.items()):
                        return c["id"]
        raise AssertionError(f"no case {fields} in grid {grid}")

    def assertPng(self, path):
        self.assertTrue(os.path.isfile(path), path)
        with open(path, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n", path)
        self.assertGreater(os.path.getsize(path), PNG_MIN_BYTES, path)

    def export(self, case_id, rate):
        with tempfile.TemporaryDirectory() as tmp:
            return mr.export_csv(MOTOPT, self.db, str(case_id), rate, tmp)

    def phi(self, row, df):
        """φ of eq. (20) recomputed from the export's u and q̇ and the robot's actuator sidecar:
        Σ_j R_j / (k_t,j N_j)² u_j² + u_j q̇_j (Kem = torque constant × gear ratio); and Σ u q̇."""
        robot = tomllib.loads(row["case_toml"])["robot"]
        side = robot.get("actuators") or os.path.splitext(robot["urdf"])[0] + ".actuators.toml"
        with open(side, "rb") as f:
            act = tomllib.load(f)["joints"]
        joule, mech = np.zeros(len(df)), np.zeros(len(df))
        for j in plot_motion.joint_names(df):
            u, qd, a = df[f"u_{j} [N.m]"].to_numpy(), df[f"qd_{j} [rad/s]"].to_numpy(), act[j]
            joule += a["winding_resistance"] / (a["torque_constant"] * a["gear_ratio"]) ** 2 * u ** 2
            mech += u * qd
        return joule + mech, mech

    # --- plot_motion ------------------------------------------------------------------------------

    def test_energy_of_the_exported_power_is_the_stored_energy(self):
        for knee in (-2.0, 20.0):
            row = mr.find_case(self.conn, str(self.case_id("knee", RLEG_JOINT3=knee)), self.db)
            df = self.export(row["id"], 1000)
            t = df["t [s]"].to_numpy()
            phi, mech = self.phi(row, df)
            p, is_phi = plot_motion.power(df)
            if is_phi:  # the export's power column is φ of eq. (20)
                np.testing.assert_allclose(p, phi, rtol=1e-9, atol=1e-9 * np.abs(phi).max())
            else:  # without it, the script's power is the mechanical power alone
                np.testing.assert_allclose(p, mech, rtol=1e-12, atol=1e-12 * np.abs(mech).max())
                p, is_phi = plot_motion.power(df.assign(**{plot_motion.POWER: phi}))  # as a newer export
                self.assertTrue(is_phi)
                np.testing.assert_array_equal(p, phi)
            points = tomllib.loads(row["case_toml"])["discretization"]["integration_points"]
            # The criterion's own rule (M24) on φ interpolated from the samples: the stored energy,
            # up to the interpolation (O(Δt²)) and the ≤ 1 ms tail after the last sample.
            self.assertAlmostEqual(plot_motion.rule_energy(t, phi, row["tf"], points) / row["energy"], 1.0, delta=1e-5)
            # The trapezoid over the 1 kHz samples (the legend's ∫): the integral itself, which the
            # stored M-point rule approximates to its accuracy (0.2 % at M = 30 here).
            fine = plot_motion.integral(t, phi)
            self.assertAlmostEqual(fine / plot_motion.rule_energy(t, phi, row["tf"], 601), 1.0, delta=1e-4)
            self.assertAlmostEqual(fine / row["energy"], 1.0, delta=1e-2)

    def test_angles_are_drawn_in_degrees(self):
        ids = [self.case_id("knee", RLEG_JOINT3=-2.0), self.case_id("knee", RLEG_JOINT3=20.0)]
        cases = plot_motion.load_cases(self.conn, self.db, [str(i) for i in ids], MOTOPT, 100)
        joints = ["RLEG_JOINT3", "LLEG_JOINT3"]
        fig = plot_motion.draw(cases, joints)
        for k, j in enumerate(joints):
            for n, c in enumerate(cases):
                rad = c["df"][f"q_{j} [rad]"].to_numpy()
                np.testing.assert_allclose(plot_motion.degrees(c["df"], j).to_numpy(), rad * 180.0 / math.pi, rtol=1e-15)
                np.testing.assert_allclose(fig.axes[k].lines[n].get_ydata(), rad * 180.0 / math.pi, rtol=1e-15)
        # The support knee of the bent case stays at or above its 20° lower limit (at the constraint
        # instants; between them by at most a small overshoot), the free one near its URDF −2°.
        self.assertGreater(plot_motion.degrees(cases[1]["df"], "RLEG_JOINT3").min(), 19.0)
        self.assertLess(plot_motion.degrees(cases[0]["df"], "RLEG_JOINT3").min(), 19.0)
        self.assertEqual(fig.axes[0].get_ylabel(), "q (deg)")
        # The power panel's legend: the integral of each case's power over its samples.
        legend = [t.get_text() for t in fig.axes[-1].get_legend().get_texts()]
        for c, text in zip(cases, legend):
            e = plot_motion.integral(c["df"]["t [s]"], plot_motion.power(c["df"])[0])
            self.assertIn(f"= {e:.4g} J", text)

    def test_default_joints_are_those_that_move_most(self):
        df = self.export(self.case_id("knee", RLEG_JOINT3=20.0), 100)
        chosen = plot_motion.pick_joints([df], 3)
        span = {j: np.ptp(df[f"q_{j} [rad]"].to_numpy()) for j in plot_motion.joint_names(df)}
        self.assertEqual(sorted(chosen, key=lambda j: -span[j]), sorted(span, key=lambda j: -span[j])[:3])

    def test_plot_motion_writes_a_png(self):
        out = os.path.join(self.tmp, "motion.png")
        ids = [str(self.case_id("knee", RLEG_JOINT3=v)) for v in (-2.0, 20.0)]
        r = run(os.path.join(HERE, "plot_motion.py"), self.db, *ids, "--motopt", MOTOPT, "--out", out)
        self.assertIn(f"wrote {out}", r.stdout)
        self.assertPng(out)

    def test_plot_motion_of_a_case_that_is_not_there_or_not_done(self):
        for key, words in (("999", ["'999'"]), ("feedbead", ["'feedbead'"]),
                           (str(self.case_id("mix", max_iter=3, cr=21.0)), ["failed", "no stored motion"])):
            r = run(os.path.join(HERE, "plot_motion.py"), self.db, key, "--motopt", MOTOPT, check=False)
            self.assertEqual(r.returncode, 2, r.stderr)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            for w in words:
                self.assertIn(w, r.stderr)
        r = run(os.path.join(HERE, "plot_motion.py"), self.db, "1", "--joints", "NO_SUCH_JOINT", "--motopt", MOTOPT,
                check=False)
        self.assertEqual(r.returncode, 2)
        self.assertIn("NO_SUCH_JOINT", r.stderr)

    # --- plot_convergence --------------------------------------------------------------------------

    def test_convergence_data_are_the_iterations_rows(self):
        ids = [self.case_id("knee", RLEG_JOINT3=-2.0), self.case_id("iters", max_iter=3)]
        fig, frames = plot_convergence.draw_cases(self.conn, self.db, [str(i) for i in ids])
        raw = sqlite3.connect(self.db)
        for n, i in enumerate(ids):
            rows = raw.execute("SELECT iter, objective, inf_pr, inf_du, mu, alpha_pr FROM iterations "
                               "WHERE case_id = ? ORDER BY iter", (i,)).fetchall()
            iterations = raw.execute("SELECT iterations FROM results WHERE case_id = ?", (i,)).fetchone()[0]
            self.assertEqual(len(rows), iterations + 1)  # iteration 0 (the start) to the last
            got = frames[i][["iter", "objective", "inf_pr", "inf_du", "mu", "alpha_pr"]].to_numpy()
            np.testing.assert_array_equal(got, np.array(rows, dtype=float))
            for k, (column, _, _) in enumerate(plot_convergence.PANELS):  # what is drawn, panel by panel
                line = fig.axes[k].lines[n]
                np.testing.assert_array_equal(line.get_xdata(), [r[0] for r in rows])
                v = frames[i][column].to_numpy(dtype=float)
                log = fig.axes[k].get_yscale() == "log"
                np.testing.assert_array_equal(line.get_ydata(), np.where(v > 0, v, np.nan) if log else v)
                np.testing.assert_array_equal(v, [r[1 + k] for r in rows])
        raw.close()
        self.assertEqual(fig.axes[1].get_yscale(), "log")
        self.assertEqual(fig.axes[0].get_ylabel(), "objective (J)")

    def test_study_wide_convergence_counts_the_statuses(self):
        fig, df = plot_convergence.draw_study(self.conn, self.db, "plots_fail")
        raw = sqlite3.connect(self.db)
        want = dict(raw.execute(
            "SELECT coalesce(r.ipopt_status, c.status), count(DISTINCT c.id) FROM study_cases sc "
            "JOIN studies s ON s.id = sc.study_id AND s.name = 'plots_fail' JOIN cases c ON c.id = sc.case_id "
            "LEFT JOIN results r ON r.case_id = c.id GROUP BY 1").fetchall())
        raw.close()
        self.assertEqual(df.outcome.value_counts().to_dict(), want)
        self.assertEqual(want, {"Solve_Succeeded": 1, "Maximum_Iterations_Exceeded": 1, "failed": 2})
        out = os.path.join(self.tmp, "convergence.png")
        r = run(os.path.join(HERE, "plot_convergence.py"), self.db, "--out", out)
        self.assertPng(out)
        out = os.path.join(self.tmp, "convergence_cases.png")
        run(os.path.join(HERE, "plot_convergence.py"), self.db, "1", "2", "--out", out)
        self.assertPng(out)

    def test_plot_convergence_of_a_case_that_is_not_there(self):
        r = run(os.path.join(HERE, "plot_convergence.py"), self.db, "1", "4242", check=False)
        self.assertEqual(r.returncode, 2)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
        self.assertIn("'4242'", r.stderr)

    # --- plot_status and plot_energy ---------------------------------------------------------------

    def grid(self, name):
        return next(g for g in mr.load_grids(self.conn) if g.name == name)

    def test_status_map_gives_the_databases_reasons(self):
        grid = self.grid("mix")
        raw = sqlite3.connect(self.db)
        db = {i: (s, reason, ipopt) for i, s, reason, ipopt in raw.execute(
            "SELECT c.id, c.status, c.reason, r.ipopt_status FROM cases c LEFT JOIN results r ON r.case_id = c.id")}
        raw.close()
        ((fig, name, cats, cat_of),) = plot_status.figures(self.conn, grid)
        self.assertEqual(len(cat_of), 4)
        for i, cat in cat_of.items():
            s, reason, ipopt = db[i]
            if s == "done":
                self.assertEqual(cat, ipopt)
                continue
            # The reason, where numbers that differ between the failed cases may be '…' (the
            # runner's measured time of each timeout): put this case's numbers back.
            numbers = iter(plot_status.NUMBER.findall(reason))
            shown = cat.removeprefix("runner failure: ")
            self.assertTrue(cat.startswith("runner failure: "), cat)
            self.assertEqual(plot_status.NUMBER.sub(lambda m: next(numbers), shown.replace("…", "0")), reason)
            self.assertIn("(limit 0.01s)", shown)  # the number they share stays
        failed = [i for i in cat_of if db[i][0] == "failed"]
        self.assertEqual(len(failed), 2)
        self.assertTrue(all("timeout" in db[i][1] for i in failed))
        legend = [t.get_text() for t in fig.legends[0].get_texts()]
        for i in failed:  # the legend says why, with the letter its cells carry
            self.assertIn(f"(a) {cat_of[i]} (2)", legend)
        cells = [t.get_text() for t in fig.axes[0].texts]
        self.assertEqual(sorted(cells), sorted(["3", str(self.iterations(self.case_id("mix", max_iter=1000, cr=50.0))), "a", "a"]))
        self.assertEqual(len(fig.axes[0].images), 1)  # a grid: a map of cells
        out = os.path.join(self.tmp, "status")
        r = run(os.path.join(HERE, "plot_status.py"), self.db, "--out", out)
        for i in failed:
            self.assertIn(f"case {i} (a) runner failure: {db[i][1]}", r.stdout)
        for f in os.listdir(out):
            self.assertPng(os.path.join(out, f))
        self.assertEqual(len(os.listdir(out)), 4)  # knee, iters, lhs, mix

    def iterations(self, case_id):
        return self.conn.execute("SELECT iterations FROM results WHERE case_id = ?", (case_id,)).fetchone()[0]

    def test_sampled_grids_are_points_grids_are_lines(self):
        self.assertEqual(mr.grid_kind(self.conn, self.grid("lhs")), "sample")
        self.assertEqual(mr.grid_kind(self.conn, self.grid("knee")), "grid")
        ((fig, _),) = plot_energy.figures(self.conn, self.grid("knee"))
        self.assertEqual(fig.axes[0].lines[0].get_linestyle(), "-")
        self.assertEqual(len(fig.axes[0].lines[0].get_xdata()), 2)
        ((fig, _),) = plot_energy.figures(self.conn, self.grid("lhs"))
        data = [ln for ln in fig.axes[0].lines if len(ln.get_xdata())]
        self.assertTrue(data and all(ln.get_linestyle() == "None" for ln in data))
        ((fig, _, cats, _),) = plot_status.figures(self.conn, self.grid("lhs"))
        ax = fig.axes[0]
        self.assertEqual(len(ax.images), 0)
        xs = sorted(x for coll in ax.collections for x, _ in coll.get_offsets())
        want = sorted(c["fields"]["friction.cr"] for c in self.grid("lhs").cases)
        np.testing.assert_allclose(xs, want, rtol=1e-15)

    # --- bad input ---------------------------------------------------------------------------------

    def test_a_file_that_is_not_a_database(self):
        bad = os.path.join(self.tmp, "not_a_db.sqlite")
        with open(bad, "w") as f:
            f.write("hello\n")
        for script, args in (("plot_motion.py", ["1", "--motopt", MOTOPT]), ("plot_convergence.py", []),
                             ("plot_status.py", []), ("plot_energy.py", [])):
            r = run(os.path.join(HERE, script), bad, *args, check=False)
            self.assertEqual(r.returncode, 2, script)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, (script, r.stderr))
            self.assertIn("not a motopt results database", r.stderr)
            self.assertIn(bad, r.stderr)


if __name__ == "__main__":
    argv = sys.argv[:1]
    args = iter(sys.argv[1:])
    for a in args:
        if a == "--motopt":
            MOTOPT = next(args)
        elif a.startswith("--motopt="):
            MOTOPT = a.split("=", 1)[1]
        else:
            argv.append(a)
    unittest.main(argv=argv)
