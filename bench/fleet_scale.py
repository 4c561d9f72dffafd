#!/usr/bin/env python3
"""Scale benchmark of multi-vehicle flights (docs/multi_vehicle.md): 1, 2, 4, 8 and 16 vehicles
swapping through a circle (circle_swap_8.yaml's vehicle, controllers and 4 shared obstacles,
with N vehicles on the 6 m circle), each flown distributed in lockstep through deploy/launch.py
on one vendor, five services per vehicle on UDP over loopback, or with --vehicle-processes one
process per vehicle (blf_vehicle; from 2 vehicles), or with --discovery-server through Fast
DDS's Discovery Server.

Per N it measures:
- the lockstep real-time factor (the first vehicle's plant; every plant advances together);
- CPU per vehicle: user + system time of the launcher and everything it started (wait4 of the
  launcher's whole tree), over N and the simulated seconds;
- discovery time: from the launcher's start to its "all N vehicles ready" line (one process
  per vehicle: the slowest vehicle's own, from its participant to every other vehicle matched);
- DDS traffic per vehicle: UDP packets and bytes to the flight domain's ports on lo (and the
  discovery server's), counted by iptables rules that the benchmark adds and removes (nothing
  else is counted), over N and the simulated seconds.

Bounded: each flight has a timeout, the whole run stops stepping after --budget-s. Needs root
(the counting rules). Writes <out>/fleet_scale.json and <out>/fleet_scale.png.

Usage: bench/fleet_scale.py [--vehicles 1,2,4,8,16] [--duration-s 2] [--vendor cyclonedds]
       [--discovery-server] [--vehicle-processes]
       [--domain 190] [--budget-s 600] [--out bench/results/fleet_scale]
Exit 0 when every flight flew; 1 if one failed; 2 on bad arguments or no root.
"""
import argparse
import json
import math
import os
import pathlib
import re
import signal
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
BASE = ROOT / "deploy" / "scenarios" / "circle_swap_8.yaml"


def scenario_text(n):
    """circle_swap_8.yaml with n vehicles evenly on its 6 m circle (n = 1: one vehicle, as the
    top-level initial_state and goal)."""
    text = BASE.read_text()
    a = text.index("\nvehicles:\n")
    b = text.index("\nobstacles:")
    entries = []
    for k in range(n):
        ang = 2 * math.pi * k / n
        p = [round(6 * math.cos(ang), 4), round(6 * math.sin(ang), 4), 5]
        g = [-p[0], -p[1], 5]
        entries.append((k + 1, p, g))
    if n == 1:
        _, p, g = entries[0]
        block = (f"\ninitial_state: {{position_m: {p}}}\n"
                 f"goal: {{waypoints_m: [{g}], goal_tolerance_m: 0.3}}\n")
    else:
        block = "\nvehicles:\n" + "".join(
            f"  - {{id: {i}, radius_m: 0.3, initial_state: {{position_m: {p}}},\n"
            f"     goal: {{waypoints_m: [{g}], goal_tolerance_m: 0.3}}}}\n"
            for i, p, g in entries)
    return text[:a] + block + text[b:].replace("name: circle_swap_8", f"name: fleet_{n}")


class Counter:
    """Counts UDP packets and bytes to one domain's DDS ports on lo (INPUT: every datagram a
    process on this machine receives there), and to the discovery server's port when there is
    one, with rules it adds and removes."""

    def __init__(self, domain, server_port=None):
        lo = 7400 + 250 * domain
        ports = [f"{lo}:{lo + 249}"] + ([str(server_port)] if server_port else [])
        self.rules = [["INPUT", "-i", "lo", "-p", "udp", "--dport", p, "-j", "RETURN"]
                      for p in ports]

    def __enter__(self):
        for rule in self.rules:
            subprocess.run(["iptables", "-I", *rule], check=True, capture_output=True)
        return self

    def __exit__(self, *exc):
        for rule in self.rules:
            subprocess.run(["iptables", "-D", *rule], check=False, capture_output=True)

    def read(self):
        text = subprocess.run(["iptables", "-L", "INPUT", "-v", "-x", "-n"], check=True,
                              capture_output=True, text=True).stdout
        packets = nbytes = 0
        for rule in self.rules:
            port = rule[6]
            tag = f"dpts:{port}" if ":" in port else f"dpt:{port}"
            for line in text.splitlines():
                if "RETURN" in line and line.split()[-1] == tag:
                    f = line.split()
                    packets, nbytes = packets + int(f[0]), nbytes + int(f[1])
        return packets, nbytes


