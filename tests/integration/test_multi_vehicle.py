"""Many vehicles on DDS (docs/multi_vehicle.md): deploy/launch.sh reads the vehicles from the
scenario and starts the five services once per vehicle, all on one domain, or one process per
vehicle (--vehicle-processes); every vehicle's flight in lockstep equals the in-process one bit
for bit, on Fast DDS, Cyclone DDS and mixed, and through Fast DDS's Discovery Server. The circle
swap of 8 vehicles flies in real time with one process per vehicle."""
import json
import os
import pathlib
import re
import subprocess
import sys
import tempfile
import unittest

from blf_testing import BIN, ROOT, alive, dds_env, fresh_domain, inprocess_reference, rows

SCENARIO = ROOT / "deploy" / "scenarios" / "circle_swap_4.yaml"
SETS = ["duration_s=12"]  # they meet at 2-5 s and settle by 9 s: enough to compare bits
DEPLOYMENTS = {
    "fastdds": ["--vendor", "fastdds"],
    "cyclonedds": ["--vendor", "cyclonedds"],
    "mixed": ["--vendor", "fastdds", "--vendor-of", "plant_sim=cyclonedds",
              "--vendor-of", "perception=cyclonedds"],
    # Fast DDS's Discovery Server instead of the unicast peers (docs/dds.md).
    "discovery_server": ["--vendor", "fastdds", "--discovery-server"],
}


def launch(out, *extra, timeout=400, env=None, scenario=SCENARIO):
    cmd = [sys.executable, str(ROOT / "deploy" / "launch.py"), str(scenario), "--out", str(out),
           "--domain", str(fresh_domain()), "--bin-dir", str(BIN), "--quiet", *extra]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    return r.returncode, r.stdout + r.stderr


class LockstepFleet(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="blf_fleet_")
        cls.ref = inprocess_reference(SCENARIO, pathlib.Path(cls.tmp.name) / "inprocess", *SETS)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def fly(self, deployment, sets=SETS):
        """`sets` other than SETS: against an in-process flight of its own."""
        out = pathlib.Path(self.tmp.name) / deployment
        ref = self.ref if sets == SETS else inprocess_reference(
            SCENARIO, pathlib.Path(self.tmp.name) / f"inprocess_{deployment}", *sets)
        rc, log = launch(out, *DEPLOYMENTS[deployment], *[x for kv in sets for x in ("--set", kv)])
        self.assertEqual(rc, 0, log)
        pids = [int(p) for p in re.findall(r"\(pid (\d+),", log)]
        self.assertEqual(len(pids), 20, log)  # five services for each of four vehicles
        pids += [int(p) for p in re.findall(r"ready \(pid (\d+)\)", log)]  # the helpers
        for pid in pids:
            self.assertFalse(alive(pid), f"pid {pid} left running\n{log}")
        fleet = json.loads((out / "metrics.json").read_text())
        self.assertEqual(sorted(fleet["vehicles"]), ["1", "3", "5", "7"])
        self.assertEqual(len(fleet["pairs"]), 6)
        self.assertEqual(fleet["pair_violation_steps"], 0)
        for p in fleet["pairs"]:
            self.assertGreater(p["min_distance_m"], p["safety_radius_m"], p)
        for vid, v in fleet["vehicles"].items():
            self.assertFalse(v["diverged"], (vid, v))
            self.assertEqual(v["safety_violations"], 0, vid)
            # Bitwise: every column the plant writes, at every row, as the in-process flight.
            got = rows(out / f"v{vid}" / "trajectory.csv")
            want = rows(ref / f"trajectory_v{vid}.csv")
            cols = list(got[0].keys())
            self.assertEqual(len(got), len(want))
            differ = sum(1 for a, b in zip(got, want) if [a[c] for c in cols] != [b[c] for c in cols])
            self.assertEqual(differ, 0, f"vehicle {vid}: {differ} rows differ from in-process")

    def test_fastdds(self):
        self.fly("fastdds")

    def test_cyclonedds(self):
        self.fly("cyclonedds")

    def test_mixed(self):
        self.fly("mixed")

    def test_vehicle_processes_mixed(self):
        # One process per vehicle (blf_vehicle), vehicles 3 and 7 on Fast DDS, 1 and 5 on Cyclone.
        out = pathlib.Path(self.tmp.name) / "vehicle_processes"
        rc, log = launch(out, "--vehicle-processes", "--vendor", "cyclonedds", "--vehicle-vendor",
                         "3=fastdds", "--vehicle-vendor", "7=fastdds",
                         *[x for kv in SETS for x in ("--set", kv)])
        self.assertEqual(rc, 0, log)
        pids = [int(p) for p in re.findall(r"\(pid (\d+),", log)]
        self.assertEqual(len(pids), 4, log)  # one process per vehicle
        for pid in pids:
            self.assertFalse(alive(pid), f"pid {pid} left running\n{log}")
        fleet = json.loads((out / "metrics.json").read_text())
        self.assertEqual(fleet["vendors"], {"1": "cyclonedds", "3": "fastdds", "5": "cyclonedds",
                                            "7": "fastdds"})
        self.assertEqual(len(fleet["pairs"]), 6)
        self.assertEqual(fleet["pair_violation_steps"], 0)
        for vid in ("1", "3", "5", "7"):
            got = (out / f"v{vid}" / "trajectory.csv").read_bytes()
            self.assertEqual(got, (self.ref / f"trajectory_v{vid}.csv").read_bytes(),
                             f"vehicle {vid} differs from in-process")

    def test_fastdds_discovery_server(self):
        self.fly("discovery_server", sets=["duration_s=4"])  # (they meet at 2-5 s: shorter)
        out = pathlib.Path(self.tmp.name) / "discovery_server"
        # The server listened on loopback at the flight's port, and every service was its client.
        server_log = (out / "v1" / "fast-discovery-server.log").read_text()
        client = (out / "dds" / "fastdds_discovery_client.xml").read_text()
        port = re.search(r"UDPv4:\[127\.0\.0\.1\]:(\d+)", server_log).group(1)
        self.assertIn(f"<port>{port}</port>", client)
        self.assertIn("<discoveryProtocol>CLIENT</discoveryProtocol>", client)
        self.assertNotIn("initialPeersList", client)


