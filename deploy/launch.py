#!/usr/bin/env python3
"""Launches the blfnav services for one scenario and supervises them.

Starts plant_sim, perception, position_control, attitude_control and mixer as separate
processes on DDS (each on Fast DDS or Cyclone DDS, mixed allowed), pinned to loopback by the
configs in deploy/dds/. The services come from the topology manifest in idl/blf_msgs.idl.
Readiness, progress and failure come from ServiceStatus, followed by a blf_status child: it
waits until every service reports READY, shows progress in simulated time, and stops everything
when the plant finishes, when any service reports FAILED or dies, or on Ctrl-C. Children are
tracked by PID (and get SIGTERM if this launcher dies), so none is left behind.

Writes into the output folder: one <service>.log per service, each service's <service>.json,
the plant's trajectory.csv, and metrics.json (plant metrics merged with every service's stats).
A scenario with vehicles: (docs/multi_vehicle.md) gets one set of the flight's services per
vehicle, with --vehicle-id, writing into <out>/v<ID>/; the tools run once, with the first
vehicle's; <out>/metrics.json then sums up the vehicles and every pair.

Exit codes: 0 flown, 1 the run diverged, 2 bad input, 3 readiness timed out,
4 a service failed, 130 interrupted.
"""
import argparse
import copy
import ctypes
import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import threading
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "idl"))
import gen_bindings  # noqa: E402  (reads the topology manifest of idl/blf_msgs.idl)

MANIFEST = gen_bindings.topology(ROOT / "idl" / "blf_msgs.idl")
SERVICES = [n["name"] for n in MANIFEST["nodes"] if n["role"] != "tool"]
CLOCK = next(n["name"] for n in MANIFEST["nodes"] if n["role"] == "clock")
READY_STATES = ("ready", "running", "finished")
VENDORS = ["fastdds", "cyclonedds"]
PR_SET_PDEATHSIG = 1


