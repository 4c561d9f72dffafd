"""Packet-level faults, black box: the services split over two network namespaces joined by a veth
pair, with packets delayed or dropped by nfq_delay (tests/netns/nfq_delay.cpp) on an iptables
NFQUEUE rule. This kernel has no netem (docs/dds.md); NFQUEUE is the packet-level path.

    ns A (blfa<pid>)  veth bva<pid> 10.231.0.1/24  <---->  10.231.0.2/24 veth bvb<pid>  ns B (blfb<pid>)

Each namespace has only lo and its end of the veth: no route leaves it, so no DDS traffic can
reach the host's network whatever a service does. The DDS configs written for each side pin
both vendors to that side's veth address (UDP only, unicast peers on both addresses, no multicast,
no shared memory).

Cleanup: everything this harness creates (processes it started, by PID; its iptables rules; its
two namespaces) is removed by NetnsPair.close(), which runs on leaving the `with` block (a
failing test included), at interpreter exit (atexit) and on SIGTERM/SIGINT (turned into an
exception that unwinds through it). If the harness itself is SIGKILLed, its services still get
SIGTERM (PR_SET_PDEATHSIG), and the next harness removes namespaces of this naming scheme whose
creating PID is gone.

Needs root (CAP_NET_ADMIN), iproute2 and iptables; without them NetnsUnavailable says so (the
tests fail, they never skip: CI runs as root).
"""
import atexit
import ctypes
import json
import os
import pathlib
import re
import shutil
import signal
import subprocess
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "integration"))
from blf_testing import BIN, ROOT  # noqa: E402

NFQ_DELAY = os.environ.get("BLF_NFQ_DELAY") or str(ROOT / "build" / "tests" / "nfq_delay")
SERVICES = ["plant_sim", "perception", "position_control", "attitude_control", "mixer"]
SUBNET = "10.231.0"
HOSTS_SUBNET = "10.232.0"
NS_PREFIX = ("blfa", "blfb")
VETH_PREFIX = ("bva", "bvb")
PR_SET_PDEATHSIG = 1

_live = []  # NetnsPair objects not closed yet
_domains = [0]


class NetnsUnavailable(RuntimeError):
    """This machine cannot run the namespace tests (not root, no ip netns, no iptables...)."""


def fresh_domain():
    """A DDS domain in 200..230 (this harness's range), different for each call of a process."""
    _domains[0] += 1
    return 200 + (os.getpid() * 7 + _domains[0] * 13) % 31


def _die_with_parent():
    libc = ctypes.CDLL("libc.so.6", use_errno=True)
    libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def _run(argv, check=True):
    r = subprocess.run(argv, capture_output=True, text=True, timeout=20)
    if check and r.returncode != 0:
        raise RuntimeError(f"{' '.join(argv)} failed ({r.returncode}): {r.stderr.strip()}")
    return r


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def check_prerequisites():
    """Raises NetnsUnavailable naming what is missing."""
    if os.geteuid() != 0:
        raise NetnsUnavailable(
            "the netns tests need root (CAP_NET_ADMIN) to create network namespaces, veth pairs "
            "and iptables rules; run them as root (CI does). They do not skip.")
    for tool in ("ip", "iptables"):
        if shutil.which(tool) is None:
            raise NetnsUnavailable(f"'{tool}' not found: deploy/setup.sh installs iproute2 and "
                                   "iptables")
    if not pathlib.Path(NFQ_DELAY).exists():
        raise NetnsUnavailable(
            f"{NFQ_DELAY} not found: it is built only when libnetfilter-queue is installed "
            "(deploy/setup.sh installs libnetfilter-queue-dev); rebuild after installing it")


def remove_stale_namespaces():
    """Namespaces of this naming scheme left by a harness that was SIGKILLed (its PID is gone)."""
    r = _run(["ip", "netns", "list"], check=False)
    for line in r.stdout.splitlines():
        name = line.split()[0] if line.split() else ""
        m = re.fullmatch(r"(blfa|blfb|blfh[a-z]|blfbr)(\d+)", name)
        if m and not _alive(int(m.group(2))):
            _run(["ip", "netns", "del", name], check=False)


