"""DDS-Security through the real processes (docs/security.md; loopback only).

A keystore from deploy/keystore.sh; secure lockstep flights on each vendor, bitwise the
in-process one while three rogues try to write RotorCommand: one without credentials, one with
perception's valid identity, and one with a mixer identity from another CA. All three are
refused. The launcher refuses secure flights on mixed vendors, and a test checks that the reason
still holds: a Cyclone DDS writer and a Fast DDS reader never complete the handshake."""
import csv
import json
import pathlib
import subprocess
import sys
import tempfile
import time
import unittest

from blf_testing import BIN, ROOT, dds_env, end_process, fresh_domain, last_json, rows

S1 = ROOT / "deploy" / "scenarios" / "s1_stationary.yaml"
KEYSTORE_SH = ROOT / "deploy" / "keystore.sh"
sys.path.insert(0, str(ROOT / "deploy"))
import security_policy  # noqa: E402


def make_keystore(path, *extra):
    return subprocess.run([str(KEYSTORE_SH), str(path), *extra], capture_output=True, text=True,
                          timeout=60)


end = end_process  # every child of a test ends by PID


class Keystore(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="blf_keystore_")
        cls.store = pathlib.Path(cls.tmp.name) / "ks"
        r = make_keystore(cls.store)
        assert r.returncode == 0, r.stderr

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def verify(self, p7s):
        """The signed document inside `p7s`, checked against the keystore's CA."""
        r = subprocess.run(["openssl", "smime", "-verify", "-in", str(p7s), "-CAfile",
                            str(self.store / "public" / "ca.cert.pem")],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        return r.stdout

    def test_layout_is_sros2_like_and_every_document_is_signed_by_the_ca(self):
        self.assertTrue((self.store / "private" / "ca.key.pem").is_file())
        self.assertIn("<allow_unauthenticated_participants>false",
                      self.verify(self.store / "enclaves" / "governance.p7s"))
        for name in security_policy.enclaves():
            d = self.store / "enclaves" / name
            for f in ("cert.pem", "key.pem", "identity_ca.cert.pem", "permissions_ca.cert.pem",
                      "governance.p7s", "permissions.p7s"):
                self.assertTrue((d / f).is_file(), f"{name}/{f}")
            # The permissions name the certificate's own subject.
            subject = subprocess.run(
                ["openssl", "x509", "-in", str(d / "cert.pem"), "-noout", "-subject", "-nameopt",
                 "RFC2253"], capture_output=True, text=True, check=True).stdout
            self.assertEqual(subject.strip(), f"subject={security_policy.subject(name)}")
            self.assertIn(f"<subject_name>{security_policy.subject(name)}</subject_name>",
                          self.verify(d / "permissions.p7s"))
            r = subprocess.run(["openssl", "verify", "-CAfile", str(d / "identity_ca.cert.pem"),
                                str(d / "cert.pem")], capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stderr)

    def test_only_the_topology_writer_may_publish_a_control_topic(self):
        grants = security_policy.enclaves()
        made = {d.name for d in (self.store / "enclaves").iterdir() if d.is_dir()}
        self.assertEqual(made, set(grants))  # what the keystore holds is what is checked here
        for topic, writer in (("RotorCommand", "mixer"), ("VehicleState", "plant_sim"),
                              ("ThrustTorque", "attitude_control"),
                              ("AttitudeSetpoint", "position_control"),
                              ("NavigationGoal", "plant_sim")):
            writers = sorted(n for n, (pub, _) in grants.items() if topic in pub)
            self.assertEqual(writers, [writer], topic)
        # The tools that write flight topics come only with --tools (a bench keystore).
        self.assertNotIn("blf_rec", grants)
        self.assertIn("RotorCommand", security_policy.enclaves(tools=True)["blf_rec"][0])
        pub, sub = grants["recorder"]
        self.assertEqual(pub, ["ServiceStatus"])  # its heartbeat only
        self.assertEqual(sorted(sub), sorted(security_policy.TOPICS))
        text = self.verify(self.store / "enclaves" / "mixer" / "permissions.p7s")
        publish = text.split("<publish>")[1].split("</publish>")[0]
        self.assertIn("<topic>RotorCommand</topic>", publish)
        self.assertNotIn("VehicleState", publish)
        self.assertIn("<default>DENY</default>", text)

    def test_protection_follows_the_governance_table(self):
        gov = self.verify(self.store / "enclaves" / "governance.p7s")
        rule = gov.split("<topic_expression>NavigationGoal</topic_expression>")[1]
        rule = rule.split("</topic_rule>")[0]
        self.assertIn("<data_protection_kind>ENCRYPT</data_protection_kind>", rule)
        rule = gov.split("<topic_expression>RotorCommand</topic_expression>")[1]
        rule = rule.split("</topic_rule>")[0]
        self.assertIn("<metadata_protection_kind>SIGN</metadata_protection_kind>", rule)
        self.assertIn("<data_protection_kind>NONE</data_protection_kind>", rule)

    def test_bad_use_is_exit_2_and_an_existing_keystore_is_kept(self):
        before = (self.store / "public" / "ca.cert.pem").read_bytes()
        r = make_keystore(self.store)
        self.assertEqual(r.returncode, 2)
        self.assertIn("exists; pass --force", r.stderr)
        self.assertEqual((self.store / "public" / "ca.cert.pem").read_bytes(), before)
        r = make_keystore(self.store, "--force", "--protection", "RotorCommand=LOUD")
        self.assertEqual(r.returncode, 2)  # and the keystore it was to replace is still there
        self.assertEqual((self.store / "public" / "ca.cert.pem").read_bytes(), before)
        with tempfile.TemporaryDirectory() as t:
            r = make_keystore(pathlib.Path(t) / "ks", "--protection", "RotorCommand=LOUD")
            self.assertEqual(r.returncode, 2)
            self.assertIn("--protection RotorCommand=LOUD", r.stderr)
            self.assertFalse((pathlib.Path(t) / "ks").exists())
            self.assertEqual(list(pathlib.Path(t).iterdir()), [])  # no half keystore left


class SecureFlight(unittest.TestCase):
    """One secure lockstep flight per vendor, with three rogues writing NaN rotor commands."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="blf_secure_")
        root = pathlib.Path(cls.tmp.name)
        cls.store, cls.foreign = root / "ks", root / "foreign"
        for s in (cls.store, cls.foreign):
            r = make_keystore(s)
            assert r.returncode == 0, r.stderr
        cls.ref = root / "ref"
        subprocess.run([str(BIN / "blf_inprocess"), str(S1), "--out", str(cls.ref), "--set",
                        "duration_s=3"], check=True, capture_output=True)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def rogue(self, vendor, domain, enclave):
        env = dds_env()
        if enclave is not None:
            env["BLF_SECURITY_ENCLAVE"] = str(enclave)
        # Bounded: 5000 samples at 500 Hz (10 s) at most; ended by PID once the flight is over.
        p = subprocess.Popen([str(BIN / "blf_rogue"), "--vendor", vendor, "--domain", str(domain),
                              "--mode", "lockstep", "--topic", "RotorCommand", "--kind", "nan",
                              "--count", "5000", "--rate-hz", "500"],
                             env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.addCleanup(end, p)
        return p

    def fly(self, vendor, *extra):
        domain = fresh_domain()
        rogues = {
            "no credentials": self.rogue(vendor, domain, None),
            "perception's identity": self.rogue(vendor, domain,
                                                self.store / "enclaves" / "perception"),
            "another CA's mixer": self.rogue(vendor, domain, self.foreign / "enclaves" / "mixer"),
        }
        time.sleep(0.5)  # the rogues are on the domain before the flight
        out = pathlib.Path(self.tmp.name) / f"fly_{vendor}"
        r = subprocess.run(
            [sys.executable, str(ROOT / "deploy" / "launch.py"), str(S1), "--out", str(out),
             "--domain", str(domain), "--bin-dir", str(BIN), "--quiet", "--vendor", vendor,
             "--secure", str(self.store), "--set", "duration_s=3", *extra],
            capture_output=True, text=True, timeout=240)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        said = {}
        for name, p in rogues.items():
            end(p)
            said[name] = last_json(p.stdout.read())
            self.assertIsNotNone(said[name],
                                 f"{name}: exit {p.returncode}, no summary; {p.stderr.read()}")
        return json.loads((out / "metrics.json").read_text()), out, said, rogues

    def check(self, vendor, *extra):
        m, out, said, rogues = self.fly(vendor, *extra)
        self.assertEqual(m["security"]["keystore"], str(self.store))
        with open(out / "trajectory.csv") as f:
            cols = next(csv.reader(f))  # the plant's columns (in process adds the controller's)
        got = [[r[c] for c in cols] for r in rows(out / "trajectory.csv")]
        want = [[r[c] for c in cols] for r in rows(self.ref / "trajectory.csv")]
        self.assertEqual(len(got), len(want))
        self.assertEqual(sum(a != b for a, b in zip(got, want)), 0, "rows differ from in-process")
        # Nothing of theirs reached any reader: no sample to refuse, no second writer.
        self.assertEqual(m["rejected_samples"], {})
        for name, stats in m["services"].items():
            self.assertEqual(stats["unexpected_writers"], {}, name)
        # The two strangers wrote all through the flight, and no reader ever matched them (the
        # most readers they reached, sampled at each write; RogueWriters, unsecured, reach some).
        for name in ("no credentials", "another CA's mixer"):
            self.assertGreater(said[name]["written"], 0, name)
            self.assertEqual(said[name]["matched_readers_max"], 0, name)
        # The insider's own middleware refused the writer its permissions do not grant.
        self.assertEqual(rogues["perception's identity"].returncode, 3)
        self.assertIn("RotorCommand", said["perception's identity"]["refused"])
        return m, out

    def test_fastdds_refuses_every_rogue_and_flies_bitwise(self):
        m, out = self.check("fastdds")
        # Fast DDS reports each participant it refused; the plant logs and counts them.
        self.assertGreaterEqual(m["security"]["refused_participants"]["plant_sim"], 1, m["security"])
        self.assertRegex((out / "plant_sim.log").read_text(),
                         r"participant [0-9a-f]{24}\.[0-9a-f]{8} failed authentication")

    def test_cyclonedds_refuses_every_rogue_and_records_the_flight(self):
        m, out = self.check("cyclonedds", "--record")
        # Cyclone DDS 0.10 reports no authentication status: None, not 0.
        self.assertIsNone(m["security"]["refused_participants"]["plant_sim"])
        # The recorder's enclave reads everything.
        self.assertEqual(m["deployment"]["lost"], {})
        rec = json.loads((out / "recorder.json").read_text())
        self.assertEqual(rec["missing"], 0, rec)
        # Every stream from its one writer, all of it: 3 s of VehicleState at 1 kHz.
        writers = rec["topics"]["VehicleState"]["writers"]
        self.assertEqual(len(writers), 1, writers)
        self.assertGreaterEqual(next(iter(writers.values()))["received"], 3000)
        self.assertEqual(len(rec["topics"]["RotorCommand"]["writers"]), 1)


class Sockets(unittest.TestCase):
    """No socket of a flight is bound outside loopback (docs/dds.md, "Sockets"): `ss -tulpn`
    read mid-flight lists only 127.0.0.1 and ::1 for every process of the flight. Cyclone DDS
    would bind 0.0.0.0 by itself; the seam pins its binds to the configured interface."""

    def flight_sockets(self, vendor):
        domain = fresh_domain()
        out = tempfile.TemporaryDirectory(prefix="blf_sockets_")
        self.addCleanup(out.cleanup)
        launcher = subprocess.Popen(
            [sys.executable, str(ROOT / "deploy" / "launch.py"), str(S1), "--out", out.name,
             "--domain", str(domain), "--bin-dir", str(BIN), "--quiet", "--vendor", vendor,
             "--mode", "realtime", "--set", "duration_s=6", "--record"],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.addCleanup(end, launcher)
        found, pids = [], set()
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and launcher.poll() is None:
            time.sleep(0.5)
            kids = set()
            for task in pathlib.Path(f"/proc/{launcher.pid}/task").glob("*/children"):
                kids |= {int(x) for x in task.read_text().split()}
            ss = subprocess.run(["ss", "-H", "-tulpn"], capture_output=True, text=True,
                                check=True).stdout.splitlines()
            found = [line.split() for line in ss if any(f"pid={k}," in line for k in kids)]
            with_sockets = {k for k in kids if any(f"pid={k}," in line for line in ss)}
            if len(kids) >= 7 and with_sockets == kids:  # five services, recorder, blf_status
                pids = kids
                break
        end(launcher)
        self.assertTrue(pids, "the flight's processes never all had sockets")
        return found

    def check(self, vendor):
        found = self.flight_sockets(vendor)
        addresses = [f[4].rsplit(":", 1)[0] for f in found]
        self.assertGreaterEqual(len(addresses), 14, found)  # two or more per process
        outside = [f for f, a in zip(found, addresses) if a not in ("127.0.0.1", "[::1]")]
        self.assertEqual(outside, [], f"{vendor}: sockets bound outside loopback")

    def test_fastdds_binds_only_loopback(self):
        self.check("fastdds")

    def test_cyclonedds_binds_only_loopback(self):
        self.check("cyclonedds")


class MixedVendors(unittest.TestCase):
    def test_launcher_refuses_a_secure_flight_on_both_vendors(self):
        r = subprocess.run([sys.executable, str(ROOT / "deploy" / "launch.py"), str(S1),
                            "--secure", "/nonexistent", "--vendor-of", "mixer=cyclonedds"],
                           capture_output=True, text=True, timeout=30)
        self.assertEqual(r.returncode, 2)
        self.assertIn("do not authenticate each other", r.stderr)

    def test_a_cyclone_writer_and_a_fastdds_reader_still_never_authenticate(self):
        """The reason of the refusal (Fast-DDS #3802, cyclonedds #1547). Beside it, the same
        writer and reader on one vendor as a control. If the cross-vendor pair starts to
        deliver, the refusal in deploy/launch.py (MIXED_SECURE_REASON) can go."""
        with tempfile.TemporaryDirectory(prefix="blf_mixed_") as t:
            store = pathlib.Path(t) / "ks"
            self.assertEqual(make_keystore(store, "--tools").returncode, 0)  # blf_rec's writes
            delivered = {}
            for writer, reader in (("cyclonedds", "fastdds"), ("cyclonedds", "cyclonedds")):
                domain = fresh_domain()
                env = dds_env()
                env["BLF_SECURITY_ENCLAVE"] = str(store / "enclaves" / "blf_status")
                mon = subprocess.Popen([str(BIN / "blf_status"), "--domain", str(domain),
                                        "--vendor", reader], env=env, stdout=subprocess.PIPE,
                                       stderr=subprocess.DEVNULL, text=True)
                self.addCleanup(end, mon)
                env["BLF_SECURITY_ENCLAVE"] = str(store / "enclaves" / "blf_rec")
                # 6 s of ServiceStatus at 100 Hz: far past the 1 s handshake retries.
                w = subprocess.run([str(BIN / "blf_rogue"), "--vendor", writer, "--domain",
                                    str(domain), "--topic", "ServiceStatus", "--count", "600",
                                    "--rate-hz", "100"], env=env, capture_output=True,
                                   text=True, timeout=60)
                self.assertEqual(w.returncode, 0, w.stderr)
                end(mon)
                delivered[(writer, reader)] = sum('"service"' in line for line in mon.stdout)
            self.assertGreater(delivered[("cyclonedds", "cyclonedds")], 300, delivered)
            self.assertEqual(delivered[("cyclonedds", "fastdds")], 0, delivered)


if __name__ == "__main__":
    unittest.main()
