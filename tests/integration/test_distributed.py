"""The distributed system, as users run it: deploy/launch.sh starting the five services as real
processes on real DDS (loopback only), in lockstep and real-time mode, with both vendors and a
mixed deployment; and the launcher's failure paths."""
import csv
import json
import os
import pathlib
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

from blf_testing import REALTIME_S1_OFF_PATH, alive, fresh_domain


ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("BLF_BIN_DIR", ROOT / "build" / "services"))
SCENARIOS = ROOT / "deploy" / "scenarios"
# Each test class uses its own DDS domain so that leftovers of one cannot reach another.
DOMAIN_BASE = int(os.environ.get("BLF_TEST_DOMAIN_BASE", "60"))
MIXED = ["--vendor", "fastdds", "--vendor-of", "plant_sim=cyclonedds",
         "--vendor-of", "perception=cyclonedds"]
DEPLOYMENTS = {"fastdds": ["--vendor", "fastdds"], "cyclonedds": ["--vendor", "cyclonedds"],
               "mixed": MIXED}


def launch(scenario, out, domain, *extra, timeout=300):
    domain = fresh_domain()  # `domain` names the caller's slot; each launch gets its own domain
    cmd = [sys.executable, str(ROOT / "deploy" / "launch.py"), str(scenario), "--out", str(out),
           "--domain", str(domain), "--bin-dir", str(BIN), "--quiet", *extra]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    return r.returncode, r.stdout + r.stderr


def pids_started(output):
    return [int(p) for p in re.findall(r"\(pid (\d+),", output)]


def read_csv(path, columns):
    with open(path) as f:
        return [[row[c] for c in columns] for row in csv.DictReader(f)]


def inprocess(scenario, out):
    subprocess.run([str(BIN / "blf_inprocess"), str(scenario), "--out", str(out)],
                   check=True, capture_output=True)
    return out / "trajectory.csv"


class LockstepScenario:
    """Flies one paper scenario on each deployment; mixed into a TestCase per scenario."""
    scenario = None
    domain = None
    deployments = {}  # a class's own launcher arguments for a deployment
    state_filtered = True  # position_control's state link is fault-free

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="blf_lockstep_")
        cls.ref = inprocess(SCENARIOS / cls.scenario, pathlib.Path(cls.tmp.name) / "inprocess")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def fly(self, deployment):
        out = pathlib.Path(self.tmp.name) / deployment
        rc, log = launch(SCENARIOS / self.scenario, out, self.domain,
                         *self.deployments.get(deployment, DEPLOYMENTS[deployment]))
        self.assertEqual(rc, 0, log)
        for pid in pids_started(log):
            self.assertFalse(alive(pid), f"pid {pid} left running\n{log}")
        m = json.loads((out / "metrics.json").read_text())
        self.assertEqual(m["mode"], "lockstep")
        self.assertFalse(m["diverged"], m["diverged_reason"])
        self.assertEqual(m["safety_violations"], 0)
        self.assertIsNotNone(m["time_to_goal_s"])
        for o in m["obstacles"]:
            self.assertGreater(o["min_margin_m"], 0.0, o)
        # Bitwise: the same 17-digit text in every column the plant writes, at every row.
        with open(out / "trajectory.csv") as f:
            plant_cols = next(csv.reader(f))
        ref = read_csv(self.ref, plant_cols)
        got = read_csv(out / "trajectory.csv", plant_cols)
        self.assertEqual(len(got), len(ref))
        mismatches = sum(1 for a, b in zip(got, ref) if a != b)
        self.assertEqual(mismatches, 0, f"{mismatches} rows differ from the in-process run")
        # position_control took only the states of its own steps (docs/dds.md, "Step filters"):
        # one per step it ran, and perhaps the plant's last; attitude_control took every one.
        # Not on a link with latency (it reads step k - L).
        pos = json.loads((out / "position_control.json").read_text())
        topic = "StateEstimate" if "StateEstimate" in pos["inputs"] else "VehicleState"
        state = pos["inputs"][topic]
        if self.state_filtered:
            self.assertEqual(state["step_filter"], 5, pos["inputs"])
            self.assertIn(state["taken"], (pos["published"], pos["published"] + 1),
                          pos["inputs"])
            # And its main thread is not woken by the others: 0.4 voluntary switches per plant
            # step were measured with the filter; 1.4-1.5 without it, or when a Fast DDS reader
            # woke for each dropped sample (docs/dds.md, "Step filters").
            woken = pos["context_switches"]["voluntary"] / m["sim_steps"]
            self.assertLess(woken, 1.0, pos["context_switches"])
        else:  # every state but those still in flight at the end (a few ms)
            self.assertEqual(state["step_filter"], 1, pos["inputs"])
            self.assertGreaterEqual(state["taken"], m["sim_steps"] - 10, pos["inputs"])
        att = json.loads((out / "attitude_control.json").read_text())
        self.assertEqual(att["inputs"][topic]["step_filter"], 1, att["inputs"])
        self.assertGreaterEqual(att["inputs"][topic]["taken"], m["sim_steps"] - 10)
        return m

    def test_fastdds(self):
        self.fly("fastdds")

    def test_cyclonedds(self):
        self.fly("cyclonedds")

    def test_mixed(self):
        self.fly("mixed")