def _on_signal(signum, _frame):
    raise SystemExit(128 + signum)


def _close_all():
    for pair in list(_live):
        pair.close()


atexit.register(_close_all)


class Proc:
    def __init__(self, name, side, popen, log_path):
        self.name, self.side, self.popen, self.log_path = name, side, popen, log_path

    @property
    def pid(self):
        return self.popen.pid

    def tail(self, n=8):
        try:
            lines = pathlib.Path(self.log_path).read_text(errors="replace").splitlines()
        except OSError:
            return ""
        return "\n".join("    " + line for line in lines[-n:])


class NetnsPair:
    """Two namespaces 'a' and 'b' joined by a veth pair; use as a context manager."""

    def __init__(self, workdir):
        check_prerequisites()
        pid = os.getpid()
        self.workdir = pathlib.Path(workdir)
        self.ns = {"a": f"{NS_PREFIX[0]}{pid}", "b": f"{NS_PREFIX[1]}{pid}"}
        self.veth = {"a": f"{VETH_PREFIX[0]}{pid}", "b": f"{VETH_PREFIX[1]}{pid}"}
        self.ip = {"a": f"{SUBNET}.1", "b": f"{SUBNET}.2"}
        self.procs = []  # Proc, every process this pair started
        self.rules = []  # (side, rule argv without -A/-D)
        self.created = []  # namespaces created
        self.closed = False

    # ---- setup / teardown -------------------------------------------------------------------
    def __enter__(self):
        if threading_main():
            for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
                signal.signal(sig, _on_signal)
        _live.append(self)
        try:
            self._create()
        except Exception:
            self.close()
            raise
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def _create(self):
        remove_stale_namespaces()
        for side in ("a", "b"):
            r = _run(["ip", "netns", "add", self.ns[side]], check=False)
            if r.returncode != 0:
                raise NetnsUnavailable(f"ip netns add {self.ns[side]} failed: {r.stderr.strip()} "
                                       "(needs CAP_NET_ADMIN and a kernel with network namespaces)")
            self.created.append(self.ns[side])
        # Created inside the namespaces: the veth never exists in the host's namespace.
        r = _run(["ip", "link", "add", self.veth["a"], "netns", self.ns["a"], "type", "veth",
                  "peer", "name", self.veth["b"], "netns", self.ns["b"]], check=False)
        if r.returncode != 0:
            raise NetnsUnavailable(f"cannot create the veth pair: {r.stderr.strip()} "
                                   "(the kernel needs CONFIG_VETH)")
        for side in ("a", "b"):
            self.ns_run(side, ["ip", "link", "set", "lo", "up"])
            self.ns_run(side, ["ip", "addr", "add", f"{self.ip[side]}/24", "dev", self.veth[side]])
            self.ns_run(side, ["ip", "link", "set", self.veth[side], "up"])
        self.write_dds_configs()
        self.check_isolated(SUBNET)
        self.wait_up()

    def check_isolated(self, subnet):
        """Each namespace has lo and its veth end, and no route but the veth's subnet (nothing a
        service sends can leave the namespaces)."""
        for side in self.ns:
            links = sorted(line.split(":")[1].strip().split("@")[0] for line in
                           self.ns_run(side, ["ip", "-o", "link", "show"]).stdout.splitlines())
            routes = self.ns_run(side, ["ip", "-4", "route", "show"]).stdout.split("\n")
            routes = [r.strip() for r in routes if r.strip()]
            if links != sorted(["lo", self.veth[side]]) or len(routes) != 1 or \
                    not routes[0].startswith(f"{subnet}.0/24 dev {self.veth[side]}"):
                raise RuntimeError(f"{self.ns[side]} is not isolated: links {links}, "
                                   f"routes {routes}")

    def wait_up(self):
        """Every veth end up with carrier (operstate UP) before a DDS participant enumerates its
        interfaces: the kernel reports carrier with a delay (linkwatch, up to about 1 s), and
        Fast DDS drops a whitelisted interface that is not running yet ("All whitelist
        interfaces were filtered out")."""
        deadline = time.monotonic() + 5
        for side in self.ns:
            while "state UP" not in self.ns_run(side, ["ip", "-o", "link", "show", "dev",
                                                       self.veth[side]]).stdout:
                if time.monotonic() > deadline:
                    raise RuntimeError(f"{self.veth[side]} in {self.ns[side]} did not come up")
                time.sleep(0.02)

    def close(self):
        if self.closed:
            return
        self.closed = True
        # A second SIGTERM/SIGINT must not cut the cleanup short: held until it is done.
        held = {signal.SIGTERM, signal.SIGINT, signal.SIGHUP}
        old_mask = signal.pthread_sigmask(signal.SIG_BLOCK, held)
        try:
            self._cleanup()
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)

    def _cleanup(self):
        # Rules first (an NFQUEUE rule whose listener is gone drops every packet), then every
        # process at once: the services, nfq_delay last.
        for side, rule in reversed(self.rules):
            if self.ns[side] in self.created:
                self.ns_run(side, ["iptables", "-D", *rule], check=False)
        self.rules.clear()
        self.stop_all([p for p in self.procs if p.name != "nfq_delay"])
        self.stop_all(self.procs)
        for ns in reversed(self.created):
            _run(["ip", "netns", "del", ns], check=False)
        self.created.clear()
        if self in _live:
            _live.remove(self)

    # ---- running things in a namespace -----------------------------------------------------
    def ns_argv(self, side, argv):
        return ["ip", "netns", "exec", self.ns[side], *[str(a) for a in argv]]

    def ns_run(self, side, argv, check=True):
        return _run(self.ns_argv(side, argv), check=check)

    def start(self, name, side, argv, log_path, env=None):
        """Starts argv in namespace `side` (ip netns exec execs it: the PID is the program's)."""
        log = open(log_path, "w")
        try:
            popen = subprocess.Popen(self.ns_argv(side, argv), stdout=log, stderr=subprocess.STDOUT,
                                     env=env, preexec_fn=_die_with_parent)
        finally:
            log.close()
        p = Proc(name, side, popen, log_path)
        self.procs.append(p)
        return p

    def _stop(self, p, grace=5.0):
        self.stop_all([p], grace)

    @staticmethod
    def stop_all(procs, grace=5.0):
        """SIGTERM to each, then SIGKILL to any still running after `grace` s: only our own
        children, by their Popen (never by name)."""
        for p in procs:
            if p.popen.poll() is None:
                p.popen.send_signal(signal.SIGTERM)
        deadline = time.monotonic() + grace
        for p in procs:
            try:
                p.popen.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.popen.kill()
                p.popen.wait()

    def iptables(self, side, *rule):
        """Appends a rule in namespace `side`'s iptables (removed again by close())."""
        self.ns_run(side, ["iptables", "-A", *rule])
        self.rules.append((side, list(rule)))

    def remove_rules(self):
        for side, rule in reversed(self.rules):
            self.ns_run(side, ["iptables", "-D", *rule], check=False)
        self.rules.clear()

    # ---- DDS --------------------------------------------------------------------------------
    def write_dds_configs(self):
        """One Cyclone and one Fast DDS config per side, pinned to that side's veth address,
        with every side's address as a unicast peer."""
        peers = [self.ip[side] for side in self.ns]
        cyc_peers = "\n".join(f'        <Peer address="{ip}"/>' for ip in peers)
        fast_peers = "\n".join(f"            <locator><udpv4><address>{ip}</address></udpv4>"
                               "</locator>" for ip in peers)
        self.env_files = {}
        for side in self.ns:
            cyc = self.workdir / f"cyclonedds_{side}.xml"
            cyc.write_text(CYCLONE_TEMPLATE.format(iface=self.veth[side], peers=cyc_peers))
            fast = self.workdir / f"fastdds_{side}.xml"
            fast.write_text(FASTDDS_TEMPLATE.format(ip=self.ip[side], peers=fast_peers))
            self.env_files[side] = (cyc, fast)

    def dds_env(self, side):
        cyc, fast = self.env_files[side]
        env = dict(os.environ)
        env["CYCLONEDDS_URI"] = f"file://{cyc}"
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(fast)
        env["SKIP_DEFAULT_XML_FILE"] = "1"
        return env

    def start_discovery_server(self, side, port=11811, timeout=10.0):
        """Fast DDS's Discovery Server (docs/dds.md) in namespace `side`, on its veth address,
        and every side's Fast DDS profile turned into the server's client (no initial peers):
        the project's own deploy/dds files with that address in place of 127.0.0.1."""
        exe = shutil.which("fast-discovery-server")
        if exe is None:
            raise NetnsUnavailable("fast-discovery-server not found (Debian fastdds-tools)")
        dds = ROOT / "deploy" / "dds"
        server = self.workdir / "fastdds_discovery_server.xml"
        server.write_text((dds / "fastdds_discovery_server.xml").read_text()
                          .replace("127.0.0.1", self.ip[side])
                          .replace("<port>11811</port>", f"<port>{port}</port>"))
        client = (dds / "fastdds_discovery_client.xml").read_text()
        for s in self.ns:
            path = self.workdir / f"fastdds_client_{s}.xml"
            # The server's address first, then this side's own for everything else.
            text = client.replace("<address>127.0.0.1</address>\n                      <port>11811",
                                  f"<address>{self.ip[side]}</address>\n"
                                  f"                      <port>{port}")
            path.write_text(text.replace("127.0.0.1", self.ip[s]))
            self.env_files[s] = (self.env_files[s][0], path)
        env = {k: v for k, v in os.environ.items() if k != "FASTRTPS_DEFAULT_PROFILES_FILE"}
        env["SKIP_DEFAULT_XML_FILE"] = "1"
        log = self.workdir / "fast-discovery-server.log"
        proc = self.start("fast-discovery-server", side, [exe, "-x", server], log, env=env)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and proc.popen.poll() is None:
            if "Server is running" in log.read_text(errors="replace"):
                return proc
            time.sleep(0.05)
        raise RuntimeError("fast-discovery-server did not come up:\n" + proc.tail())

    # ---- packet faults ----------------------------------------------------------------------
    def delay(self, side, delay_ms, loss=0.0, seed=1, queue=231, match=("-p", "udp"),
              max_seconds=60.0):
        """Runs nfq_delay in namespace `side` and diverts the packets leaving its veth (OUTPUT,
        -o veth, plus `match`) to it. Returns the NfqDelay; stop() it to get its counters."""
        stats = self.workdir / f"nfq_{side}_{queue}_{len(self.procs)}.json"
        log = self.workdir / f"nfq_{side}_{queue}_{len(self.procs)}.log"
        proc = self.start("nfq_delay", side,
                          [NFQ_DELAY, "--queue", queue, "--delay-ms", delay_ms, "--loss", loss,
                           "--seed", seed, "--max-seconds", max_seconds, "--stats", stats], log)
        deadline = time.monotonic() + 5
        while "bound queue" not in pathlib.Path(log).read_text(errors="replace"):
            if proc.popen.poll() is not None or time.monotonic() > deadline:
                self._stop(proc)
                raise RuntimeError(f"nfq_delay did not bind queue {queue}:\n{proc.tail()}")
            time.sleep(0.01)
        rule = ["OUTPUT", "-o", self.veth[side], *match, "-j", "NFQUEUE", "--queue-num", str(queue)]
        self.iptables(side, *rule)
        return NfqDelay(self, side, rule, proc, stats)


