#!/usr/bin/env python3
"""Recording overhead: lockstep real-time factor of S1 with and without the recorder, and the
recording's size per simulated minute, zstd and uncompressed.

Per vendor, flies S1 (deploy/scenarios/s1_stationary.yaml, --duration-s simulated, lockstep)
through deploy/launch.py three ways: without --record, with --record (zstd, the default) and
with --recorder-opt=--compression=none; --repeats times each, interleaved so that a disturbance
of the machine spreads over all three. Reports the median (and range) of metrics.json's
real_time_factor, and the recorder's file size scaled to MB per simulated minute, its message
count and missing samples.

Bounded: every launch has a timeout (the launcher stops its own services by PID), and no new run
starts once --budget-s is spent.

Usage: bench/recording_overhead.py [--vendors fastdds,cyclonedds] [--repeats 3]
       [--duration-s 20] [--budget-s 170] [--domain 170 (uses 170..189)]
       [--out bench/results/recording_overhead]
Writes <out>/recording_overhead.json and prints a markdown table. Exit 0 when every run flew.
"""
import argparse
import json
import os
import pathlib
import shutil
import statistics
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
CONFIGS = [("off", []), ("zstd", ["--record"]), ("none", ["--recorder-opt=--compression=none"])]


def main(argv):
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--vendors", default="fastdds,cyclonedds")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--duration-s", type=float, default=20.0, help="simulated time per run [s]")
    p.add_argument("--budget-s", type=float, default=170.0, help="no new run after this [s]")
    p.add_argument("--domain", type=int, default=170,
                   help="first of the 20 DDS domains the runs use in turn")
    p.add_argument("--scenario", default=str(ROOT / "deploy/scenarios/s1_stationary.yaml"))
    p.add_argument("--out", default=str(ROOT / "bench/results/recording_overhead"))
    a = p.parse_args(argv)
    if not 0 <= a.domain <= 212:
        p.error("--domain must lie in 0..212 (it uses 20 domains from there)")
    out = pathlib.Path(a.out)
    t0 = time.monotonic()
    runs, ok, n = [], True, 0
    for rep in range(a.repeats):
        for vendor in a.vendors.split(","):
            for cfg, extra in CONFIGS:
                if time.monotonic() - t0 > a.budget_s:
                    print(f"budget of {a.budget_s:g} s spent; stopping", flush=True)
                    ok = False
                    break
                d = out / "runs" / f"{vendor}_{cfg}_{rep}"
                shutil.rmtree(d, ignore_errors=True)
                cmd = [sys.executable, str(ROOT / "deploy/launch.py"), a.scenario, "--mode",
                       "lockstep", "--vendor", vendor, "--set", f"duration_s={a.duration_s:g}",
                       "--domain", str(a.domain + n % 20), "--out", str(d), "--quiet"] + extra
                n += 1
                try:
                    r = subprocess.run(cmd, capture_output=True, text=True,
                                       timeout=a.duration_s * 5 + 60)
                    rc = r.returncode
                except subprocess.TimeoutExpired:
                    rc = 124  # subprocess.run killed the launcher; its children get SIGTERM
                row = {"vendor": vendor, "recording": cfg, "repeat": rep, "launcher_rc": rc}
                try:
                    m = json.loads((d / "metrics.json").read_text())
                    row["real_time_factor"] = m["real_time_factor"]
                    row["wall_time_s"] = m["wall_time_s"]
                    rec = m["services"].get("recorder")
                    if rec:
                        row.update(bytes=rec["bytes"], messages=rec["messages"],
                                   missing=rec["missing"], payload_bytes=rec.get("payload_bytes"),
                                   mb_per_sim_min=rec["bytes"] / 1e6 * 60.0 / m["duration_s"])
                except (OSError, ValueError, KeyError) as e:
                    row["error"] = str(e)
                ok = ok and rc == 0 and "error" not in row
                runs.append(row)
                extra_txt = (f", {row['mb_per_sim_min']:.2f} MB/sim-min, "
                             f"{row['messages']} msgs, {row['missing']} missing"
                             if "bytes" in row else "")
                print(f"  {vendor:10} record {cfg:4} #{rep}: rc {rc}, "
                      f"RTF {row.get('real_time_factor', float('nan')):.2f}{extra_txt}",
                      flush=True)
    print(f"\nS1 lockstep, {a.duration_s:g} s simulated, {a.repeats} runs each "
          f"({time.monotonic() - t0:.0f} s in all); median [min-max]:\n")
    print("| vendor | recording | real-time factor | MB per simulated minute | missing |")
    print("|---|---|---|---|---|")
    summary = []
    for vendor in a.vendors.split(","):
        for cfg, _ in CONFIGS:
            rs = [r for r in runs if r["vendor"] == vendor and r["recording"] == cfg
                  and "real_time_factor" in r]
            if not rs:
                continue
            rtf = [r["real_time_factor"] for r in rs]
            size = [r["mb_per_sim_min"] for r in rs if "mb_per_sim_min" in r]
            miss = sum(r.get("missing", 0) for r in rs)
            s = {"vendor": vendor, "recording": cfg, "runs": len(rs),
                 "rtf_median": statistics.median(rtf), "rtf_min": min(rtf), "rtf_max": max(rtf)}
            cells = [f"{s['rtf_median']:.2f}x [{s['rtf_min']:.2f}-{s['rtf_max']:.2f}]", "-", "-"]
            if size:
                s.update(mb_per_sim_min=statistics.median(size), missing=miss)
                cells[1:] = [f"{s['mb_per_sim_min']:.2f}", str(miss)]
            summary.append(s)
            print(f"| {vendor} | {cfg} | " + " | ".join(cells) + " |")
    out.mkdir(parents=True, exist_ok=True)
    (out / "recording_overhead.json").write_text(json.dumps(
        {"date": time.strftime("%Y-%m-%d %H:%M:%S"), "duration_s": a.duration_s,
         "cpus": os.cpu_count(), "loadavg_end": os.getloadavg(), "summary": summary,
         "runs": runs}, indent=2) + "\n")
    print(f"\nwrote {out / 'recording_overhead.json'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
