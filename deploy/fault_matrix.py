#!/usr/bin/env python3
"""The fault matrix: scenario x faulty link x latency x dropout, flown in lockstep by the in-process
runner (blf_inprocess) with the scenario's fault injection (docs/faults.md), one run per cell, in
parallel. Writes matrix.csv, matrix.md and one heatmap PNG per scenario (min margin to R_i against
latency and dropout, one panel per link).

  deploy/fault_matrix.py                      # the full grid, both cores
  deploy/fault_matrix.py --scenarios s2 --links VehicleState@position_control --jobs 2
"""
import argparse
import concurrent.futures as cf
import csv
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import debian_python

debian_python.require("fault_matrix", "numpy", "matplotlib")
import matplotlib  # noqa: E402
matplotlib.use("Agg")

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCENARIOS = {"s1": "s1_stationary.yaml", "s2": "s2_moving.yaml", "s3": "s3_start_inside.yaml"}
LINKS = ["VehicleState@position_control", "VehicleState@attitude_control",
         "ObstacleTruth@perception", "ObstacleTrack@position_control",
         "AttitudeSetpoint@attitude_control", "ThrustTorque@mixer", "RotorCommand@plant_sim"]
# Gilbert-Elliott: 1/6 of messages lost on average, in bursts of 4 on average.
BURST = "burst: {p_good_to_bad: 0.05, p_bad_to_good: 0.25}"
# The colour scale of the heatmaps: barrier contacts leave margins of a few mm.
SCALE_M = 0.01
COLUMNS = ["scenario", "link", "latency_ms", "dropout", "compensation", "goal_reached",
           "final_error_m", "min_margin_m", "violation_steps", "failsafe_activations", "diverged",
           "diverged_reason", "dropped", "messages"]


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--scenarios", default="s1,s2,s3", help="comma list of s1, s2, s3")
    p.add_argument("--links", default=",".join(LINKS), help="comma list of TOPIC@READER")
    p.add_argument("--latencies-ms", default="0,2,5,10,20,50")
    p.add_argument("--dropouts", default="0,0.1,0.3,0.5,burst",
                   help="Bernoulli probabilities, and 'burst' for the Gilbert-Elliott setting")
    p.add_argument("--compensation", choices=["off", "on", "both"], default="both",
                   help="latency compensation of the position controller (both: the VehicleState "
                        "links to position_control are flown with it off and on)")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    p.add_argument("--out", default=str(ROOT / "out" / "fault_matrix"))
    p.add_argument("--bin", default=str(ROOT / "build" / "services" / "blf_inprocess"))
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="extra scenario override for every cell (e.g. duration_s=20)")
    a = p.parse_args(argv)
    a.scenarios = a.scenarios.split(",")
    for s in a.scenarios:
        if s not in SCENARIOS:
            p.error(f"--scenarios: unknown scenario '{s}' (one of {', '.join(SCENARIOS)})")
    a.links = a.links.split(",")
    for link in a.links:
        if link not in LINKS:
            p.error(f"--links: unknown link '{link}' (one of {', '.join(LINKS)})")
    try:
        a.latencies = [float(x) for x in a.latencies_ms.split(",")]
        a.drops = [x if x == "burst" else float(x) for x in a.dropouts.split(",")]
    except ValueError as e:
        p.error(f"bad number in --latencies-ms or --dropouts: {e}")
    if any(x < 0 for x in a.latencies) or any(x != "burst" and not 0 <= x <= 1 for x in a.drops):
        p.error("latencies must be >= 0 and dropouts in [0, 1]")
    if not pathlib.Path(a.bin).exists():
        p.error(f"{a.bin} not found: build first (deploy/build.sh)")
    return a


def cells(a):
    for scen in a.scenarios:
        for link in a.links:
            comps = [False]
            if link == "VehicleState@position_control":
                comps = {"off": [False], "on": [True], "both": [False, True]}[a.compensation]
            for comp in comps:
                for lat in a.latencies:
                    for drop in a.drops:
                        yield scen, link, lat, drop, comp


def fly(a, cell, workdir):
    scen, link, lat, drop, comp = cell
    topic, reader = link.split("@")
    loss = BURST if drop == "burst" else f"drop_probability: {drop}"
    spec = f"[{{topic: {topic}, reader: {reader}, latency_ms: {lat}, {loss}}}]"
    out = pathlib.Path(workdir) / f"{scen}_{topic}_{reader}_{lat}_{drop}_{int(comp)}"
    cmd = [a.bin, str(ROOT / "deploy" / "scenarios" / SCENARIOS[scen]), "--out", str(out),
           "--decimation", "100000", "--set", f"faults.links={spec}",
           "--set", f"position_control.latency_compensation={'true' if comp else 'false'}"]
    for s in a.set:
        cmd += ["--set", s]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    if r.returncode not in (0, 1):
        raise RuntimeError(f"{' '.join(cmd)}\n{r.stdout}{r.stderr}")
    m = json.loads((out / "metrics.json").read_text())
    counters = next(iter(m["faults"].values()), {"dropped": 0, "messages": 0})
    return {"scenario": scen, "link": link, "latency_ms": lat, "dropout": drop,
            "compensation": "on" if comp else "off",
            "goal_reached": m["time_to_goal_s"] is not None,
            "final_error_m": m["final_position_error_m"],
            "min_margin_m": min(o["min_margin_m"] for o in m["obstacles"]),
            "violation_steps": sum(o["violation_steps"] for o in m["obstacles"]),
            "failsafe_activations": m["failsafe_activations"],
            "diverged": m["diverged"], "diverged_reason": m["diverged_reason"],
            "dropped": counters["dropped"], "messages": counters["messages"]}


