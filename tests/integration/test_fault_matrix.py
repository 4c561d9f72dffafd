"""deploy/fault_matrix.py on a small grid: one row per cell with the documented columns (the filter's
appended after the old ones), the markdown table, a heatmap per scenario, the known outcome of a
few cells with the safety filter off and on, and clear errors."""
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
# The columns before the safety filter, in their order, then the filter's (appended).
OLD_COLUMNS = ["scenario", "link", "latency_ms", "dropout", "compensation", "goal_reached",
               "final_error_m", "min_margin_m", "violation_steps", "failsafe_activations",
               "diverged", "diverged_reason", "dropped", "messages"]
FILTER_COLUMNS = ["filter", "rotor_limit_rad_s", "max_rotor_speed_rad_s"]


def run(*args):
    return subprocess.run([sys.executable, str(TOOL), "--bin", str(BIN / "blf_inprocess"),
                           *map(str, args)], capture_output=True, text=True, timeout=600)


class FaultMatrix(unittest.TestCase):
    def test_small_grid(self):
        # 3 links x 3 latencies x 2 dropouts, filter off and on, and the position link once more
        # with latency compensation (filter off only): 42 runs of 60 s, a few seconds in all.
        with tempfile.TemporaryDirectory(prefix="blf_matrix_") as tmp:
            out = pathlib.Path(tmp)
            r = run("--scenarios", "s2", "--links",
                    "RotorCommand@plant_sim,ObstacleTrack@position_control,"
                    "VehicleState@position_control",
                    "--latencies-ms", "0,2,20", "--dropouts", "0,burst", "--compensation", "both",
                    "--filter", "both", "--jobs", "2", "--out", out)
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(out / "matrix.csv") as f:
                reader = csv.DictReader(f)
                rows = list(reader)
            self.assertEqual(reader.fieldnames, OLD_COLUMNS + FILTER_COLUMNS)
            self.assertEqual(len(rows), 42)
            self.assertEqual(sum(r["filter"] == "on" for r in rows), 18)
            # With the filter on its state predictor replaces the compensation: not flown.
            self.assertFalse([r for r in rows if r["filter"] == "on" and r["compensation"] == "on"])
            cell = {(r["link"], float(r["latency_ms"]), r["dropout"], r["compensation"], r["filter"]): r
                    for r in rows}
            off = lambda link, lat, drop: cell[(link, lat, drop, "off", "off")]
            on = lambda link, lat, drop: cell[(link, lat, drop, "off", "on")]
            # Filter off, the matrix's S2 findings (docs/faults.md): 2 ms on the rotor commands
            # crosses obstacle 4's barrier; the tracks take it; no fault, no violation.
            crossed = off("RotorCommand@plant_sim", 2.0, "0.0")
            self.assertEqual(crossed["diverged"], "True")
            self.assertGreater(int(crossed["violation_steps"]), 0)
            for row in (off("RotorCommand@plant_sim", 0.0, "0.0"),
                        off("ObstacleTrack@position_control", 2.0, "burst")):
                self.assertEqual(row["diverged"], "False", row)
                self.assertEqual(row["goal_reached"], "True", row)
            self.assertGreater(int(off("ObstacleTrack@position_control", 2.0, "burst")["dropped"]), 0)
            # 20 ms on the state into position control: the paper's design (unlimited rotors)
            # crosses obstacle 4's barrier; with the filter and rotors limited to thrust-to-weight 3,
            # no violation, no divergence, the goal reached, and the rotors within their limit.
            late_off = off("VehicleState@position_control", 20.0, "0.0")
            self.assertEqual(late_off["diverged"], "True", late_off)
            self.assertGreater(int(late_off["violation_steps"]), 0, late_off)
            self.assertEqual(float(late_off["rotor_limit_rad_s"]), 0.0)
            late_on = on("VehicleState@position_control", 20.0, "0.0")
            self.assertEqual(late_on["diverged"], "False", late_on)
            self.assertEqual(int(late_on["violation_steps"]), 0, late_on)
            self.assertGreater(float(late_on["min_margin_m"]), 0.0, late_on)
            self.assertEqual(late_on["goal_reached"], "True", late_on)
            self.assertGreater(int(late_on["messages"]), 0, late_on)
            for row in (r for r in rows if r["filter"] == "on"):
                self.assertEqual(float(row["rotor_limit_rad_s"]), 1213.0, row)
                self.assertLessEqual(float(row["max_rotor_speed_rad_s"]), 1213.0 + 1e-6, row)
            # Without faults the unlimited paper design needs far more than the filter's limit.
            self.assertGreater(float(off("RotorCommand@plant_sim", 0.0, "0.0")["max_rotor_speed_rad_s"]),
                               5000.0)
            md = (out / "matrix.md").read_text()
            self.assertIn("## s2: RotorCommand@plant_sim", md)
            self.assertIn("| latency [ms] | drop 0 % | drop burst | filter |", md)
            self.assertRegex(md, r"\| 20 \| 0\.\d+ ok \| [^|]+ \| on \|")
            self.assertIn("## s2: per-link limits", md)
            self.assertIn("| VehicleState@position_control | < 2 ms | < burst | 20 ms | burst |", md)
            self.assertGreater((out / "heatmap_s2.png").stat().st_size, 10000)

    def test_bad_input_is_a_clear_error(self):
        r = run("--scenarios", "s9")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--scenarios: unknown scenario 's9'", r.stderr)
        r = run("--dropouts", "1.5")
        self.assertEqual(r.returncode, 2)
        self.assertIn("dropouts in [0, 1]", r.stderr)
        r = run("--filter", "maybe")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--filter: invalid choice", r.stderr)
        r = run("--filter-rotor-limit", "0")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--filter-rotor-limit must be > 0", r.stderr)


if __name__ == "__main__":
    unittest.main()