class NetnsHosts(NetnsPair):
    """Several namespaces ('a', 'b', 'c', ...: "hosts"), each joined by a veth pair to a bridge
    in one more namespace (the "switch"), all on one /24; use as a context manager. As
    NetnsPair otherwise: each host has only lo and its veth end and no route off the subnet, the
    switch has no address, and everything is removed on close.

        host a  veth .1 ---+
        host b  veth .2 ---+--- bridge (namespace blfbr<pid>)
        host c  veth .3 ---+
    """

    def __init__(self, workdir, sides=("a", "b", "c")):
        check_prerequisites()
        pid = os.getpid()
        self.workdir = pathlib.Path(workdir)
        self.ns = {side: f"blfh{side}{pid}" for side in sides}
        self.veth = {side: f"bvh{side}{pid}" for side in sides}
        self.port = {side: f"bvp{side}{pid}" for side in sides}  # the switch's end
        self.ip = {side: f"{HOSTS_SUBNET}.{k + 1}" for k, side in enumerate(sides)}
        self.switch = f"blfbr{pid}"
        self.procs, self.rules, self.created = [], [], []
        self.closed = False

    def _create(self):
        remove_stale_namespaces()
        for ns in [self.switch, *self.ns.values()]:
            r = _run(["ip", "netns", "add", ns], check=False)
            if r.returncode != 0:
                raise NetnsUnavailable(f"ip netns add {ns} failed: {r.stderr.strip()}")
            self.created.append(ns)
        sw = ["ip", "netns", "exec", self.switch]
        _run([*sw, "ip", "link", "add", "br0", "type", "bridge"])
        _run([*sw, "ip", "link", "set", "br0", "up"])
        for side in self.ns:
            _run(["ip", "link", "add", self.veth[side], "netns", self.ns[side], "type", "veth",
                  "peer", "name", self.port[side], "netns", self.switch])
            _run([*sw, "ip", "link", "set", self.port[side], "master", "br0"])
            _run([*sw, "ip", "link", "set", self.port[side], "up"])
            self.ns_run(side, ["ip", "link", "set", "lo", "up"])
            self.ns_run(side, ["ip", "addr", "add", f"{self.ip[side]}/24", "dev", self.veth[side]])
            self.ns_run(side, ["ip", "link", "set", self.veth[side], "up"])
        self.write_dds_configs()
        self.check_isolated(HOSTS_SUBNET)
        self.wait_up()

    def cut(self, side):
        """Cuts host `side` off the switch (its port down): nothing passes either way."""
        _run(["ip", "netns", "exec", self.switch, "ip", "link", "set", self.port[side], "down"])

    def reconnect(self, side):
        _run(["ip", "netns", "exec", self.switch, "ip", "link", "set", self.port[side], "up"])

    def packets(self):
        """{namespace/interface: packets received + sent} of every interface of this harness."""
        out = {}
        for ns in self.created:
            links = json.loads(_run(["ip", "netns", "exec", ns, "ip", "-j", "-s", "link",
                                     "show"]).stdout)
            for link in links:
                st = link["stats64"]
                out[f"{ns}/{link['ifname']}"] = st["rx"]["packets"] + st["tx"]["packets"]
        return out