class RealTimeVehicleProcesses(unittest.TestCase):
    """The circle swap of the acceptance in real time: 8 vehicles, one process each
    (blf_vehicle), through 4 shared obstacles, on Cyclone DDS (docs/multi_vehicle.md)."""

    def test_circle_swap_8(self):
        with tempfile.TemporaryDirectory(prefix="blf_fleet_rt_") as tmp:
            out = pathlib.Path(tmp)
            rc, log = launch(out, "--vehicle-processes", "--vendor", "cyclonedds", "--mode",
                             "realtime", timeout=300,
                             scenario=ROOT / "deploy" / "scenarios" / "circle_swap_8.yaml")
            self.assertEqual(rc, 0, log)
            for pid in [int(p) for p in re.findall(r"\(pid (\d+),", log)]:
                self.assertFalse(alive(pid), f"pid {pid} left running\n{log}")
            fleet = json.loads((out / "metrics.json").read_text())
            self.assertEqual(len(fleet["pairs"]), 28)
            self.assertEqual(fleet["pair_violation_steps"], 0)
            for p in fleet["pairs"]:
                self.assertGreater(p["min_distance_m"], p["safety_radius_m"], p)
            for vid in range(1, 9):
                m = json.loads((out / f"v{vid}" / "metrics.json").read_text())
                self.assertEqual(m["mode"], "realtime")
                self.assertFalse(m["diverged"], (vid, m["diverged_reason"]))
                self.assertEqual(m["safety_violations"], 0, vid)  # shared obstacles and the others
                self.assertLessEqual(m["final_position_error_m"], 0.3, vid)  # its goal tolerance
                # Real time held: at most 5 % of the 40 001 plant steps late.
                self.assertLess(m["loop"]["missed_deadlines"], 2000, (vid, m["loop"]))
                print(f"vehicle {vid}: final error {m['final_position_error_m']:.3f} m, "
                      f"{m['loop']}, {m['peer_states_received']} states of the others")
            print("closest pair:", min(p["min_distance_m"] for p in fleet["pairs"]))


class VehicleProcessRefusals(unittest.TestCase):
    def test_what_one_process_per_vehicle_does_not_do_is_exit_2(self):
        tmp = tempfile.TemporaryDirectory(prefix="blf_fleet_refuse_")
        self.addCleanup(tmp.cleanup)
        cases = [(["--vehicle-processes", "--record"], "not with one process per vehicle"),
                 (["--vehicle-processes", "--vehicle-vendor", "9=fastdds"], "no vehicle 9"),
                 (["--vehicle-vendor", "3=fastdds"], "needs --vehicle-processes")]
        for extra, words in cases:
            rc, log = launch(pathlib.Path(tmp.name), *extra, timeout=60)
            self.assertEqual(rc, 2, (extra, log))
            self.assertIn(words, log, extra)
            self.assertNotIn("(pid ", log)
        rc, log = launch(pathlib.Path(tmp.name), "--vehicle-processes", timeout=60,
                         scenario=ROOT / "deploy" / "scenarios" / "s1_stationary.yaml")
        self.assertEqual(rc, 2, log)
        self.assertIn("needs a scenario with vehicles:", log)


