"""deploy/plot_figures.py as a user runs it: the paper's figure set for a short in-process S3
run (with the scenario, with metrics.json only, and as the distributed plant writes it: without
the controller columns, with and without a diagnostics CSV), and clear failures on bad input."""
import csv
import os
import pathlib
import subprocess
import sys
import tempfile
import unittest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("BLF_BIN_DIR", ROOT / "build" / "services"))
SCRIPT = ROOT / "deploy" / "plot_figures.py"
SCENARIO = ROOT / "deploy" / "scenarios" / "s3_start_inside.yaml"
FIGURES = ("trajectory_3d.png", "distance.png", "rotor_speeds.png", "states.png", "velocity.png")
CONTROLLER = ("e1x_m", "e1y_m", "e1z_m", "fq_hat", "thrust_sp_N", "roll_sp_rad", "pitch_sp_rad")


def plot(*args):
    # The script re-executes itself under Debian's python3 if this one lacks matplotlib.
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True,
                          text=True, timeout=180)


class PlotFigures(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="blf_plots_")
        cls.run_dir = pathlib.Path(cls.tmp.name) / "s3"
        r = subprocess.run([str(BIN / "blf_inprocess"), str(SCENARIO), "--set", "duration_s=5",
                            "--out", str(cls.run_dir)], capture_output=True, text=True, timeout=120)
        if r.returncode != 0:
            raise RuntimeError(f"blf_inprocess failed ({r.returncode}): {r.stdout}{r.stderr}")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def assert_figures(self, result, out_dir):
        self.assertEqual(result.returncode, 0, result.stdout + result.stderr)
        printed = result.stdout.split()
        for name in FIGURES:
            path = out_dir / name
            self.assertIn(str(path), printed, f"{name} not printed")
            self.assertTrue(path.is_file(), f"{path} missing")
            with open(path, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG")
            self.assertGreater(path.stat().st_size, 10_000, f"{path} is suspiciously small")

    def test_figures_with_the_scenario(self):
        out = pathlib.Path(self.tmp.name) / "figs"
        self.assert_figures(plot(self.run_dir, "--scenario", SCENARIO, "--out-dir", out), out)

    def test_safety_filter_figure_only_when_the_filter_is_on(self):
        self.assertFalse((pathlib.Path(self.tmp.name) / "figs" / "safety_filter.png").exists())
        run = pathlib.Path(self.tmp.name) / "s3_filter"
        scenario = ROOT / "deploy" / "scenarios" / "s3_safety_filter.yaml"
        r = subprocess.run([str(BIN / "blf_inprocess"), str(scenario), "--set", "duration_s=3",
                            "--out", str(run)], capture_output=True, text=True, timeout=120)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        result = plot(run, "--scenario", scenario)
        self.assert_figures(result, run)
        path = run / "safety_filter.png"
        self.assertIn(str(path), result.stdout.split())
        self.assertGreater(path.stat().st_size, 10_000)
        # The plain run's figures leave it out.
        plain = plot(self.run_dir, "--out-dir", pathlib.Path(self.tmp.name) / "plain")
        self.assertNotIn("safety_filter.png", plain.stdout)

    def test_figures_into_the_run_folder_from_metrics_alone(self):
        self.assert_figures(plot(self.run_dir), self.run_dir)

    def without_controller_columns(self, name):
        """The run as the distributed plant writes it; returns its folder and the columns."""
        with open(self.run_dir / "trajectory.csv", newline="") as f:
            rows = list(csv.DictReader(f))
        plant = [c for c in rows[0] if c not in CONTROLLER and not c.startswith("gamma")]
        folder = pathlib.Path(self.tmp.name) / name
        folder.mkdir()
        with open(folder / "trajectory.csv", "w", newline="") as f:
            w = csv.DictWriter(f, plant, extrasaction="ignore")
            w.writeheader()
            w.writerows(rows)
        return folder, rows

    def test_plant_trajectory_without_controller_columns(self):
        folder, _ = self.without_controller_columns("plant_only")
        self.assert_figures(plot(folder, "--scenario", SCENARIO), folder)
        self.assert_figures(plot(folder), folder)  # no scenario, no metrics, no diagnostics

    def test_plant_trajectory_with_a_diagnostics_csv(self):
        folder, rows = self.without_controller_columns("with_diagnostics")
        diag = folder / "diagnostics.csv"
        with open(diag, "w", newline="") as f:  # ControllerDiagnostics export, e1_m[0] style
            w = csv.writer(f)
            w.writerow(["sim_time_s", "e1_m[0]", "e1_m[1]", "e1_m[2]", "e2_m_s[0]", "e2_m_s[1]",
                        "e2_m_s[2]", "fq_hat", "distance_ratio[0]", "safety_radius_m[0]"])
            for r in rows[::5]:
                w.writerow([r["t_s"], r["e1x_m"], r["e1y_m"], r["e1z_m"], r["vx_m_s"],
                            r["vy_m_s"], r["vz_m_s"], r["fq_hat"], r["gamma1"], 1.5])
        self.assert_figures(plot(folder, "--diagnostics", diag), folder)

    def test_missing_trajectory_is_a_clear_error(self):
        with tempfile.TemporaryDirectory() as empty:
            r = plot(empty)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("trajectory.csv", r.stderr)
        self.assertNotIn("Traceback", r.stderr)

    def test_malformed_trajectory_is_a_clear_error(self):
        for text, what in (("t_s,px_m,py_m,pz_m\n0,1,2,3\n0.1,1,2\n", "row 3"),
                           ("t_s,px_m,py_m,pz_m\n0,1,2,3\n0.1,x,2,3\n", "non-numeric"),
                           ("t_s,px_m,py_m\n0,1,2\n0.1,1,2\n", "pz_m"),
                           ("", "header")):
            with self.subTest(what=what), tempfile.TemporaryDirectory() as d:
                (pathlib.Path(d) / "trajectory.csv").write_text(text)
                r = plot(d)
                self.assertEqual(r.returncode, 2, r.stderr)
                self.assertIn(what, r.stderr)
                self.assertNotIn("Traceback", r.stderr)


if __name__ == "__main__":
    unittest.main()
