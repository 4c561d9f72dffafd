"""Recording the system's DDS traffic to MCAP, and the blf_rec tool: info, export, recover and
replay, through the real processes (loopback only)."""
import json
import os
import pathlib
import re
import subprocess
import sys
import tempfile
import time
import unittest

from blf_testing import REALTIME_S1_OFF_PATH, dds_env, fresh_domain, rows


ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("BLF_BIN_DIR", ROOT / "build" / "services"))
S1 = ROOT / "deploy" / "scenarios" / "s1_stationary.yaml"
DOMAIN_BASE = int(os.environ.get("BLF_TEST_DOMAIN_BASE", "60")) + 20
from blf_testing import TOPICS  # noqa: E402  (the manifest's, idl/blf_msgs.idl)




def launch(out, domain, *extra, scenario=S1, timeout=300):
    domain = fresh_domain()  # `domain` names the caller's slot; each launch gets its own domain
    cmd = [sys.executable, str(ROOT / "deploy" / "launch.py"), str(scenario), "--out", str(out),
           "--domain", str(domain), "--bin-dir", str(BIN), "--quiet", "--record", *extra]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    text = r.stdout + r.stderr
    if r.returncode not in (0,):  # the services' own words, for the failure message
        for log in sorted(pathlib.Path(out).glob("*.log")):
            text += f"\n--- {log.name}\n" + "\n".join(log.read_text(errors="replace").splitlines()[-4:])
    return r.returncode, text


def rec(*args, timeout=120):
    r = subprocess.run([str(BIN / "blf_rec"), *map(str, args)], capture_output=True, text=True,
                       timeout=timeout, env=dds_env())
    return r.returncode, r.stdout + r.stderr


