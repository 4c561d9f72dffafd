#!/usr/bin/env python3
"""The fault matrix: scenario x faulty link x latency x dropout x safety filter, flown in lockstep by
the in-process runner (blf_inprocess) with the scenario's fault injection (docs/faults.md), one run
per cell, in parallel. Writes matrix.csv, matrix.md (one table per link and the per-link limits)
and one heatmap PNG per scenario (min margin to R_i against latency and dropout, one panel per
link, one block of panels per filter setting).

  deploy/fault_matrix.py                      # the full grid, both cores
  deploy/fault_matrix.py --scenarios s2 --links VehicleState@position_control --jobs 2
  deploy/fault_matrix.py --scenarios s2 --filter off    # the matrix as it was before the filter

The safety filter (--filter): 'off' flies the scenario files as they are, the paper's design with
unlimited rotors, so the matrix of before the filter is reproduced cell for cell. 'on' adds
--set position_control.safety_filter.enabled=true and a realistic rotor limit,
--set vehicle.rotors.max_speed_rad_s=1213 (--filter-rotor-limit; 1213 rad/s is a thrust-to-weight
ratio of 3 for the shipped vehicle), since the filter's whole point is to keep the barrier with
the thrust a real vehicle has. 'both' (the default) flies every cell both ways.

Latency compensation with the filter on: the compensation axis is fixed to 'off'. With the filter
on, its own state predictor (safety_filter.predict_state, on by default) replaces
position_control.latency_compensation in the position stage: the vehicle state is predicted over
its age with the commands actually sent, and the constant-velocity compensation is not applied
at all. Flying compensation 'on' with the filter on would repeat the 'off' cells bit for bit
(checked: identical metrics and trajectory on S2 with 20 ms on VehicleState@position_control), so
those cells are not flown; with --compensation on the filter-on cells of that link are still flown
once, with compensation off. Columns added for the filter are appended at the end of matrix.csv
(filter, rotor_limit_rad_s with 0 = unlimited, max_rotor_speed_rad_s), so readers of the old
columns keep working.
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
# The colour scale of the heatmaps: barrier contacts leave margins of a few mm without the filter;
# with it the margin is its standoff (0.1 m by default) and what the faults eat of it.
SCALE_M = 0.01
FILTER_SCALE_M = 0.2
# The rotor limit of the filter-on cells: 4 k_l w^2 = 3 m g for the shipped vehicle (2 kg, k_l 1e-5).
FILTER_ROTOR_LIMIT = 1213.0
ROTOR_KEY = "vehicle.rotors.max_speed_rad_s"
# The columns before the filter first, in their order; the filter's appended (old readers work).
COLUMNS = ["scenario", "link", "latency_ms", "dropout", "compensation", "goal_reached",
           "final_error_m", "min_margin_m", "violation_steps", "failsafe_activations", "diverged",
           "diverged_reason", "dropped", "messages",
           "filter", "rotor_limit_rad_s", "max_rotor_speed_rad_s"]


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--scenarios", default="s1,s2,s3", help="comma list of s1, s2, s3")
    p.add_argument("--links", default=",".join(LINKS), help="comma list of TOPIC@READER")
    p.add_argument("--latencies-ms", default="0,2,5,10,20,50")
    p.add_argument("--dropouts", default="0,0.1,0.3,0.5,burst",
                   help="Bernoulli probabilities, and 'burst' for the Gilbert-Elliott setting")
    p.add_argument("--compensation", choices=["off", "on", "both"], default="both",
                   help="latency compensation of the position controller (both: the VehicleState "
                        "links to position_control are flown with it off and on); with the "
                        "safety filter on, compensation is always off (its predictor replaces it)")
    p.add_argument("--filter", choices=["off", "on", "both"], default="both",
                   help="position_control.safety_filter: off = the scenario files as they are "
                        "(unlimited rotors, the paper's design), on = the filter with the rotor "
                        "limit of --filter-rotor-limit, both = each cell both ways")
    p.add_argument("--filter-rotor-limit", type=float, default=FILTER_ROTOR_LIMIT,
                   metavar="RAD_S",
                   help=f"vehicle.rotors.max_speed_rad_s of the filter-on cells (default "
                        f"{FILTER_ROTOR_LIMIT:g}: thrust-to-weight 3)")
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
    if not a.filter_rotor_limit > 0:
        p.error("--filter-rotor-limit must be > 0 rad/s (the filter-on cells fly limited rotors)")
    a.filters = {"off": [False], "on": [True], "both": [False, True]}[a.filter]
    if not pathlib.Path(a.bin).exists():
        p.error(f"{a.bin} not found: build first (deploy/build.sh)")
    return a


def cells(a):
    for scen in a.scenarios:
        for filt in a.filters:
            for link in a.links:
                comps = [False]
                # With the filter on, its state predictor replaces the compensation (docstring).
                if link == "VehicleState@position_control" and not filt:
                    comps = {"off": [False], "on": [True], "both": [False, True]}[a.compensation]
                for comp in comps:
                    for lat in a.latencies:
                        for drop in a.drops:
                            yield scen, link, lat, drop, comp, filt


def rotor_limit(a, filt):
    """The cell's vehicle.rotors.max_speed_rad_s: the last override wins (the runner applies them
    in order); 0 (unlimited) is what the shipped scenario files have."""
    limit = a.filter_rotor_limit if filt else 0.0
    for s in a.set:
        key, _, value = s.partition("=")
        if key.strip() == ROTOR_KEY:
            try:
                limit = float(value)
            except ValueError:
                pass  # the runner names a bad value itself
    return limit


def run_cell(cmd):
    """One run; an executable being replaced by a build ('Text file busy', or missing for a
    moment) is retried for up to 5 minutes."""
    for attempt in range(11):
        try:
            return subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        except OSError as e:  # ETXTBSY, ENOENT
            if attempt == 10:
                raise
            print(f"fault_matrix: {e}; retrying in 30 s", file=sys.stderr, flush=True)
            time.sleep(30)


def fly(a, cell, workdir):
    scen, link, lat, drop, comp, filt = cell
    topic, reader = link.split("@")
    loss = BURST if drop == "burst" else f"drop_probability: {drop}"
    spec = f"[{{topic: {topic}, reader: {reader}, latency_ms: {lat}, {loss}}}]"
    out = pathlib.Path(workdir) / f"{scen}_{topic}_{reader}_{lat}_{drop}_{int(comp)}_{int(filt)}"
    cmd = [a.bin, str(ROOT / "deploy" / "scenarios" / SCENARIOS[scen]), "--out", str(out),
           "--decimation", "100000", "--set", f"faults.links={spec}",
           "--set", f"position_control.latency_compensation={'true' if comp else 'false'}"]
    if filt:
        cmd += ["--set", "position_control.safety_filter.enabled=true",
                "--set", f"{ROTOR_KEY}={a.filter_rotor_limit:g}"]
    for s in a.set:
        cmd += ["--set", s]
    r = run_cell(cmd)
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
            "dropped": counters["dropped"], "messages": counters["messages"],
            "filter": "on" if filt else "off", "rotor_limit_rad_s": rotor_limit(a, filt),
            "max_rotor_speed_rad_s": m["max_rotor_speed_rad_s"]}


def mark_of(r):
    """ok = safe and goal reached, safe = safe but not at the goal, X = barrier crossed,
    D = diverged otherwise; F appended when a failsafe engaged."""
    crossed = r["violation_steps"] > 0
    mark = ("X" if crossed else "D") if r["diverged"] else ("ok" if r["goal_reached"] else "safe")
    return mark + (" F" if r["failsafe_activations"] > 0 else "")


def is_safe(r):
    return r["violation_steps"] == 0 and not r["diverged"]


def filter_label(filt, rows):
    limits = sorted({r["rotor_limit_rad_s"] for r in rows if r["filter"] == filt})
    rotors = ("unlimited rotors" if limits == [0.0]
              else "rotors <= " + ", ".join("unlimited" if x == 0 else f"{x:g}" for x in limits) + " rad/s")
    if filt == "off":
        return f"safety filter off (the paper's design, {rotors})"
    return f"safety filter on ({rotors}; latency compensation replaced by its predictor)"


def limit_text(sub, axis):
    """The largest latency at 0 % loss (axis 'latency_ms') or the largest loss at 0 ms (axis
    'dropout') up to which every cell of the grid is safe (no violation, not diverged); safe
    cells beyond the first unsafe one are named after it ('also')."""
    if axis == "latency_ms":
        line = sorted((r for r in sub if r["dropout"] == 0.0), key=lambda r: r["latency_ms"])
        fmt = lambda r: f"{r['latency_ms']:g} ms"
    else:
        line = sorted((r for r in sub if r["latency_ms"] == 0.0),
                      key=lambda r: (1, 0) if r["dropout"] == "burst" else (0, r["dropout"]))
        fmt = lambda r: "burst" if r["dropout"] == "burst" else f"{100 * r['dropout']:g} %"
    if not line or line[0][axis] != 0.0:
        return "n/a"  # the grid has no fault-free end on this axis
    safe = [is_safe(r) for r in line]
    k = safe.index(False) if False in safe else len(line)
    if k == 0:
        text = "none"
    elif k == 1 and len(line) > 1:
        text = f"< {fmt(line[1])}"
    else:
        text = fmt(line[k - 1])
    again = [fmt(r) + (" F" if r["failsafe_activations"] > 0 else "")
             for r, ok in zip(line[k:], safe[k:]) if ok]
    if again:
        text += f" (also {', '.join(again)})"
    return text


def write_markdown(rows, path):
    """One table per (scenario, link): latency down, dropout across, one block of rows per filter
    setting with the setting in the last column; each cell 'margin [m]' with its mark. Then, per
    scenario, the per-link limits with the filter off and on."""
    lines = ["# Fault matrix", "",
             "Min margin to R_i [m] per cell; `ok` safe and at the goal, `safe` safe but not at "
             "the goal, `X` barrier crossed, `D` diverged (not a barrier), `F` failsafe engaged.",
             ""]
    filters = [f for f in ("off", "on") if any(r["filter"] == f for r in rows)]
    lines += [f"Filter `{f}`: {filter_label(f, rows)}." for f in filters] + [""]
    scens = sorted({r["scenario"] for r in rows})
    keys_of = {scen: sorted({(r["link"], r["compensation"]) for r in rows if r["scenario"] == scen},
                            key=lambda k: (LINKS.index(k[0]), k[1])) for scen in scens}
    for scen in scens:
        for link, comp in keys_of[scen]:
            sub = [r for r in rows if (r["scenario"], r["link"], r["compensation"]) == (scen, link, comp)]
            drops = list(dict.fromkeys(r["dropout"] for r in sub))
            title = f"## {scen}: {link}" + (" (latency compensation on)" if comp == "on" else "")
            lines += [title, "", "| latency [ms] | " + " | ".join(
                f"drop {d}" if d == "burst" else f"drop {int(100 * d)} %" for d in drops) + " | filter |",
                      "|---" * (len(drops) + 2) + "|"]
            for filt in filters:
                fsub = [r for r in sub if r["filter"] == filt]
                for lat in sorted({r["latency_ms"] for r in fsub}):
                    cells_ = []
                    for d in drops:
                        r = next((x for x in fsub if x["latency_ms"] == lat and x["dropout"] == d), None)
                        cells_.append("-" if r is None else f"{r['min_margin_m']:.3f} {mark_of(r)}")
                    lines.append(f"| {lat:g} | " + " | ".join(cells_) + f" | {filt} |")
            lines.append("")
    for scen in scens:
        lines += [f"## {scen}: per-link limits", "",
                  "The largest latency at 0 % loss and the largest loss at 0 ms up to which every "
                  "cell is safe (0 violation steps, not diverged; the goal need not be reached); "
                  "'< x': only the fault-free cell is safe; 'also': safe cells beyond the first "
                  "unsafe one (F: a failsafe engaged).", "",
                  "| link | " + " | ".join(f"latency, filter {f} | loss, filter {f}" for f in filters) + " |",
                  "|---" * (1 + 2 * len(filters)) + "|"]
        for link, comp in keys_of[scen]:
            cols = []
            for f in filters:
                sub = [r for r in rows if (r["scenario"], r["link"], r["compensation"], r["filter"])
                       == (scen, link, comp, f)]
                cols += ([limit_text(sub, "latency_ms"), limit_text(sub, "dropout")] if sub
                         else ["not flown", "not flown"])
            name = link + (" (latency compensation on)" if comp == "on" else "")
            lines.append(f"| {name} | " + " | ".join(cols) + " |")
        lines.append("")
    path.write_text("\n".join(lines))


def draw_heatmaps(rows, out):
    """One figure per scenario: a block of panels per filter setting (off above on), the same
    link in the same place in each block, one colour bar per block."""
    import matplotlib.pyplot as plt
    import numpy as np
    files = []
    for scen in sorted({r["scenario"] for r in rows}):
        srows = [r for r in rows if r["scenario"] == scen]
        filters = [f for f in ("off", "on") if any(r["filter"] == f for r in srows)]
        keys = sorted({(r["link"], r["compensation"]) for r in srows},
                      key=lambda k: (LINKS.index(k[0]), k[1]))
        n = len(keys)
        cols = min(4, n)
        rows_ = (n + cols - 1) // cols
        fig = plt.figure(figsize=(4.3 * cols + 1.2, (3.5 * rows_ + 0.6) * len(filters) + 0.5),
                         layout="constrained")
        subfigs = np.atleast_1d(fig.subfigures(len(filters), 1, hspace=0.04))
        for sf, filt in zip(subfigs, filters):
            scale = FILTER_SCALE_M if filt == "on" else SCALE_M
            axes = sf.subplots(rows_, cols, squeeze=False)
            im = None
            for ax, (link, comp) in zip(axes.flat, keys):
                sub = [r for r in srows if r["link"] == link and r["compensation"] == comp
                       and r["filter"] == filt]
                title = link.replace("@", " -> ") + (" (comp.)" if comp == "on" else "")
                if not sub:
                    ax.set_axis_off()
                    ax.set_title(title, fontsize=9)
                    ax.text(0.5, 0.5, "not flown with the filter on:\nits state predictor\n"
                            "replaces the compensation", ha="center", va="center", fontsize=9,
                            transform=ax.transAxes)
                    continue
                lats = sorted({r["latency_ms"] for r in sub})
                drops = list(dict.fromkeys(r["dropout"] for r in sub))
                z = np.full((len(lats), len(drops)), np.nan)
                for r in sub:
                    i, j = lats.index(r["latency_ms"]), drops.index(r["dropout"])
                    # A diverged run's margin is not a margin: show it as the floor of the scale.
                    z[i, j] = -scale if r["diverged"] else r["min_margin_m"]
                    mark = ("X" if r["violation_steps"] > 0 else "D") if r["diverged"] else (
                        "" if r["goal_reached"] else "s")
                    ax.text(j, i, mark + ("F" if r["failsafe_activations"] > 0 else ""),
                            ha="center", va="center", fontsize=8)
                im = ax.imshow(np.clip(z, -scale, scale), cmap="RdYlGn", vmin=-scale,
                               vmax=scale, aspect="auto", origin="lower")
                ax.set_xticks(range(len(drops)),
                              [str(d) if d == "burst" else f"{int(100 * d)}%" for d in drops],
                              fontsize=8)
                ax.set_yticks(range(len(lats)), [f"{l:g}" for l in lats], fontsize=8)
                ax.set_xlabel("dropout [-]", fontsize=8)
                ax.set_ylabel("latency [ms]", fontsize=8)
                ax.set_title(title, fontsize=9)
            for ax in list(axes.flat)[n:]:
                ax.set_axis_off()
            if im is not None:
                sf.colorbar(im, ax=axes.ravel().tolist(), shrink=0.9,
                            label=f"min margin d - R_i [m]\n(clipped at +-{scale:g}; "
                                  f"diverged: -{scale:g})")
            sf.suptitle(filter_label(filt, srows), fontsize=11, fontweight="bold")
        fig.suptitle(f"{scen}: min margin to R_i under injected faults (lockstep); X barrier "
                     "crossed, D diverged, s safe but goal not reached, F failsafe engaged",
                     fontsize=12)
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
    rows.sort(key=lambda r: (r["scenario"], r["filter"], LINKS.index(r["link"]),
                             r["compensation"], r["latency_ms"], str(r["dropout"])))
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