def parse_args(argv):
    p = argparse.ArgumentParser(
        prog="deploy/launch.sh", description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Example: deploy/launch.sh deploy/scenarios/s3_start_inside.yaml "
               "--vendor fastdds --vendor-of plant_sim=cyclonedds --mode lockstep --out out/s3")
    p.add_argument("scenario", help="scenario YAML file")
    p.add_argument("--out", default=None, help="output folder (default out/<scenario name>)")
    p.add_argument("--mode", choices=["lockstep", "realtime"], default="lockstep",
                   help="lockstep (simulated time, deterministic) or realtime (wall clock)")
    p.add_argument("--vendor", choices=VENDORS, default=os.environ.get("BLF_DDS_VENDOR", "fastdds"),
                   help="DDS vendor for every service (default $BLF_DDS_VENDOR or fastdds)")
    p.add_argument("--vendor-of", action="append", default=[], metavar="SERVICE=VENDOR",
                   help="vendor of one service, e.g. plant_sim=cyclonedds (repeatable)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="scenario override passed to every service (repeatable)")
    p.add_argument("--fault", action="append", default=[], metavar="TOPIC[@READER]:{...}",
                   help="inject faults on a link (repeatable; docs/faults.md), e.g. "
                        "'VehicleState@position_control:{latency_ms: 5, drop_probability: 0.1}'; "
                        "replaces the scenario's faults.links")
    p.add_argument("--only", default="",
                   help="comma list of services to start (default: every service the scenario "
                        "flies; the plant still waits for all of them)")
    p.add_argument("--domain", type=int, default=int(os.environ.get("BLF_DDS_DOMAIN", "0")),
                   help="DDS domain id (default $BLF_DDS_DOMAIN or 0)")
    p.add_argument("--ready-timeout", type=float, default=30.0,
                   help="seconds to wait for every service to be ready")
    p.add_argument("--input-timeout", type=float, default=20.0,
                   help="lockstep: seconds a service waits for an input before failing")
    p.add_argument("--bin-dir", default=os.environ.get("BLF_BIN_DIR", str(ROOT / "build" / "services")),
                   help="folder with the service executables")
    p.add_argument("--kill", action="append", default=[], metavar="SERVICE:SECONDS",
                   help="fault test: SIGKILL SERVICE this many seconds after all are ready")
    p.add_argument("--restart", action="append", default=[], metavar="SERVICE:AT:GAP",
                   help="fault test, real time only: SIGKILL SERVICE AT seconds after all are "
                        "ready and start it again GAP seconds later (one of "
                        f"{', '.join(RESTARTABLE)})")
    p.add_argument("--stop", action="append", default=[], metavar="SERVICE:AT:FOR",
                   help="fault test, real time only: SIGSTOP SERVICE AT seconds after all are "
                        "ready and SIGCONT it FOR seconds later (a hung process; the plant's "
                        "actuator watchdog and the launcher's heartbeat check see it)")
    p.add_argument("--record", action="store_true",
                   help="also start the recorder: every topic into <out>/recording.mcap")
    p.add_argument("--recorder-fatal", action="store_true",
                   help="stop the flight when the recorder dies or fails (default: the flight "
                        "goes on without it, and metrics.json says when it was lost)")
    p.add_argument("--recorder-opt", action="append", default=[], metavar="OPT",
                   help="option passed to the recorder as is (repeatable; implies --record), "
                        "e.g. --recorder-opt=--compression=none --recorder-opt=--flush-ms=500")
    p.add_argument("--bridge", nargs="?", type=int, const=8765, default=None, metavar="PORT",
                   help="also start blf_bridge: the flight live on 127.0.0.1:PORT (default 8765), "
                        "a Foxglove WebSocket and a web page (docs/bridge.md)")
    p.add_argument("--bridge-opt", action="append", default=[], metavar="OPT",
                   help="option passed to blf_bridge as is (repeatable), e.g. "
                        "--bridge-opt=--queue=256 --bridge-opt=--scene-hz=10")
    p.add_argument("--bridge-linger", type=float, default=0.0, metavar="S",
                   help="after the flight, the bridge serves its last state S more seconds")
    p.add_argument("--ros2-mirror", action="store_true",
                   help="also start ros2_mirror: the flight on ROS 2 topics (rt/blf/odom, "
                        "rt/blf/pose, rt/blf/obstacles) for ros2 topic echo and RViz "
                        "(docs/ros2.md)")
    p.add_argument("--ros2-mirror-opt", action="append", default=[], metavar="OPT",
                   help="option passed to ros2_mirror as is (repeatable; implies --ros2-mirror), "
                        "e.g. --ros2-mirror-opt=--rate-hz=20")
    p.add_argument("--secure", nargs="?", const=str(ROOT / "out" / "keystore"), default=None,
                   metavar="KEYSTORE",
                   help="DDS-Security: each service authenticates with its own enclave of "
                        "KEYSTORE (default out/keystore, made by deploy/keystore.sh if missing); "
                        "docs/security.md")
    p.add_argument("--transport", choices=["udp", "shm"], default="udp",
                   help="udp (default) or shm: shared memory between processes of one vendor "
                        "(Fast DDS SHM and data sharing; Cyclone DDS iceoryx, for which the "
                        "launcher starts and stops iox-roudi); docs/dds.md")
    p.add_argument("--discovery-server", action="store_true",
                   help="Fast DDS discovery through Debian's fast-discovery-server (package "
                        "fastdds-tools) on 127.0.0.1, port 11811 + DOMAIN, which the launcher "
                        "starts and stops by PID; Fast DDS services only (docs/dds.md)")
    p.add_argument("--vehicle-processes", action="store_true",
                   help="with vehicles: one process per vehicle (blf_vehicle: its five nodes "
                        "in-process, DDS between the vehicles) instead of five services per "
                        "vehicle (docs/multi_vehicle.md)")
    p.add_argument("--vehicle-vendor", action="append", default=[], metavar="ID=VENDOR",
                   help="with --vehicle-processes: vehicle ID on VENDOR (repeatable; the others "
                        "on --vendor)")
    p.add_argument("--rt-priority", type=int, default=0, metavar="P",
                   help="real time: run the flight's services SCHED_FIFO at priority P (1-98, "
                        "through chrt; needs CAP_SYS_NICE); off by default")
    p.add_argument("--pin", action="append", default=[], metavar="SERVICE=CPUS",
                   help="pin a service to CPUS (a taskset list, e.g. 1 or 0-1); repeatable")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    a = p.parse_args(argv)
    # As the services' loader does (common/scenario/scenario.cpp): a regular file of at most
    # 1 MiB, before this launcher reads it for the digest.
    f = pathlib.Path(a.scenario)
    if not f.exists():
        p.error(f"{a.scenario}: cannot open scenario file: no such file")
    if f.is_dir():
        p.error(f"{a.scenario}: cannot open scenario file: it is a directory")
    if not f.is_file():
        p.error(f"{a.scenario}: cannot open scenario file: not a regular file")
    if f.stat().st_size > 1 << 20:
        p.error(f"{a.scenario}: cannot open scenario file: larger than 1 MiB, not a scenario")
    links = []
    for item in a.fault:
        link, sep, spec = item.partition(":")
        topic, _, reader = link.partition("@")
        spec = spec.strip()
        if not sep or not topic or not (spec.startswith("{") and spec.endswith("}")):
            p.error(f"--fault {item}: expected TOPIC[@READER]:{{key: value, ...}}")
        inner = spec[1:-1].strip()
        fields = [f"topic: {topic}"] + ([f"reader: {reader}"] if reader else []) + \
                 ([inner] if inner else [])
        links.append("{" + ", ".join(fields) + "}")
    if links:  # the services check it and name the key on error (validated before the start)
        a.set.append("faults.links=[" + ", ".join(links) + "]")
    a.record = a.record or bool(a.recorder_opt)
    a.ros2_mirror = a.ros2_mirror or bool(a.ros2_mirror_opt)
    if a.bridge is not None and not 0 <= a.bridge <= 65535:
        p.error(f"--bridge {a.bridge}: expected a TCP port, 0-65535 (0: any free one)")
    if not 0 <= a.bridge_linger <= 3600:
        p.error(f"--bridge-linger {a.bridge_linger:g}: expected 0-3600 s")
    if (a.bridge_linger or a.bridge_opt) and a.bridge is None:
        p.error("--bridge-linger and --bridge-opt need --bridge")
    a.services = SERVICES + (["recorder"] if a.record else []) + \
        (["bridge"] if a.bridge is not None else []) + (["ros2_mirror"] if a.ros2_mirror else [])
    a.vendors = {s: a.vendor for s in a.services}
    for item in a.vendor_of:
        svc, _, vendor = item.partition("=")
        if svc not in a.services or vendor not in VENDORS:
            p.error(f"--vendor-of {item}: expected SERVICE=VENDOR with SERVICE in "
                    f"{', '.join(a.services)} (a tool only with its option, e.g. --record) and "
                    f"VENDOR in {', '.join(VENDORS)}")
        a.vendors[svc] = vendor
    a.only_given = bool(a.only)
    a.only = [s for s in a.only.split(",") if s] or list(a.services)
    for tool, on in (("recorder", a.record), ("bridge", a.bridge is not None),
                     ("ros2_mirror", a.ros2_mirror)):
        if on and tool not in a.only:
            a.only.append(tool)
    for s in a.only:
        if s not in a.services:
            p.error(f"--only: unknown service {s}")
    a.kills = []
    for item in a.kill:
        svc, _, secs = item.partition(":")
        if svc not in a.services:
            p.error(f"--kill {item}: unknown service {svc}")
        a.kills.append((svc, float(secs)))

    def timed(opt, item, third, third_ok, third_range):
        """SERVICE:AT:THIRD of --restart and --stop, checked; [service, at, third]."""
        parts = item.split(":")
        try:
            svc, at, x = parts[0], float(parts[1]), float(parts[2])
        except (IndexError, ValueError):
            p.error(f"{opt} {item}: expected SERVICE:AT:{third} (seconds)")
        if svc not in RESTARTABLE or at < 0 or not third_ok(x):
            p.error(f"{opt} {item}: SERVICE is one of {', '.join(RESTARTABLE)}, AT >= 0 and "
                    f"{third_range}")
        return [svc, at, x]
    a.restarts = [timed("--restart", item, "GAP", lambda x: x >= 0, "GAP >= 0")
                  for item in a.restart]
    a.stops = [timed("--stop", item, "FOR", lambda x: 0 < x <= 60, "0 < FOR <= 60") + ["running"]
               for item in a.stop]
    if a.rt_priority and not 1 <= a.rt_priority <= 98:
        p.error(f"--rt-priority {a.rt_priority}: expected 1-98")
    if a.rt_priority and a.mode != "realtime":
        p.error("--rt-priority needs --mode realtime (lockstep waits on its peers, not the clock)")
    a.pins = {}
    ncpu = os.cpu_count() or 1
    for item in a.pin:
        svc, _, cpus = item.partition("=")
        try:
            ids = {int(x) for part in cpus.split(",") for x in
                   (range(int(part.split("-")[0]), int(part.split("-")[-1]) + 1))}
        except ValueError:
            ids = set()
        if svc not in a.services or not ids or not all(0 <= c < ncpu for c in ids):
            p.error(f"--pin {item}: expected SERVICE=CPUS with SERVICE in {', '.join(a.services)} "
                    f"and CPUS a list of 0-{ncpu - 1} such as 1 or 0-1")
        a.pins[svc] = cpus
    if a.secure is not None and a.ros2_mirror:
        p.error("--ros2-mirror with --secure: the keystore's permissions grant the project's own "
                "topics only, and DDS-Security refuses a writer on rt/blf/* (docs/ros2.md)")
    if a.secure is not None and len(set(a.vendors.values())) > 1:
        p.error("--secure with services on both vendors: " + MIXED_SECURE_REASON)
    a.vehicle_vendors = {}
    for item in a.vehicle_vendor:
        vid, _, vendor = item.partition("=")
        if not vid.isdigit() or vendor not in VENDORS:
            p.error(f"--vehicle-vendor {item}: expected ID=VENDOR with VENDOR in "
                    f"{', '.join(VENDORS)}")
        a.vehicle_vendors[int(vid)] = vendor
    if a.vehicle_vendors and not a.vehicle_processes:
        p.error("--vehicle-vendor needs --vehicle-processes (else --vendor-of SERVICE=VENDOR)")
    if a.vehicle_processes:
        given = [o for o, on in (("--record", a.record), ("--bridge", a.bridge is not None),
                                 ("--ros2-mirror", a.ros2_mirror), ("--secure", a.secure),
                                 ("--fault", a.fault), ("--vendor-of", a.vendor_of),
                                 ("--only", a.only_given), ("--kill", a.kill),
                                 ("--restart", a.restart), ("--stop", a.stop),
                                 ("--transport shm", a.transport == "shm"),
                                 ("--rt-priority", a.rt_priority), ("--pin", a.pin)) if on]
        if given:
            p.error(f"--vehicle-processes with {', '.join(given)}: not with one process per "
                    "vehicle yet (only VehicleState is on the bus; docs/multi_vehicle.md)")
    if a.discovery_server:
        if set(a.vendors.values()) | set(a.vehicle_vendors.values()) != {"fastdds"}:
            p.error("--discovery-server with a Cyclone DDS service or vehicle: " +
                    DISCOVERY_SERVER_REASON)
        if a.secure is not None or a.transport != "udp":
            p.error("--discovery-server is for UDP flights without --secure (the secure and the "
                    "shared-memory profiles have no server client: not tried)")
        if not 0 <= a.domain <= 232:
            p.error(f"--discovery-server on domain {a.domain}: expected 0-232 (DDS domain ids)")
    if a.stops and a.mode != "realtime":
        p.error("--stop needs --mode realtime (in lockstep a stopped service stops time)")
    if a.restarts and a.mode != "realtime":
        # In lockstep the plant waits for the commands of every step: a dead link stops
        # simulated time itself, so nothing would cover the gap.
        p.error("--restart needs --mode realtime")
    return a


RESTARTABLE = [n for n in SERVICES if n != CLOCK]  # every service but the clock
TOOLS = [n["name"] for n in MANIFEST["nodes"] if n["role"] == "tool"]  # outside the loop
EXECUTABLE = {"bridge": "blf_bridge"}  # the others' executables are named as the service
# Measured (docs/security.md, tests/integration/test_security.py): Fast DDS 2.9.1 and Cyclone DDS
# 0.10.2 do not complete the DDS-Security handshake with each other.
MIXED_SECURE_REASON = ("Fast DDS 2.9 and Cyclone DDS 0.10 do not authenticate each other "
                       "(docs/security.md, Mixed vendors); fly secure on one vendor")
# fast-discovery-server speaks Fast DDS's client-server discovery; a Cyclone DDS participant
# announces itself by simple discovery (SPDP), which a client does not answer.
DISCOVERY_SERVER_REASON = ("Fast DDS's Discovery Server serves Fast DDS participants only; fly "
                           "every service on fastdds, or use the unicast peers (docs/dds.md)")
DISCOVERY_SERVER_PORT = 11811  # fast-discovery-server's default; a flight uses 11811 + domain
HEARTBEAT_SILENCE_S = 3.0  # ServiceStatus beats at 1 Hz: three missed beats


def dds_environment(transport="udp", fastdds_profile=None):
    """`fastdds_profile`: another Fast DDS profile (the discovery server's client)."""
    env = dict(os.environ)
    suffix = "_shm" if transport == "shm" else ""
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(
        fastdds_profile or ROOT / f"deploy/dds/fastdds_loopback{suffix}.xml")
    env["SKIP_DEFAULT_XML_FILE"] = "1"
    env["CYCLONEDDS_URI"] = "file://" + str(ROOT / f"deploy/dds/cyclonedds_loopback{suffix}.xml")
    if transport == "shm":
        env["BLF_SHARED_MEMORY"] = "1"
    else:
        env.pop("BLF_SHARED_MEMORY", None)
    return env


def discovery_profiles(a):
    """--discovery-server: the server's and the clients' Fast DDS profiles of this flight, in
    <out>/dds/: deploy/dds/fastdds_discovery_{server,client}.xml with the flight's port."""
    port = DISCOVERY_SERVER_PORT + a.domain
    paths = []
    for role in ("server", "client"):
        text = (ROOT / f"deploy/dds/fastdds_discovery_{role}.xml").read_text()
        text = text.replace(f"<port>{DISCOVERY_SERVER_PORT}</port>", f"<port>{port}</port>")
        path = pathlib.Path(a.out).resolve() / "dds" / f"fastdds_discovery_{role}.xml"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        paths.append(path)
    return paths


def end_child(proc, grace_s):
    """SIGTERM a child of ours by PID, SIGKILL it after `grace_s`; it is reaped either way."""
    if proc.poll() is None:
        proc.terminate()
    try:
        proc.wait(timeout=grace_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


LIBC = ctypes.CDLL("libc.so.6", use_errno=True)  # loaded here: the child must not load it


def die_with_parent():
    """Runs in the child before exec: SIGTERM it if the launcher dies (no orphans). The launcher
    has threads (the status followers), so this does as little as it can: one prctl call."""
    LIBC.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def run_child(cmd, **kw):
    """subprocess.run for the launcher's short jobs (validation, the keystore): a SIGINT or
    SIGTERM meanwhile is passed on to the child, which is waited for (so that it cleans up, as
    keystore.sh removes its half-made folder) before the launcher exits with 130."""
    got, child = [], []

    def forward(signum, _frame):
        got.append(signum)
        if child:
            child[0].send_signal(signum)
    old = {s: signal.signal(s, forward) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        if got:
            sys.exit(130)
        with subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              errors="replace", preexec_fn=die_with_parent, **kw) as p:
            child.append(p)
            if got:  # came while Popen ran
                p.send_signal(got[-1])
            out, err = p.communicate()
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    if got:
        sys.exit(130)
    return subprocess.CompletedProcess(cmd, p.returncode, out, err)


def scenario_digest(scenario, overrides):
    """The digest every service of this flight puts in ServiceStatus (FNV-1a, 64 bit, of the
    scenario file and each --set override after a NUL; services/common/service.cpp)."""
    h = 14695981039346656037
    for chunk in [pathlib.Path(scenario).read_bytes()] + [b"\0" + o.encode() for o in overrides]:
        for c in chunk:
            h = ((h ^ c) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return h


class Launcher:
    def __init__(self, args, vehicle=None):
        """`vehicle`: the id of the vehicle these services fly, in a multi-vehicle flight."""
        self.a = args
        self.vehicle = vehicle
        self.procs = {}  # name -> Popen
        self.logs = {}
        self.interrupted = False
        self.bin = pathlib.Path(args.bin_dir)
        self.out = pathlib.Path(args.out) / (f"v{vehicle}" if vehicle is not None else "")
        self.sinks = [self]  # the launchers the status monitor feeds (one per vehicle)
        self.env = dds_environment(args.transport, args.discovery_profiles[1]
                                   if args.discovery_server else None)
        self.helpers = []  # iox-roudi, fast-discovery-server: started first, stopped last
        self.keystore = pathlib.Path(args.secure).resolve() if args.secure is not None else None
        self.status = {}  # service -> its latest ServiceStatus (a dict, from blf_status)
        # Only this flight's statuses count: another flight on the domain has another digest.
        self.digest = scenario_digest(args.scenario, args.set)
        self.status_lock = threading.Lock()
        self.seen = {}  # service -> time.monotonic() of its latest ServiceStatus
        self.silent = {}  # service -> when its heartbeat was reported missing
        self.stalls = []  # heartbeat gaps, for metrics.json
        self.lost = {}  # service -> how it was lost while the flight went on (the recorder)
        self.monitors = []

    def start_monitor(self):
        """One blf_status per vendor in the flight: every ServiceStatus sample as a JSON line.
        Each service is followed on its own vendor, so the control plane never depends on a
        cross-vendor late join."""
        exe = self.bin / "blf_status"
        if not exe.exists():
            sys.exit(f"launch: {exe} not found; build first (deploy/build.sh) or pass --bin-dir")
        for vendor in sorted(set(self.a.vendors[n] for n in self.a.services)):
            mon = subprocess.Popen(
                [str(exe), "--domain", str(self.a.domain), "--vendor", vendor],
                stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=self.env_of("blf_status"),
                text=True,
                preexec_fn=die_with_parent)
            self.monitors.append(mon)
            started = threading.Event()
            threading.Thread(target=self.follow, args=(mon, vendor, started), daemon=True).start()
            # Its participant exists before any service starts (ServiceStatus is transient-local
            # anyway); a monitor that cannot start is an error of its own.
            started.wait(10.0)
            if mon.poll() is not None:
                raise RuntimeError(f"blf_status exited with code {mon.returncode}")

    def follow(self, mon, vendor, started):
        for line in mon.stdout:
            try:
                st = json.loads(line)
            except ValueError:
                continue
            if "monitor" in st:
                started.set()
            else:
                for sink in self.sinks:
                    sink.take_status(st, vendor)
        started.set()

    def take_status(self, st, vendor):
        mine = self.vehicle is None or st.get("vehicle_id") == self.vehicle
        if (mine and st.get("service") in self.a.services and st.get("vendor") == vendor
                and st.get("scenario_digest") == self.digest):
            with self.status_lock:
                self.status[st["service"]] = st
                self.seen[st["service"]] = time.monotonic()

    def state_of(self, name):
        with self.status_lock:
            return self.status.get(name, {}).get("state")

    def common_args(self, name, expect=True):
        args = [str(self.bin / EXECUTABLE.get(name, name)), "--scenario", self.a.scenario,
                "--mode", self.a.mode, "--out", str(self.out), "--domain", str(self.a.domain),
                "--vendor", self.a.vendors[name], "--input-timeout", str(self.a.input_timeout)]
        for s in self.a.set:
            args += ["--set", s]
        if self.vehicle is not None:
            args += ["--vehicle-id", str(self.vehicle)]
        if expect:  # (not while validating: the flight is what --validate tells)
            args += ["--expect", ",".join(self.a.services)]
        if self.a.record and name != "recorder":
            args += ["--recorded"]
        if name == "recorder":
            args += self.a.recorder_opt
        if name == "bridge":
            args += ["--port", str(self.a.bridge), "--linger-s", str(self.a.bridge_linger)]
            args += self.a.bridge_opt
        if name == "ros2_mirror":
            args += self.a.ros2_mirror_opt
        return args

    def validate(self):
        exe = self.bin / CLOCK
        if not exe.exists():
            sys.exit(f"launch: {exe} not found; build first (deploy/build.sh) or pass --bin-dir")
        r = run_child(self.common_args(CLOCK, expect=False) + ["--validate"], env=self.env)
        if r.returncode != 0:
            sys.stderr.write(r.stderr or r.stdout)
            sys.exit(2)
        for line in (r.stdout + r.stderr).splitlines():  # valid, but likely not meant
            if "[warning]" in line:
                self.say(line.split("[warning] ", 1)[1])
        flight = next((line.split(":", 1)[1].strip().split(",")
                       for line in r.stdout.splitlines() if line.startswith("flight:")), None)
        if flight is None:
            sys.exit(f"launch: {exe} --validate did not name the flight's services")
        self.fit_to_flight(flight)
        # A multi-vehicle flight: the ids, in the scenario's order (else none).
        return next(([int(v) for v in line.split(":", 1)[1].strip().split(",")]
                     for line in r.stdout.splitlines() if line.startswith("vehicles:")), [])

    def fit_to_flight(self, flight):
        """Drops the services this scenario does not fly (a node with when= in the manifest whose
        key is false); naming one in --only, --vendor-of, --kill or --restart is an error."""
        grounded = {n["name"]: n["when"] for n in MANIFEST["nodes"]
                    if n["role"] != "tool" and n["name"] not in flight}
        named = ([s for s in self.a.only] if self.a.only_given else []) + \
            [v.partition("=")[0] for v in self.a.vendor_of] + \
            [k for k, _ in self.a.kills] + [r[0] for r in self.a.restarts] + \
            [st[0] for st in self.a.stops]
        for s in named:
            if s in grounded:
                sys.exit(f"launch: {s} does not fly in this scenario ({grounded[s]} is false)")
        self.a.services = [s for s in self.a.services if s not in grounded]
        self.a.only = [s for s in self.a.only if s not in grounded]
        self.a.vendors = {s: v for s, v in self.a.vendors.items() if s not in grounded}

    def start_helper(self, name, cmd, ready_text, env=None):
        """A process the services need before they start (RouDi, the discovery server): tracked
        by PID, its output in <out>/<name>.log, up once it printed `ready_text`."""
        log = open(self.out / f"{name}.log", "w")
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                                preexec_fn=die_with_parent)
        self.helpers.append((proc, log))
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and proc.poll() is None:
            if ready_text in (self.out / f"{name}.log").read_text(errors="replace"):
                self.say(f"{name} ready (pid {proc.pid})")
                return
            time.sleep(0.05)
        raise RuntimeError(f"{name} did not come up: " + self.tail(name))

    def start_helpers(self):
        if self.a.transport == "shm" and "cyclonedds" in self.a.vendors.values():
            # A Cyclone participant on iceoryx blocks until RouDi runs.
            exe = shutil.which("iox-roudi")
            if exe is None:
                raise RuntimeError("--transport shm needs iox-roudi (Debian package iceoryx; "
                                   "deploy/setup.sh installs it)")
            self.start_helper("iox-roudi", [exe, "-l", "info"], "RouDi is ready for clients")
        if self.a.discovery_server:
            exe = shutil.which("fast-discovery-server")
            if exe is None:
                raise RuntimeError("--discovery-server needs fast-discovery-server (Debian "
                                   "package fastdds-tools; deploy/setup.sh installs it)")
            server = self.a.discovery_profiles[0]
            # Its own profile pins it to 127.0.0.1 (the clients' one would make it a client).
            env = dict(os.environ, SKIP_DEFAULT_XML_FILE="1")
            env.pop("FASTRTPS_DEFAULT_PROFILES_FILE", None)
            self.start_helper("fast-discovery-server", [exe, "-x", str(server)],
                              "Server is running", env)

    def stop_helpers(self):
        """After every participant (they deregister from RouDi), the newest first."""
        for proc, log in reversed(self.helpers):
            end_child(proc, 10.0)
            log.close()

    def start(self, monitor=True):
        """`monitor`: start the status monitor and the helpers (the first vehicle's launcher
        does)."""
        self.started_at = time.time()
        if monitor:
            self.start_helpers()
        ready = self.out / "ready"  # the services' ready files, for tools without DDS
        ready.mkdir(parents=True, exist_ok=True)
        for f in ready.iterdir():
            f.unlink()
        if monitor:
            self.start_monitor()
        for name in self.a.only:
            self.spawn(name, "w")
        self.say("started " + ", ".join(f"{n} (pid {p.pid}, {self.a.vendors[n]})"
                                        for n, p in self.procs.items()))

    def say(self, text):
        who = f" vehicle {self.vehicle}:" if self.vehicle is not None else ""
        print(f"launch:{who} {text}", flush=True)

    def spawn(self, name, mode, join=False):
        """Starts a service; `join`: mid-flight (a restart), so it accepts input stamps from
        any step of the run (docs/faults.md, Validated inputs)."""
        log = self.logs.get(name) or open(self.out / f"{name}.log", mode)
        self.logs[name] = log
        self.procs[name] = subprocess.Popen(
            self.scheduling(name) + self.common_args(name) + (["--join"] if join else []),
            stdout=log,
            stderr=subprocess.STDOUT, env=self.env_of(name), preexec_fn=die_with_parent)

    def scheduling(self, name):
        """--rt-priority and --pin, as chrt and taskset in front of the service: both exec it,
        so the PID stays the service's own (docs/realtime.md)."""
        cmd = []
        if name in self.a.pins:
            cmd += ["taskset", "-c", self.a.pins[name]]
        if self.a.rt_priority and name not in TOOLS:
            cmd += ["chrt", "-f", str(self.a.rt_priority)]
        return cmd

    def env_of(self, name):
        """The environment of a child: with --secure, its own enclave of the keystore."""
        if self.keystore is None:
            return self.env
        return dict(self.env, BLF_SECURITY_ENCLAVE=str(self.keystore / "enclaves" / name))

    def make_keystore(self):
        """--secure: the keystore, made by deploy/keystore.sh when it does not exist yet; an
        enclave missing for one of this flight's services is an error before anything starts."""
        if not self.keystore.exists():
            self.say(f"making the keystore {self.keystore} (deploy/keystore.sh)")
            r = run_child([str(ROOT / "deploy" / "keystore.sh"), str(self.keystore)])
            if r.returncode != 0:
                sys.stderr.write(r.stderr)
                sys.exit(2)
        for name in self.a.services + ["blf_status"]:
            if not (self.keystore / "enclaves" / name / "permissions.p7s").is_file():
                sys.exit(f"launch: --secure {self.keystore}: no enclave for {name} "
                         f"(make the keystore again with deploy/keystore.sh --force)")

    def say_bridge(self):
        """Where to look: the port the bridge bound (it writes it before it is ready)."""
        try:
            port = int((self.out / "bridge.port").read_text())
        except (OSError, ValueError):
            return
        self.say(f"live: http://127.0.0.1:{port}/ (Foxglove: open a connection to "
                 f"ws://127.0.0.1:{port})")

    def died(self):
        """Name and exit code of a service that exited, if any."""
        for name, p in self.procs.items():
            rc = p.poll()
            if rc is not None:
                return name, rc
        return None

    def tail(self, name, n=5):
        try:
            lines = (self.out / f"{name}.log").read_text(errors="replace").splitlines()
        except OSError:
            return ""
        return "\n".join("    " + l for l in lines[-n:])

    def wait_ready(self):
        deadline = time.monotonic() + self.a.ready_timeout
        while time.monotonic() < deadline and not self.interrupted:
            missing = [n for n in self.a.services if self.state_of(n) not in READY_STATES]
            if not missing:
                return 0
            failed = [n for n in self.a.services if self.state_of(n) == "failed"]
            if failed:
                self.say(f"{failed[0]} reported FAILED before it was ready:\n{self.tail(failed[0])}")
                return 4
            d = self.died()
            if d:
                name, rc = d
                self.say(f"{name} exited with code {rc} before it was ready:\n{self.tail(name)}")
                return 2 if rc == 2 else 4
            time.sleep(0.05)
        if self.interrupted:
            return 130
        missing = [n for n in self.a.services if self.state_of(n) not in READY_STATES]
        absent = [n for n in missing if n not in self.procs]
        waiting = [n for n in missing if n in self.procs]
        parts = []
        if absent:
            parts.append(f"{', '.join(absent)} (not running)")
        if waiting:
            parts.append(f"{', '.join(waiting)} (started, not ready)")
        self.say(f"timed out after {self.a.ready_timeout:g} s waiting for: {'; '.join(parts)}")
        return 3

    def progress(self):
        """The plant's progress in simulated time, from its ServiceStatus heartbeat (1 Hz)."""
        with self.status_lock:
            st = self.status.get(CLOCK)
        if not st or st["state"] != "running":
            return None
        return f"t = {st['last_sim_time_s']:.2f} / {st['run_duration_s']:.1f} s"

    def supervise(self):
        self.begin_supervision()
        while not self.interrupted:
            rc = self.supervise_step()
            if rc is not None:
                return rc
            time.sleep(0.1 if self.a.quiet else 0.5)
        return 130

    def begin_supervision(self):
        self.t0 = time.monotonic()
        self.pending_kills = list(self.a.kills)
        self.restart_items = [item + ["running"] for item in self.a.restarts]
        self.last_shown = None

    def supervise_step(self):
        """One look at the flight: the fault injections due, the plant's end, failures,
        heartbeats and progress. The launcher's exit code once the run is over, else None."""
        t0, kills, restarts = self.t0, self.pending_kills, self.restart_items
        for item in list(kills):
            if time.monotonic() - t0 >= item[1] and item[0] in self.procs:
                self.say(f"fault injection: SIGKILL {item[0]} (pid {self.procs[item[0]].pid})")
                self.procs[item[0]].send_signal(signal.SIGKILL)
                kills.remove(item)
        for item in restarts:  # [service, at, gap, phase]
            name, at, gap = item[0], item[1], item[2]
            if item[3] == "running" and time.monotonic() - t0 >= at:
                old = self.procs[name]
                self.say(f"fault injection: SIGKILL {name} (pid {old.pid}), restart in {gap:g} s")
                old.send_signal(signal.SIGKILL)
                old.wait()
                item[3] = "dead"
            elif item[3] == "dead" and time.monotonic() - t0 >= at + gap:
                self.spawn(name, "a", join=True)
                self.say(f"restarted {name} (pid {self.procs[name].pid}, "
                         f"{self.a.vendors[name]})")
                item[3] = "restarted"
        for item in self.a.stops:  # [service, at, for, phase]
            name, at, span = item[0], item[1], item[2]
            if item[3] == "running" and time.monotonic() - t0 >= at:
                self.say(f"fault injection: SIGSTOP {name} (pid {self.procs[name].pid}) "
                         f"for {span:g} s")
                self.procs[name].send_signal(signal.SIGSTOP)
                item[3] = "stopped"
            elif item[3] == "stopped" and time.monotonic() - t0 >= at + span:
                self.procs[name].send_signal(signal.SIGCONT)
                self.say(f"fault injection: SIGCONT {name} (pid {self.procs[name].pid})")
                item[3] = "continued"
        restarting = {item[0] for item in restarts if item[3] == "dead"}
        plant = self.procs.get(CLOCK)
        if plant is not None and plant.poll() is not None:
            return self.finish_after_plant(plant.returncode)
        for mon in self.monitors:
            if mon.poll() is not None:
                self.say(f"blf_status (pid {mon.pid}) exited with code {mon.returncode}; "
                         "without it no status is seen: stopping the run")
                return 4
        for name in self.procs:
            if self.state_of(name) == "failed" and name not in restarting:
                if self.spare(name, "reported FAILED", t0):
                    continue
                self.say(f"{name} reported FAILED; stopping the run:\n{self.tail(name)}")
                return 4
        for name, p in self.procs.items():
            rc = p.poll()
            if rc is not None and rc != 0 and name not in restarting:
                if self.spare(name, f"died with code {rc}", t0):
                    continue
                self.say(f"{name} (pid {p.pid}) died with code {rc}; stopping the run:\n"
                         f"{self.tail(name)}")
                return 4
        self.watch_heartbeats(restarting)
        if not self.a.quiet:
            prog = self.progress()
            if prog and prog != self.last_shown:
                self.say(prog)
                self.last_shown = prog
        return None

    def spare(self, name, what, t0):
        """The tools are outside the control loop: the flight goes on without the bridge or the
        ROS 2 mirror, and without the recorder unless --recorder-fatal. True if `name` is spared
        (reported once)."""
        if name not in TOOLS or (name == "recorder" and self.a.recorder_fatal):
            return False
        if name not in self.lost:
            p = self.procs[name]
            self.lost[name] = {"what": what, "after_ready_s": round(time.monotonic() - t0, 3),
                               "exit_code": p.poll()}
            without = {"recorder": "a recording (--recorder-fatal stops it instead)",
                       "bridge": "a live view"}.get(name, "its ROS 2 mirror")
            self.say(f"{name} (pid {p.pid}) {what}; the flight goes on without {without}:\n"
                     f"{self.tail(name)}")
        return True

    def watch_heartbeats(self, restarting):
        """A service whose ServiceStatus heartbeat (1 Hz) stops while its process lives is
        stopped or hung (SIGSTOP, a deadlock): reported once, and again when it comes back."""
        now = time.monotonic()
        with self.status_lock:
            seen = dict(self.seen)
        for name, p in self.procs.items():
            if name in restarting or p.poll() is not None or name not in seen:
                continue
            quiet = now - seen[name]
            if quiet > HEARTBEAT_SILENCE_S and name not in self.silent:
                self.silent[name] = seen[name]
                self.say(f"{name} (pid {p.pid}): no heartbeat for {quiet:.1f} s; "
                         "stopped or hung")
            elif quiet <= HEARTBEAT_SILENCE_S and name in self.silent:
                gap = seen[name] - self.silent.pop(name)
                self.stalls.append({"service": name, "silent_s": round(gap, 3)})
                self.say(f"{name} (pid {p.pid}): heartbeat back after {gap:.1f} s")

    def finish_after_plant(self, rc):
        # The others end by themselves once they see the plant finished; give them a moment
        # (and the bridge its --bridge-linger).
        deadline = time.monotonic() + 5.0 + self.a.bridge_linger
        if self.a.bridge_linger and "bridge" in self.procs:
            self.say(f"the bridge serves the final state for {self.a.bridge_linger:g} s more")
        while time.monotonic() < deadline and any(p.poll() is None for p in self.procs.values()):
            time.sleep(0.05)
        bad = [(n, p.returncode) for n, p in self.procs.items()
               if p.returncode is not None and p.returncode != 0 and n != CLOCK
               and n not in self.lost]
        # Exit 1 is a divergence, or a failure: its ServiceStatus tells them apart.
        until = time.monotonic() + 1.0
        while rc == 1 and self.state_of(CLOCK) != "failed" and time.monotonic() < until:
            time.sleep(0.05)
        if rc not in (0, 1) or self.state_of(CLOCK) == "failed":
            self.say(f"{CLOCK} failed with code {rc}:\n{self.tail(CLOCK)}")
            return 4
        for n, c in bad:
            self.say(f"{n} exited with code {c}:\n{self.tail(n)}")
        return 4 if bad else rc

    def stop_all(self):
        for item in self.a.stops:  # a stopped process would not see SIGTERM
            if item[3] == "stopped" and self.procs[item[0]].poll() is None:
                self.procs[item[0]].send_signal(signal.SIGCONT)
                item[3] = "continued"
        for p in self.procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        deadline = time.monotonic() + 5.0
        for name, p in self.procs.items():
            try:
                p.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                self.say(f"{name} (pid {p.pid}) ignored SIGTERM; SIGKILL")
                p.kill()
                p.wait()
        for log in self.logs.values():
            log.close()
        for mon in self.monitors:
            end_child(mon, 5.0)
        self.check_shm()

    def check_shm(self):
        """The shipped Fast DDS profile uses UDP only, so no /dev/shm segment may be left."""
        left = [f.name for f in pathlib.Path("/dev/shm").glob("fastrtps_*")
                if f.stat().st_mtime >= self.started_at]
        if left:
            self.say(f"warning: /dev/shm leftovers from this run: {', '.join(left)}")

    def print_summary(self):
        """The plant's end-of-run summary (the metrics table), from its log."""
        try:
            lines = (self.out / "plant_sim.log").read_text(errors="replace").splitlines()
        except OSError:
            return
        start = next((i for i, l in enumerate(lines) if l.startswith("simulated ")), None)
        if start is not None:
            print("\n".join(l for l in lines[start:] if not l.startswith("[")), flush=True)

    def merge_metrics(self, rc):
        merged = {}
        plant = self.out / "plant_metrics.json"
        if plant.exists():
            merged = json.loads(plant.read_text())
        merged["deployment"] = {"mode": self.a.mode, "vendors": self.a.vendors,
                                "transport": self.a.transport,
                                "launcher_exit_code": rc, "lost": self.lost,
                                # negative: ended by that signal (Popen's convention)
                                "exit_codes": {n: p.returncode for n, p in self.procs.items()}}
        # docs/security.md: remote participants each service's DDS-Security refused. Fast DDS
        # reports them; Cyclone DDS 0.10 has no such status (None).
        merged["security"] = {"keystore": str(self.keystore) if self.keystore else None,
                              "refused_participants": {}}
        merged["services"] = {}
        merged["faults"] = {}
        merged["failsafe_activations"] = 0
        merged["rejected_samples"] = {}  # per topic and reason, over every reader
        merged["heartbeat_gaps"] = self.stalls + [  # still silent at the end: to the end
            {"service": n, "silent_s": round(time.monotonic() - t, 3), "at_end": True}
            for n, t in self.silent.items()]
        for name in self.a.services:
            f = self.out / f"{name}.json"
            if f.exists():
                stats = json.loads(f.read_text())
                merged["services"][name] = stats
                for topic, counters in stats.get("faults", {}).items():
                    merged["faults"][f"{topic}>{name}"] = counters
                merged["failsafe_activations"] += stats.get("failsafe", {}).get("activations", 0)
                for topic, reasons in stats.get("rejected_samples", {}).items():
                    into = merged["rejected_samples"].setdefault(topic, {})
                    for reason, n in reasons.items():
                        into[reason] = into.get(reason, 0) + n
                if self.keystore is not None:
                    merged["security"]["refused_participants"][name] = (
                        stats.get("dds_events", {}).get("security_refused", {})
                        .get("(participant)", 0) if stats.get("vendor") == "fastdds" else None)
                if "safety_filter" in stats:  # docs/safety_filter.md: at the top, as in-process
                    merged["safety_filter"] = stats["safety_filter"]
        # Whole or not at all (a full disk leaves an earlier metrics.json as it was).
        path = self.out / "metrics.json"
        tmp = path.with_name(path.name + ".tmp")
        try:
            tmp.write_text(json.dumps(merged, indent=2) + "\n")
            os.replace(tmp, path)
        except OSError as e:
            tmp.unlink(missing_ok=True)
            self.say(f"cannot write {path}: {e.strerror}")
            return False
        return True


def say(text):
    print(f"launch: {text}", flush=True)


SEVERITY = {0: 0, 1: 1, 2: 4, 3: 3, 4: 5, 130: 6}  # which exit code of a fleet's wins


def fleet_metrics(a, outs, vendors, rc):
    """<out>/metrics.json of a multi-vehicle flight: each vehicle's summary (its own
    v<ID>/metrics.json, `outs[id]`, has the rest) and every pair, from the plants' metrics of the
    other vehicles as obstacles (id 1000 + their id; both plants of a pair measure the same
    steps)."""
    vehicles, pairs = {}, {}
    for vid, out in outs.items():
        f = out / "metrics.json"
        m = json.loads(f.read_text()) if f.exists() else {}
        vehicles[str(vid)] = {
            k: m.get(k) for k in ("final_position_error_m", "time_to_goal_s", "safety_violations",
                                  "diverged", "diverged_reason", "real_time_factor")}
        for o in m.get("obstacles", []):
            if o["id"] < 1000:
                continue
            key = tuple(sorted((vid, o["id"] - 1000)))
            p = pairs.setdefault(key, {"vehicles": list(key), "min_distance_m": None,
                                       "safety_radius_m": o["safety_radius_m"],
                                       "violation_steps": 0})
            d = o["min_distance_m"]
            p["min_distance_m"] = d if p["min_distance_m"] is None else min(p["min_distance_m"], d)
            p["violation_steps"] = max(p["violation_steps"], o["violation_steps"])
    merged = {"scenario": a.scenario, "mode": a.mode, "vendors": vendors,
              "launcher_exit_code": rc, "vehicles": vehicles,
              "pairs": [pairs[k] for k in sorted(pairs)],
              "pair_violation_steps": sum(p["violation_steps"] for p in pairs.values())}
    path = pathlib.Path(a.out) / "metrics.json"
    path.write_text(json.dumps(merged, indent=2) + "\n")


def fly_vehicle_processes(a, first, ids):
    """--vehicle-processes: one blf_vehicle per vehicle (its five nodes in one process, DDS
    between the vehicles; docs/multi_vehicle.md), each into <out>/v<ID>/. A failure of one stops
    the others."""
    exe = first.bin / "blf_vehicle"
    if not exe.exists():
        sys.exit(f"launch: {exe} not found; build first (deploy/build.sh) or pass --bin-dir")
    vendors = {vid: a.vehicle_vendors.get(vid, a.vendor) for vid in ids}
    unknown = set(a.vehicle_vendors) - set(ids)
    if unknown:
        say(f"--vehicle-vendor: no vehicle {', '.join(map(str, sorted(unknown)))} in the "
            f"scenario (vehicles {', '.join(map(str, ids))})")
        return 2
    interrupted = []
    signal.signal(signal.SIGINT, lambda *_: interrupted.append(1))
    signal.signal(signal.SIGTERM, lambda *_: interrupted.append(1))
    procs, logs, outs = {}, [], {}
    rc = 0
    try:
        first.start_helpers()
        for vid in ids:
            out = pathlib.Path(a.out) / f"v{vid}"
            out.mkdir(parents=True, exist_ok=True)
            (out / "metrics.json").unlink(missing_ok=True)
            outs[vid] = out
            log = open(out / "blf_vehicle.log", "w")
            logs.append(log)
            cmd = [str(exe), "--scenario", a.scenario, "--vehicle-id", str(vid), "--vendor",
                   vendors[vid], "--mode", a.mode, "--out", str(out), "--domain", str(a.domain),
                   "--input-timeout", str(a.input_timeout)]
            for s in a.set:
                cmd += ["--set", s]
            procs[vid] = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                                          env=first.env, preexec_fn=die_with_parent)
        say("started " + ", ".join(f"vehicle {v} (pid {p.pid}, {vendors[v]})"
                                   for v, p in procs.items()))
        codes, shown = {}, time.monotonic()
        while len(codes) < len(procs) and not interrupted:
            if not a.quiet and time.monotonic() - shown >= 5.0:  # the first vehicle's progress
                shown = time.monotonic()
                lines = (outs[ids[0]] / "blf_vehicle.log").read_text(errors="replace").splitlines()
                t_now = [l.split("] ")[-1] for l in lines if "] t = " in l]
                if t_now:
                    say(t_now[-1])
            for vid, proc in procs.items():
                if vid not in codes and proc.poll() is not None:
                    codes[vid] = proc.returncode
                    if proc.returncode not in (0, 1):
                        tail = (outs[vid] / "blf_vehicle.log").read_text(errors="replace")
                        say(f"vehicle {vid} exited with code {proc.returncode}:\n    " +
                            "\n    ".join(tail.splitlines()[-3:]))
            if any(c not in (0, 1) for c in codes.values()):
                break
            time.sleep(0.1)
        rc = max(codes.values(), key=lambda r: SEVERITY.get(r, 5)) if codes else 130
        if interrupted:
            say("interrupted; stopping every vehicle")
            rc = 130
        elif rc not in (0, 1) and len(codes) < len(procs):
            rc = 4  # one failed: the others are stopped
    except RuntimeError as e:
        say(str(e))
        rc = 4
    finally:
        for proc in procs.values():
            end_child(proc, 10.0)
        first.stop_helpers()
        for log in logs:
            log.close()
    fleet_metrics(a, outs, {str(v): vendors[v] for v in ids}, rc)
    for vid in ids:
        lines = (outs[vid] / "blf_vehicle.log").read_text(errors="replace").splitlines()
        ends = [l for l in lines if l.startswith("simulated ") or l.startswith("final ")]
        print(f"vehicle {vid}: " + "; ".join(ends), flush=True)
    say(f"done, exit code {rc}; outputs in {a.out} (one folder per vehicle)")
    return rc


def fly_fleet(a, first, ids):
    """One launcher per vehicle (docs/multi_vehicle.md), on one domain; the first one also runs
    the status monitor, the helpers (RouDi, the discovery server) and the tools. A failure
    anywhere stops every vehicle."""
    if a.kills or a.restarts or a.stops:
        say("--kill, --restart and --stop are not supported with vehicles: yet "
            "(docs/multi_vehicle.md)")
        return 2
    fleet = []
    for k, vid in enumerate(ids):
        va = copy.copy(a)
        if k > 0:
            va.services = [s for s in a.services if s not in TOOLS]
            va.only = [s for s in a.only if s not in TOOLS]
            va.vendors = {s: v for s, v in a.vendors.items() if s in va.services}
        launcher = Launcher(va, vehicle=vid)
        launcher.keystore = first.keystore
        launcher.out.mkdir(parents=True, exist_ok=True)
        for stale in ("metrics.json", "plant_metrics.json", "bridge.port"):
            (launcher.out / stale).unlink(missing_ok=True)
        fleet.append(launcher)
    fleet[0].sinks = fleet

    def on_signal(signum, _frame):
        for launcher in fleet:
            launcher.interrupted = True
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)

    rc = 4
    try:
        for k, launcher in enumerate(fleet):
            launcher.start(monitor=k == 0)
        rc = 0
        for launcher in fleet:
            rc = launcher.wait_ready()
            if rc != 0:
                break
        if rc == 0:
            say(f"all {len(fleet)} vehicles ready ({a.mode}); flying {a.scenario}")
            for launcher in fleet:
                launcher.begin_supervision()
            done = {}
            while len(done) < len(fleet) and not fleet[0].interrupted:
                for launcher in fleet:
                    if launcher.vehicle not in done:
                        r = launcher.supervise_step()
                        if r is not None:
                            done[launcher.vehicle] = r
                if any(r not in (0, 1) for r in done.values()):
                    break  # a failure: stop the others too
                time.sleep(0.1 if a.quiet else 0.5)
            rc = max(done.values(), key=lambda r: SEVERITY.get(r, 5)) if done else 130
    except RuntimeError as e:
        say(str(e))
        rc = 4
    finally:
        if fleet[0].interrupted:
            say("interrupted; stopping every service")
            rc = 130
        for launcher in reversed(fleet):  # the first last: it has the monitor
            launcher.stop_all()
        fleet[0].stop_helpers()
        for launcher in fleet:
            if not launcher.merge_metrics(rc) and rc == 0:
                rc = 2
        fleet_metrics(a, {launcher.vehicle: launcher.out for launcher in fleet},
                      fleet[0].a.vendors, rc)
    for launcher in fleet:
        launcher.print_summary()
    say(f"done, exit code {rc}; outputs in {a.out} (one folder per vehicle)")
    return rc