class Recording(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="blf_rec_")
        cls.out = pathlib.Path(cls.tmp.name) / "s1"
        rc, cls.log = launch(cls.out, DOMAIN_BASE + 1, "--set", "duration_s=5",
                             "--vendor", "fastdds", "--vendor-of", "plant_sim=cyclonedds",
                             "--vendor-of", "recorder=cyclonedds")
        assert rc == 0, cls.log
        cls.mcap = cls.out / "recording.mcap"
        cls.metrics = json.loads((cls.out / "metrics.json").read_text())

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_every_topic_recorded_without_gaps(self):
        stats = self.metrics["services"]["recorder"]
        self.assertEqual(set(stats["topics"]), set(TOPICS))
        for topic, t in stats["topics"].items():
            self.assertEqual(t["missing"], 0, topic)
            self.assertEqual(t["received"], t["recorded"], topic)
        self.assertEqual(stats["topics"]["VehicleState"]["received"], self.metrics["sim_steps"])

    def test_recording_carries_the_scenario_every_service_flew(self):
        """Self-describing: the resolved scenario (file text and --set overrides) is in the MCAP
        metadata, with the digest every service's ServiceStatus carried."""
        rc, out = rec("scenario", self.mcap)
        self.assertEqual(rc, 0, out)
        self.assertIn("# --set duration_s=5", out)
        self.assertIn(S1.read_text(), out)  # the file as it was
        digest = out.split("(digest ")[1].split(")")[0]
        rc, info = rec("info", self.mcap)
        self.assertIn(f"digest {digest}, overrides: duration_s=5", info)
        csv_dir = self.out / "status_csv"
        rc, text = rec("export", self.mcap, "--out", csv_dir, "--topics", "ServiceStatus")
        self.assertEqual(rc, 0, text)
        status = rows(csv_dir / "ServiceStatus.csv")
        self.assertGreater(len(status), 5)
        self.assertEqual({f"{int(r['scenario_digest']):016x}" for r in status}, {digest})

    def test_lockstep_log_time_is_simulated_time(self):
        """As use_sim_time in ROS 2: a viewer's timeline and info's rates follow the flight (5 s at
        1 kHz), not the wall clock the lockstep ran at; the wall time is in the publish time and
        the "recording" metadata."""
        rc, out = rec("info", self.mcap)
        self.assertEqual(rc, 0, out)
        rate = float(re.search(r"VehicleState\s+blf_msgs::VehicleState\s+\d+\s+([\d.]+)", out)[1])
        self.assertAlmostEqual(rate, 1000.0, delta=1.0)
        self.assertRegex(out, r"in \d+ chunks, 5\.000 s,")
        csv_dir = self.out / "time_csv"
        rc, text = rec("export", self.mcap, "--out", csv_dir, "--topics", "VehicleState")
        self.assertEqual(rc, 0, text)
        for r in rows(csv_dir / "VehicleState.csv")[:50]:
            self.assertEqual(int(r["log_time_ns"]), round(float(r["stamp.sim_time_s"]) * 1e9))
            self.assertGreater(int(r["publish_time_ns"]), 1_600_000_000 * 10**9)  # wall clock
        self.assertIn("metadata 'recording'", out)

    def test_latency_per_topic_from_the_stamps(self):
        rc, out = rec("latency", self.mcap)
        self.assertEqual(rc, 0, out)
        table = {l.split()[0]: l.split()[1:] for l in out.splitlines()[4:] if l.strip()}
        for topic in ("VehicleState", "AttitudeSetpoint", "ThrustTorque", "RotorCommand"):
            self.assertIn(topic, table, out)
            count, p50, p90, p99, mx = (float(x) for x in table[topic][:5])
            self.assertGreater(count, 0)
            self.assertTrue(0 <= p50 <= p90 <= p99 <= mx, (topic, table[topic]))
        # The chain adds up: a rotor command is published after the state it answers, later than
        # the state's own publication, and lockstep has no hop column (log time is simulated).
        self.assertLess(float(table["VehicleState"][1]), float(table["RotorCommand"][1]))
        self.assertEqual(table["RotorCommand"][5:], ["-", "-"])
        rc, out = rec("latency", ROOT / "tests" / "CMakeLists.txt")
        self.assertNotEqual(rc, 0)

    def test_info_lists_topics_counts_and_duration(self):
        rc, out = rec("info", self.mcap)
        self.assertEqual(rc, 0, out)
        for topic in TOPICS:
            self.assertIn(topic, out)
        self.assertIn("blf_msgs::VehicleState", out)
        self.assertRegex(out, rf"VehicleState\s+blf_msgs::VehicleState\s+{self.metrics['sim_steps']}\s")

    def test_export_matches_what_the_plant_published(self):
        csv_dir = self.out / "csv"
        rc, out = rec("export", self.mcap, "--out", csv_dir)
        self.assertEqual(rc, 0, out)
        states = rows(csv_dir / "VehicleState.csv")
        self.assertEqual(len(states), self.metrics["sim_steps"])
        by_step = {int(r["stamp.sim_step"]): r for r in states}
        plant = rows(self.out / "trajectory.csv")  # every 10th step, 17 significant digits
        self.assertGreater(len(plant), 400)
        for k, p in enumerate(plant):
            s = by_step[10 * k]
            for i, col in enumerate(("px_m", "py_m", "pz_m")):
                self.assertEqual(s[f"position_m[{i}]"], p[col], f"step {10 * k} {col}")
            for i, col in enumerate(("roll_rad", "pitch_rad", "yaw_rad")):
                self.assertEqual(s[f"euler_rad[{i}]"], p[col], f"step {10 * k} {col}")
        for topic in TOPICS:
            self.assertTrue((csv_dir / f"{topic}.csv").exists(), topic)

    def test_foreign_and_truncated_files_are_clear_errors(self):
        rc, out = rec("info", S1)
        self.assertEqual(rc, 2)
        self.assertIn("not an MCAP file", out)
        cut = pathlib.Path(self.tmp.name) / "cut.mcap"
        data = self.mcap.read_bytes()
        cut.write_bytes(data[: len(data) // 2])
        rc, out = rec("info", cut)
        self.assertEqual(rc, 2)
        self.assertIn("recover", out)
        fixed = pathlib.Path(self.tmp.name) / "fixed.mcap"
        rc, out = rec("recover", cut, fixed)
        self.assertEqual(rc, 0, out)
        rc, out = rec("info", fixed)
        self.assertEqual(rc, 0, out)
        rc, out = rec("scenario", fixed)  # the recovered file still says what it flew
        self.assertEqual(rc, 0, out)
        self.assertIn(S1.read_text(), out)


class FleetRecording(unittest.TestCase):
    """One recorder for a flight of four vehicles (docs/multi_vehicle.md): every vehicle's every
    state and command, until the last vehicle's plant has finished."""

    def test_every_vehicle_recorded_to_the_end(self):
        with tempfile.TemporaryDirectory(prefix="blf_rec_fleet_") as tmp:
            out = pathlib.Path(tmp)
            rc, log = launch(out, 0, "--vendor", "cyclonedds", "--set", "duration_s=3",
                             scenario=ROOT / "deploy" / "scenarios" / "circle_swap_4.yaml")
            self.assertEqual(rc, 0, log)
            stats = json.loads((out / "v1" / "metrics.json").read_text())["services"]["recorder"]
            steps = json.loads((out / "v1" / "metrics.json").read_text())["sim_steps"]
            for topic in ("VehicleState", "RotorCommand"):
                t = stats["topics"][topic]
                self.assertEqual(t["missing"], 0, topic)
                self.assertEqual(t["received"], t["recorded"], topic)
                # One writer per vehicle; the plant publishes every step, the mixer every step
                # but the last (docs/architecture.md).
                self.assertEqual(len(t["writers"]), 4, (topic, t["writers"]))
            self.assertEqual(stats["topics"]["VehicleState"]["received"], 4 * steps)
            rc, info = rec("info", out / "v1" / "recording.mcap")
            self.assertEqual(rc, 0, info)


class KilledRecorder(unittest.TestCase):
    def test_sigkill_loses_at_most_the_last_flush_interval(self):
        with tempfile.TemporaryDirectory(prefix="blf_kill_") as tmp:
            out = pathlib.Path(tmp)
            rc, log = launch(out, DOMAIN_BASE + 2, "--vendor", "cyclonedds", "--mode", "realtime",
                             "--set", "duration_s=10", "--kill", "recorder:3.0", *REALTIME_S1_OFF_PATH)
            # The recorder is outside the loop: the flight flies on to its end without it.
            self.assertEqual(rc, 0, log)
            self.assertRegex(log, r"recorder \(pid \d+\) died with code -9; the flight goes on")
            m = json.loads((out / "metrics.json").read_text())
            self.assertAlmostEqual(m["duration_s"], 10.0, delta=0.01)
            self.assertEqual(m["deployment"]["lost"]["recorder"]["exit_code"], -9)
            self.assertEqual(m["safety_violations"], 0)
            damaged, fixed = out / "recording.mcap", out / "recovered.mcap"
            rc, info = rec("info", damaged)
            self.assertEqual(rc, 2, info)
            rc, msg = rec("recover", damaged, fixed)
            self.assertEqual(rc, 0, msg)
            rc, info = rec("info", fixed)
            self.assertEqual(rc, 0, info)
            # Killed 3 s after ready; flushes every 200 ms: at least 2.7 s of the stream remain
            # (the run start itself is counted from readiness, so allow the flush interval twice).
            span = float(info.split(" s, library")[0].split(", ")[-1])
            self.assertGreater(span, 2.6, info)


    def test_recorder_fatal_stops_the_flight(self):
        with tempfile.TemporaryDirectory(prefix="blf_killf_") as tmp:
            out = pathlib.Path(tmp)
            rc, log = launch(out, DOMAIN_BASE + 2, "--vendor", "cyclonedds", "--mode", "realtime",
                             "--set", "duration_s=6", "--kill", "recorder:1.0",
                             "--recorder-fatal", *REALTIME_S1_OFF_PATH)
            self.assertEqual(rc, 4, log)
            self.assertRegex(log, r"recorder \(pid \d+\) died with code -9; stopping the run")


class RealTimeRecording(unittest.TestCase):
    def test_nothing_dropped_at_full_rate(self):
        with tempfile.TemporaryDirectory(prefix="blf_rtrec_") as tmp:
            out = pathlib.Path(tmp)
            rc, log = launch(out, DOMAIN_BASE + 3, "--vendor", "cyclonedds", "--mode", "realtime",
                             "--set", "duration_s=3", *REALTIME_S1_OFF_PATH)
            self.assertEqual(rc, 0, log)
            m = json.loads((out / "metrics.json").read_text())
            for topic, t in m["services"]["recorder"]["topics"].items():
                self.assertEqual(t["missing"], 0, f"{topic}: {t}")
            self.assertGreater(m["services"]["recorder"]["topics"]["VehicleState"]["received"], 2900)


class Replay(unittest.TestCase):
    def test_lockstep_replay_into_position_control_is_bitwise(self):
        """Recorded VehicleState, tracks and goal, replayed into a fresh position_control, give
        back exactly the recorded AttitudeSetpoint payloads."""
        with tempfile.TemporaryDirectory(prefix="blf_replay_") as tmp:
            tmp = pathlib.Path(tmp)
            rc, log = launch(tmp / "orig", DOMAIN_BASE + 4, "--vendor", "fastdds",
                             "--set", "duration_s=3")
            self.assertEqual(rc, 0, log)
            domain = str(fresh_domain())
            common = ["--scenario", str(S1), "--set", "duration_s=3", "--mode", "lockstep",
                      "--vendor", "fastdds", "--domain", domain]
            env = dds_env()
            # --recorded: its writers wait for the recorder's readers (AttitudeSetpoint also for
            # the replay's pace reader) before it reports ready, so the recorder misses no step.
            pc = subprocess.Popen([str(BIN / "position_control"), *common, "--recorded",
                                   "--out", str(tmp / "pc")],
                                  env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            recorder = subprocess.Popen(
                [str(BIN / "recorder"), *common, "--out", str(tmp / "rec2"),
                 "--topics", "AttitudeSetpoint,ControllerDiagnostics"],
                env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            t0 = time.monotonic()
            try:
                rc, out = rec("replay", tmp / "orig" / "recording.mcap", "--vendor", "fastdds",
                              "--domain", domain, "--fast", "--paced-by", "AttitudeSetpoint",
                              "--wait-ready", "position_control,recorder",
                              "--topics", "VehicleState,ObstacleTrack,NavigationGoal,ServiceStatus")
                t_replay = time.monotonic() - t0
                if rc == 0:
                    pc.wait(timeout=60)
                    # The recorder ends by itself on the replayed "plant finished"; should that
                    # status not reach it, a SIGTERM ends it as cleanly (drained, file closed,
                    # exit 0), and what it recorded is checked below all the same.
                    try:
                        recorder.wait(timeout=15)
                    except subprocess.TimeoutExpired:
                        recorder.terminate()
                        recorder.wait(timeout=30)
            finally:
                for p in (pc, recorder):
                    if p.poll() is None:
                        p.kill()
                        p.wait()
            logs = (f"replay ({t_replay:.1f} s): {out}\n--- position_control\n{pc.stdout.read()}"
                    f"\n--- recorder\n{recorder.stdout.read()}")
            pc.stdout.close()
            recorder.stdout.close()
            self.assertEqual(rc, 0, logs)
            self.assertEqual(pc.returncode, 0, logs)
            self.assertEqual(recorder.returncode, 0, logs)
            # Paced replay of 3 s of flight takes a few seconds; a 20 s stall is an input timeout.
            self.assertLess(time.monotonic() - t0, 15, logs)
            for name in ("orig", "rec2"):
                rc, out = rec("export", tmp / (name if name == "rec2" else "orig") / "recording.mcap",
                              "--out", tmp / f"{name}_csv", "--topics", "AttitudeSetpoint")
                self.assertEqual(rc, 0, out)
            a = rows(tmp / "orig_csv" / "AttitudeSetpoint.csv")
            b = rows(tmp / "rec2_csv" / "AttitudeSetpoint.csv")
            self.assertEqual(len(a), 600)  # 3 s at 200 Hz
            steps_a = [r["stamp.sim_step"] for r in a]
            steps_b = {r["stamp.sim_step"] for r in b}
            self.assertEqual(len(a), len(b), [k for k in steps_a if k not in steps_b][:10])
            drop = {"log_time_ns", "publish_time_ns"}
            for ra, rb in zip(a, b):
                self.assertEqual({k: v for k, v in ra.items() if k not in drop},
                                 {k: v for k, v in rb.items() if k not in drop})


if __name__ == "__main__":
    unittest.main()
