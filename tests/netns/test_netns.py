"""Packet-level faults, black box (docs/faults.md, "Packet-level faults (network namespaces)").

The plant runs in namespace A, the other four services in namespace B, joined by a veth pair; an
iptables NFQUEUE rule in A hands every UDP packet leaving A's veth to nfq_delay, which holds it
for the configured delay (or drops it). Real packets, real kernel, real DDS: nothing in the
services knows. Needs root (CAP_NET_ADMIN): these tests fail, never skip, without it.
"""
import json
import pathlib
import statistics
import subprocess
import tempfile
import unittest

import netns_harness as nh
from blf_testing import REALTIME_S1_OFF_PATH

ROOT = pathlib.Path(__file__).resolve().parents[2]
S1 = ROOT / "deploy" / "scenarios" / "s1_stationary.yaml"
PROBE_PORT = 47001
PROBE_MATCH = ("-p", "udp", "--dport", str(PROBE_PORT))  # only the probe's packets are queued


class NfqDelay(unittest.TestCase):
    """nfq_delay on its own: numbered UDP datagrams from A to B, one-way times on the shared
    monotonic clock."""

    def test_udp_packets_are_held_for_the_delay(self):
        with tempfile.TemporaryDirectory(prefix="blf_nfq_") as tmp, nh.NetnsPair(tmp) as pair:
            base = nh.udp_probe(pair, 200, port=PROBE_PORT)
            nfq = pair.delay("a", 5.0, match=PROBE_MATCH)
            held = nh.udp_probe(pair, 200, port=PROBE_PORT)
            stats = nfq.stop()
        self.assertEqual(len(base), 200)
        self.assertEqual(len(held), 200)
        # One constant delay keeps the order.
        self.assertEqual([g[0] for g in held], list(range(200)))
        one_way = lambda got: sorted((r - s) * 1e-6 for _, s, r in got)  # noqa: E731
        b, d = one_way(base), one_way(held)
        print(f"one-way UDP A->B: median {statistics.median(b):.3f} ms without nfq_delay, "
              f"{statistics.median(d):.3f} ms with 5 ms (min {d[0]:.3f}, max {d[-1]:.3f}); "
              f"nfq hold p50 {stats['hold_ms']['p50']:.3f} ms")
        # No packet overtakes its hold; the median is the delay plus the queue's round trip
        # (NFQUEUE to userspace and back: 50-150 us here).
        self.assertGreaterEqual(d[0], 5.0)
        self.assertAlmostEqual(statistics.median(d) - statistics.median(b), 5.0, delta=0.5)
        self.assertEqual(stats["packets"], 200)
        self.assertEqual(stats["accepted"], 200)
        self.assertEqual(stats["dropped"], 0)
        self.assertGreaterEqual(stats["hold_ms"]["min"], 5.0)
        self.assertLess(stats["hold_ms"]["p50"], 5.5)
        # Never early in sum either. No upper bound on the sum: one scheduling stall (a 51 ms one
        # was seen in CI) holds every packet queued behind it, so the tail is the machine's.
        self.assertGreaterEqual(stats["hold_ms"]["total_s"], 200 * 5.0e-3)
        self.assertEqual(stats["stopped_by"], "SIGTERM")

    def test_seeded_loss_drops_the_same_packets(self):
        runs = []
        with tempfile.TemporaryDirectory(prefix="blf_nfq_") as tmp, nh.NetnsPair(tmp) as pair:
            for seed in (7, 7, 8):
                nfq = pair.delay("a", 0.0, loss=0.3, seed=seed, match=PROBE_MATCH)
                got = nh.udp_probe(pair, 500, period_ms=0.5, port=PROBE_PORT, idle_s=0.5)
                runs.append(({g[0] for g in got}, nfq.stop()))
        for received, stats in runs:
            self.assertEqual(stats["packets"], 500)
            self.assertEqual(stats["accepted"], len(received))
            self.assertEqual(stats["dropped"], 500 - len(received))
            # 150 expected; binomial sd 10.2, so 4 sd either side.
            self.assertGreater(stats["dropped"], 110)
            self.assertLess(stats["dropped"], 190)
        self.assertEqual(runs[0][0], runs[1][0], "the same seed drops the same packets")
        self.assertNotEqual(runs[0][0], runs[2][0], "another seed drops others")


