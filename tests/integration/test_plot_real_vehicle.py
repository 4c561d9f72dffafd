"""deploy/plot_real_vehicle.py: both figures of docs/real_vehicle.md from a short flight each (the
in-process S1 under both laws, and a recorded real-vehicle S1 through the launcher)."""
import pathlib
import re
import subprocess
import sys
import tempfile
import unittest

from blf_testing import BIN, ROOT, fresh_domain


class PlotRealVehicle(unittest.TestCase):
    def test_both_figures_are_written(self):
        with tempfile.TemporaryDirectory(prefix="blf_rvfig_") as tmp:
            r = subprocess.run([sys.executable, str(ROOT / "deploy" / "plot_real_vehicle.py"),
                                "--out", tmp, "--seconds", "3", "--bin-dir", str(BIN),
                                "--domain", str(fresh_domain())],
                               capture_output=True, text=True, timeout=240)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            # The recorded estimate against the recorded truth, as the figure shows it: within
            # 1 cm and 0.5 deg rms with 5 mm / 0.57 deg fixes (docs/estimation.md).
            m = re.search(r"estimate vs truth: (\d+) samples, position rms ([\d.]+) mm, "
                          r"attitude rms ([\d.]+) deg", r.stdout)
            self.assertIsNotNone(m, r.stdout)
            self.assertGreater(int(m.group(1)), 2000)
            self.assertLess(float(m.group(2)), 10.0)
            self.assertLess(float(m.group(3)), 0.5)
            for name in ("tracking.png", "estimate.png"):
                png = pathlib.Path(tmp) / name
                self.assertTrue(png.exists(), name)
                self.assertEqual(png.read_bytes()[:8], b"\x89PNG\r\n\x1a\n", name)
                self.assertGreater(png.stat().st_size, 20000, name)

    def test_bad_input_is_a_clear_error(self):
        r = subprocess.run([sys.executable, str(ROOT / "deploy" / "plot_real_vehicle.py"),
                            "--seconds", "0", "--bin-dir", str(BIN)],
                           capture_output=True, text=True, timeout=30)
        self.assertEqual(r.returncode, 2)
        self.assertIn("--seconds must be > 0", r.stderr)


if __name__ == "__main__":
    unittest.main()
