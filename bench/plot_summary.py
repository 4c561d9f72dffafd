#!/usr/bin/env python3
"""One summary figure of bench/run_benchmarks.sh's results.

Left: the lockstep real-time factor of S1 per deployment and transport (UDP on loopback, shared
memory), each beside its target, with the in-process runner's figure in the title. Right: the
distribution of the real-time sense-to-actuate latency (VehicleState published -> its
RotorCommand at plant_sim) per deployment, from plant_sim's percentiles 0..100 (with 99.5, 99.9
and 99.99), on a log scale of 1 - F so that the tail shows.

Usage: bench/plot_summary.py [--results bench/results/benchmarks.json] [--out bench/results/summary.png]
Exit 0 when the figure was written; 2 on a missing or unreadable results file, or one without
part (a) or (b).
"""
import argparse
import json
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent / "deploy"))
import debian_python  # noqa: E402

debian_python.require("plot_summary", "numpy", "matplotlib")
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent.parent
# (key in benchmarks.json, label, transport)
DEPLOYMENTS = [("fastdds", "Fast DDS", "UDP"), ("fastdds_shm", "Fast DDS", "SHM"),
               ("cyclonedds", "Cyclone DDS", "UDP"), ("cyclonedds_shm", "Cyclone DDS", "iceoryx"),
               ("mixed", "mixed", "UDP")]
COLOURS = {"UDP": "#4477aa", "SHM": "#66ccee", "iceoryx": "#66ccee"}


def plot(results, out):
    lock, rt = results.get("lockstep"), results.get("realtime")
    if not lock or not rt:
        raise ValueError("the results have no part (a) lockstep or (b) realtime")
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.8))

    names, rtf, targets, colours = [], [], [], []
    for key, label, transport in DEPLOYMENTS:
        row = lock.get(key) or {}
        if row.get("real_time_factor") is None:
            continue
        names.append(f"{label}\n{transport}")
        rtf.append(row["real_time_factor"])
        targets.append(row.get("target_min"))
        colours.append(COLOURS[transport])
    x = np.arange(len(names))
    ax1.bar(x, rtf, color=colours)
    for i, (v, t) in enumerate(zip(rtf, targets)):
        ax1.text(i, v, f"{v:.1f}x", ha="center", va="bottom", fontsize=9)
        if t:
            ax1.plot([i - 0.4, i + 0.4], [t, t], color="#cc3311", lw=1.5)
    ax1.plot([], [], color="#cc3311", lw=1.5, label="target (issue 13)")
    ax1.set_xticks(x, names, fontsize=9)
    ax1.set_ylabel("lockstep real-time factor [x]")
    ip = (lock.get("inprocess") or {}).get("real_time_factor")
    ax1.set_title("S1 lockstep, distributed" + (f" (in-process: {ip:.0f}x)" if ip else ""))
    ax1.legend(loc="upper left", fontsize=9)
    ax1.grid(axis="y", alpha=0.3)

    drawn = 0
    for key, label, transport in DEPLOYMENTS:
        q = (rt.get(key) or {}).get("quantiles_ms")
        if not q or not q.get("ms"):
            continue
        p = np.array(q["percent"], dtype=float)
        ms = np.array(q["ms"], dtype=float)
        tail = np.maximum(1.0 - p / 100.0, 1e-5)  # the 100th percentile drawn at 1e-5
        ax2.step(ms, tail, where="post", label=f"{label} {transport}",
                 color=COLOURS[transport] if label != "mixed" else "#999933",
                 ls="-" if label.startswith("Fast") else ("--" if label.startswith("Cyc") else ":"))
        drawn += 1
    if drawn == 0:
        raise ValueError("part (b) has no latency percentiles (quantiles_ms)")
    ax2.set_yscale("log")
    ax2.set_xscale("log")
    ax2.set_xlabel("sense-to-actuate latency [ms]")
    ax2.set_ylabel("fraction of steps slower (1 - F)")
    ax2.axhline(0.01, color="#bbbbbb", lw=0.8)
    ax2.text(ax2.get_xlim()[0], 0.011, " p99", fontsize=8, color="#888888")
    ax2.set_title("real time, three hops per step")
    ax2.legend(fontsize=8)
    ax2.grid(alpha=0.3, which="both")
    machine = results.get("machine", {})
    fig.suptitle(f"bench/run_benchmarks.sh, {results.get('date', '')}, "
                 f"{machine.get('cores', '?')} cores", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--results", default=str(ROOT / "bench/results/benchmarks.json"))
    ap.add_argument("--out", default=str(ROOT / "bench/results/summary.png"))
    a = ap.parse_args(argv)
    try:
        results = json.loads(pathlib.Path(a.results).read_text())
        plot(results, a.out)
    except (OSError, ValueError) as e:
        print(f"plot_summary: {a.results}: {e}", file=sys.stderr)
        return 2
    print(f"plot_summary: wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
