"""Faults injected in the seam, through the real processes (loopback only): a faulty lockstep
flight of the distributed system repeats the in-process one bit for bit, with the same fault
counts; the failsafe transitions go out on ServiceStatus; wall-clock latency in real time shows
in the measured input age. docs/faults.md."""
import csv
import json
import os
import pathlib
import re
import subprocess
import sys
import tempfile
import unittest

from blf_testing import REALTIME_S1_OFF_PATH, alive, dds_env, fresh_domain, rows

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("BLF_BIN_DIR", ROOT / "build" / "services"))
S2 = ROOT / "deploy" / "scenarios" / "s2_moving.yaml"
S1 = ROOT / "deploy" / "scenarios" / "s1_stationary.yaml"
S1_REAL_VEHICLE = ROOT / "deploy" / "scenarios" / "s1_real_vehicle.yaml"

# One fault of each kind, on six links, plus a 0.2 s setpoint outage that engages attitude
# control's failsafe. Together they keep S2 safe in-process (with 10 % loss on RotorCommand and
# 5 % reordering on ThrustTorque added to the rest, S2 crosses obstacle 4's barrier by 0.6 mm).
FAULTS = [
    "VehicleState@position_control:{latency_ms: 1, drop_probability: 0.1}",
    "ObstacleTruth@perception:{latency_ms: {uniform: [0, 30]}, burst: {p_good_to_bad: 0.05, "
    "p_bad_to_good: 0.25}}",
    "ObstacleTrack@position_control:{latency_ms: {normal: {mean: 20, stddev: 10, floor: 5}}, "
    "drop_probability: 0.3}",
    "AttitudeSetpoint@attitude_control:{outages: [{start_s: 3, duration_s: 0.2}]}",
    "ThrustTorque@mixer:{duplicate_probability: 0.05, reorder_probability: 0.02, "
    "reorder_delay_ms: 1}",
    "RotorCommand@plant_sim:{drop_probability: 0.05}",
]


def launch(scenario, out, *extra, timeout=300):
    cmd = [sys.executable, str(ROOT / "deploy" / "launch.py"), str(scenario), "--out", str(out),
           "--domain", str(fresh_domain()), "--bin-dir", str(BIN), "--quiet", *extra]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    return r.returncode, r.stdout + r.stderr


def fault_set(faults):
    """The same faults as one scenario override, for the in-process runner."""
    links = []
    for f in faults:
        link, _, spec = f.partition(":")
        topic, _, reader = link.partition("@")
        links.append("{topic: %s, reader: %s, %s}" % (topic, reader, spec.strip()[1:-1]))
    return "faults.links=[" + ", ".join(links) + "]"