def main(argv):
    a = parse_args(argv)
    if a.out is None:
        a.out = str(ROOT / "out" / pathlib.Path(a.scenario).stem)
    pathlib.Path(a.out).mkdir(parents=True, exist_ok=True)
    for stale in ("metrics.json", "plant_metrics.json", "bridge.port"):
        (pathlib.Path(a.out) / stale).unlink(missing_ok=True)
    a.discovery_profiles = discovery_profiles(a) if a.discovery_server else None
    launcher = Launcher(a)
    vehicles = launcher.validate()
    if launcher.keystore is not None:
        launcher.make_keystore()
    if a.vehicle_processes and not vehicles:
        say("--vehicle-processes needs a scenario with vehicles: (docs/multi_vehicle.md)")
        return 2
    if a.vehicle_processes:
        return fly_vehicle_processes(a, launcher, vehicles)
    if vehicles:
        return fly_fleet(a, launcher, vehicles)

    def on_signal(signum, _frame):
        launcher.interrupted = True
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)

    rc = 4
    try:
        launcher.start()
        rc = launcher.wait_ready()
        if rc == 0:
            launcher.say(f"all ready ({a.mode}); flying {a.scenario}")
            launcher.say_bridge()
            rc = launcher.supervise()
    except RuntimeError as e:
        launcher.say(str(e))
        rc = 4
    finally:
        if launcher.interrupted:
            launcher.say("interrupted; stopping every service")
            rc = 130
        launcher.stop_all()
        launcher.stop_helpers()  # after every participant
        if not launcher.merge_metrics(rc) and rc == 0:
            rc = 2
    launcher.print_summary()
    launcher.say(f"done, exit code {rc}; outputs in {a.out}")
    return rc


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
