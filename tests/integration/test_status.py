"""ServiceStatus as the flight's control plane: blf_status follows it, the launcher reads it for
readiness and progress, and plant_sim refuses peers that resolved another scenario."""
import json
import pathlib
import signal
import subprocess
import sys
import tempfile
import time
import unittest

from blf_testing import BIN, ROOT, SERVICES, alive, dds_env, fresh_domain

S1 = ROOT / "deploy" / "scenarios" / "s1_stationary.yaml"


def service(name, domain, out, *extra, vendor="cyclonedds"):
    return subprocess.Popen(
        [str(BIN / name), "--scenario", str(S1), "--domain", str(domain), "--out", str(out),
         "--vendor", vendor, "--input-timeout", "10", *extra],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=dds_env())


def stop(procs):
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    for p in procs:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


class Status(unittest.TestCase):
    def test_blf_status_follows_every_service_through_a_run(self):
        domain = fresh_domain()
        with tempfile.TemporaryDirectory(prefix="blf_status_") as tmp:
            mon = subprocess.Popen([str(BIN / "blf_status"), "--domain", str(domain), "--vendor",
                                    "fastdds", "--until-finished"],
                                   stdout=subprocess.PIPE, text=True, env=dds_env())
            procs = [service(n, domain, tmp, "--set", "duration_s=1", vendor="fastdds")
                     for n in SERVICES]
            try:
                out, _ = mon.communicate(timeout=60)
            finally:
                stop(procs + [mon])
            lines = [json.loads(l) for l in out.splitlines() if l.strip()]
            self.assertEqual(lines[0], {"monitor": "started"})
            states = {}
            for st in lines[1:]:
                states.setdefault(st["service"], []).append(st["state"])
            self.assertEqual(set(states), set(SERVICES), out)
            # The clock goes from READY to RUNNING at once (it is ready last, when every peer is),
            # and ServiceStatus keeps the last sample only (docs/qos.md): a monitor that matched
            # the plant's writer late sees it running. Every other service waits in READY.
            for name, seen in states.items():
                self.assertIn("running" if name == "plant_sim" else "ready", seen, name)
            self.assertEqual(states["plant_sim"][-1], "finished")
            self.assertIn("running", states["plant_sim"])
            last = [st for st in lines[1:] if st["service"] == "plant_sim"][-1]
            self.assertEqual(last["run_duration_s"], 1.0)
            self.assertEqual({st["vendor"] for st in lines[1:]}, {"fastdds"})
            self.assertEqual(mon.returncode, 0)  # --until-finished: it ended by itself

    def test_plant_refuses_a_peer_that_resolved_another_scenario(self):
        domain = fresh_domain()
        with tempfile.TemporaryDirectory(prefix="blf_digest_") as tmp:
            expect = "--expect", "plant_sim,mixer"
            plant = service("plant_sim", domain, tmp, "--set", "duration_s=1", *expect)
            mixer = service("mixer", domain, tmp, "--set", "duration_s=2", *expect)
            try:
                out, _ = plant.communicate(timeout=30)
            finally:
                stop([plant, mixer])
            self.assertEqual(plant.returncode, 1, out)
            self.assertIn("mixer flies another scenario", out)
            self.assertFalse(alive(mixer.pid))


class LauncherReadsStatus(unittest.TestCase):
    def test_progress_comes_from_the_plant_heartbeat(self):
        with tempfile.TemporaryDirectory(prefix="blf_progress_") as tmp:
            r = subprocess.run(
                [sys.executable, str(ROOT / "deploy" / "launch.py"), str(S1), "--out", tmp,
                 "--domain", str(fresh_domain()), "--bin-dir", str(BIN), "--mode", "realtime",
                 "--set", "duration_s=3"], capture_output=True, text=True, timeout=120)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            shown = [l for l in r.stdout.splitlines() if l.startswith("launch: t = ")]
            # The plant's 1 Hz heartbeat over a 3 s real-time run: at least two, rising.
            self.assertGreaterEqual(len(shown), 2, r.stdout)
            times = [float(l.split()[3]) for l in shown]
            self.assertEqual(times, sorted(times))
            self.assertGreater(times[-1], 0.9)
            self.assertTrue(all(l.endswith("/ 3.0 s") for l in shown), shown)


if __name__ == "__main__":
    unittest.main()