class NetnsGuard(unittest.TestCase):
    def test_veth_profile_is_refused_outside_the_namespaces(self):
        """The Fast DDS guard accepts a veth address only inside an `ip netns` namespace: the
        same profile in the host's namespace is refused before anything touches the network."""
        with tempfile.TemporaryDirectory(prefix="blf_guard_") as tmp, nh.NetnsPair(tmp) as pair:
            r = subprocess.run([str(nh.BIN / "perception"), "--scenario", str(S1), "--mode",
                                "realtime", "--out", tmp, "--domain", str(nh.fresh_domain()),
                                "--vendor", "fastdds"], env=pair.dds_env("a"),
                               capture_output=True, text=True, timeout=30)
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn(f"whitelists '{pair.ip['a']}', not 127.0.0.1 (other addresses only inside "
                      "an `ip netns` namespace)", r.stdout + r.stderr)


    def test_inside_a_namespace_only_its_own_isolated_addresses(self):
        """Inside the namespace the guard still refuses an address that is not one of its
        interfaces', and any address once the namespace has a default route."""
        with tempfile.TemporaryDirectory(prefix="blf_guard_") as tmp, nh.NetnsPair(tmp) as pair:
            def refused(profile, why):
                """perception in namespace a with `profile`'s Fast DDS profile exits 2, why."""
                r = subprocess.run(pair.ns_argv("a", [nh.BIN / "perception", "--scenario", S1,
                                                      "--mode", "realtime", "--out", tmp,
                                                      "--domain", nh.fresh_domain(), "--vendor",
                                                      "fastdds"]),
                                   env=pair.dds_env(profile), capture_output=True, text=True,
                                   timeout=30)
                self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
                self.assertIn(f"whitelists '{pair.ip[profile]}', not 127.0.0.1 ({why})",
                              r.stdout + r.stderr)

            refused("b", "not an address of this namespace's interfaces")  # b's address in a
            pair.ns_run("a", ["ip", "route", "add", "default", "via", pair.ip["b"]])
            refused("a", "this namespace has a default route (off the machine)")


class PacketDelay(unittest.TestCase):
    """S1 in real time (3 s, obstacle 4 off the path), plant_sim in A, the other four services in
    B. Every packet the plant sends (VehicleState above all) leaves A through nfq_delay; what
    comes back (ThrustTorque stays in B, RotorCommand enters A) is not delayed. The chain latency
    the plant measures (VehicleState published -> RotorCommand received, on the monotonic clock
    the namespaces share) must therefore rise by the one-way delay.

    Bounds, from 8 paired runs per vendor on the 2-core dev VM with other work running (load
    3-4.5; docs/faults.md). The rise of the p50 for a 2 ms delay was 1.98-2.08 ms (Cyclone) and
    1.93-2.27 ms (Fast DDS). It is the delay, plus nfq_delay's release lateness (p50 20-45 us;
    no packet is ever held less than the delay), plus the difference between the two runs' own
    transport latency: baseline p50 0.22-0.37 ms (Cyclone), 0.29-0.49 ms (Fast DDS), delayed
    2.24-2.36 and 2.33-2.59 ms. Pairing the extremes of those runs gives 1.84-2.30 ms; the bounds
    are that range widened by about 0.1 ms: 1.75-2.40 ms.

    The loop with 1-2 ms of extra delay between state and actuation is marginal: some runs
    diverge (tilt beyond 89 deg), more often under load. That is a finding (docs/faults.md),
    not this test's subject, so a diverged run is accepted when the plant says so and it
    measured enough samples before it ended."""

    DELAY_MS = 2.0
    MIN_SAMPLES = 300

    def fly(self, pair, out, vendor, delay_ms):
        nfq = pair.delay("a", delay_ms)
        flight = nh.fly(pair, out, S1, domain=nh.fresh_domain(), vendor=vendor,
                        sets=["duration_s=3", REALTIME_S1_OFF_PATH[1]])
        stats = nfq.stop()
        self.assertEqual(flight.failures, [], flight.report())
        m = flight.metrics
        if flight.rc == 1:
            self.assertTrue(m.get("diverged"), flight.report())
            print(f"note: {vendor} with {delay_ms} ms diverged at t = {m['diverged_time_s']} s "
                  f"({m['diverged_reason']})")
        else:
            self.assertEqual(flight.rc, 0, flight.report())
        lat = flight.latency_ms()
        self.assertGreater(lat["count"], self.MIN_SAMPLES, flight.report())
        # VehicleState alone is one packet per plant step; nfq_delay lost none and held each
        # for the delay.
        self.assertGreater(stats["packets"], m["sim_steps"])
        self.assertEqual(stats["dropped"], 0)
        self.assertEqual(stats["verdict_errors"], 0)
        self.assertEqual(stats["recv_enobufs"], 0)
        self.assertEqual(stats["kernel"]["queue_dropped"], 0)
        self.assertGreaterEqual(stats["hold_ms"]["min"], delay_ms)
        return lat, stats

    def check(self, vendor):
        with tempfile.TemporaryDirectory(prefix="blf_netns_") as tmp, nh.NetnsPair(tmp) as pair:
            base, _ = self.fly(pair, pathlib.Path(tmp) / "base", vendor, 0.0)
            held, nfq = self.fly(pair, pathlib.Path(tmp) / "held", vendor, self.DELAY_MS)
        rise = held["p50"] - base["p50"]
        msg = (f"{vendor}: chain latency p50 {base['p50']:.3f} ms without delay, "
               f"{held['p50']:.3f} ms with {self.DELAY_MS} ms: rise {rise:.3f} ms "
               f"(p99 {base['p99']:.3f} -> {held['p99']:.3f} ms; nfq hold p50 "
               f"{nfq['hold_ms']['p50']:.3f} ms, {nfq['packets']} packets)")
        print(msg)
        self.assertLess(base["p50"], 1.0, msg)  # three hops, well below a period
        self.assertGreaterEqual(rise, self.DELAY_MS - 0.25, msg)
        self.assertLessEqual(rise, self.DELAY_MS + 0.4, msg)

    def test_cyclonedds(self):
        self.check("cyclonedds")

    def test_fastdds(self):
        self.check("fastdds")


