"""Validated inputs through the real processes (docs/faults.md, "Validated inputs"; loopback
only): hostile writers on the domain (services/blf_rogue) send NaN, out-of-range values, stamps
from the future and an impossible NavigationGoal. The readers refuse and count them, the flight
stays bitwise the in-process one in lockstep, and in real time it stays safe."""
import csv
import json
import pathlib
import subprocess
import sys
import tempfile
import unittest

from blf_testing import BIN, REALTIME_S1_OFF_PATH, ROOT, dds_env, end_process, fresh_domain, rows

S1 = ROOT / "deploy" / "scenarios" / "s1_stationary.yaml"

# topic, kind: each reaches a different reader (plant_sim; mixer; attitude_control and
# position_control).
ROGUES = [("RotorCommand", "nan"), ("ThrustTorque", "out_of_range"),
          ("VehicleState", "future")]


class RogueWriters(unittest.TestCase):
    def fly(self, mode, vendor, *extra, rogues=ROGUES, expect_rc=0):
        tmp = tempfile.TemporaryDirectory(prefix="blf_rogue_")
        self.addCleanup(tmp.cleanup)
        out = pathlib.Path(tmp.name)
        domain = fresh_domain()
        procs = []
        for topic, kind in rogues:
            # Bounded: 10 s at most; ended by PID below once the flight is over.
            p = subprocess.Popen([str(BIN / "blf_rogue"), "--vendor", vendor, "--domain",
                                  str(domain), "--mode", mode, "--topic", topic, "--kind", kind,
                                  "--count", "5000", "--rate-hz", "500"],
                                 env=dds_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                 text=True)
            procs.append(p)
            self.addCleanup(self.end, p)
        cmd = [sys.executable, str(ROOT / "deploy" / "launch.py"), str(S1), "--out", str(out),
               "--domain", str(domain), "--bin-dir", str(BIN), "--quiet", "--mode", mode,
               "--vendor", vendor, *extra]
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        log = r.stdout + r.stderr
        for p in procs:
            self.end(p)
        # Unsecured, every rogue reaches the readers of its topic (test_security.py's secure
        # flights check the same figure stays 0).
        for p in procs:
            said = [json.loads(line) for line in p.stdout.read().splitlines() if line.startswith("{")]
            if said and "matched_readers_max" in said[-1]:
                self.assertGreater(said[-1]["matched_readers_max"], 0, said[-1])
        if isinstance(expect_rc, tuple):
            self.assertIn(r.returncode, expect_rc, log)
        else:
            self.assertEqual(r.returncode, expect_rc, log)
        m = json.loads((out / "metrics.json").read_text())
        return m, out, log

    end = staticmethod(end_process)

    def check_refused(self, m, out):
        rejected = m["rejected_samples"]
        self.assertGreater(rejected.get("RotorCommand", {}).get("not_finite", 0), 0, rejected)
        self.assertGreater(rejected.get("ThrustTorque", {}).get("out_of_range", 0), 0, rejected)
        self.assertGreater(rejected.get("VehicleState", {}).get("stamp_window", 0), 0, rejected)
        # Per reader too: the plant refused the rotor commands.
        plant = m["services"]["plant_sim"]["rejected_samples"]
        self.assertGreater(plant["RotorCommand"]["not_finite"], 0)
        plant_log = (out / "plant_sim.log").read_text()
        self.assertIn("refused", plant_log)
        # The rogue is named: a second writer where the topology has one.
        self.assertRegex(plant_log, r"a second writer on RotorCommand: GUID [0-9a-f]{24}\.[0-9a-f]{8}")
        self.assertTrue(m["services"]["plant_sim"]["unexpected_writers"]["RotorCommand"])

    def test_lockstep_flight_is_bitwise_unaffected(self):
        m, out, log = self.fly("lockstep", "fastdds", "--set", "duration_s=3", "--record")
        self.check_refused(m, out)
        # The recorder keeps each writer's sequence apart (by DataWriter GUID): the rogue is a
        # second writer of RotorCommand with its own count, and nothing is missing from either
        # (once, one sum over both made "16045481047390945008 samples missing").
        rec = json.loads((out / "recorder.json").read_text())
        writers = rec["topics"]["RotorCommand"]["writers"]
        self.assertEqual(len(writers), 2, writers)
        self.assertEqual(rec["missing"], 0, rec["topics"])
        self.assertTrue(all(w["received"] > 0 for w in writers.values()), writers)
        self.assertFalse(m["diverged"], m["diverged_reason"])
        ref = pathlib.Path(tempfile.mkdtemp(prefix="blf_rogue_ref_"))
        self.addCleanup(lambda: subprocess.run(["rm", "-rf", str(ref)]))
        subprocess.run([str(BIN / "blf_inprocess"), str(S1), "--out", str(ref), "--set",
                        "duration_s=3"], check=True, capture_output=True)
        with open(out / "trajectory.csv") as f:
            cols = next(csv.reader(f))  # the plant's columns (in process adds the controller's)
        got = [[r[c] for c in cols] for r in rows(out / "trajectory.csv")]
        want = [[r[c] for c in cols] for r in rows(ref / "trajectory.csv")]
        self.assertEqual(len(got), len(want))
        differ = sum(1 for a, b in zip(got, want) if a != b)
        self.assertEqual(differ, 0, f"{differ} of {len(got)} rows differ from the in-process run")

    def test_an_impossible_goal_is_refused_and_the_flight_does_not_start(self):
        # 100000 waypoints once crashed position_control. Here it flies alone (--expect), so the
        # rogue's goal is the only one on the domain: every sample is refused, and it says so
        # when its wait for a goal runs out, with an exit code and no crash. (Beside the plant,
        # which of the two goals a last-only reader keeps is a race; the refusal is the same.)
        domain = fresh_domain()
        rogue = subprocess.Popen([str(BIN / "blf_rogue"), "--vendor", "fastdds", "--domain",
                                  str(domain), "--mode", "lockstep", "--topic", "NavigationGoal",
                                  "--kind", "out_of_range", "--count", "5000", "--rate-hz", "500"],
                                 env=dds_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                 text=True)
        self.addCleanup(self.end, rogue)
        with tempfile.TemporaryDirectory(prefix="blf_rogue_goal_") as tmp:
            r = subprocess.run([str(BIN / "position_control"), "--scenario", str(S1), "--mode",
                                "lockstep", "--out", tmp, "--domain", str(domain), "--vendor",
                                "fastdds", "--input-timeout", "3", "--expect", "position_control"],
                               env=dds_env(), capture_output=True, text=True, timeout=60)
        self.end(rogue)
        log = r.stdout + r.stderr
        self.assertGreater(r.returncode, 0, log)  # an error exit, not a signal
        self.assertRegex(log, r"waiting for the NavigationGoal: every one came was refused: "
                              r'\{"NavigationGoal":\{"out_of_range":\d+\}\}')

    def test_realtime_flight_stays_safe(self):
        m, out, log = self.fly("realtime", "cyclonedds", "--set", "duration_s=4",
                               *REALTIME_S1_OFF_PATH)
        self.check_refused(m, out)
        self.assertFalse(m["diverged"], m["diverged_reason"])
        self.assertEqual(m["safety_violations"], 0)
        self.assertAlmostEqual(m["duration_s"], 4.0, delta=0.01)