def write_markdown(rows, path):
    """One table per (scenario, link): latency down, dropout across; each cell 'margin [m]' with
    a mark: ok = safe and goal reached, X = barrier crossed, D = diverged otherwise."""
    lines = ["# Fault matrix", "",
             "Min margin to R_i [m] per cell; `ok` safe and at the goal, `safe` safe but not at "
             "the goal, `X` barrier crossed, `D` diverged (not a barrier), `F` failsafe engaged.",
             ""]
    keys = sorted({(r["scenario"], r["link"], r["compensation"]) for r in rows},
                  key=lambda k: (k[0], LINKS.index(k[1]), k[2]))
    for scen, link, comp in keys:
        sub = [r for r in rows if (r["scenario"], r["link"], r["compensation"]) == (scen, link, comp)]
        lats = sorted({r["latency_ms"] for r in sub})
        drops = list(dict.fromkeys(r["dropout"] for r in sub))
        title = f"## {scen}: {link}" + (" (latency compensation on)" if comp == "on" else "")
        lines += [title, "", "| latency [ms] | " + " | ".join(
            f"drop {d}" if d == "burst" else f"drop {int(100 * d)} %" for d in drops) + " |",
                  "|---" * (len(drops) + 1) + "|"]
        for lat in lats:
            cells_ = []
            for d in drops:
                r = next(x for x in sub if x["latency_ms"] == lat and x["dropout"] == d)
                crossed = r["violation_steps"] > 0
                mark = ("X" if crossed else "D") if r["diverged"] else ("ok" if r["goal_reached"] else "safe")
                if r["failsafe_activations"] > 0:
                    mark += " F"
                cells_.append(f"{r['min_margin_m']:.3f} {mark}")
            lines.append(f"| {lat:g} | " + " | ".join(cells_) + " |")
        lines.append("")
    path.write_text("\n".join(lines))


def draw_heatmaps(rows, out):
    import matplotlib.pyplot as plt
    import numpy as np
    files = []
    for scen in sorted({r["scenario"] for r in rows}):
        keys = sorted({(r["link"], r["compensation"]) for r in rows if r["scenario"] == scen},
                      key=lambda k: (LINKS.index(k[0]), k[1]))
        n = len(keys)
        cols = min(4, n)
        rows_ = (n + cols - 1) // cols
        fig, axes = plt.subplots(rows_, cols, figsize=(4.2 * cols, 3.6 * rows_), squeeze=False,
                                 constrained_layout=True)
        for ax, (link, comp) in zip(axes.flat, keys):
            sub = [r for r in rows if r["scenario"] == scen and r["link"] == link and r["compensation"] == comp]
            lats = sorted({r["latency_ms"] for r in sub})
            drops = list(dict.fromkeys(r["dropout"] for r in sub))
            z = np.full((len(lats), len(drops)), np.nan)
            for r in sub:
                i, j = lats.index(r["latency_ms"]), drops.index(r["dropout"])
                # A diverged run's margin is not a margin: show it as the floor of the scale.
                z[i, j] = -SCALE_M if r["diverged"] else r["min_margin_m"]
                mark = ("X" if r["violation_steps"] > 0 else "D") if r["diverged"] else ""
                ax.text(j, i, mark + ("F" if r["failsafe_activations"] > 0 else ""),
                        ha="center", va="center", fontsize=8)
            im = ax.imshow(np.clip(z, -SCALE_M, SCALE_M), cmap="RdYlGn", vmin=-SCALE_M,
                           vmax=SCALE_M, aspect="auto", origin="lower")
            ax.set_xticks(range(len(drops)), [str(d) if d == "burst" else f"{int(100 * d)}%" for d in drops])
            ax.set_yticks(range(len(lats)), [f"{l:g}" for l in lats])
            ax.set_xlabel("dropout [-]")
            ax.set_ylabel("latency [ms]")
            ax.set_title(link.replace("@", " -> ") + (" (comp.)" if comp == "on" else ""), fontsize=9)
        for ax in list(axes.flat)[n:]:
            ax.axis("off")
        fig.colorbar(im, ax=axes.ravel().tolist(),
                     label=f"min margin d - R_i [m] (clipped at +-{SCALE_M:g}; diverged: -{SCALE_M:g})")
        fig.suptitle(f"{scen}: min margin to R_i under injected faults (lockstep); "
                     "X barrier crossed, D diverged, F failsafe engaged")
        f = out / f"heatmap_{scen}.png"
        fig.savefig(f, dpi=90)
        plt.close(fig)
        files.append(f)
    return files


def main(argv=None):
    a = parse_args(sys.argv[1:] if argv is None else argv)
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    todo = list(cells(a))
    rows, t0 = [], time.monotonic()
    with tempfile.TemporaryDirectory(prefix="blf_matrix_") as work, \
            cf.ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
        futures = [pool.submit(fly, a, c, work) for c in todo]
        try:
            for i, f in enumerate(cf.as_completed(futures), 1):
                rows.append(f.result())
                if i % 10 == 0 or i == len(todo):
                    print(f"fault_matrix: {i}/{len(todo)} runs, {time.monotonic() - t0:.0f} s",
                          file=sys.stderr, flush=True)
        except BaseException:
            for f in futures:
                f.cancel()
            raise
    rows.sort(key=lambda r: (r["scenario"], LINKS.index(r["link"]), r["compensation"],
                             r["latency_ms"], str(r["dropout"])))
    with open(out / "matrix.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    write_markdown(rows, out / "matrix.md")
    figs = draw_heatmaps(rows, out)
    print(f"fault_matrix: {len(rows)} runs in {time.monotonic() - t0:.0f} s; wrote "
          f"{out / 'matrix.csv'}, {out / 'matrix.md'}, " + ", ".join(str(x) for x in figs))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        sys.exit(130)
