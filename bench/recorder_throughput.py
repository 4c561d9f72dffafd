#!/usr/bin/env python3
"""Recorder throughput: the highest rate the recorder takes without a missing sample.

For each vendor and compression, steps the offered rate up (doubling from --start-hz), then
bisects twice between the last lossless rate and the first lossy one. One step = a fresh
`recorder --topics VehicleState` and `blf_rec_load` (bench/recorder_load.cpp) publishing
VehicleState (172 B CDR payloads) through the bus seam for --step-s seconds at the rate, on a
DDS domain of its own. A step is lossless when the recorder received every sample sent (its
per-writer gap count against writer_seq is 0, and received == sent); it passes when it is
lossless and the publisher reached 95 % of the rate (a reliable writer throttled by the
recorder's acks offers less, losing nothing). The result per configuration is the lossless step
with the most messages per second. Reported per step: msgs/s and MB/s (CDR payload and MCAP file
bytes) over the publishing interval, and the recorder's CPU use (from wait4).

Bounded: every process is tracked by PID and stopped (SIGTERM, then SIGKILL) on a timeout; the
whole run stops stepping when --budget-s is spent (about 2 minutes by default).

Usage: bench/recorder_throughput.py [--vendors fastdds,cyclonedds] [--compression zstd,none]
       [--qos lockstep|realtime] [--step-s 2] [--start-hz 2000] [--max-hz 128000]
       [--budget-s 150] [--domain 150 (uses 150..169)] [--out bench/results/recorder_throughput]
Writes <out>/recorder_throughput.json and prints a markdown table. Exit 0 when every
configuration had a lossless step, 1 otherwise.
"""
import argparse
import ctypes
import json
import math
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
PR_SET_PDEATHSIG = 1


def dds_environment():
    env = dict(os.environ)
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(ROOT / "deploy/dds/fastdds_loopback.xml")
    env["SKIP_DEFAULT_XML_FILE"] = "1"
    env["CYCLONEDDS_URI"] = "file://" + str(ROOT / "deploy/dds/cyclonedds_loopback.xml")
    for f in (env["FASTRTPS_DEFAULT_PROFILES_FILE"], env["CYCLONEDDS_URI"][len("file://"):]):
        if not pathlib.Path(f).is_file():
            sys.exit(f"recorder_throughput: {f} missing: refusing to run DDS off loopback")
    return env


def die_with_parent():
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def reap(p, timeout):
    """Waits for `p` up to `timeout` s (then SIGTERM, then SIGKILL); returns (rc, cpu_s)."""
    deadline = time.monotonic() + timeout
    sig = None
    while True:
        pid, status, ru = os.wait4(p.pid, os.WNOHANG)
        if pid == p.pid:
            p.returncode = os.waitstatus_to_exitcode(status)
            return p.returncode, ru.ru_utime + ru.ru_stime
        if time.monotonic() > deadline:
            if sig is None:
                sig = signal.SIGTERM
            elif sig == signal.SIGTERM:
                sig = signal.SIGKILL
            else:
                raise RuntimeError(f"pid {p.pid} survived SIGKILL")
            print(f"  pid {p.pid} ({p.args[0]}) timed out; {sig.name}", file=sys.stderr)
            p.send_signal(sig)
            deadline = time.monotonic() + 3.0
        time.sleep(0.02)


def best_of(rows):
    """The lossless step with the most messages per second, if any."""
    ok = [r for r in rows if r.get("lossless")]
    return max(ok, key=lambda r: r["msgs_per_s"]) if ok else None