class NfqDelay:
    def __init__(self, pair, side, rule, proc, stats_path):
        self.pair, self.side, self.rule, self.proc, self.stats_path = (pair, side, rule, proc,
                                                                       stats_path)

    def stop(self):
        """Removes the rule (traffic flows undelayed again), stops nfq_delay, returns its stats."""
        entry = (self.side, self.rule)
        if entry in self.pair.rules:
            self.pair.ns_run(self.side, ["iptables", "-D", *self.rule], check=False)
            self.pair.rules.remove(entry)
        self.pair._stop(self.proc)
        if self.proc.popen.returncode != 0:
            raise RuntimeError(f"nfq_delay exited with {self.proc.popen.returncode}:\n"
                               f"{self.proc.tail()}")
        return json.loads(pathlib.Path(self.stats_path).read_text())


def threading_main():
    import threading
    return threading.current_thread() is threading.main_thread()


# Cyclone DDS 0.10: only this side's veth, no multicast, unicast discovery of both addresses
# (the element names are those of deploy/dds/cyclonedds_loopback.xml, which explains them).
CYCLONE_TEMPLATE = """<?xml version="1.0" encoding="UTF-8"?>
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="{iface}" multicast="false"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <Transport>udp</Transport>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>
      <Peers>
{peers}
      </Peers>
      <SPDPInterval>1s</SPDPInterval>
    </Discovery>
    <SharedMemory>
      <Enable>false</Enable>
    </SharedMemory>
  </Domain>
</CycloneDDS>
"""

