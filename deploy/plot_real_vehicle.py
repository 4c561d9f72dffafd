#!/usr/bin/env python3
"""The real-vehicle figures (docs/real_vehicle.md), flown and drawn in one go:

  tracking.png   S1 at thrust-to-weight 3 with the safety filter, in process: ||e1||(t) and the
                 distance to obstacle 4's sphere under the AMFC (33) and the cascaded law, on the
                 same plant (instant motors, the true state).
  estimate.png   s1_real_vehicle.yaml through the launcher, recorded: the state estimate's
                 position and attitude error against the plant's truth, each estimate compared
                 with the true state at the time of its sensor sample.

  deploy/plot_real_vehicle.py --out out/real_vehicle_figures [--seconds 20] [--domain N]

Needs the build (deploy/build.sh) and Debian's python3-numpy, -matplotlib and -yaml. Exit 0 when both
PNGs are written, 1 if a flight fails, 2 on bad input.
"""
import argparse
import csv
import math
import os
import pathlib
import subprocess
import sys

import debian_python

debian_python.require("plot_real_vehicle", "numpy", "matplotlib", "yaml")
import numpy as np  # noqa: E402
import matplotlib  # noqa: E402
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import yaml  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCEN = ROOT / "deploy" / "scenarios"
CASCADED = ["attitude_control.law=cascaded", "position_control.safety_filter.attitude_lag_s=0.17",
            "position_control.safety_filter.barrier_rate_1_s=1.8",
            "position_control.safety_filter.closing_acceleration_over_lag=true"]


def run(cmd):
    r = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    if r.returncode != 0:
        sys.stderr.write(r.stdout[-2000:] + r.stderr[-2000:])
        sys.exit(f"plot_real_vehicle: {cmd[0]} exited with {r.returncode}")
    return r.stdout


def columns(path, names):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {n: np.array([float(r[n]) for r in rows]) for n in names}


def tracking(bin_dir, out):
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    obs = [o for o in yaml.safe_load((SCEN / "s1_safety_filter.yaml").read_text())["obstacles"]
           if o["id"] == 4][0]
    for law, sets in (("AMFC (33)", []), ("cascaded SO(3)", CASCADED)):
        d = out / ("tracking_" + law.split()[0].lower())
        cmd = [bin_dir / "blf_inprocess", SCEN / "s1_safety_filter.yaml", "--out", d,
               "--set", "duration_s=20"]
        for s in sets:
            cmd += ["--set", s]
        run(cmd)
        c = columns(d / "trajectory.csv", ["t_s", "e1x_m", "e1y_m", "e1z_m", "px_m", "py_m",
                                           "pz_m", "obs4_x_m", "obs4_y_m", "obs4_z_m"])
        e1 = np.sqrt(c["e1x_m"] ** 2 + c["e1y_m"] ** 2 + c["e1z_m"] ** 2)
        dist = np.sqrt((c["px_m"] - c["obs4_x_m"]) ** 2 + (c["py_m"] - c["obs4_y_m"]) ** 2 +
                       (c["pz_m"] - c["obs4_z_m"]) ** 2) - obs["safety_radius_m"]
        ax1.plot(c["t_s"], e1, label=law)
        ax2.plot(c["t_s"], dist, label=law)
    ax1.set_ylabel("||e1|| [m]")
    ax1.set_yscale("log")
    ax2.axhline(0.0, color="k", lw=0.8)
    ax2.set_ylabel("distance to R_4 [m]")
    ax2.set_xlabel("t [s]")
    ax2.set_ylim(-0.1, 3.0)
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.suptitle("S1 at T/W 3 with the safety filter: the two attitude laws")
    fig.tight_layout()
    fig.savefig(out / "tracking.png", dpi=110)


def euler_to_r(phi, theta, psi):
    cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                              math.cos(psi), math.sin(psi))
    return np.array([[cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
                     [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
                     [-st, ct * sf, ct * cf]])  # (3a)


def estimate(bin_dir, out, seconds, domain):
    d = out / "estimate_flight"
    run([sys.executable, ROOT / "deploy" / "launch.py", SCEN / "s1_real_vehicle.yaml", "--record",
         "--out", d, "--bin-dir", bin_dir, "--quiet", "--domain", domain,
         "--set", f"duration_s={seconds:g}"])
    run([bin_dir / "blf_rec", "export", d / "recording.mcap", "--out", d / "csv", "--topics",
         "VehicleState,StateEstimate"])
    names = ["stamp.sim_time_s"] + [f"position_m[{i}]" for i in range(3)] + \
        [f"euler_rad[{i}]" for i in range(3)]
    truth = columns(d / "csv" / "VehicleState.csv", names)
    est = columns(d / "csv" / "StateEstimate.csv", names)
    index = {round(t, 9): i for i, t in enumerate(truth["stamp.sim_time_s"])}
    t, ep, ea = [], [], []
    for j, ts in enumerate(est["stamp.sim_time_s"]):
        i = index.get(round(ts, 9))
        if i is None or ts == 0.0:
            continue
        t.append(ts)
        ep.append(math.sqrt(sum((est[f"position_m[{k}]"][j] - truth[f"position_m[{k}]"][i]) ** 2
                                for k in range(3))))
        r = euler_to_r(*(est[f"euler_rad[{k}]"][j] for k in range(3))).T @ euler_to_r(
            *(truth[f"euler_rad[{k}]"][i] for k in range(3)))
        ea.append(math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(r) - 1.0) / 2.0)))))
    if not t:
        sys.exit("plot_real_vehicle: no estimate matched a true state")
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    ax1.plot(t, 1e3 * np.array(ep), lw=0.6)
    ax1.axhline(5.0, color="r", lw=0.8, ls="--", label="fix noise 5 mm")
    ax1.set_ylabel("position error [mm]")
    ax2.plot(t, ea, lw=0.6)
    ax2.axhline(0.57, color="r", lw=0.8, ls="--", label="fix noise 0.57 deg")
    ax2.set_ylabel("attitude error [deg]")
    ax2.set_xlabel("t [s]")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.suptitle(f"s1_real_vehicle: estimate against the truth (rms {1e3 * np.sqrt(np.mean(np.square(ep))):.1f} mm, "
                 f"{np.sqrt(np.mean(np.square(ea))):.2f} deg)")
    fig.tight_layout()
    fig.savefig(out / "estimate.png", dpi=110)
    print(f"estimate vs truth: {len(t)} samples, position rms "
          f"{1e3 * np.sqrt(np.mean(np.square(ep))):.2f} mm, attitude rms "
          f"{np.sqrt(np.mean(np.square(ea))):.3f} deg")


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--out", default=str(ROOT / "out" / "real_vehicle_figures"))
    p.add_argument("--seconds", type=float, default=20.0, help="length of the recorded flight")
    p.add_argument("--bin-dir", default=os.environ.get("BLF_BIN_DIR", str(ROOT / "build" / "services")))
    p.add_argument("--domain", type=int, default=int(os.environ.get("BLF_DDS_DOMAIN", "0")),
                   help="DDS domain of the recorded flight (default $BLF_DDS_DOMAIN or 0)")
    a = p.parse_args(argv)
    bin_dir = pathlib.Path(a.bin_dir)
    if not (bin_dir / "blf_inprocess").exists():
        p.error(f"{bin_dir / 'blf_inprocess'} not found: build first (deploy/build.sh)")
    if not a.seconds > 0:
        p.error("--seconds must be > 0")
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    tracking(bin_dir, out)
    estimate(bin_dir, out, a.seconds, a.domain)
    print(f"wrote {out / 'tracking.png'} and {out / 'estimate.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
