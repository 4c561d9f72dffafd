"""Recordings checked independently with the readers Foxglove itself uses (@mcap/core,
@mcap/support, @foxglove/omgidl-parser, @foxglove/omgidl-serialization via
tests/mcap_check/check_recording.mjs): S1 recorded for 5 s in lockstep on Fast DDS and on
Cyclone DDS, every message decoded, counts against the recorder's and the file's statistics,
VehicleState against the plant's trajectory.csv; and a corrupted copy must be rejected."""
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import unittest

from blf_testing import fresh_domain


ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("BLF_BIN_DIR", ROOT / "build" / "services"))
S1 = ROOT / "deploy" / "scenarios" / "s1_stationary.yaml"
CHECK_DIR = ROOT / "tests" / "mcap_check"
CHECKER = CHECK_DIR / "check_recording.mjs"
from blf_testing import MANIFEST, PAPER_UNWRITTEN, TOPICS  # noqa: E402  (idl/blf_msgs.idl)
MONITOR_ONLY = [t["name"] for t in MANIFEST["topics"] if t["writer"] == "*" and not t["readers"]]
# vendor -> DDS domain: 95 and 96 by default, shifted like the other tests' by
# $BLF_TEST_DOMAIN_BASE. Two runs of this test at once on the same domains see each other's
# samples (the checker then reports duplicate writer_seq values), so give each its own base.
DOMAIN_BASE = int(os.environ.get("BLF_TEST_DOMAIN_BASE", "60")) + 35
RUNS = {"fastdds": DOMAIN_BASE, "cyclonedds": DOMAIN_BASE + 1}


def require_checker():
    """The JS dependencies are installed by deploy/setup.sh; missing ones are a failure, not a
    skip, so a machine without them cannot pass this test silently."""
    node = shutil.which("node")
    if node is None:
        raise AssertionError("node is not installed: run deploy/setup.sh")
    for pkg in ("@mcap/core", "@mcap/support", "@foxglove/omgidl-parser",
                "@foxglove/omgidl-serialization", "@foxglove/rosmsg",
                "@foxglove/rosmsg2-serialization"):
        if not (CHECK_DIR / "node_modules" / pkg / "package.json").exists():
            raise AssertionError(f"{CHECK_DIR / 'node_modules' / pkg} is missing: run deploy/setup.sh "
                                 f"(it runs npm ci --prefix tests/mcap_check)")
    return node


def record(out, vendor, domain):
    domain = fresh_domain()  # each launch gets its own domain
    cmd = [sys.executable, str(ROOT / "deploy" / "launch.py"), str(S1), "--record",
           "--set", "duration_s=5", "--out", str(out), "--domain", str(domain), "--quiet",
           "--bin-dir", str(BIN), "--vendor", vendor]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    return r.returncode, r.stdout + r.stderr


def check(node, mcap, *args):
    r = subprocess.run([node, str(CHECKER), str(mcap), *map(str, args)], capture_output=True,
                       text=True, timeout=120, cwd=CHECK_DIR)
    try:
        summary = json.loads(r.stdout)
    except json.JSONDecodeError:
        summary = None
    return r.returncode, summary, r.stdout + r.stderr


