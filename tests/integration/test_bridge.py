"""blf_bridge through the real processes (docs/bridge.md; 127.0.0.1 only).

Headless Foxglove clients (tests/mcap_check/bridge_check.mjs, on @foxglove/ws-protocol and
@foxglove/omgidl-serialization) connect before a lockstep S1 flight starts and take everything the
bridge streams; every VehicleState payload must be byte for byte the recording's message of the
same log time. A client that stops reading loses frames, never the flight, which stays bitwise the
in-process one. The live page is checked in headless Chromium (live_page_check.mjs)."""
import json
import pathlib
import socket
import subprocess
import sys
import tempfile
import time
import unittest

from blf_testing import (BIN, ROOT, dds_env, end_process, fresh_domain, inprocess_reference,
                         last_json, rows, trajectory_tables)

S1 = ROOT / "deploy" / "scenarios" / "s1_stationary.yaml"
CHECK_DIR = ROOT / "tests" / "mcap_check"
DURATION_S = 3


def free_port():
    """A port nothing listens on now (the bridge binds it a moment later)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def node_script(name, *args):
    """A check script of tests/mcap_check, started now; ended by PID at the latest by cleanup."""
    return subprocess.Popen(["node", str(CHECK_DIR / name), *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def said(p, timeout=60):
    out, err = p.communicate(timeout=timeout)
    got = last_json(out)
    assert got is not None, f"exit {p.returncode}, no JSON on stdout; {err[-2000:]}"
    return p.returncode, got


class Bridge(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not (CHECK_DIR / "node_modules" / "@foxglove" / "ws-protocol").is_dir():
            raise RuntimeError("tests/mcap_check/node_modules is missing: run deploy/setup.sh "
                               "(it runs npm ci --prefix tests/mcap_check)")
        cls.tmp = tempfile.TemporaryDirectory(prefix="blf_bridge_")
        cls.ref = pathlib.Path(cls.tmp.name) / "ref"
        inprocess_reference(S1, cls.ref, f"duration_s={DURATION_S}")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def fly(self, name, port, *extra):
        out = pathlib.Path(self.tmp.name) / name
        r = subprocess.run(
            [sys.executable, str(ROOT / "deploy" / "launch.py"), str(S1), "--out", str(out),
             "--domain", str(fresh_domain()), "--bin-dir", str(BIN), "--quiet", "--bridge",
             str(port), "--set", f"duration_s={DURATION_S}", *map(str, extra)],
            capture_output=True, text=True, timeout=240, env=dds_env())
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn(f"live: http://127.0.0.1:{port}/", r.stdout)
        return out, json.loads((out / "metrics.json").read_text())

    def assert_bitwise(self, out, ref=None):
        self.assertEqual(*trajectory_tables(out, ref or self.ref),
                         "the flight with the bridge differs from in-process")

    def check_stream(self, name, *extra):
        port = free_port()
        out = pathlib.Path(self.tmp.name) / name
        client = node_script("bridge_check.mjs", "--url", f"ws://127.0.0.1:{port}",
                             "--recording", out / "recording.mcap", "--min-messages", 1000)
        self.addCleanup(end_process, client)
        out, m = self.fly(name, port, "--record", "--bridge-opt=--wait-clients=1", *extra)
        rc, got = said(client)
        self.assertEqual(rc, 0, got["errors"])
        self.assertTrue(got["lockstep"])
        # Connected before the flight: every VehicleState of it, each equal to the recording's.
        n = DURATION_S * 1000 + 1
        self.assertEqual(got["topics"]["VehicleState"]["count"], n)
        self.assertEqual(got["compared_with_recording"], n)
        self.assertEqual(got["last_time_ns"], str(DURATION_S * 1_000_000_000))  # the timeline's end
        self.assertEqual(got["live"]["position_m"],
                         [float(rows(out / "trajectory.csv")[-1][k]) for k in ("px_m", "py_m", "pz_m")])
        bridge = m["services"]["bridge"]
        self.assertEqual([c["dropped"] for c in bridge["clients"]], [0])
        self.assert_bitwise(out)
        return m

    def test_fastdds_stream_equals_the_recording(self):
        self.check_stream("fast", "--vendor", "fastdds")

    def test_a_cyclone_bridge_on_a_fastdds_flight(self):
        m = self.check_stream("mixed", "--vendor", "fastdds", "--vendor-of", "bridge=cyclonedds")
        self.assertEqual(m["deployment"]["vendors"]["bridge"], "cyclonedds")

    def test_a_stalled_client_loses_frames_not_the_flight(self):
        port = free_port()
        stalled = node_script("bridge_check.mjs", "--url", f"ws://127.0.0.1:{port}",
                              "--stall-s", 60, "--timeout-s", 60)
        self.addCleanup(end_process, stalled)
        reader = node_script("bridge_check.mjs", "--url", f"ws://127.0.0.1:{port}",
                             "--min-messages", 1000)
        self.addCleanup(end_process, reader)
        out, m = self.fly("stalled", port, "--bridge-opt=--queue=256",
                          "--bridge-opt=--wait-clients=2",
                          "--set", "duration_s=10")  # more than the sockets' buffers hold
        ref10 = inprocess_reference(S1, pathlib.Path(self.tmp.name) / "ref10", "duration_s=10")
        self.assert_bitwise(out, ref10)
        rc, got = said(reader)
        self.assertEqual(rc, 0, got["errors"])
        end_process(stalled)
        clients = m["services"]["bridge"]["clients"]
        self.assertEqual(len(clients), 2, clients)
        # One kept up; the other's queue overflowed, oldest first, while the flight went on.
        self.assertEqual(sorted(c["dropped"] == 0 for c in clients), [False, True], clients)
        self.assertGreater(max(c["dropped"] for c in clients), 1000, clients)

    def test_live_page_shows_the_flight_in_chromium(self):
        port = free_port()
        shot = pathlib.Path(self.tmp.name) / "live.png"
        page = node_script("live_page_check.mjs", "--url", f"http://127.0.0.1:{port}/",
                           "--screenshot", shot, "--min-messages", 20, "--wait-final",
                           "--timeout-s", 120)
        self.addCleanup(end_process, page)
        out, m = self.fly("page", port, "--bridge-linger", 15)
        rc, got = said(page, timeout=120)
        self.assertEqual(rc, 0, got)
        # The page retries until the bridge listens; nothing else may go wrong.
        self.assertEqual([e for e in got["console_errors"] if "ERR_CONNECTION_REFUSED" not in e],
                         [])
        self.assertEqual(got["blocked_requests"], [])
        self.assertGreater(shot.stat().st_size, 10_000)
        # What the page shows is the flight's final state, as the plant logged it.
        last = rows(out / "trajectory.csv")[-1]
        shown = got["shown"]
        self.assertAlmostEqual(shown["sim_time_s"], DURATION_S, places=2)
        for i, k in enumerate(("px_m", "py_m", "pz_m")):
            self.assertAlmostEqual(shown["position_m"][i], float(last[k]), delta=0.0005)
        self.assertEqual(shown["services"]["plant_sim"], "finished")
        # Each obstacle's clearance ||p - x_o,i|| - R_i, from the plant's own columns and the
        # R_i(t) position_control used (constant in S1: the scenario's radii).
        obstacles = {o["id"]: o for o in got["last"]["obstacles"]}
        for oid, clearance in shown["obstacles"].items():
            o = obstacles[int(oid)]
            j = list(obstacles).index(int(oid)) + 1
            centre = [float(last[f"obs{j}_{a}_m"]) for a in "xyz"]
            d = sum((float(last[k]) - c) ** 2 for k, c in zip(("px_m", "py_m", "pz_m"), centre))
            self.assertAlmostEqual(clearance, d ** 0.5 - o["radius_m"], delta=0.0005)
        self.assertAlmostEqual(shown["min_clearance_m"], min(shown["obstacles"].values()),
                               delta=0.0005)
        self.assert_bitwise(out)

    def test_nobody_watching_means_no_reader(self):
        """Without a client the bridge reads nothing of the flight: no DDS reader, no cost. A
        client of VehicleState alone gets that one reader."""
        out, m = self.fly("idle", free_port())
        bridge = m["services"]["bridge"]
        self.assertEqual(bridge["readers"], [])
        self.assertEqual(sum(bridge["received"].values()), 0)
        port = free_port()
        client = node_script("bridge_check.mjs", "--url", f"ws://127.0.0.1:{port}", "--topics",
                             "VehicleState", "--min-messages", 1000)
        self.addCleanup(end_process, client)
        out, m = self.fly("one_topic", port, "--bridge-opt=--wait-clients=1")
        rc, got = said(client)
        self.assertEqual(rc, 0, got["errors"])
        self.assertEqual(m["services"]["bridge"]["readers"], ["VehicleState"])
        self.assertEqual(list(got["topics"]), ["VehicleState"])
        self.assertEqual(got["topics"]["VehicleState"]["count"], DURATION_S * 1000 + 1)

    def test_a_port_in_use_is_a_clear_error(self):
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            s.listen()
            port = s.getsockname()[1]
            r = subprocess.run(
                [sys.executable, str(ROOT / "deploy" / "launch.py"), str(S1), "--out",
                 str(pathlib.Path(self.tmp.name) / "busy"), "--domain", str(fresh_domain()),
                 "--bin-dir", str(BIN), "--quiet", "--bridge", str(port)],
                capture_output=True, text=True, timeout=120, env=dds_env())
        self.assertEqual(r.returncode, 4, r.stdout + r.stderr)
        self.assertIn(f"cannot listen on 127.0.0.1:{port}", r.stdout)
        r = subprocess.run([sys.executable, str(ROOT / "deploy" / "launch.py"), str(S1),
                            "--bridge", "70000"], capture_output=True, text=True, timeout=60)
        self.assertEqual(r.returncode, 2)
        self.assertIn("--bridge 70000: expected a TCP port", r.stderr)


if __name__ == "__main__":
    unittest.main()