class LockstepS1(LockstepScenario, unittest.TestCase):
    scenario, domain = "s1_stationary.yaml", DOMAIN_BASE + 1


class LockstepS2(LockstepScenario, unittest.TestCase):
    scenario, domain = "s2_moving.yaml", DOMAIN_BASE + 2


class LockstepS3(LockstepScenario, unittest.TestCase):
    scenario, domain = "s3_start_inside.yaml", DOMAIN_BASE + 3

    def test_exit_before_preassigned_time(self):
        m = self.fly("cyclonedds")
        o3 = m["obstacles"][2]
        self.assertTrue(o3["started_inside"])
        self.assertLess(o3["exit_time_s"], 0.5)


class LockstepSharedMemory(LockstepScenario, unittest.TestCase):
    """--transport shm (docs/dds.md, "Shared memory"): S1 on Fast DDS SHM with data sharing, on
    Cyclone DDS with iceoryx (the launcher runs iox-roudi), and mixed, each bitwise the in-process
    flight; RouDi is gone afterwards and leaves nothing in /dev/shm."""
    scenario = "s1_stationary.yaml"
    domain = DOMAIN_BASE + 40
    deployments = {name: args + ["--transport", "shm"] for name, args in DEPLOYMENTS.items()}

    def fly(self, deployment):
        before = {p.name for p in pathlib.Path("/dev/shm").iterdir()}
        m = super().fly(deployment)
        self.assertEqual(m["deployment"]["transport"], "shm")
        left = {p.name for p in pathlib.Path("/dev/shm").iterdir()} - before
        self.assertEqual({n for n in left if "iceoryx" in n or n.startswith("fastrtps")}, set())
        return m


class LockstepSafetyFilter(LockstepScenario, unittest.TestCase):
    """S3 at thrust-to-weight 3 with the safety filter (docs/safety_filter.md): the start inside a
    sphere, rotor saturation and the filter's constraints, bitwise across vendors."""
    scenario, domain = "s3_safety_filter.yaml", DOMAIN_BASE + 10

    def test_mixed(self):
        m = self.fly("mixed")
        ref = json.loads((self.ref.parent / "metrics.json").read_text())
        self.assertTrue(m["safety_filter"]["enabled"])
        self.assertGreater(m["safety_filter"]["active_steps"], 0)
        self.assertEqual(m["safety_filter"]["fallback_steps"], 0)
        for key in ("steps", "active_steps", "fallback_steps", "max_command_change_N"):
            self.assertEqual(m["safety_filter"][key], ref["safety_filter"][key], key)
        self.assertEqual(m["rotor_saturation_steps"], ref["rotor_saturation_steps"])
        self.assertLessEqual(m["max_rotor_speed_rad_s"], 1213.0)