def die_with_parent():
    import ctypes
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


def fly(n, a, domain, out):
    scen = out / f"fleet_{n}.yaml"
    scen.write_text(scenario_text(n))
    cmd = [sys.executable, str(ROOT / "deploy" / "launch.py"), str(scen), "--out",
           str(out / f"fleet_{n}"), "--domain", str(domain), "--vendor", a.vendor,
           "--set", f"duration_s={a.duration_s}", "--quiet", "--ready-timeout", "120",
           "--input-timeout", "90"]
    if a.discovery_server:
        cmd.append("--discovery-server")
    if a.vehicle_processes:
        cmd.append("--vehicle-processes")
    row = {"vehicles": n, "vendor": a.vendor, "duration_s": a.duration_s,
           "discovery": "server" if a.discovery_server else "unicast peers",
           "deployment": "one process per vehicle" if a.vehicle_processes
           else "five services per vehicle"}
    with Counter(domain, 11811 + domain if a.discovery_server else None) as counter:
        t0 = time.monotonic()
        p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                             preexec_fn=die_with_parent)
        ready_s = None
        lines = []
        for line in p.stdout:
            lines.append(line)
            if ready_s is None and re.search(r"all (\d+ vehicles )?ready", line):
                ready_s = time.monotonic() - t0
        _, status, usage = os.wait4(p.pid, 0)
        p.returncode = os.waitstatus_to_exitcode(status)
        wall = time.monotonic() - t0
        packets, nbytes = counter.read()
    row.update(exit_code=p.returncode, wall_s=round(wall, 2),
               discovery_s=round(ready_s, 2) if ready_s is not None else None)
    first = out / f"fleet_{n}" / ("v1" if n > 1 else "") / "metrics.json"
    if p.returncode != 0 or not first.exists():
        # What the launcher said went wrong (its own lines, not the services' tables).
        said = [l for l in lines if l.startswith("launch:") and " started " not in l]
        row["error"] = "".join((said or lines)[-6:])
        return row
    m = json.loads(first.read_text())
    if a.vehicle_processes:  # no "ready" line: each process measures its own discovery
        ready_s = max(json.loads((out / f"fleet_{n}" / f"v{k}" / "metrics.json").read_text())
                      .get("discovery_s", 0.0) for k in range(1, n + 1)) if n > 1 else None
        row["discovery_s"] = round(ready_s, 2) if ready_s is not None else None
    cpu = usage.ru_utime + usage.ru_stime
    row.update(real_time_factor=round(m["real_time_factor"], 3),
               cpu_s_per_vehicle_per_sim_s=round(cpu / n / a.duration_s, 3),
               packets_per_vehicle_per_sim_s=round(packets / n / a.duration_s),
               kbytes_per_vehicle_per_sim_s=round(nbytes / 1e3 / n / a.duration_s, 1))
    return row


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ok = [r for r in rows if "real_time_factor" in r]
    n = [r["vehicles"] for r in ok]
    panels = [("real_time_factor", "lockstep real-time factor [x]"),
              ("cpu_s_per_vehicle_per_sim_s", "CPU per vehicle [s per simulated s]"),
              ("discovery_s", "discovery to all ready [s]"),
              ("kbytes_per_vehicle_per_sim_s", "DDS traffic per vehicle [kB per simulated s]")]
    fig, axes = plt.subplots(1, 4, figsize=(16, 3.8))
    for ax, (key, label) in zip(axes, panels):
        ax.plot(n, [r[key] for r in ok], "o-")
        ax.set_xscale("log", base=2)
        ax.set_xticks(n, [str(v) for v in n])
        ax.set_xlabel("vehicles")
        ax.set_title(label, fontsize=10)
        ax.grid(alpha=0.3)
    fig.suptitle(f"bench/fleet_scale.py: {ok[0]['vendor'] if ok else ''} "
                 f"({ok[0]['discovery'] if ok else ''}, {ok[0]['deployment'] if ok else ''}), "
                 f"lockstep, UDP on loopback, {os.cpu_count()} cores")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv):
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--vehicles", default="1,2,4,8,16")
    p.add_argument("--duration-s", type=float, default=2.0)
    p.add_argument("--vendor", choices=["fastdds", "cyclonedds"], default="cyclonedds")
    p.add_argument("--domain", type=int, default=190, help="uses DOMAIN..DOMAIN+4")
    p.add_argument("--discovery-server", action="store_true",
                   help="Fast DDS through the launcher's --discovery-server (needs --vendor "
                        "fastdds)")
    p.add_argument("--vehicle-processes", action="store_true",
                   help="one process per vehicle (the launcher's --vehicle-processes)")
    p.add_argument("--budget-s", type=float, default=600.0)
    p.add_argument("--out", default=str(ROOT / "bench" / "results" / "fleet_scale"))
    a = p.parse_args(argv)
    try:
        counts = [int(v) for v in a.vehicles.split(",")]
    except ValueError:
        p.error(f"--vehicles {a.vehicles}: expected counts such as 1,2,4")
    if any(not 1 <= c <= 16 for c in counts) or not 0 < a.duration_s <= 60:
        p.error("--vehicles: 1 to 16 each; --duration-s: (0, 60]")
    if a.vehicle_processes and min(counts) < 2:
        p.error("--vehicle-processes: from 2 vehicles (a vehicles: list has 2 to 16)")
    if a.discovery_server and a.vendor != "fastdds":
        p.error("--discovery-server needs --vendor fastdds")
    if os.geteuid() != 0:
        print("fleet_scale: needs root for the iptables counting rules", file=sys.stderr)
        return 2
    # Before any flight: without matplotlib this re-executes under Debian's python3.
    sys.path.insert(0, str(ROOT / "deploy"))
    import debian_python
    debian_python.require("fleet_scale", "matplotlib")
    # SIGTERM and SIGINT unwind (the counting rule is removed, the launcher gets SIGTERM).
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda signum, _f: sys.exit(128 + signum))
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    rows, start = [], time.monotonic()
    for k, n in enumerate(counts):
        if time.monotonic() - start > a.budget_s:
            print(f"fleet_scale: budget of {a.budget_s:g} s spent; not flying {n}", flush=True)
            break
        print(f"fleet_scale: {n} vehicle(s) ...", flush=True)
        row = fly(n, a, a.domain + k % 5, out)
        print(f"  {json.dumps(row)}", flush=True)
        rows.append(row)
    (out / "fleet_scale.json").write_text(json.dumps({"date": time.strftime("%Y-%m-%dT%H:%MZ",
                                                                            time.gmtime()),
                                                      "cores": os.cpu_count(), "rows": rows},
                                                     indent=2) + "\n")
    print("\n| vehicles | real-time factor | CPU / vehicle [s/sim s] | discovery [s] | "
          "packets / vehicle / sim s | kB / vehicle / sim s |\n|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['vehicles']} | {r.get('real_time_factor', 'failed')} | "
              f"{r.get('cpu_s_per_vehicle_per_sim_s', '-')} | {r.get('discovery_s', '-')} | "
              f"{r.get('packets_per_vehicle_per_sim_s', '-')} | "
              f"{r.get('kbytes_per_vehicle_per_sim_s', '-')} |")
    if any("real_time_factor" in r for r in rows):
        plot(rows, out / "fleet_scale.png")
        print(f"wrote {out / 'fleet_scale.json'} and {out / 'fleet_scale.png'}")
    return 0 if all(r.get("exit_code") == 0 for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