class FoxgloveReaders(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.node = require_checker()
        cls.tmp = tempfile.TemporaryDirectory(prefix="blf_mcap_npm_")
        cls.runs = {}
        for vendor, domain in RUNS.items():
            out = pathlib.Path(cls.tmp.name) / vendor
            rc, log = record(out, vendor, domain)
            cls.runs[vendor] = (out, rc, log)
        cls.results = {}

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def recorded(self, vendor):
        out, rc, log = self.runs[vendor]
        self.assertEqual(rc, 0, f"launcher --record on {vendor} failed:\n{log}")
        mcap = out / "recording.mcap"
        self.assertTrue(mcap.exists(), log)
        return out, mcap

    def checked(self, vendor):
        out, mcap = self.recorded(vendor)
        if vendor not in self.results:
            self.results[vendor] = check(self.node, mcap, "--expect-counts", out / "metrics.json",
                                         "--plant-trajectory", out / "trajectory.csv")
        rc, summary, text = self.results[vendor]
        self.assertEqual(rc, 0, f"checker rejected the {vendor} recording:\n{text}")
        self.assertIsNotNone(summary, text)
        return out, mcap, summary

    def passes(self, vendor):
        try:
            self.checked(vendor)
            return True
        except AssertionError:
            return False

    def assert_recording(self, vendor):
        out, _, s = self.checked(vendor)
        metrics = json.loads((out / "metrics.json").read_text())
        self.assertTrue(s["ok"], s)
        self.assertEqual(sorted(s["topics"]), sorted(TOPICS))
        for topic, t in s["topics"].items():
            # A topic only a monitor node writes (writer=* in the manifest), or one only the
            # state estimator's flight has, is empty here.
            if MONITOR_ONLY.count(topic) == 0 and topic not in PAPER_UNWRITTEN:
                self.assertGreater(t["messages"], 0, topic)
            self.assertEqual(t["decoded"], t["messages"], topic)
            self.assertEqual(t["statistics"], t["messages"], topic)
            self.assertEqual(t["recorder_recorded"], t["messages"], topic)
        self.assertEqual(s["topics"]["VehicleState"]["messages"], metrics["sim_steps"])
        self.assertGreaterEqual(s["plant_trajectory"]["compared"], 100)
        self.assertEqual(s["plant_trajectory"]["mismatches"], 0)
        self.assertEqual(s["chunks"]["compression"].keys(), {"zstd"})
        print(f"\n{vendor}: " + ", ".join(f"{k} {v['messages']}" for k, v in s["topics"].items()),
              file=sys.stderr)

    def test_fastdds_recording(self):
        self.assert_recording("fastdds")

    def test_cyclonedds_recording(self):
        self.assert_recording("cyclonedds")

    def test_ros2_export_reads_with_ros_readers(self):
        """blf_rec export-ros2: the Fast DDS recording as Odometry, PoseStamped and MarkerArray,
        decoded with @foxglove/rosmsg2-serialization against the plant's own trajectory."""
        out, mcap = self.recorded("fastdds")
        ros2 = pathlib.Path(self.tmp.name) / "ros2.mcap"
        r = subprocess.run([str(BIN / "blf_rec"), "export-ros2", str(mcap), "--out", str(ros2)],
                           capture_output=True, text=True, timeout=120)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        metrics = json.loads((out / "metrics.json").read_text())
        self.assertIn(f"{metrics['sim_steps']} nav_msgs/msg/Odometry on /blf/odom", r.stdout)
        c = subprocess.run([self.node, str(CHECK_DIR / "ros2_check.mjs"), str(ros2),
                            "--trajectory", str(out / "trajectory.csv"), "--metrics",
                            str(out / "metrics.json")],
                           capture_output=True, text=True, timeout=120, cwd=CHECK_DIR)
        self.assertEqual(c.returncode, 0, c.stdout + c.stderr)
        s = json.loads(c.stdout)
        self.assertEqual(s["counts"]["/blf/odom"], metrics["sim_steps"])
        self.assertGreaterEqual(s["checked_rows"], 500)  # 5 s at the trajectory's 100 Hz
        self.assertGreater(s["markers"], 0)
        # Its own input as output is refused, and the recording is untouched.
        before = mcap.read_bytes()
        r = subprocess.run([str(BIN / "blf_rec"), "export-ros2", str(mcap), "--out", str(mcap)],
                           capture_output=True, text=True, timeout=60)
        self.assertEqual(r.returncode, 2)
        self.assertIn("--out is the recording itself", r.stderr)
        self.assertEqual(mcap.read_bytes(), before)

    def test_corrupted_copy_is_rejected(self):
        """The checker has teeth: one flipped byte in the middle of the file (inside a zstd
        chunk) must fail it, naming a CRC or decompression error."""
        # A copy of a recording the checker accepts, so that the flipped byte is what fails it.
        good = [v for v in RUNS if self.runs[v][1] == 0 and self.passes(v)]
        self.assertTrue(good, "no recording passed the checker to corrupt a copy of")
        out, mcap = self.recorded(good[0])
        data = bytearray(mcap.read_bytes())
        data[len(data) // 2] ^= 0xFF
        bad = pathlib.Path(self.tmp.name) / "corrupted.mcap"
        bad.write_bytes(bytes(data))
        rc, summary, text = check(self.node, bad, "--expect-counts", out / "metrics.json",
                                  "--plant-trajectory", out / "trajectory.csv")
        self.assertEqual(rc, 1, text)
        self.assertIn("FAIL", text)
        self.assertIsNotNone(summary, text)
        self.assertFalse(summary["ok"])
        self.assertRegex("\n".join(summary["failures"]), r"(?i)crc|decompress", text)

    def test_truncated_copy_is_rejected(self):
        out, mcap = self.recorded("cyclonedds")
        data = mcap.read_bytes()
        cut = pathlib.Path(self.tmp.name) / "truncated.mcap"
        cut.write_bytes(data[: len(data) * 2 // 3])
        rc, summary, text = check(self.node, cut, "--expect-counts", out / "metrics.json")
        self.assertEqual(rc, 1, text)
        self.assertIn("trailing magic", text)

    def test_wrong_expected_count_is_rejected(self):
        out, mcap = self.recorded("cyclonedds")
        metrics = json.loads((out / "metrics.json").read_text())
        metrics["services"]["recorder"]["topics"]["RotorCommand"]["recorded"] += 1
        wrong = pathlib.Path(self.tmp.name) / "wrong_counts.json"
        wrong.write_text(json.dumps(metrics))
        rc, _, text = check(self.node, mcap, "--expect-counts", wrong)
        self.assertEqual(rc, 1, text)
        self.assertIn("RotorCommand", text)


if __name__ == "__main__":
    unittest.main()