# Fast DDS 2.9: no builtin transports, one UDPv4 transport whitelisted to this side's veth
# address, discovery and user data unicast on it, initial peers on both addresses (as
# deploy/dds/fastdds_loopback.xml does for 127.0.0.1).
FASTDDS_TEMPLATE = """<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>blf_udp_veth</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>{ip}</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>40</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="blf_veth" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>blf_udp_veth</transport_id>
        </userTransports>
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>{ip}</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
{peers}
          </initialPeersList>
        </builtin>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>{ip}</address></udpv4></locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
  </profiles>
  <library_settings>
    <intraprocess_delivery>OFF</intraprocess_delivery>
  </library_settings>
</dds>
"""


# ---- flights --------------------------------------------------------------------------------
class Flight:
    def __init__(self, rc, out, metrics, failures):
        self.rc, self.out, self.metrics, self.failures = rc, out, metrics, failures

    def latency_ms(self):
        return self.metrics["state_to_rotor_command_latency_ms"]

    def report(self):
        return f"rc {self.rc}, out {self.out}\n" + "\n".join(self.failures)


def fly(pair, out, scenario, *, domain, vendor="cyclonedds", placement=None, sets=(),
        timeout=40.0):
    """Flies `scenario` in real-time mode with each service started directly in its namespace
    (placement: service -> 'a'/'b'; default plant_sim in a, the rest in b), as deploy/launch.py
    would: same flags, ready files in <out>/ready, and metrics.json merged the same way from
    plant_metrics.json and every <service>.json. Returns a Flight."""
    placement = placement or {s: ("a" if s == "plant_sim" else "b") for s in SERVICES}
    vendors = vendor if isinstance(vendor, dict) else {s: vendor for s in SERVICES}
    out = pathlib.Path(out)
    (out / "ready").mkdir(parents=True, exist_ok=True)
    for stale in [*(out / "ready").iterdir(), out / "metrics.json", out / "plant_metrics.json"]:
        stale.unlink(missing_ok=True)
    procs = {}
    for name in SERVICES:
        argv = [BIN / name, "--scenario", scenario, "--mode", "realtime", "--out", out,
                "--domain", domain, "--vendor", vendors[name], "--input-timeout", "20"]
        for s in sets:
            argv += ["--set", s]
        procs[name] = pair.start(name, placement[name], argv, out / f"{name}.log",
                                 env=pair.dds_env(placement[name]))
    plant = procs["plant_sim"].popen
    failures = _await_clocks(pair, list(procs.values()), [procs["plant_sim"]], timeout)
    merged = {}
    if (out / "plant_metrics.json").exists():
        merged = json.loads((out / "plant_metrics.json").read_text())
    merged["deployment"] = {"mode": "realtime", "vendors": vendors, "namespaces": placement}
    merged["services"] = {n: json.loads((out / f"{n}.json").read_text())
                          for n in SERVICES if (out / f"{n}.json").exists()}
    (out / "metrics.json").write_text(json.dumps(merged, indent=2) + "\n")
    return Flight(plant.returncode, out, merged, failures)


