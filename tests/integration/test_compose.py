"""deploy/compose.py: one container per service of the manifest (idl/blf_msgs.idl), each told
the whole flight; docker-compose (when installed) accepts the file without an engine."""
import shutil
import subprocess
import sys
import tempfile
import unittest

import yaml

from blf_testing import ROOT, SERVICES


def generate(*args):
    r = subprocess.run([sys.executable, str(ROOT / "deploy" / "compose.py"), *args],
                       capture_output=True, text=True, check=True)
    return r.stdout


class Compose(unittest.TestCase):
    def test_one_container_per_service_of_the_manifest(self):
        doc = yaml.safe_load(generate())
        self.assertEqual(list(doc["services"]), SERVICES)
        for name, svc in doc["services"].items():
            cmd = svc["command"]
            self.assertEqual(cmd[0], name)
            self.assertEqual(cmd[cmd.index("--expect") + 1], ",".join(SERVICES))
            self.assertEqual(svc["network_mode"], "host")  # loopback pinning holds

    def test_record_adds_the_recorder_and_tells_the_others(self):
        doc = yaml.safe_load(generate("--record", "--mode", "realtime"))
        self.assertEqual(list(doc["services"]), SERVICES + ["recorder"])
        self.assertIn("--recorded", doc["services"]["plant_sim"]["command"])
        self.assertNotIn("--recorded", doc["services"]["recorder"]["command"])
        self.assertIn("realtime", doc["services"]["mixer"]["command"])

    def test_a_when_key_adds_the_nodes_that_fly_on_it(self):
        doc = yaml.safe_load(generate("--when", "estimator.enabled"))
        self.assertIn("state_estimator", doc["services"])
        self.assertEqual(set(doc["services"]), set(SERVICES) | {"state_estimator"})
        self.assertNotIn("state_estimator", yaml.safe_load(generate())["services"])

    def test_one_set_of_services_per_vehicle_and_the_recorder_once(self):
        doc = yaml.safe_load(generate("--vehicles", "1,3,5,7", "--record"))
        want = [f"{n}_v{v}" for v in (1, 3, 5, 7) for n in SERVICES] + ["recorder_v1"]
        self.assertEqual(sorted(doc["services"]), sorted(want))
        cmd = doc["services"]["mixer_v5"]["command"]
        self.assertEqual(cmd[cmd.index("--vehicle-id") + 1], "5")
        self.assertEqual(cmd[cmd.index("--out") + 1], "/out/v5")
        self.assertEqual(list(yaml.safe_load(generate("--vehicles", "1-8"))["services"])[-1],
                         "mixer_v8")
        for bad in ("1", "1,1", "a-3", "1-17"):
            r = subprocess.run([sys.executable, str(ROOT / "deploy" / "compose.py"),
                                "--vehicles", bad], capture_output=True, text=True)
            self.assertEqual(r.returncode, 2, bad)
            self.assertIn("--vehicles", r.stderr)

    @unittest.skipIf(shutil.which("docker-compose") is None, "docker-compose not installed")
    def test_docker_compose_accepts_it(self):
        with tempfile.NamedTemporaryFile("w", suffix=".yaml") as f:
            f.write(generate("--record"))
            f.flush()
            r = subprocess.run(["docker-compose", "-f", f.name, "config", "-q"],
                               capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stderr)


if __name__ == "__main__":
    unittest.main()