if __name__ == "__main__":
    unittest.main()


class MultiHost(unittest.TestCase):
    """Four vehicles on three hosts (namespaces joined through a bridge), one vendor per host and
    one mixed host, in lockstep (docs/multi_vehicle.md): nfq_delay holds every UDP packet host a
    sends by 1 ms, and host b is cut off the switch for 1.5 s mid-flight. Lockstep waits the cut
    out (reliable QoS repairs what was lost), so every vehicle still flies bit for bit as
    in-process; and no packet of the flight's DDS domain passes through the host's own network
    stack."""

    SCENARIO = ROOT / "deploy" / "scenarios" / "circle_swap_4.yaml"
    SETS = ["duration_s=6"]

    def test_four_vehicles_on_three_hosts_with_a_cut(self):
        fast = {s: "fastdds" for s in nh.SERVICES}
        cyc = {s: "cyclonedds" for s in nh.SERVICES}
        mixed = dict(fast, plant_sim="cyclonedds", perception="cyclonedds")
        placement = {1: "a", 3: "b", 5: "c", 7: "c"}
        vendors = {1: fast, 3: cyc, 5: mixed, 7: mixed}
        domain = nh.fresh_domain()
        lo, hi = 7400 + 250 * domain, 7400 + 250 * domain + 249  # the domain's DDS ports
        with tempfile.TemporaryDirectory(prefix="blf_hosts_") as tmp:
            tmp = pathlib.Path(tmp)
            ref = tmp / "inprocess"
            subprocess.run([str(nh.BIN / "blf_inprocess"), str(self.SCENARIO), "--out", str(ref),
                            *[a for kv in self.SETS for a in ("--set", kv)]],
                           check=True, capture_output=True)
            with HostCounter(lo, hi) as host, nh.NetnsHosts(tmp) as hosts:
                nfq = hosts.delay("a", 1.0)
                cut = {"done": False, "at": None}

                def during(elapsed):
                    if not cut["done"] and elapsed > 5.0 and cut["at"] is None:
                        hosts.cut("b")
                        cut["at"] = elapsed
                    elif cut["at"] is not None and not cut["done"] and elapsed > cut["at"] + 1.5:
                        hosts.reconnect("b")
                        cut["done"] = True

                codes, failures = nh.fly_fleet(hosts, tmp / "fleet", self.SCENARIO, domain=domain,
                                               placement=placement, vendors=vendors,
                                               sets=self.SETS, timeout=150.0, during=during)
                stats = nfq.stop()
                traffic = hosts.packets()
            self.assertEqual(failures, [], "\n".join(failures))
            self.assertEqual(codes, {1: 0, 3: 0, 5: 0, 7: 0})
            self.assertTrue(cut["done"], "the flight ended before the cut")
            self.assertGreater(stats["packets"], 1000)  # the delay acted on the flight
            for vid in placement:
                got = nh.rows_of(tmp / "fleet" / f"v{vid}" / "trajectory.csv")
                want = nh.rows_of(ref / f"trajectory_v{vid}.csv", got[0].keys())
                self.assertEqual(len(got), len(want), vid)
                differ = sum(1 for a, b in zip(got, want) if list(a.values()) != b)
                self.assertEqual(differ, 0, f"vehicle {vid}: {differ} rows differ")
                m = __import__("json").loads((tmp / "fleet" / f"v{vid}" / "plant_metrics.json")
                                             .read_text())
                self.assertEqual(m["safety_violations"], 0, vid)
            # Every host's veth carried the flight; the host itself saw none of its packets.
            for side in placement.values():
                self.assertGreater(traffic[f"{hosts.ns[side]}/{hosts.veth[side]}"], 1000, side)
            self.assertEqual(host.packets(), 0, "DDS packets of the flight's domain on the host")
            print(f"multi-host: cut host b at {cut['at']:.1f} s for 1.5 s; nfq_delay held "
                  f"{stats['packets']} packets; per-host veth packets "
                  f"{ {s: traffic[f'{hosts.ns[s]}/{hosts.veth[s]}'] for s in 'abc'} }")