class LockstepFaults(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="blf_faults_")
        tmp = pathlib.Path(cls.tmp.name)
        cls.ref = tmp / "inprocess"
        subprocess.run([str(BIN / "blf_inprocess"), str(S2), "--out", str(cls.ref),
                        "--set", "duration_s=6", "--set", fault_set(FAULTS)],
                       check=True, capture_output=True)
        cls.out = tmp / "mixed"
        extra = ["--set", "duration_s=6", "--record", "--vendor", "fastdds",
                 "--vendor-of", "plant_sim=cyclonedds", "--vendor-of", "attitude_control=cyclonedds"]
        for f in FAULTS:
            extra += ["--fault", f]
        cls.rc, cls.log = launch(S2, cls.out, *extra)
        cls.m = json.loads((cls.out / "metrics.json").read_text())
        cls.ref_m = json.loads((cls.ref / "metrics.json").read_text())

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_flight_is_safe_and_bitwise_the_inprocess_one(self):
        self.assertEqual(self.rc, 0, self.log)
        self.assertEqual(self.m["safety_violations"], 0)
        with open(self.out / "trajectory.csv") as f:
            cols = next(csv.reader(f))
        got = [[r[c] for c in cols] for r in rows(self.out / "trajectory.csv")]
        ref = [[r[c] for c in cols] for r in rows(self.ref / "trajectory.csv")]
        self.assertEqual(len(got), len(ref))
        differ = sum(1 for a, b in zip(got, ref) if a != b)
        self.assertEqual(differ, 0, f"{differ} of {len(got)} rows differ from the in-process run")

    def test_fault_counters_match_the_inprocess_run(self):
        self.assertEqual(self.rc, 0, self.log)
        # Every configured link reports, with the same counts as in-process. VehicleState into
        # position_control is compared on its drops among the same messages only: in-process
        # offers the states of the last 4 steps after the last position step too.
        self.assertEqual(len(self.m["faults"]), len(FAULTS), self.m["faults"])
        for link, ref in self.ref_m["faults"].items():
            got = self.m["faults"][link]
            if link == "VehicleState>position_control":
                self.assertEqual(ref["messages"] - got["messages"], 4)
                continue
            for key in ("messages", "delivered", "dropped_random", "dropped_burst",
                        "dropped_outage", "duplicated", "reordered", "delayed"):
                self.assertEqual(got[key], ref[key], f"{link}: {key}")
        self.assertEqual(self.m["faults"]["AttitudeSetpoint>attitude_control"]["dropped_outage"], 40)
        self.assertGreater(self.m["faults"]["ThrustTorque>mixer"]["duplicated"], 0)

    def test_failsafe_goes_out_on_service_status(self):
        self.assertEqual(self.rc, 0, self.log)
        att = self.m["services"]["attitude_control"]["failsafe"]
        self.assertEqual(att, self.ref_m["failsafe"]["attitude_control"])
        self.assertEqual(att["activations"], 1)
        self.assertEqual([t["to"] for t in att["first_transitions"]], ["level_hover", "none"])
        self.assertEqual(self.m["failsafe_activations"], self.ref_m["failsafe_activations"])
        self.assertIn("failsafe none -> level_hover",
                      (self.out / "attitude_control.log").read_text())
        # The recorder saw attitude_control (service 3) publish failsafe 1 (level_hover) and then 0.
        subprocess.run([str(BIN / "blf_rec"), "export", str(self.out / "recording.mcap"), "--out",
                        str(self.out / "csv"), "--topics", "ServiceStatus"],
                       check=True, capture_output=True, env=dds_env())
        codes = [int(r["failsafe"]) for r in rows(self.out / "csv" / "ServiceStatus.csv")
                 if r["service"] == "3"]
        self.assertIn(1, codes)
        self.assertEqual(codes[-1], 0)


class RealTimeFaults(unittest.TestCase):
    def test_wall_clock_latency_shows_in_the_input_age(self):
        """1 ms on VehicleState into attitude_control, real time, 3 s: the attitude loop's input
        age grows by the injected latency. The delayed state is due when the next one arrives,
        give or take jitter, so the age is the latency plus up to one state period (1 ms) plus
        transport: measured p50 1.4 and 2.0 ms with it, 0.09 ms without, on this VM."""
        with tempfile.TemporaryDirectory(prefix="blf_rtfault_") as tmp:
            out = pathlib.Path(tmp)
            rc, log = launch(S1, out, "--mode", "realtime", "--vendor", "cyclonedds",
                             "--set", "duration_s=3", *REALTIME_S1_OFF_PATH,
                             "--fault", "VehicleState@attitude_control:{latency_ms: 1}")
            m = json.loads((out / "metrics.json").read_text())
            self.assertIn(rc, (0, 1), log)
            counters = m["faults"]["VehicleState>attitude_control"]
            self.assertGreater(counters["delayed"], 2000)
            self.assertEqual(counters["max_latency_ms"], 1.0)
            age = m["services"]["attitude_control"]["loop"]["input_age_ms"]["VehicleState"]
            self.assertGreater(age["p50"], 1.0, age)
            self.assertLess(age["p50"], 3.0, age)  # latency + period + 1 ms of transport


