"""ros2_mirror on the wire (docs/ros2.md; loopback only). ROS 2 is not in Debian 12, so the test
plays the ROS 2 node: blf_ros2_probe subscribes under the ROS 2 type names and notes what
discovery announces. A lockstep S1 flight with the mirror on one vendor and the probe on the
other must give:
- the names, QoS and type hashes a ROS 2 node expects (rt/ topics, pkg::msg::dds_::Type_, no key,
  reliable, volatile, "typehash=RIHS01_...;"), the hashes recomputed here from the definitions
  (ros2_hash.py) and, for Odometry and PoseStamped, equal to what ROS 2 itself generates;
- payloads that @foxglove/rosmsg2-serialization decodes (tests/mcap_check/ros2_wire_check.mjs),
  each Odometry and PoseStamped at the plant's own position of that step;
- a flight bitwise the in-process one."""
import json
import pathlib
import subprocess
import sys
import tempfile
import unittest

from blf_testing import (BIN, ROOT, dds_env, end_process, fresh_domain, inprocess_reference,
                         last_json, rows, trajectory_tables)
from ros2_hash import rihs01

S1 = ROOT / "deploy" / "scenarios" / "s1_stationary.yaml"
CHECK_DIR = ROOT / "tests" / "mcap_check"
DURATION_S = 3
# As rosidl_generator_type_description generates them for Humble's and Jazzy's common_interfaces.
ROS2_GENERATED = {
    "nav_msgs/msg/Odometry":
        "RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0",
    "geometry_msgs/msg/PoseStamped":
        "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8",
}
DDS_TYPE = {"rt/blf/odom": "nav_msgs::msg::dds_::Odometry_",
            "rt/blf/pose": "geometry_msgs::msg::dds_::PoseStamped_",
            "rt/blf/obstacles": "visualization_msgs::msg::dds_::MarkerArray_"}
ROS_TYPE = {"rt/blf/odom": "nav_msgs/msg/Odometry", "rt/blf/pose": "geometry_msgs/msg/PoseStamped",
            "rt/blf/obstacles": "visualization_msgs/msg/MarkerArray"}


