"""The paper's mode stays bit for bit: S1-S3 flown by blf_inprocess with the shipped files (safety
filter off, so its observer and thrust projection are off too) give, at every plant step, the
trajectory.csv of the project before the filter existed (commit c194c6a, built and flown on this
kind of machine). A change that moves one bit of the paper mode fails here; if that change is
meant, say so in its commit and update the digests."""
import hashlib
import os
import pathlib
import subprocess
import tempfile
import unittest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("BLF_BIN_DIR", ROOT / "build" / "services"))
# sha256 of trajectory.csv at --decimation 1 (60 001 rows, 17 significant digits), c194c6a.
GOLDEN = {
    "s1_stationary.yaml": "20dabff9ee44ea6af05c6274db60189defd206212fc5f92c7c3fb12691c9dd8f",
    "s2_moving.yaml": "7c7473bb2fa289aeb180075fa139bceb14b4aacac32b8e64e244bfaf4a05eddc",
    "s3_start_inside.yaml": "c8522bfe4354e57bbdc303c40cb47b8aacb8042ba3c36669220e84e09bc1be6e",
}


class PaperModeGolden(unittest.TestCase):
    def test_s1_s2_s3_trajectories_are_bitwise_unchanged(self):
        for name, digest in GOLDEN.items():
            with self.subTest(scenario=name), tempfile.TemporaryDirectory() as tmp:
                r = subprocess.run([str(BIN / "blf_inprocess"), str(ROOT / "deploy" / "scenarios" / name),
                                    "--out", tmp, "--decimation", "1"],
                                   capture_output=True, text=True, timeout=120)
                self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
                data = (pathlib.Path(tmp) / "trajectory.csv").read_bytes()
                self.assertEqual(data.count(b"\n"), 60002)  # header + every plant step
                self.assertEqual(hashlib.sha256(data).hexdigest(), digest, name)


if __name__ == "__main__":
    unittest.main()