class RealTimeSafetyFilter(unittest.TestCase):
    """Real time on the wall clock with the filter, obstacle 4 on the straight line (the paper's
    S1 at T/W 3): the barrier contact that a scheduling stall once broke without the filter."""

    def fly(self, vendor, domain):
        with tempfile.TemporaryDirectory(prefix="blf_rtf_") as tmp:
            out = pathlib.Path(tmp)
            rc, log = launch(SCENARIOS / "s1_safety_filter.yaml", out, domain,
                             "--mode", "realtime", "--vendor", vendor, "--set", "duration_s=10")
            self.assertEqual(rc, 0, log)
            m = json.loads((out / "metrics.json").read_text())
            self.assertEqual(m["mode"], "realtime")
            self.assertFalse(m["diverged"], m["diverged_reason"])
            self.assertEqual(m["safety_violations"], 0)
            self.assertGreater(m["safety_filter"]["active_steps"], 0)  # it met obstacle 4
            self.assertGreater(m["safety_filter"]["max_state_age_s"], 0.0)  # real ages, measured
            self.assertLessEqual(m["max_rotor_speed_rad_s"], 1213.0)

    def test_fastdds(self):
        self.fly("fastdds", DOMAIN_BASE + 11)

    def test_cyclonedds(self):
        self.fly("cyclonedds", DOMAIN_BASE + 12)


class LockstepRealVehicle(LockstepScenario, unittest.TestCase):
    """S3 on the real vehicle (docs/real_vehicle.md): 30 ms motors, MEMS sensors, the
    state_estimator process between the plant and the controllers, 5-7 ms on every link and the
    cascaded law; bitwise the in-process run on each vendor and mixed (the estimator on
    Cyclone, the controllers on Fast DDS)."""
    scenario, domain = "s3_real_vehicle.yaml", DOMAIN_BASE + 13
    state_filtered = False  # its links carry 5-7 ms of latency
    deployments = {"mixed": MIXED + ["--vendor-of", "state_estimator=cyclonedds"]}

    def test_mixed(self):
        m = self.fly("mixed")
        self.assertIn("state_estimator", m["services"])
        # One estimate per plant step (60 s at 1 kHz).
        self.assertEqual(m["services"]["state_estimator"]["published"], 60000)


class RealTimeRealVehicle(unittest.TestCase):
    """The real-vehicle S1 on the wall clock, the estimator process in the loop: 0 violations."""

    def fly(self, vendor, domain):
        with tempfile.TemporaryDirectory(prefix="blf_rtrv_") as tmp:
            out = pathlib.Path(tmp)
            rc, log = launch(SCENARIOS / "s1_real_vehicle.yaml", out, domain,
                             "--mode", "realtime", "--vendor", vendor, "--set", "duration_s=10")
            self.assertEqual(rc, 0, log)
            self.assertRegex(log, r"state_estimator \(pid \d+")
            m = json.loads((out / "metrics.json").read_text())
            self.assertFalse(m["diverged"], m["diverged_reason"])
            self.assertEqual(m["safety_violations"], 0)
            self.assertGreater(m["services"]["state_estimator"]["published"], 5000)  # 10 s

    def test_fastdds(self):
        self.fly("fastdds", DOMAIN_BASE + 14)

    def test_cyclonedds(self):
        self.fly("cyclonedds", DOMAIN_BASE + 15)