# ---- a raw UDP probe across the veth --------------------------------------------------------
_RECEIVER = r"""
import json, socket, sys, time
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.bind((sys.argv[1], int(sys.argv[2])))
print("bound", flush=True)
s.settimeout(float(sys.argv[4]))
got = []
try:
    while len(got) < int(sys.argv[3]):
        m = s.recv(64)
        got.append((int(m[:8].decode(), 16), int(m[8:].decode()), time.monotonic_ns()))
except socket.timeout:
    pass
json.dump(got, sys.stdout)
"""

_SENDER = r"""
import socket, sys, time
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
period = float(sys.argv[4]) * 1e-3
t = time.monotonic()
for i in range(int(sys.argv[3])):
    s.sendto(b"%08x%d" % (i, time.monotonic_ns()), (sys.argv[1], int(sys.argv[2])))
    t += period
    time.sleep(max(0.0, t - time.monotonic()))
"""


def udp_probe(pair, count, period_ms=1.0, port=47001, idle_s=1.0):
    """Sends `count` numbered datagrams from a to b's veth address; returns the list of
    (seq, sent_ns, received_ns) b received, in arrival order (monotonic clock, shared by the
    namespaces)."""
    recv = subprocess.Popen(pair.ns_argv("b", [sys.executable, "-c", _RECEIVER, pair.ip["b"], port,
                                               count, idle_s]),
                            stdout=subprocess.PIPE, text=True, preexec_fn=_die_with_parent)
    try:
        if recv.stdout.readline().strip() != "bound":
            raise RuntimeError("the UDP receiver did not start")
        pair.ns_run("a", [sys.executable, "-c", _SENDER, pair.ip["b"], port, count, period_ms])
        data, _ = recv.communicate(timeout=count * period_ms * 1e-3 + idle_s + 10)
    finally:
        if recv.poll() is None:
            recv.kill()
            recv.wait()
    return json.loads(data)