class Bench:
    def __init__(self, a):
        self.a = a
        self.env = dds_environment()
        self.bin = pathlib.Path(a.build_dir)
        self.out = pathlib.Path(a.out)
        self.runs = self.out / "runs"
        self.step_no = 0
        self.t0 = time.monotonic()
        self.live = []  # processes of the step in progress, stopped by PID on exit

    def domain(self):
        d = self.a.domain + self.step_no % 20  # 20 domains from --domain, one per step
        self.step_no += 1
        return d

    def step(self, vendor, compression, rate):
        domain = self.domain()
        d = self.runs / f"{vendor}_{compression}_{int(rate)}"
        shutil.rmtree(d, ignore_errors=True)
        d.mkdir(parents=True)
        count = max(1, int(round(rate * self.a.step_s)))
        rec_cmd = [str(self.bin / "services/recorder"), "--scenario", str(self.a.scenario),
                   "--topics", "VehicleState", "--out", str(d), "--domain", str(domain),
                   "--vendor", vendor, "--mode", self.a.qos, "--compression", compression]
        load_cmd = [str(self.bin / "bench/blf_rec_load"), "--vendor", vendor, "--domain",
                    str(domain), "--rate-hz", str(rate), "--count", str(count), "--qos",
                    self.a.qos, "--ready-file", str(d / "ready" / "recorder"), "--scenario",
                    str(self.a.scenario), "--timeout",
                    str(self.a.step_s * 2 + 15)]
        row = {"vendor": vendor, "compression": compression, "qos": self.a.qos,
               "target_hz": rate, "domain": domain, "lossless": False, "passed": False}
        with open(d / "recorder.log", "w") as rlog, open(d / "load.log", "w") as llog:
            try:
                rec = subprocess.Popen(rec_cmd, stdout=rlog, stderr=subprocess.STDOUT,
                                       env=self.env, preexec_fn=die_with_parent)
            except OSError as e:  # e.g. the binary is being relinked
                row["error"] = f"cannot start the recorder: {e}"
                return row
            self.live.append(rec)
            try:
                load = subprocess.Popen(load_cmd, stdout=subprocess.PIPE, stderr=llog,
                                        env=self.env, preexec_fn=die_with_parent)
            except OSError as e:
                reap(rec, 0.0)
                self.live.remove(rec)
                row["error"] = f"cannot start blf_rec_load: {e}"
                return row
            self.live.append(load)
            try:
                out, _ = load.communicate(timeout=self.a.step_s * 2 + 20)
            except subprocess.TimeoutExpired:
                load.kill()
                out, _ = load.communicate()
            self.live.remove(load)
            rec_rc, rec_cpu = reap(rec, 10.0)
            self.live.remove(rec)
        row.update(load_rc=load.returncode, recorder_rc=rec_rc,
                   recorder_cpu_s=round(rec_cpu, 3), loadavg_1min=os.getloadavg()[0])
        try:
            lj = json.loads(out.decode().strip().splitlines()[-1])
            rj = json.loads((d / "recorder.json").read_text())
        except (IndexError, ValueError, OSError) as e:
            row["error"] = f"no result ({e}); see {d}"
            return row
        t = rj["topics"]["VehicleState"]
        secs = lj["publish_s"]
        row.update(
            sent=lj["sent"], achieved_hz=round(lj["achieved_rate_hz"], 1),
            received=t["received"], missing=t["missing"], lost=lj["sent"] - t["received"],
            payload_bytes=t["payload_bytes"], file_bytes=rj["bytes"], publish_s=round(secs, 3),
            recorder_wall_s=round(rj["wall_time_s"], 3),
            recorder_cpu_pct=round(100.0 * rec_cpu / rj["wall_time_s"], 1),
            msgs_per_s=round(t["received"] / secs, 1),
            payload_mb_s=round(t["payload_bytes"] / secs / 1e6, 3),
            file_mb_s=round(rj["bytes"] / secs / 1e6, 3))
        # Lossless: nothing missing. Passed: lossless at 95 % of the target rate (a reliable
        # writer throttled by the recorder's acks offers less than the target, losing nothing).
        row["lossless"] = rec_rc == 0 and lj["complete"] and t["missing"] == 0 and row["lost"] == 0
        row["passed"] = row["lossless"] and lj["achieved_rate_hz"] >= 0.95 * rate
        return row

    def budget_left(self):
        return self.a.budget_s - (time.monotonic() - self.t0)

    def sweep(self, vendor, compression):
        """Doubles the rate while nothing is lost, then bisects twice between the last lossless
        rate and the first lossy one. Stops early, without bisecting, once the publisher is
        throttled (below 95 % of the target and under 10 % more than the previous step).
        Returns (best lossless row, all rows, truncated by the budget)."""
        rows, lo, fail, prev = [], None, None, 0.0
        need = self.a.step_s + 3.0  # one step's wall time, roughly [s]
        rate = self.a.start_hz
        while rate <= self.a.max_hz:
            if self.budget_left() < need:
                return best_of(rows), rows, True
            r = self.step(vendor, compression, rate)
            rows.append(r)
            self.show(r)
            if "error" in r:  # no measurement: no bisection either
                return best_of(rows), rows, False
            if not r["lossless"]:
                fail = rate
                break
            lo = rate
            if not r["passed"] and r["achieved_hz"] < 1.1 * prev:
                return best_of(rows), rows, False
            prev = r["achieved_hz"]
            rate *= 2
        for _ in range(2 if fail and lo else 0):
            mid = round(math.sqrt(lo * fail), -2)
            if mid <= lo or mid >= fail or self.budget_left() < need:
                break
            r = self.step(vendor, compression, mid)
            rows.append(r)
            self.show(r)
            if "error" in r:
                break
            if r["lossless"]:
                lo = mid
            else:
                fail = mid
        return best_of(rows), rows, False

    @staticmethod
    def show(r):
        if "error" in r:
            print(f"  {r['vendor']:10} {r['compression']:4} {r['target_hz']:>8.0f}/s: "
                  f"{r['error']}", flush=True)
            return
        print(f"  {r['vendor']:10} {r['compression']:4} {r['target_hz']:>8.0f}/s: "
              f"achieved {r['achieved_hz']:>8.0f}/s, received {r['received']}/{r['sent']}, "
              f"missing {r['missing']}, {r['payload_mb_s']:.2f} MB/s payload, "
              f"{r['file_mb_s']:.2f} MB/s file, recorder CPU {r['recorder_cpu_pct']:.0f} %, "
              f"load {r['loadavg_1min']:.1f} "
              f"-> {'pass' if r['passed'] else 'lossless' if r['lossless'] else 'LOST'}",
              flush=True)

    def stop_live(self):
        for p in self.live:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
                try:
                    p.wait(timeout=3)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
        self.live = []