class HostCounter:
    """iptables rules in the host's own namespace that count (and do nothing else) every UDP
    packet to or from the DDS ports of one domain, on any interface: removed on exit."""

    def __init__(self, lo, hi):
        self.rules = [["INPUT", "-p", "udp", "--dport", f"{lo}:{hi}", "-j", "RETURN"],
                      ["OUTPUT", "-p", "udp", "--dport", f"{lo}:{hi}", "-j", "RETURN"]]

    def __enter__(self):
        for r in self.rules:
            subprocess.run(["iptables", "-I", *r], check=True, capture_output=True)
        return self

    def __exit__(self, *exc):
        for r in self.rules:
            subprocess.run(["iptables", "-D", *r], check=False, capture_output=True)
        return False

    def packets(self):
        n = 0
        for chain in ("INPUT", "OUTPUT"):
            text = subprocess.run(["iptables", "-L", chain, "-v", "-x", "-n"], check=True,
                                  capture_output=True, text=True).stdout
            for line in text.splitlines():
                if "RETURN" in line and "udp dpts:" in line:
                    n += int(line.split()[0])
        return n


class DiscoveryServerHosts(unittest.TestCase):
    """Fast DDS's Discovery Server across hosts (docs/dds.md): the server in host a's namespace
    on its veth address; every service on both hosts its client, with no initial peers. Two
    vehicles head-on, one per host, in lockstep: bitwise the in-process flight."""

    SCENARIO = ROOT / "deploy" / "scenarios" / "swap_head_on_2.yaml"
    SETS = ["duration_s=4"]

    def test_two_hosts_discover_through_the_server(self):
        fast = {s: "fastdds" for s in nh.SERVICES}
        with tempfile.TemporaryDirectory(prefix="blf_ds_hosts_") as tmp:
            tmp = pathlib.Path(tmp)
            ref = tmp / "inprocess"
            subprocess.run([str(nh.BIN / "blf_inprocess"), str(self.SCENARIO), "--out", str(ref),
                            *[a for kv in self.SETS for a in ("--set", kv)]],
                           check=True, capture_output=True)
            with nh.NetnsHosts(tmp, sides=("a", "b")) as hosts:
                server = hosts.start_discovery_server("a")
                for side in ("a", "b"):
                    client = hosts.dds_env(side)["FASTRTPS_DEFAULT_PROFILES_FILE"]
                    text = pathlib.Path(client).read_text()
                    self.assertIn("<discoveryProtocol>CLIENT</discoveryProtocol>", text)
                    self.assertNotIn("initialPeersList", text)
                    self.assertIn(f"<address>{hosts.ip['a']}</address>", text)  # the server
                codes, failures = nh.fly_fleet(
                    hosts, tmp / "fleet", self.SCENARIO, domain=nh.fresh_domain(),
                    placement={1: "a", 2: "b"}, vendors={1: fast, 2: fast}, sets=self.SETS,
                    timeout=120.0)
                self.assertIn(f"UDPv4:[{hosts.ip['a']}]:11811",
                              (tmp / "fast-discovery-server.log").read_text())
                self.assertIsNone(server.popen.poll(), "the server stopped during the flight")
            self.assertEqual(failures, [], "\n".join(failures))
            self.assertEqual(codes, {1: 0, 2: 0})
            self.assertFalse(nh._alive(server.pid), "the server was left running")
            for vid in (1, 2):
                got = nh.rows_of(tmp / "fleet" / f"v{vid}" / "trajectory.csv")
                want = nh.rows_of(ref / f"trajectory_v{vid}.csv")
                cols = list(got[0].keys())
                self.assertEqual(len(got), len(want), vid)
                differ = sum(1 for g, w in zip(got, want) if [g[c] for c in cols] != [w[c] for c in cols])
                self.assertEqual(differ, 0, f"vehicle {vid}: {differ} rows differ from in-process")