class CrashRestart(unittest.TestCase):
    """Real time, S1 with obstacle 4 off the path, 6 s: one service is SIGKILLed mid-flight by
    PID and started again; the failsafe covers the gap, the restarted service picks up the
    durable goal and its inputs, and the flight ends at its full length with every bound kept."""

    def fly(self, service, at, gap, scenario=S1, services=5):
        tmp = tempfile.TemporaryDirectory(prefix="blf_restart_")
        self.addCleanup(tmp.cleanup)
        out = pathlib.Path(tmp.name)
        rc, log = launch(scenario, out, "--mode", "realtime", "--vendor", "cyclonedds",
                         "--set", "duration_s=6", *REALTIME_S1_OFF_PATH,
                         "--restart", f"{service}:{at}:{gap}")
        self.assertEqual(rc, 0, log)
        self.assertRegex(log, rf"SIGKILL {service} \(pid \d+\), restart in {gap:g} s")
        self.assertRegex(log, rf"restarted {service} \(pid \d+, cyclonedds\)")
        pids = [int(p) for p in re.findall(r"\(pid (\d+),", log)]
        self.assertEqual(len(pids), services + 1, log)  # the services and the restarted one
        for pid in pids:
            self.assertFalse(alive(pid), f"pid {pid} left running\n{log}")
        m = json.loads((out / "metrics.json").read_text())
        self.assertFalse(m["diverged"], m["diverged_reason"])
        self.assertEqual(m["safety_violations"], 0)
        self.assertAlmostEqual(m["duration_s"], 6.0, delta=0.01)
        return m, (out / f"{service}.log").read_text()

    def test_position_control_gap_is_covered_by_level_hover(self):
        m, log = self.fly("position_control", 2.0, 0.5)
        att = m["services"]["attitude_control"]["failsafe"]
        self.assertGreaterEqual(att["activations"], 1)
        self.assertIn("level_hover", [t["to"] for t in att["first_transitions"]])
        self.assertEqual(att["final_state"], "none")  # the restarted controller took over
        self.assertEqual(log.count("] ready"), 2)  # started twice; the second got its goal
        self.assertGreater(m["services"]["position_control"]["published"], 200)

    def test_attitude_control_gap_is_covered_by_the_mixer_hover(self):
        m, log = self.fly("attitude_control", 2.0, 0.3)
        mixer = m["services"]["mixer"]["failsafe"]
        # At least the gap; a restarted process's first tens of ms can miss the 20 ms timeout
        # once more on a loaded 2-core machine.
        self.assertGreaterEqual(mixer["activations"], 1)
        first, back = mixer["first_transitions"][:2]
        self.assertEqual(first["to"], "mixer_hover")
        self.assertGreater(first["t_s"], 1.5)  # killed 2 s after ready: not at the start
        # The restarted attitude controller took over (the state at exit is no evidence: the
        # input also stops when the run ends).
        self.assertEqual(back["to"], "none")
        self.assertLess(back["t_s"], first["t_s"] + 1.5)
        self.assertEqual(log.count("] ready"), 2)

    def test_state_estimator_gap_is_covered_by_the_mixer_hover(self):
        # The real-vehicle S1: the controllers run on each estimate, so without the estimator
        # they pause and the mixer hovers; the restarted estimator publishes from its first
        # fix on (never the scenario's start) and the controllers take over again.
        m, log = self.fly("state_estimator", 2.0, 0.3, scenario=S1_REAL_VEHICLE, services=6)
        mixer = m["services"]["mixer"]["failsafe"]
        # At least the gap (the chain's first 20 ms are not one). As for attitude_control above,
        # the restarted estimator's first tens of ms can miss the timeout once more on a loaded
        # two-core machine (1 run in 6 here).
        self.assertGreaterEqual(mixer["activations"], 1, mixer)
        # Killed 2 s after ready: the hover and the return after 1.5 s.
        first, back = [t for t in mixer["first_transitions"] if t["t_s"] > 1.5][:2]
        self.assertEqual(first["to"], "mixer_hover")
        self.assertEqual(back["to"], "none")
        self.assertGreater(back["t_s"] - first["t_s"], 0.2)  # about the 0.3 s gap
        self.assertLess(back["t_s"], first["t_s"] + 1.5)
        self.assertEqual(log.count("] ready"), 2)
        self.assertGreater(m["services"]["state_estimator"]["published"], 1000)  # the restarted

    def test_mixer_gap_holds_the_last_rotor_command(self):
        # Nothing downstream of the mixer has a failsafe: the plant holds the last command for
        # the 0.3 s, as rotors hold their last speed, and the bound is kept.
        m, log = self.fly("mixer", 2.0, 0.3)
        self.assertEqual(log.count("] ready"), 2)
        self.assertGreater(m["services"]["mixer"]["commands"], 1000)  # the restarted one's

    def test_perception_gap_longer_than_the_track_limit_holds(self):
        m, log = self.fly("perception", 2.0, 1.0)
        pc = m["services"]["position_control"]["failsafe"]
        self.assertGreaterEqual(pc["activations"], 1)
        hold, back = pc["first_transitions"][:2]
        self.assertEqual(hold["to"], "track_hold")
        self.assertGreater(hold["t_s"], 2.0)  # killed 2 s after ready, held 0.5 s later
        # The restarted perception's tracks end the hold (the state at exit is no evidence: the
        # plant's truth stops when the run ends).
        self.assertEqual(back["to"], "none")
        self.assertLess(back["t_s"], hold["t_s"] + 2.0)