class DiscoveryServer(unittest.TestCase):
    """--discovery-server: the services find each other through the server or not at all."""

    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="blf_discovery_server_")
        self.addCleanup(self.tmp.cleanup)

    def test_without_a_working_server_nothing_is_discovered(self):
        # A stand-in that says it runs and serves nobody: no unicast peers are left to fall
        # back on, so the vehicles' services never match and the launch fails, naming it.
        fake = pathlib.Path(self.tmp.name) / "bin" / "fast-discovery-server"
        fake.parent.mkdir()
        fake.write_text("#!/bin/sh\necho '### Server is running ###'\nexec sleep 60\n")
        fake.chmod(0o755)
        env = dict(os.environ, PATH=f"{fake.parent}:{os.environ['PATH']}")
        rc, log = launch(pathlib.Path(self.tmp.name) / "out", "--vendor", "fastdds",
                         "--discovery-server", "--input-timeout", "4", "--ready-timeout", "8",
                         timeout=120, env=env)
        self.assertNotEqual(rc, 0, log)
        self.assertRegex(log, r"waiting for (every reader and writer to match|services to be "
                              r"ready)", log)
        server = int(re.search(r"fast-discovery-server ready \(pid (\d+)\)", log).group(1))
        for pid in [server] + [int(p) for p in re.findall(r"\(pid (\d+),", log)]:
            self.assertFalse(alive(pid), f"pid {pid} left running\n{log}")

    def test_refused_with_a_cyclone_dds_service(self):
        for extra in (["--vendor", "cyclonedds"], DEPLOYMENTS["mixed"]):
            rc, log = launch(pathlib.Path(self.tmp.name) / "out", *extra, "--discovery-server",
                             timeout=60)
            self.assertEqual(rc, 2, log)
            self.assertIn("serves Fast DDS participants only", log)
            self.assertNotIn("(pid ", log)  # nothing was started


class FleetServices(unittest.TestCase):
    def test_a_service_flies_a_vehicle_of_the_scenario(self):
        r = subprocess.run([str(BIN / "plant_sim"), "--scenario", str(SCENARIO), "--vehicle-id",
                            "2", "--domain", str(fresh_domain())],
                           capture_output=True, text=True, timeout=30, env=dds_env())
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("--vehicle-id 2: not in the scenario's vehicles: (1, 3, 5, 7)",
                      r.stdout + r.stderr)

    def test_security_lets_the_peers_readers_read_the_others(self):
        sys.path.insert(0, str(ROOT / "deploy"))
        import security_policy
        grants = security_policy.enclaves()
        for node in ("perception", "plant_sim"):  # peers= of VehicleState (idl/blf_msgs.idl)
            self.assertIn("VehicleState", grants[node][1], node)
        self.assertNotIn("VehicleState", grants["mixer"][1])
        self.assertEqual(grants["perception"][0].count("VehicleState"), 0)  # reads, not writes

    def test_process_faults_are_refused_with_vehicles(self):
        tmp = tempfile.TemporaryDirectory(prefix="blf_fleet_kill_")
        self.addCleanup(tmp.cleanup)
        r = subprocess.run([sys.executable, str(ROOT / "deploy" / "launch.py"), str(SCENARIO),
                            "--out", tmp.name, "--domain",
                            str(fresh_domain()), "--bin-dir", str(BIN), "--kill", "mixer:1"],
                           capture_output=True, text=True, timeout=60)
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("--kill, --restart and --stop are not supported with vehicles:", r.stdout)
        self.assertNotIn("(pid ", r.stdout)  # nothing was started

    def test_validate_names_the_vehicles(self):
        r = subprocess.run([str(BIN / "plant_sim"), "--scenario", str(SCENARIO), "--validate"],
                           capture_output=True, text=True, timeout=30, env=dds_env())
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("vehicles: 1,3,5,7", r.stdout)


if __name__ == "__main__":
    unittest.main()