class HostCutOff(unittest.TestCase):
    """Two vehicles head-on on two hosts in real time (docs/multi_vehicle.md): host b is cut off
    the switch 1 s after vehicle 1's plant is ready (the flight's first second), for 3 s, longer
    than the writers' liveliness lease (2 s, docs/qos.md), before they meet. Each vehicle's track
    of the other then goes stale: past failsafe.position.track_hold_after_s (0.5 s) its radius
    grows and the vehicle holds its position (track_hold), on both sides of the cut; DDS then
    reports the other's VehicleState writer not alive; once reconnected they fly on, pass and
    arrive, with no violation."""

    SCENARIO = ROOT / "deploy" / "scenarios" / "swap_head_on_2.yaml"

    def test_a_cut_off_vehicle_and_the_other_both_hold(self):
        fast = {s: "fastdds" for s in nh.SERVICES}
        cyc = {s: "cyclonedds" for s in nh.SERVICES}
        with tempfile.TemporaryDirectory(prefix="blf_cut_") as tmp:
            tmp = pathlib.Path(tmp)
            with nh.NetnsHosts(tmp, sides=("a", "b")) as hosts:
                ready = tmp / "fleet" / "v1" / "ready" / "plant_sim"
                cut = {"start": None, "at": None, "back": None}

                def during(elapsed):
                    if cut["start"] is None and ready.exists():
                        cut["start"] = elapsed
                    elif cut["start"] is not None and cut["at"] is None and \
                            elapsed > cut["start"] + 1.0:
                        hosts.cut("b")
                        cut["at"] = elapsed
                    elif cut["at"] is not None and cut["back"] is None and \
                            elapsed > cut["at"] + 3.0:
                        hosts.reconnect("b")
                        cut["back"] = elapsed

                codes, failures = nh.fly_fleet(
                    hosts, tmp / "fleet", self.SCENARIO, domain=nh.fresh_domain(),
                    placement={1: "a", 2: "b"}, vendors={1: fast, 2: cyc}, mode="realtime",
                    sets=["duration_s=12"], timeout=90.0, during=during)
            self.assertEqual(failures, [], "\n".join(failures))
            self.assertEqual(codes, {1: 0, 2: 0})
            self.assertIsNotNone(cut["back"], "the flight ended before the cut was over")
            for vid in (1, 2):
                v = tmp / "fleet" / f"v{vid}"
                plant = json.loads((v / "plant_metrics.json").read_text())
                pos = json.loads((v / "position_control.json").read_text())
                self.assertEqual(plant["safety_violations"], 0, vid)
                other = next(o for o in plant["obstacles"] if o["id"] >= 1000)
                self.assertGreater(other["min_distance_m"], 0.6, (vid, other))
                self.assertLess(plant["final_position_error_m"], 0.3, vid)
                fs = pos["failsafe"]
                self.assertGreaterEqual(fs["activations"], 1, (vid, fs))
                self.assertIn("track_hold", json.dumps(fs), (vid, fs))
                # DDS saw the other vehicle go: its VehicleState instance missed the reader's
                # deadline (3 plant periods, docs/qos.md) about every 3 ms of the 3 s cut...
                events = json.loads((v / "perception.json").read_text())["dds_events"]
                missed = events.get("requested_deadline_missed", {}).get("VehicleState", 0)
                self.assertGreater(missed, 500, (vid, events))
                print(f"vehicle {vid} perception DDS events: {events}")
                print(f"vehicle {vid}: closest {other['min_distance_m']:.2f} m, final error "
                      f"{plant['final_position_error_m']:.3f} m, position failsafe {fs}")
            # ...and, on Cyclone DDS (vehicle 2), its writer's 2 s liveliness lease ran out.
            # Fast DDS 2.9 (vehicle 1) reported no lost writer in the cut, as Fast-DDS issue 4373
            # describes (a remote writer's liveliness is asserted by any alive writer of the same
            # kind; fixed in later releases): one reason the failsafe acts on the track's age
            # instead (docs/multi_vehicle.md).
            self.assertRegex((tmp / "fleet" / "v2" / "perception.log").read_text(),
                             r"liveliness_changed on VehicleState: alive \d+ not_alive [1-9]")