# ---- a fleet across hosts -------------------------------------------------------------------
def fly_fleet(hosts, out, scenario, *, domain, placement, vendors, sets=(), mode="lockstep",
              timeout=120.0, during=None):
    """Flies a multi-vehicle scenario (docs/multi_vehicle.md) with each vehicle's five services
    started in its host's namespace (placement: vehicle id -> side; vendors: vehicle id ->
    {service: vendor}), as deploy/launch.py would: --vehicle-id, one <out>/v<ID> per vehicle.
    `during(elapsed_s)` is called every 50 ms while the flight runs (to cut a link). Returns
    ({vehicle id: plant exit code}, failures)."""
    out = pathlib.Path(out)
    procs = {}
    for vid, side in placement.items():
        vout = out / f"v{vid}"
        (vout / "ready").mkdir(parents=True, exist_ok=True)
        for name in SERVICES:
            argv = [BIN / name, "--scenario", scenario, "--mode", mode, "--out", vout,
                    "--domain", domain, "--vendor", vendors[vid][name], "--vehicle-id", vid,
                    "--input-timeout", "20"]
            for s in sets:
                argv += ["--set", s]
            procs[(vid, name)] = hosts.start(f"{name}_v{vid}", side, argv, vout / f"{name}.log",
                                             env=hosts.dds_env(side))
    plants = [procs[(vid, "plant_sim")] for vid in placement]
    failures = _await_clocks(hosts, list(procs.values()), plants, timeout, during)
    return {vid: p.popen.returncode for vid, p in zip(placement, plants)}, failures


def _await_clocks(net, procs, clocks, timeout, during=None):
    """Waits until every clock (plant_sim) of `procs` has exited, or one of `procs` failed, or
    `timeout` [s]; then gives the others 5 s to end by themselves (they do once their plant
    finished) and stops what is left. `during(elapsed_s)` is called every 50 ms meanwhile.
    Returns the failures: a process that died, the timeout, and a non-zero exit of a
    non-clock."""
    failures = []
    t0 = time.monotonic()
    while any(c.popen.poll() is None for c in clocks) and time.monotonic() - t0 < timeout:
        dead = [p for p in procs if p.popen.poll() not in (None, 0)]
        if dead:
            failures += [f"{p.name} ({p.side}, pid {p.pid}) exited with {p.popen.returncode}:\n"
                         f"{p.tail()}" for p in dead]
            break
        if during is not None:
            during(time.monotonic() - t0)
        time.sleep(0.05)
    late = [c for c in clocks if c.popen.poll() is None]
    if late and not failures:
        failures.append(f"{late[0].name} did not finish within {timeout:g} s:\n{late[0].tail()}")
    grace = time.monotonic() + 5
    while time.monotonic() < grace and any(p.popen.poll() is None for p in procs):
        time.sleep(0.05)
    net.stop_all(procs)
    for p in procs:
        if p not in clocks and p.popen.returncode != 0 and not failures:
            failures.append(f"{p.name} exited with {p.popen.returncode}:\n{p.tail()}")
    return failures


def rows_of(path, columns=None):
    """A CSV file's rows: dicts, or with `columns` lists of those columns' text."""
    import csv
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return rows if columns is None else [[r[c] for c in columns] for r in rows]