# Every topic a node reads, plus ServiceStatus (readiness and the scenario digest): random bit
# flips in plausible samples (blf_rogue --kind bitflip), 500 Hz each.
BITFLIP_TOPICS = ["RotorCommand", "ThrustTorque", "AttitudeSetpoint", "VehicleState",
                  "ObstacleTruth", "ObstacleTrack", "NavigationGoal", "ServiceStatus"]


class BitFlips(RogueWriters):
    """Random bit flips in samples never crash a service (docs/faults.md, "Validated inputs").
    Flipped values that stay plausible do change the flight, and in real time they can bring it
    down: only DDS-Security keeps them out (docs/security.md). What is asserted: the flight ends
    by itself, every service exits with a code of its own (0, or 1 for the plant when the run
    diverged: no signal, no abort), and the readers refused and counted what they saw."""

    def check_survived(self, m, out):
        codes = m["deployment"]["exit_codes"]
        self.assertTrue(all(c == 0 or (n == "plant_sim" and c == 1 and m["diverged"])
                            for n, c in codes.items()), codes)
        for log in out.glob("*.log"):
            text = log.read_text(errors="replace")
            for crash in ("terminate called", "Segmentation", "Assertion", "AddressSanitizer"):
                self.assertNotIn(crash, text, log.name)
        refused = {t for t, reasons in m["rejected_samples"].items() if sum(reasons.values())}
        # The flips reach every stream reader: each refused some.
        self.assertTrue({"RotorCommand", "ThrustTorque", "AttitudeSetpoint", "VehicleState",
                         "ObstacleTruth", "ObstacleTrack"} <= refused, m["rejected_samples"])

    def test_lockstep_flight_ends_and_no_service_crashes(self):
        # 8 s, not 3: a lockstep flight of 3 s ends about 1 s after the start, and under load
        # a rogue's writer was once matched by attitude_control only after that (seen
        # 2026-12-22: no AttitudeSetpoint refused).
        m, out, log = self.fly("lockstep", "fastdds", "--set", "duration_s=8",
                               "--input-timeout", "10", expect_rc=(0, 1),
                               rogues=[(t, "bitflip") for t in BITFLIP_TOPICS])
        self.check_survived(m, out)
        if not m["diverged"]:
            self.assertAlmostEqual(m["duration_s"], 8.0, delta=0.01)

    def test_realtime_flight_ends_and_no_service_crashes(self):
        # 6 s, not 3: most flipped ObstacleTracks name no obstacle of the flight and are ignored,
        # not refused; in 3 s position_control once refused none (seen 2026-12-22, in CI).
        m, out, log = self.fly("realtime", "cyclonedds", "--set", "duration_s=6",
                               *REALTIME_S1_OFF_PATH, expect_rc=(0, 1),
                               rogues=[(t, "bitflip") for t in BITFLIP_TOPICS])
        self.check_survived(m, out)

    # The inherited tests run once, in RogueWriters.
    test_lockstep_flight_is_bitwise_unaffected = None
    test_an_impossible_goal_is_refused_and_the_flight_does_not_start = None
    test_realtime_flight_stays_safe = None


if __name__ == "__main__":
    unittest.main()