def main(argv):
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--vendors", default="fastdds,cyclonedds")
    p.add_argument("--compression", default="zstd,none")
    p.add_argument("--qos", choices=["lockstep", "realtime"], default="lockstep",
                   help="QoS of the stream (the recorder's --mode): lockstep is reliable, "
                        "keep-last 1024; realtime is best effort, keep-last 1")
    p.add_argument("--step-s", type=float, default=2.0, help="publishing time per step [s]")
    p.add_argument("--start-hz", type=float, default=2000.0)
    p.add_argument("--max-hz", type=float, default=128000.0)
    p.add_argument("--budget-s", type=float, default=150.0, help="stop stepping after this [s]")
    p.add_argument("--domain", type=int, default=150,
                   help="first of the 20 DDS domains the steps use in turn")
    p.add_argument("--scenario", default=str(ROOT / "deploy/scenarios/s1_stationary.yaml"))
    p.add_argument("--build-dir", default=os.environ.get("BLF_BUILD_DIR", str(ROOT / "build")))
    p.add_argument("--out", default=str(ROOT / "bench/results/recorder_throughput"))
    a = p.parse_args(argv)
    if not 0 <= a.domain <= 212:
        p.error("--domain must lie in 0..212 (it uses 20 domains from there)")
    for exe in ("services/recorder", "bench/blf_rec_load"):
        if not (pathlib.Path(a.build_dir) / exe).exists():
            sys.exit(f"recorder_throughput: {a.build_dir}/{exe} missing; build first")
    b = Bench(a)

    def on_signal(signum, _frame):
        b.stop_live()
        sys.exit(130)
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)

    summary, all_rows, ok = [], [], True
    try:
        for vendor in a.vendors.split(","):
            for comp in a.compression.split(","):
                best, rows, truncated = b.sweep(vendor, comp)
                all_rows += rows
                ok = ok and best is not None
                summary.append({"vendor": vendor, "compression": comp, "best": best,
                                "first_lossy": next((r for r in rows if not r.get("lossless")),
                                                    None),
                                "last": rows[-1] if rows else None,
                                "truncated": truncated})
    finally:
        b.stop_live()
    print(f"\nRecorder throughput, VehicleState, {a.qos} QoS, {a.step_s:g} s per step "
          f"({time.monotonic() - b.t0:.0f} s in all):\n")
    print("| vendor | compression | max rate, 0 lost [msg/s] | payload [MB/s] | file [MB/s] "
          "| recorder CPU | first lossy step |")
    print("|---|---|---|---|---|---|---|")
    for s in summary:
        bst, ff, last = s["best"], s["first_lossy"], s["last"]
        cells = ([f"{bst['msgs_per_s']:.0f}", f"{bst['payload_mb_s']:.2f}",
                  f"{bst['file_mb_s']:.2f}", f"{bst['recorder_cpu_pct']:.0f} %"]
                 if bst else ["none", "-", "-", "-"])
        if ff is not None and "error" in ff:
            fails = f"{ff['target_hz']:.0f}/s: no result"
        elif ff is not None:
            fails = (f"{ff['target_hz']:.0f}/s: {ff['received']} of {ff['sent']} "
                     f"({ff['missing']} missing)")
        elif last is not None and not last["passed"]:
            fails = (f"none; publisher throttled at {last['achieved_hz']:.0f}/s "
                     f"of {last['target_hz']:.0f}")
        else:
            fails = "none up to --max-hz" + (" (budget spent)" if s["truncated"] else "")
        print(f"| {s['vendor']} | {s['compression']} | " + " | ".join(cells) + f" | {fails} |")
    result = {"date": time.strftime("%Y-%m-%d %H:%M:%S"), "qos": a.qos, "step_s": a.step_s,
              "topic": "VehicleState", "payload_bytes_per_msg": 172, "cpus": os.cpu_count(),
              "loadavg_end": os.getloadavg(), "summary": summary, "steps": all_rows}
    b.out.mkdir(parents=True, exist_ok=True)
    (b.out / "recorder_throughput.json").write_text(json.dumps(result, indent=2) + "\n")
    print(f"\nwrote {b.out / 'recorder_throughput.json'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
