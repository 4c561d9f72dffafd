"""deploy/fault_matrix.py on a small grid: one row per cell with the documented columns, the
markdown table, a heatmap per scenario, the known outcome of a few cells, and clear errors."""
import csv
import os
import pathlib
import subprocess
import sys
import tempfile
import unittest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("BLF_BIN_DIR", ROOT / "build" / "services"))
TOOL = ROOT / "deploy" / "fault_matrix.py"


def run(*args):
    return subprocess.run([sys.executable, str(TOOL), "--bin", str(BIN / "blf_inprocess"),
                           *map(str, args)], capture_output=True, text=True, timeout=600)


class FaultMatrix(unittest.TestCase):
    def test_small_grid(self):
        with tempfile.TemporaryDirectory(prefix="blf_matrix_") as tmp:
            out = pathlib.Path(tmp)
            r = run("--scenarios", "s2", "--links",
                    "RotorCommand@plant_sim,ObstacleTrack@position_control",
                    "--latencies-ms", "0,2", "--dropouts", "0,burst", "--jobs", "2", "--out", out)
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(out / "matrix.csv") as f:
                rows = list(csv.DictReader(f))
            self.assertEqual(len(rows), 8)
            self.assertEqual(set(rows[0]), {
                "scenario", "link", "latency_ms", "dropout", "compensation", "goal_reached",
                "final_error_m", "min_margin_m", "violation_steps", "failsafe_activations",
                "diverged", "diverged_reason", "dropped", "messages"})
            cell = {(r["link"], float(r["latency_ms"]), r["dropout"]): r for r in rows}
            # The matrix's S2 findings (docs/faults.md): 2 ms on the rotor commands crosses
            # obstacle 4's barrier; the tracks take it; no fault, no violation.
            crossed = cell[("RotorCommand@plant_sim", 2.0, "0.0")]
            self.assertEqual(crossed["diverged"], "True")
            self.assertGreater(int(crossed["violation_steps"]), 0)
            for key in (("RotorCommand@plant_sim", 0.0, "0.0"),
                        ("ObstacleTrack@position_control", 2.0, "burst")):
                self.assertEqual(cell[key]["diverged"], "False", cell[key])
                self.assertEqual(cell[key]["goal_reached"], "True", cell[key])
            self.assertGreater(int(cell[("ObstacleTrack@position_control", 2.0, "burst")]["dropped"]), 0)
            md = (out / "matrix.md").read_text()
            self.assertIn("## s2: RotorCommand@plant_sim", md)
            self.assertGreater((out / "heatmap_s2.png").stat().st_size, 10000)

    def test_bad_input_is_a_clear_error(self):
        r = run("--scenarios", "s9")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--scenarios: unknown scenario 's9'", r.stderr)
        r = run("--dropouts", "1.5")
        self.assertEqual(r.returncode, 2)
        self.assertIn("dropouts in [0, 1]", r.stderr)


if __name__ == "__main__":
    unittest.main()