class HungService(unittest.TestCase):
    """Real time, S1 off the path: the mixer is SIGSTOPped for 3.5 s (hung, not dead). The
    plant's actuator watchdog holds the last command after 3 command periods and stops the rotors
    after 0.1 s (failsafe.plant), the launcher reports the silent heartbeat with the PID, and
    nothing is left running. The vehicle falls meanwhile, as one whose ESCs lost their signal: the flight may
    diverge after it, so its exit code may be 1."""

    def test_stopped_mixer_trips_the_actuator_watchdog_and_the_heartbeat_check(self):
        tmp = tempfile.TemporaryDirectory(prefix="blf_hung_")
        self.addCleanup(tmp.cleanup)
        out = pathlib.Path(tmp.name)
        rc, log = launch(S1, out, "--mode", "realtime", "--vendor", "cyclonedds",
                         "--set", "duration_s=7", *REALTIME_S1_OFF_PATH, "--stop", "mixer:2:3.5")
        self.assertIn(rc, (0, 1), log)
        self.assertRegex(log, r"SIGSTOP mixer \(pid \d+\) for 3.5 s")
        self.assertRegex(log, r"mixer \(pid \d+\): no heartbeat for [3-9]\.\d s; stopped or hung")
        pids = [int(p) for p in re.findall(r"\(pid (\d+),", log)]
        self.assertEqual(len(pids), 5, log)
        for pid in pids:
            self.assertFalse(alive(pid), f"pid {pid} left running\n{log}")
        m = json.loads((out / "metrics.json").read_text())
        plant = m["services"]["plant_sim"]["failsafe"]
        tr = plant["first_transitions"]
        # The rotors stop about 2 s after ready and stay stopped for the 3.5 s (earlier short
        # holds, a loaded two-core machine's stalls past 3 ms, do not stop them).
        long_off = [(a["t_s"], b["t_s"]) for a, b in zip(tr, tr[1:] + [{"t_s": 1e9}])
                    if a["to"] == "motors_off" and b["t_s"] - a["t_s"] > 3.0 and a["t_s"] < 3.0]
        self.assertEqual(len(long_off), 1, plant)  # (a diverged run ends with its rotors off)
        self.assertGreater(long_off[0][0], 1.5)
        self.assertLess(long_off[0][0], 3.0)
        gaps = [g for g in m["heartbeat_gaps"] if g["service"] == "mixer"]
        self.assertTrue(gaps, m["heartbeat_gaps"])
        self.assertGreater(gaps[0]["silent_s"], 3.0)


if __name__ == "__main__":
    unittest.main()