class RealTime(unittest.TestCase):
    def test_s1_rates_and_latency(self):
        with tempfile.TemporaryDirectory(prefix="blf_rt_") as tmp:
            out = pathlib.Path(tmp)
            rc, log = launch(SCENARIOS / "s1_stationary.yaml", out, DOMAIN_BASE + 4,
                             "--mode", "realtime", "--vendor", "cyclonedds",
                             "--set", "duration_s=3",
                             *REALTIME_S1_OFF_PATH)
            self.assertEqual(rc, 0, log)
            m = json.loads((out / "metrics.json").read_text())
            self.assertEqual(m["mode"], "realtime")
            # Simulated time follows the wall clock: 3 s flown in 3 s (+- 5 %).
            self.assertAlmostEqual(m["wall_time_s"], 3.0, delta=0.15)
            # Periodic loops keep their mean period within 2 % of the target: two cores shared by
            # five processes give jitter, but a loop that slips accumulates and shows here.
            for svc, target in (("plant_sim", 1.0), ("position_control", 5.0),
                                ("perception", 20.0), ("attitude_control", 1.0)):
                loop = m["services"][svc]["loop"]
                self.assertAlmostEqual(loop["period_ms"]["mean"], target, delta=0.02 * target, msg=svc)
                self.assertGreater(loop["period_ms"]["count"], 0.9 * 3000 / target, svc)
            lat = m["state_to_rotor_command_latency_ms"]
            self.assertGreater(lat["count"], 2500)
            self.assertGreater(lat["p50"], 0.0)
            self.assertLess(lat["p50"], 1.0)  # three hops on loopback, well below a period
            self.assertLessEqual(lat["p50"], lat["p99"])
            self.assertIn("VehicleState", m["services"]["position_control"]["loop"]["input_age_ms"])


class RealTimeScheduling(unittest.TestCase):
    """--rt-priority and --pin (docs/realtime.md): the services run SCHED_FIFO on the CPUs asked
    for, and report their loop jitter as a histogram and their wake-ups per step."""

    def test_fifo_priority_and_pinning_take_effect(self):
        if subprocess.run(["chrt", "-f", "1", "true"], capture_output=True).returncode != 0:
            self.skipTest("SCHED_FIFO not permitted here (needs CAP_SYS_NICE)")
        with tempfile.TemporaryDirectory(prefix="blf_fifo_") as tmp:
            out = pathlib.Path(tmp)
            cmd = [sys.executable, str(ROOT / "deploy" / "launch.py"),
                   str(SCENARIOS / "s1_stationary.yaml"), "--out", tmp, "--domain",
                   str(fresh_domain()), "--bin-dir", str(BIN), "--mode", "realtime",
                   "--vendor", "cyclonedds", "--set", "duration_s=3", *REALTIME_S1_OFF_PATH,
                   "--rt-priority", "20", "--pin", "attitude_control=1"]
            p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                 text=True)
            first = p.stdout.readline()
            while "started" not in first and first:
                first = p.stdout.readline()
            names = re.findall(r"(\w+) \(pid (\d+),", first)
            pids = {n: int(pid) for n, pid in names}
            self.assertIn("attitude_control", pids, first)
            deadline = time.monotonic() + 5  # chrt sets it just after its exec, then execs on
            while time.monotonic() < deadline and any(
                    os.sched_getscheduler(pid) != os.SCHED_FIFO for pid in pids.values()):
                time.sleep(0.01)
            for name, pid in pids.items():
                self.assertEqual(os.sched_getscheduler(pid), os.SCHED_FIFO, name)
                self.assertEqual(os.sched_getparam(pid).sched_priority, 20, name)
            self.assertEqual(os.sched_getaffinity(pids["attitude_control"]), {1})
            rest, _ = p.communicate(timeout=120)
            self.assertEqual(p.returncode, 0, first + rest)
            m = json.loads((out / "metrics.json").read_text())
            loop = m["services"]["attitude_control"]["loop"]
            hist = loop["jitter_histogram_us"]
            self.assertEqual(len(hist["counts"]), len(hist["edges_us"]) + 1)
            self.assertEqual(sum(hist["counts"]), loop["jitter_ms"]["count"])
            cs = m["services"]["attitude_control"]["context_switches"]
            self.assertGreater(cs["voluntary"], 0)
            self.assertGreater(cs["per_plant_step"], 0)