class Ros2Mirror(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="blf_ros2_")
        cls.ref = pathlib.Path(cls.tmp.name) / "ref"
        inprocess_reference(S1, cls.ref, f"duration_s={DURATION_S}")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def fly(self, mirror_vendor, probe_vendor):
        domain = fresh_domain()
        probe = subprocess.Popen([str(BIN / "blf_ros2_probe"), "--vendor", probe_vendor,
                                  "--domain", str(domain), "--seconds", "120", "--idle-s", "3"],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                 env=dds_env())
        self.addCleanup(end_process, probe)
        for _ in range(100):  # its "ready" line (Fast DDS may log lines of its own first)
            line = probe.stdout.readline()
            if not line or line.startswith('{"probe"'):
                break
        self.assertIn("ready", line)
        out = pathlib.Path(self.tmp.name) / f"{mirror_vendor}_{probe_vendor}"
        r = subprocess.run(
            [sys.executable, str(ROOT / "deploy" / "launch.py"), str(S1), "--out", str(out),
             "--domain", str(domain), "--bin-dir", str(BIN), "--quiet",
             "--ros2-mirror-opt=--wait-readers=1",
             "--vendor", "fastdds", "--vendor-of", f"ros2_mirror={mirror_vendor}",
             "--set", f"duration_s={DURATION_S}"],
            capture_output=True, text=True, timeout=240, env=dds_env())
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        text, err = probe.communicate(timeout=60)
        self.assertEqual(probe.returncode, 0, err)
        seen = last_json(text)
        self.assertIsNotNone(seen, text[-2000:])
        (out / "probe.json").write_text(json.dumps(seen))
        return out, seen

    def check(self, mirror_vendor, probe_vendor):
        out, seen = self.fly(mirror_vendor, probe_vendor)
        # Discovery: as a ROS 2 node announces its publishers.
        writers = {w["topic"]: w for w in seen["writers"]}
        self.assertEqual(sorted(writers), sorted(DDS_TYPE), seen["writers"])
        for topic, w in writers.items():
            self.assertEqual(w["type"], DDS_TYPE[topic])
            self.assertFalse(w["keyed"], topic)
            self.assertTrue(w["reliable"], topic)
            self.assertFalse(w["transient_local"], topic)
            d = seen["definitions"][ROS_TYPE[topic]]
            self.assertEqual(w["user_data"], f"typehash={d['type_hash']};")
            self.assertEqual(rihs01(ROS_TYPE[topic], d["schema"]), d["type_hash"], topic)
            if ROS_TYPE[topic] in ROS2_GENERATED:
                self.assertEqual(d["type_hash"], ROS2_GENERATED[ROS_TYPE[topic]])
        # Payloads, decoded by a ROS 2 decoder, against the plant.
        c = subprocess.run(["node", str(CHECK_DIR / "ros2_wire_check.mjs"), str(out / "probe.json"),
                            "--trajectory", str(out / "trajectory.csv"), "--obstacles", "4"],
                           capture_output=True, text=True, timeout=120, cwd=CHECK_DIR)
        self.assertEqual(c.returncode, 0, c.stdout + c.stderr)
        got = json.loads(c.stdout)
        # 50 Hz of flight time for 3 s, from t = 0.
        self.assertEqual(got["counts"]["rt/blf/odom"], DURATION_S * 50 + 1, got)
        self.assertGreaterEqual(got["compared"]["rt/blf/odom"], DURATION_S * 50)
        m = json.loads((out / "metrics.json").read_text())
        self.assertEqual(m["services"]["ros2_mirror"]["topics"]["rt/blf/odom"]["published"],
                         DURATION_S * 50 + 1)
        self.assertEqual(*trajectory_tables(out, self.ref))

    def test_fastdds_mirror_seen_from_cyclonedds(self):
        self.check("fastdds", "cyclonedds")

    def test_cyclonedds_mirror_seen_from_fastdds(self):
        self.check("cyclonedds", "fastdds")


    def test_without_a_ros_reader_the_mirror_reads_nothing(self):
        out = pathlib.Path(self.tmp.name) / "unwatched"
        r = subprocess.run(
            [sys.executable, str(ROOT / "deploy" / "launch.py"), str(S1), "--out", str(out),
             "--domain", str(fresh_domain()), "--bin-dir", str(BIN), "--quiet", "--ros2-mirror",
             "--set", f"duration_s={DURATION_S}"],
            capture_output=True, text=True, timeout=240, env=dds_env())
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        mirror = json.loads((out / "metrics.json").read_text())["services"]["ros2_mirror"]
        self.assertFalse(mirror["read_the_flight"])
        self.assertEqual(mirror["topics"]["rt/blf/odom"]["published"], 0)


    def test_secure_flights_refuse_the_mirror_with_the_reason(self):
        r = subprocess.run([sys.executable, str(ROOT / "deploy" / "launch.py"), str(S1),
                            "--ros2-mirror", "--secure", str(pathlib.Path(self.tmp.name) / "ks")],
                           capture_output=True, text=True, timeout=60)
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("--ros2-mirror with --secure", r.stderr)
        self.assertFalse((pathlib.Path(self.tmp.name) / "ks").exists())  # refused before it


class TypeHashes(unittest.TestCase):
    def test_the_hash_function_gives_what_ros2_generates(self):
        """ros2_hash.rihs01 itself, on hand-written definitions of two small types whose
        generated hashes are published (builtin_interfaces/msg/Time, geometry_msgs/msg/Point)."""
        self.assertEqual(rihs01("builtin_interfaces/msg/Time", "int32 sec\nuint32 nanosec\n"),
                         "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197")
        self.assertEqual(rihs01("geometry_msgs/msg/Point", "float64 x\nfloat64 y\nfloat64 z\n"),
                         "RIHS01_6963084842a9b04494d6b2941d11444708d892da2f4b09843b9c43f42a7f6881")
        # Comments, blank lines and constants change nothing.
        self.assertEqual(rihs01("geometry_msgs/msg/Point", "# a point\nint8 K=1\n\nfloat64 x\n"
                                "float64 y\nfloat64 z\n"),
                         rihs01("geometry_msgs/msg/Point", "float64 x\nfloat64 y\nfloat64 z\n"))


if __name__ == "__main__":
    unittest.main()