class LauncherFailures(unittest.TestCase):
    def test_crash_mid_run_names_service_and_leaves_nothing(self):
        with tempfile.TemporaryDirectory(prefix="blf_crash_") as tmp:
            rc, log = launch(SCENARIOS / "s1_stationary.yaml", tmp, DOMAIN_BASE + 5,
                             "--vendor", "cyclonedds", "--kill", "position_control:1.0")
            self.assertEqual(rc, 4, log)
            self.assertIn("position_control", log)
            self.assertRegex(log, r"position_control \(pid \d+\) died with code -9")
            pids = pids_started(log)
            self.assertEqual(len(pids), 5)
            for pid in pids:
                self.assertFalse(alive(pid), f"pid {pid} left running\n{log}")

    def test_missing_service_times_out_naming_it(self):
        with tempfile.TemporaryDirectory(prefix="blf_missing_") as tmp:
            t0 = time.monotonic()
            rc, log = launch(SCENARIOS / "s1_stationary.yaml", tmp, DOMAIN_BASE + 6,
                             "--vendor", "cyclonedds", "--ready-timeout", "3",
                             "--only", "plant_sim,perception,attitude_control,mixer")
            self.assertEqual(rc, 3, log)
            self.assertLess(time.monotonic() - t0, 20)
            self.assertIn("waiting for: position_control (not running)", log)
            for pid in pids_started(log):
                self.assertFalse(alive(pid), f"pid {pid} left running\n{log}")

    def test_bad_scenario_is_a_clear_error(self):
        with tempfile.TemporaryDirectory(prefix="blf_bad_") as tmp:
            rc, log = launch(SCENARIOS / "s1_stationary.yaml", tmp, DOMAIN_BASE + 7,
                             "--set", "obstacles[1].safety_radius_m=-2")
            self.assertEqual(rc, 2, log)
            self.assertIn("s1_stationary.yaml: obstacles[1].safety_radius_m: must be > 0", log)
            self.assertEqual(pids_started(log), [])

    def test_every_bad_file_and_bound_is_exit_2_before_anything_starts(self):
        # Each once ended in a traceback, a hang or a service failing at its start (exit 4).
        with tempfile.TemporaryDirectory(prefix="blf_badfile_") as tmp:
            fifo = pathlib.Path(tmp) / "fifo.yaml"
            os.mkfifo(fifo)
            many = ", ".join(f"{{id: {i}, initial_position_m: [{3 * i}, -20, 0], "
                             f"safety_radius_m: 1}}" for i in range(1, 34))
            cases = [((tmp,), f"{tmp}: cannot open scenario file: it is a directory"),
                     (("/dev/zero",), "/dev/zero: cannot open scenario file: not a regular file"),
                     ((fifo,), f"{fifo}: cannot open scenario file: not a regular file"),
                     ((SCENARIOS / "s1_stationary.yaml", "--set", f"obstacles=[{many}]"),
                      "s1_stationary.yaml: obstacles: 33 obstacles; at most 32"),
                     ((SCENARIOS / "s1_stationary.yaml", "--set", "duration_s=1e300"),
                      "s1_stationary.yaml: duration_s: "),
                     ((SCENARIOS / "s1_stationary.yaml", "--set", "rates.plant_hz=4294967296"),
                      "s1_stationary.yaml: rates.plant_hz: must be in (0, 100000]")]
            for args, message in cases:
                rc, log = launch(args[0], tmp, DOMAIN_BASE + 7, *args[1:], timeout=60)
                self.assertEqual(rc, 2, log)
                self.assertIn(message, log)
                self.assertNotIn("Traceback", log)
                self.assertEqual(pids_started(log), [])

    def test_full_disk_is_one_clear_error_and_keeps_what_was_written(self):
        # A 64 KiB tmpfs in a private mount namespace (as root), seen by this command only.
        if os.geteuid() != 0 or shutil.which("unshare") is None:
            self.skipTest("needs root and unshare(1)")
        with tempfile.TemporaryDirectory(prefix="blf_fulldisk_") as mnt:
            script = (f"mount -t tmpfs -o size=64k tmpfs {mnt} && mkdir {mnt}/out && "
                      f"echo '{{\"earlier\": true}}' > {mnt}/out/metrics.json && "
                      f"{BIN / 'blf_inprocess'} {SCENARIOS / 's1_stationary.yaml'} "
                      f"--out {mnt}/out --decimation 1 --set duration_s=20; echo rc=$?; "
                      f"cat {mnt}/out/metrics.json; ls {mnt}/out")
            r = subprocess.run(["unshare", "--mount", "--propagation", "private", "sh", "-c",
                                script], capture_output=True, text=True, timeout=120)
            out = r.stdout + r.stderr
            self.assertIn("rc=2", out)
            self.assertIn(f"cannot write {mnt}/out/trajectory.csv: No space left on device", out)
            self.assertIn('{"earlier": true}', out)  # the earlier metrics.json is as it was
            self.assertNotIn("metrics.json.tmp", out)
            self.assertEqual(os.listdir(mnt), [])  # the mount never left the namespace

    def test_sigterm_at_any_moment_leaves_no_process(self):
        """SIGTERM to the launcher while it parses, validates, makes a keystore, starts the
        monitor and the services, flies, and stops: every process it started, and theirs, is
        gone soon after it exits, and a keystore is either whole or absent."""
        def descendants(root):
            kids, found = {root}, set()
            for _ in range(3):  # launcher -> service or tool -> anything of theirs
                for stat in pathlib.Path("/proc").glob("[0-9]*/stat"):
                    try:
                        fields = stat.read_text().rsplit(")", 1)[1].split()
                    except OSError:
                        continue
                    if int(fields[1]) in kids:
                        found.add(int(stat.parent.name))
                kids |= found
            return found

        # A secure launch (it makes a keystore), then shared memory on Cyclone (iox-roudi).
        # "half": as soon as keystore.sh has made its temporary folder (the launcher must wait
        # for it to remove that folder before it exits).
        moments = [(at, "secure") for at in ("half", 0.02, 0.15, 0.4, 0.8, 1.5, 3.0, 5.0)] + \
                  [(at, "shm") for at in (0.3, 1.0, 2.5)]
        for at, kind in moments:
            with tempfile.TemporaryDirectory(prefix="blf_sigterm_") as tmp:
                store = pathlib.Path(tmp) / "ks"
                extra = ["--secure", str(store)] if kind == "secure" else \
                    ["--transport", "shm", "--vendor", "cyclonedds"]
                cmd = [sys.executable, str(ROOT / "deploy" / "launch.py"),
                       str(SCENARIOS / "s1_stationary.yaml"), "--out", tmp, "--domain",
                       str(fresh_domain()), "--bin-dir", str(BIN), "--quiet", "--set",
                       "duration_s=4", *extra]
                p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True)
                seen = set()
                t0 = time.monotonic()
                def waiting():
                    if at == "half":
                        return not list(pathlib.Path(tmp).glob(".keystore.*")) and \
                            time.monotonic() - t0 < 30
                    return time.monotonic() - t0 < at
                while waiting() and p.poll() is None:
                    seen |= descendants(p.pid)
                    time.sleep(0.001 if at == "half" else 0.01)
                if at == "half":
                    self.assertTrue(list(pathlib.Path(tmp).glob(".keystore.*")),
                                    "keystore.sh made no temporary folder")
                p.send_signal(signal.SIGTERM)
                out, _ = p.communicate(timeout=60)
                # The launcher waits for keystore.sh to remove its temporary folder.
                self.assertEqual(list(pathlib.Path(tmp).glob(".keystore.*")), [], at)
                deadline = time.monotonic() + 10
                while any(alive(q) for q in seen) and time.monotonic() < deadline:
                    time.sleep(0.05)
                left = [q for q in seen if alive(q)]
                self.assertEqual(left, [], f"SIGTERM at {at} s left {left}\n{out}")
                # By 1.5 s the monitor and the five services run (and RouDi).
                if at != "half" and at >= 1.5:
                    self.assertGreaterEqual(len(seen), 6 if kind == "secure" else 7,
                                            f"at {at} s:\n{out}")
                self.assertIn(p.returncode, (0, 2, 4, 130, -signal.SIGTERM), f"at {at} s:\n{out}")
                if store.exists():  # made whole, or not at all
                    self.assertTrue((store / "enclaves" / "mixer" / "permissions.p7s").is_file())

    def test_keystore_sh_interrupted_early_leaves_no_temporary_folder(self):
        """keystore.sh SIGTERMed 0-39 ms into a run, 1 ms apart: no temporary folder stays. The
        old script left one in 7 of 40 runs (17-27 ms: the TERM killed bash during
        `$(mktemp -d)`, and mktemp made the folder after), and CI's launcher test hit it."""
        left = []
        for ms in range(40):
            with tempfile.TemporaryDirectory(prefix="blf_ks_sigterm_") as tmp:
                p = subprocess.Popen([str(ROOT / "deploy" / "keystore.sh"),
                                      str(pathlib.Path(tmp) / "ks")],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                time.sleep(ms / 1000)
                p.send_signal(signal.SIGTERM)
                p.wait(timeout=30)
                time.sleep(0.05)  # a child of a killed script would still be making it
                if list(pathlib.Path(tmp).glob(".keystore.*")):
                    left.append(ms)
        self.assertEqual(left, [], "SIGTERM this many ms in left a temporary folder")

    def test_ctrl_c_stops_everything(self):
        with tempfile.TemporaryDirectory(prefix="blf_sigint_") as tmp:
            cmd = [sys.executable, str(ROOT / "deploy" / "launch.py"),
                   str(SCENARIOS / "s1_stationary.yaml"), "--out", tmp, "--domain",
                   str(fresh_domain()), "--bin-dir", str(BIN), "--quiet", "--vendor", "fastdds"]
            p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            ready = pathlib.Path(tmp) / "ready" / "plant_sim"
            deadline = time.monotonic() + 30
            while not ready.exists() and time.monotonic() < deadline:
                time.sleep(0.05)
            time.sleep(0.5)
            p.send_signal(signal.SIGINT)
            out, _ = p.communicate(timeout=30)
            self.assertEqual(p.returncode, 130, out)
            self.assertIn("interrupted", out)
            for pid in pids_started(out):
                self.assertFalse(alive(pid), f"pid {pid} left running\n{out}")


class ServiceGuards(unittest.TestCase):
    def run_service(self, env_changes):
        env = dict(os.environ)
        env.update(env_changes)
        with tempfile.TemporaryDirectory() as tmp:
            return subprocess.run([str(BIN / "mixer"), "--scenario", str(SCENARIOS / "s1_stationary.yaml"),
                                   "--vendor", "fastdds", "--out", tmp, "--domain", str(DOMAIN_BASE + 9)],
                                  env=env, capture_output=True, text=True, timeout=30)

    def test_refuses_without_the_fast_dds_profile(self):
        r = self.run_service({"FASTRTPS_DEFAULT_PROFILES_FILE": "/nonexistent/profile.xml",
                              "SKIP_DEFAULT_XML_FILE": "1"})
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("FASTRTPS_DEFAULT_PROFILES_FILE", r.stdout + r.stderr)

    def test_expect_must_be_the_scenarios_flight(self):
        """A hand-made --expect (a compose file, a script) that leaves out the state estimator of
        a real-vehicle scenario, or adds it to a paper one, is refused naming it."""
        paper = ["plant_sim", "perception", "position_control", "attitude_control", "mixer"]

        def validate(scenario, expect):
            return subprocess.run([str(BIN / "plant_sim"), "--scenario", str(SCENARIOS / scenario),
                                   "--expect", ",".join(expect), "--validate"],
                                  capture_output=True, text=True, timeout=30)
        r = validate("s1_real_vehicle.yaml", paper)
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("--expect lacks state_estimator", r.stdout + r.stderr)
        r = validate("s1_stationary.yaml", paper + ["state_estimator"])
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("state_estimator does not fly in this scenario (estimator.enabled is false)",
                      r.stdout + r.stderr)
        r = validate("s1_real_vehicle.yaml", paper + ["state_estimator"])
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("flight: plant_sim,state_estimator,perception", r.stdout)


if __name__ == "__main__":
    unittest.main()
