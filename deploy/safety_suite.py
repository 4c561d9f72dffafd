#!/usr/bin/env python3
"""The safety suite: fly a generated scenario set (deploy/generate_scenarios.py) in parallel with
the in-process runner at a rotor limit, a VehicleState latency into position_control and the
safety filter on (or off: the paper's design), and judge each flight.

  deploy/generate_scenarios.py --seed 1 --count 100 --out out/scenarios
  deploy/safety_suite.py out/scenarios --out out/safety_suite
  deploy/safety_suite.py out/scenarios --filter off --out out/safety_suite_paper --min-pass 0

A pass: 0 safety_violations, not diverged, final_position_error_m < 0.5. Writes suite.csv (one
row per scenario) and suite.md (pass rates per family and overall; every failure with its reason,
an avoidability check and the command that reproduces it). Each failure is flown again with a
100 Hz trajectory (OUT/failures/NAME), in paper mode (filter off, same rotor limit and latency;
NAME_paper) and as the file has it (filter off, unlimited rotors, no latency; NAME_ideal). The
checks: exit from a start-inside sphere (can any tilt-and-thrust strategy, with the attitude
loop's measured response, stay ahead of eta(t) R of (11) until T_s?); a sphere reached (trapped
against another? until when could the vehicle brake along the normal or side-step at
--escape-accel? after an earlier divergence?); goal tracking only (stalled, or offset by the
equilibrium c_1 e_1 = Gamma_1 of (12) and oscillating with f_d). Exit code 0 if the pass rate
is at least --min-pass, 1 if not, 2 on bad input. The binary: --bin, else
$BLF_BUILD_DIR/services/blf_inprocess, else build/services/blf_inprocess.
"""
import argparse
import concurrent.futures as cf
import csv
import json
import math
import os
import pathlib
import re
import shlex
import subprocess
import sys
import time

import debian_python

debian_python.require("safety_suite", "numpy", "yaml")
import numpy as np  # noqa: E402
import yaml  # noqa: E402

import generate_scenarios as gen  # noqa: E402  (obstacle motion, as in common/sim/setup.cpp)

ROOT = pathlib.Path(__file__).resolve().parents[1]
PASS_ERROR_M = 0.5
TAU_S = 0.065           # attitude lag (0.06 s) and one position period, before the latency
DISTURBANCE_M_S2 = 0.5  # |f_d| / M
ATT_DEAD_S, ATT_LAG_S = 0.035, 0.06  # tilt response to a step (measured on these gains)
TORQUE_RESERVE = 0.1    # of the rotor thrust limit, kept for the torques (the filter's default)
MARGINAL_M = 0.05       # an exit cleared by less than this is within the check's model error
# The overrides of --real-vehicle: what deploy/scenarios/s*_real_vehicle.yaml add to the
# safety-filter files (their cascaded gains are the defaults).
JITTER = "latency_ms: {uniform: [5, 7]}"
REAL_VEHICLE = [
    "vehicle.rotors.time_constant_s=0.03", "vehicle.rotors.min_speed_rad_s=150",
    "attitude_control.law=cascaded", "attitude_control.latency_compensation=true",
    "sensors={gyro_noise_rad_s: 0.005, gyro_bias_rad_s: [0.01, -0.01, 0.005], "
    "accel_noise_m_s2: 0.04, accel_bias_m_s2: [0.02, -0.02, 0.03], position_noise_m: 0.005, "
    "velocity_noise_m_s: 0.05, attitude_noise_rad: 0.01, fix_hz: 100}",
    "estimator.enabled=true",
    "failsafe.mixer.input_timeout_s=0.05",  # the chain to the mixer is up to 24 ms old
    "position_control.safety_filter.attitude_lag_s=0.17",  # measured, docs/real_vehicle.md
    "position_control.safety_filter.closing_acceleration_over_lag=true",
    "position_control.safety_filter.barrier_rate_1_s=1.8",  # gamma * lag = 0.3, as for the AMFC
    "faults={links: [" + ", ".join(
        "{topic: %s, %s}" % (link, JITTER) for link in (
            "SensorReadings", "StateEstimate, reader: position_control",
            "StateEstimate, reader: attitude_control", "AttitudeSetpoint", "ThrustTorque",
            "RotorCommand")) + "]}",
]
COLUMNS = ["family", "file", "pass", "violations", "diverged", "reason", "final_error_m",
           "min_margin_m", "max_rotor_speed_rad_s", "failure", "avoidability", "paper_final_error_m"]


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("set_dir", help="folder with manifest.json (deploy/generate_scenarios.py)")
    p.add_argument("--out", default=str(ROOT / "out" / "safety_suite"))
    build = os.environ.get("BLF_BUILD_DIR")
    p.add_argument("--bin", default=str(pathlib.Path(build or ROOT / "build") / "services" /
                                        "blf_inprocess"))
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--rotor-limit", type=float, default=1213.0, metavar="RAD_S",
                   help="vehicle.rotors.max_speed_rad_s (0 = unlimited; default 1213)")
    p.add_argument("--filter", choices=["on", "off"], default="on",
                   help="position_control.safety_filter.enabled (off = the paper's design)")
    p.add_argument("--latency-ms", type=float, default=20.0,
                   help="latency of VehicleState into position_control (default 20)")
    p.add_argument("--real-vehicle", action="store_true",
                   help="fly as deploy/scenarios/s*_real_vehicle.yaml do (docs/real_vehicle.md): "
                        "30 ms motors, MEMS sensors and the state estimator, 5-7 ms on every "
                        "link, the cascaded attitude law; replaces --latency-ms")
    p.add_argument("--min-pass", type=float, default=0.99)
    p.add_argument("--timeout", type=float, default=120.0, help="seconds per run")
    p.add_argument("--escape-accel", type=float, default=10.0, metavar="M_S2",
                   help="sideways acceleration of the side-step check (default 10)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="extra override for every run")
    a = p.parse_args(argv)
    man = pathlib.Path(a.set_dir) / "manifest.json"
    if not man.exists():
        p.error(f"{man} not found: generate the set first (deploy/generate_scenarios.py)")
    if not pathlib.Path(a.bin).exists():
        p.error(f"{a.bin} not found: build first (deploy/build.sh)")
    if a.jobs < 1 or a.rotor_limit < 0 or a.latency_ms < 0 or not 0 <= a.min_pass <= 1:
        p.error("--jobs >= 1, --rotor-limit >= 0, --latency-ms >= 0, --min-pass in [0, 1]")
    a.manifest = json.loads(man.read_text())
    return a


def command(a, scenario, out, filter_on, decimation, ideal=False):
    cmd = [a.bin, str(scenario), "--out", str(out), "--decimation", str(decimation)]
    if ideal:  # the paper's design as the file has it
        return cmd
    sets = [f"vehicle.rotors.max_speed_rad_s={a.rotor_limit:g}",
            f"position_control.safety_filter.enabled={'true' if filter_on else 'false'}"]
    if a.real_vehicle:
        sets += REAL_VEHICLE
    elif a.latency_ms > 0:
        sets.append("faults={links: [{topic: VehicleState, reader: position_control, "
                    f"latency_ms: {a.latency_ms:g}}}]}}")
    for s in sets + a.set:
        cmd += ["--set", s]
    return cmd


def fly(a, scenario, out, filter_on=None, decimation=100000, ideal=False):
    """One flight: (metrics, "") or (None, why). A binary being replaced by a build ('Text file
    busy', or missing for a moment) is retried every 30 s for up to 5 minutes."""
    cmd = command(a, scenario, out, a.filter == "on" if filter_on is None else filter_on,
                  decimation, ideal)
    for attempt in range(11):
        try:
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=a.timeout)
            break
        except subprocess.TimeoutExpired:
            return None, f"timeout after {a.timeout:g} s"
        except OSError as e:  # ETXTBSY, ENOENT
            if attempt == 10:
                return None, f"cannot run {a.bin}: {e}"
            print(f"safety_suite: {e}; retrying in 30 s", file=sys.stderr, flush=True)
            time.sleep(30)
    if r.returncode not in (0, 1):
        return None, f"exit {r.returncode}: " + (r.stderr.strip().splitlines() or ["?"])[-1]
    return json.loads((pathlib.Path(out) / "metrics.json").read_text()), ""


def judge(m):
    """pass, reason."""
    reasons = []
    if m["safety_violations"]:
        ids = [str(o["id"]) for o in m["obstacles"] if o["violation_steps"]]
        reasons.append(f"{m['safety_violations']} violation steps (obstacle {', '.join(ids)})")
    if m["diverged"]:
        reasons.append(f"diverged at {m['diverged_time_s']:.3f} s: {m['diverged_reason']}")
    if not m["final_position_error_m"] < PASS_ERROR_M:
        reasons.append(f"final error {m['final_position_error_m']:.3f} m >= {PASS_ERROR_M}")
    return not reasons, "; ".join(reasons)


# --- the avoidability check ----------------------------------------------------------------
def obstacle(raw):
    v = raw.get("velocity_m_s") or {}
    return {"id": raw["id"], "R": float(raw["safety_radius_m"]), "raw": raw,
            "p0": tuple(raw["initial_position_m"]), "const": tuple(v.get("constant", (0, 0, 0))),
            "terms": [(t["omega_rad_s"], tuple(t.get("sin", (0, 0, 0))),
                       tuple(t.get("cos", (0, 0, 0)))) for t in v.get("terms", [])]}


def pos(o, t): return np.array(gen.position(o, t))
def vel(o, t): return np.array(gen.velocity(o, t))


class Vehicle:
    """What the vehicle can do: thrust up to 4 k_l w_max^2 within the tilt limit and above the
    thrust floor (fix 1); capacity(n) is the largest acceleration along n, less gravity and the
    disturbance bound."""

    def __init__(self, sc, rotor_limit):
        v, f = sc["vehicle"], sc["fixes"]["thrust_floor"]
        self.m, self.g, self.tilt_deg = v["mass_kg"], v["gravity_m_s2"], f["tilt_limit_deg"]
        self.tmax = 4 * v["rotors"]["lift_coeff"] * rotor_limit ** 2 if rotor_limit > 0 \
            else 50 * self.m * self.g
        self.top = self.tmax * (1 - TORQUE_RESERVE) if rotor_limit > 0 else self.tmax
        self.floor = f["u3_min_fraction_of_weight"] * self.m * self.g
        th = np.radians(np.linspace(0, self.tilt_deg, 31))[:, None]
        ph = np.linspace(0, 2 * np.pi, 72, endpoint=False)[None, :]
        e = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph),
                      np.cos(th) + 0 * ph], -1).reshape(-1, 3)
        low = np.minimum(self.floor / e[:, 2:], self.tmax)
        self.thrusts = np.concatenate([e * low, e * self.tmax]) / self.m

    def capacity(self, n):
        return float(np.max(self.thrusts @ n) - self.g * n[2]) - DISTURBANCE_M_S2


def trajectory(path):
    with open(path) as f:
        r = csv.reader(f)
        head = next(r)
        data = np.array([[float(x) for x in row] for row in r])
    tr = {k: data[:, i] for i, k in enumerate(head)}
    tr["p"] = np.stack([tr["px_m"], tr["py_m"], tr["pz_m"]], 1)
    tr["v"] = np.stack([tr["vx_m_s"], tr["vy_m_s"], tr["vz_m_s"]], 1)
    return tr


def way(n):
    return "up" if n[2] > 0.7 else "down" if n[2] < -0.7 else "sideways"


def exit_check(o, sc, veh, tr):
    """Start inside o: can a point mass from the initial state, its thrust direction following a
    tilt toward the outward normal (dead time ATT_DEAD_S, lag ATT_LAG_S), the magnitude at once
    (the limit less the torque reserve while it points outward, the floor while not), stay
    ahead of eta(t) R until T_s? Commands act from t = 0: the check is on the vehicle's side."""
    p0 = np.array(sc["initial_state"]["position_m"], float)
    v0 = [float(x) for x in sc["initial_state"].get("velocity_m_s", [0, 0, 0])]
    ts = float(o["raw"].get("exit_time_s", 0.5))
    n0 = (p0 - pos(o, 0.0)) / np.linalg.norm(p0 - pos(o, 0.0))
    d0 = float(np.linalg.norm(p0 - pos(o, 0.0)))
    h = np.array([n0[0], n0[1], 0.0])
    h = h / np.linalg.norm(h) if np.linalg.norm(h) > 1e-9 else np.array([1.0, 0.0, 0.0])
    dt, m, g, best = 0.001, veh.m, veh.g, (-math.inf, 0, 0.0)
    for tilt in range(0, int(veh.tilt_deg) + 1, 5):
        c = math.radians(tilt)
        ec = [math.sin(c) * h[0], math.sin(c) * h[1], math.cos(c)]
        e, p, v, t, worst = [0.0, 0.0, 1.0], list(p0), list(v0), 0.0, math.inf
        while t < ts + 0.05 and worst > 0:
            if t >= ATT_DEAD_S:
                e = [ei + (ci - ei) * dt / ATT_LAG_S for ei, ci in zip(e, ec)]
                e = [x / math.sqrt(sum(y * y for y in e)) for x in e]
            r = [pi - ci for pi, ci in zip(p, gen.position(o, t))]
            eta = 1 - (1 - t / ts) ** 3 if t < ts else 1.0
            worst = min(worst, math.sqrt(sum(x * x for x in r)) - eta * o["R"])
            out = sum(ei * ri for ei, ri in zip(e, r)) > 0
            thrust = veh.top if out else min(veh.floor / max(e[2], 1e-3), veh.top)
            a = [thrust / m * e[0], thrust / m * e[1], thrust / m * e[2] - g + math.sin(t) / m]
            v = [vi + ai * dt for vi, ai in zip(v, a)]
            p = [pi + vi * dt for pi, vi in zip(p, v)]
            t += dt
        if worst > best[0]:
            best = (worst, tilt, t)
    early = tr["t_s"] <= ts
    vn = (tr["v"][early] - np.array([vel(o, t) for t in tr["t_s"][early]])) @ n0
    what = (f"exit from d(0) = {d0 / o['R']:.2f} R (R {o['R']} m, outward {way(n0)}, "
            f"n_z {n0[2]:+.2f}) by T_s = {ts} s")
    flown = f"flown: outward speed {vn.min():+.2f} m/s at worst, {vn.max():+.2f} at best"
    if best[0] > 0:
        cat = "avoidable" if best[0] >= MARGINAL_M else "marginal"
        return (f"{cat}: {what}: tilting {best[1]} deg toward it keeps {best[0]:.3f} m clear "
                f"of eta(t) R; {flown}"), cat
    return (f"unavoidable: {what}: the best strategy (tilt {best[1]} deg) is caught by eta(t) R "
            f"at t = {best[2]:.3f} s; {flown}"), "unavoidable"


def contact_check(o, obs, tr, veh, tau, side_accel, tc):
    """A sphere reached at tc: trapped against another sphere? Until when could the vehicle
    brake along the normal (c^2 / 2 (s - c tau) <= capacity) or side-step (R - b in the time
    to entry at side_accel)? That time is the point of no return."""
    t, P, V = tr["t_s"], tr["p"], tr["v"]
    k_end = min(int(np.searchsorted(t, tc)), len(t) - 1)
    last_ok = None
    for k in range(k_end + 1):
        r = P[k] - pos(o, t[k])
        d = np.linalg.norm(r)
        n, vrel, s = r / d, V[k] - vel(o, t[k]), d - o["R"]
        c = -float(n @ vrel)
        cap = veh.capacity(n) - np.linalg.norm(gen.accel(o, t[k]))
        brake = 0.0 if c <= 0 else c * c / (2 * (s - c * tau)) if s > c * tau else math.inf
        vv, side = float(vrel @ vrel), True
        if vv > 1e-9 and -float(r @ vrel) > 0:
            tca = -float(r @ vrel) / vv
            b = np.linalg.norm(r + vrel * tca)
            entry = tca - math.sqrt(max(o["R"] ** 2 - b ** 2, 0.0) / vv)
            side = b >= o["R"] or 0.5 * side_accel * max(entry - tau, 0) ** 2 >= o["R"] + 0.1 - b
        if s > 0 and (brake <= cap or side):
            last_ok = (t[k], s, c, brake, cap)
    r = P[k_end] - pos(o, tc)
    n = r / np.linalg.norm(r)
    trap = []
    for j in obs:
        rj = P[k_end] - pos(j, tc)
        sj = np.linalg.norm(rj) - j["R"]
        if j is not o and sj < 1.0 and float(n @ (-rj / np.linalg.norm(rj))) > 0.3:
            trap.append(f"{j['id']} ({sj:.2f} m)")
    where = (f"obstacle {o['id']} (R {o['R']} m, {np.linalg.norm(vel(o, tc)):.2f} m/s) reached "
             f"at t = {tc:.2f} s, escape {way(n)} ({veh.capacity(n):.1f} m/s^2 that way)")
    if trap:
        return f"trapped: {where}; sphere(s) {', '.join(trap)} on the escape side", "trapped"
    if last_ok is None:
        return f"unavoidable: {where}; no brake or side-step possible from t = 0", "unavoidable"
    tl, s, c, brake, cap = last_ok
    return (f"avoidable: {where}; it could brake or side-step until t = {tl:.2f} s (gap "
            f"{s:.2f} m, closing {c:.2f} m/s, braking needs {brake:.1f} of {cap:.1f} m/s^2)"), \
        "avoidable"


def tracking_check(sc, obs, tr, goal):
    """Goal tracking only: stalled, or offset by the equilibrium c_1 e_1 = Gamma_1 of (12)-(13c)
    (spheres near the goal) and oscillating with f_d."""
    t, P = tr["t_s"], tr["p"]
    tail = t >= t[-1] - 10.0
    err = np.linalg.norm(P[tail] - goal, axis=1)
    speed = np.linalg.norm(np.diff(P[tail], axis=0), axis=1).sum() / 10.0
    near = min(((np.linalg.norm(P[-1] - pos(o, t[-1])) - o["R"], o["id"]) for o in obs),
               default=(math.inf, None))
    pc = sc.get("position_control", {})
    g1 = np.zeros(3)
    for o in obs:
        r = goal - pos(o, t[-1])
        d = np.linalg.norm(r)
        c = o["raw"].get("c", pc.get("obstacle_defaults", {}).get("c", 3.0))
        g1 += c / d ** 4 / math.cos(math.pi / 2 * (o["R"] / d) ** 2) ** 2 * r
    if err.mean() >= PASS_ERROR_M and speed < 0.3:
        return (f"goal tracking only, stalled {err.mean():.2f} m from the goal (path speed "
                f"{speed:.2f} m/s over the last 10 s), obstacle {near[1]} surface {near[0]:.2f} "
                f"m away: trapped in a local minimum"), "stalled"
    return (f"goal tracking only, error {err.min():.2f}-{err.max():.2f} m over the last 10 s "
            f"(mean offset {np.linalg.norm((P[tail] - goal).mean(axis=0)):.2f} m; "
            f"|Gamma_1(x_d)| / c_1 = {np.linalg.norm(g1) / pc.get('c1', 1.0):.2f} m), nearest "
            f"surface: obstacle {near[1]} at {near[0]:.2f} m"), "tracking"


def avoidability(a, entry, m, fail_dir):
    """Text and category of one failure, the cause of the divergence first."""
    sc = yaml.safe_load((pathlib.Path(a.set_dir) / entry["file"]).read_text())
    obs = {raw["id"]: obstacle(raw) for raw in sc["obstacles"]}
    veh, tau = Vehicle(sc, a.rotor_limit), TAU_S + a.latency_ms / 1000.0
    tr = trajectory(fail_dir / "trajectory.csv")
    hit = re.search(r"gamma_(\d+) ", m["diverged_reason"] or "") if m["diverged"] else None
    hit = int(hit.group(1)) if hit else None
    crossed = sorted((om for om in m["obstacles"] if om["violation_steps"] or om["id"] == hit),
                     key=lambda om: om["id"] != hit)
    found = []
    for om in crossed:
        o, here, exit_t = obs[om["id"]], om["id"] == hit, om["exit_time_s"]
        if om["started_inside"] and here and (exit_t is None or m["diverged_time_s"] < exit_t):
            found.append(exit_check(o, sc, veh, tr))  # the schedule (5) caught the vehicle
            if not om["violation_steps"]:
                continue
            here = False
        after = exit_t if om["started_inside"] and exit_t is not None else -1.0
        gap = [np.linalg.norm(p - pos(o, t)) - o["R"] if t > after else math.inf
               for p, t in zip(tr["p"], tr["t_s"])]
        tc = m["diverged_time_s"] if here else float(tr["t_s"][int(np.argmin(gap))])
        text, cat = contact_check(o, list(obs.values()), tr, veh, tau, a.escape_accel, tc)
        if m["diverged"] and not here and m["diverged_time_s"] < tc - 0.01:
            text, cat = (f"cascade: after the divergence at {m['diverged_time_s']:.2f} s "
                         f"({m['diverged_reason']}), {text}"), "cascade"
        found.append((text, cat))
    if not found and m["diverged"]:
        found.append((f"diverged without a barrier crossing: {m['diverged_reason']}", "diverged"))
    if not found:
        found.append(tracking_check(sc, list(obs.values()), tr,
                                    np.array(sc["goal"]["waypoints_m"][-1], float)))
    return " | ".join(t for t, _ in found), found[0][1]


# --- the suite -------------------------------------------------------------------------------
def run_all(a, jobs, label):
    """jobs: list of (key, fn); returns {key: fn()}, with progress on stderr."""
    out, t0 = {}, time.time()
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        futs = {ex.submit(fn): key for key, fn in jobs}
        for f in cf.as_completed(futs):
            out[futs[f]] = f.result()
            if len(out) % 10 == 0 or len(out) == len(jobs):
                print(f"\r{label}: {len(out)}/{len(jobs)} ({time.time() - t0:.0f} s)", end="",
                      file=sys.stderr, flush=True)
    print(file=sys.stderr)
    return out


def fmt(x, nd=3):
    return "" if x is None else f"{x:.{nd}f}"


def row_of(e, m, err):
    row = dict.fromkeys(COLUMNS, "")
    row.update(family=e["family"], file=e["file"])
    if m is None:
        row.update({"pass": False, "violations": 0, "reason": err, "failure": "error"})
        return row
    ok, reason = judge(m)
    margins = [o["min_margin_m"] for o in m["obstacles"]
               if o["min_margin_m"] is not None and o["min_margin_m"] < 1e100]
    row.update({"pass": ok, "violations": m["safety_violations"], "diverged": m["diverged"],
                "reason": reason, "final_error_m": fmt(m["final_position_error_m"]),
                "min_margin_m": fmt(min(margins) if margins else None, 4),
                "max_rotor_speed_rad_s": fmt(m["max_rotor_speed_rad_s"], 1)})
    return row


def main(argv=None):
    a = parse_args(argv)
    out, set_dir, entries = pathlib.Path(a.out), pathlib.Path(a.set_dir), a.manifest["scenarios"]
    out.mkdir(parents=True, exist_ok=True)
    a.bin_mtime = [time.ctime(os.stat(a.bin).st_mtime)]
    res = run_all(a, [(e["name"], lambda e=e: fly(a, set_dir / e["file"], out / "runs" /
                                                   e["name"])) for e in entries], "flights")
    rows = {e["name"]: row_of(e, *res[e["name"]]) for e in entries}
    failed = [e for e in entries if not rows[e["name"]]["pass"] and res[e["name"]][0]]
    kinds = {"f": {"decimation": 10}, "i": {"ideal": True}}
    if a.filter == "on":
        kinds["p"] = {"filter_on": False}
    suffix = {"f": "", "p": "_paper", "i": "_ideal"}
    extra = run_all(a, [((k, e["name"]), lambda e=e, k=k: fly(
        a, set_dir / e["file"], out / "failures" / (e["name"] + suffix[k]), **kinds[k]))
        for e in failed for k in kinds], "failures flown again") if failed else {}
    for e in failed:
        row, m = rows[e["name"]], extra[("f", e["name"])][0]
        if m is None:
            row["avoidability"], row["failure"] = "the second flight failed", "error"
            continue
        row["avoidability"], row["failure"] = avoidability(a, e, m, out / "failures" / e["name"])
        paper, ideal = extra.get(("p", e["name"]), (None,))[0], extra[("i", e["name"])][0]
        if paper:
            row["paper_final_error_m"] = fmt(paper["final_position_error_m"])
            row["avoidability"] += (f" | paper mode (filter off): final error "
                                    f"{paper['final_position_error_m']:.3f} m, "
                                    f"{paper['safety_violations']} violation steps"
                                    + (", diverged" if paper["diverged"] else ""))
        if ideal and row["failure"] in ("tracking", "stalled"):
            row["avoidability"] += (f" | as the file has it (filter off, unlimited rotors, no "
                                    f"latency): final error {ideal['final_position_error_m']:.3f}"
                                    f" m" + (", diverged" if ideal["diverged"] else ""))
    a.bin_mtime.append(time.ctime(os.stat(a.bin).st_mtime))
    with open(out / "suite.csv", "w", newline="") as f:
        w = csv.DictWriter(f, COLUMNS, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows[e["name"]] for e in entries)
    rate = write_markdown(a, entries, rows, out / "suite.md")
    print(f"pass rate {rate:.4f} ({sum(r['pass'] for r in rows.values())}/{len(rows)}); "
          f"{out / 'suite.md'}")
    return 0 if rate >= a.min_pass else 1


def write_markdown(a, entries, rows, path):
    fams = list(dict.fromkeys(e["family"] for e in entries))
    lines = [f"# Safety suite: {a.set_dir}", "",
             f"- runner: `{a.bin}` of {a.bin_mtime[0]}" + ("" if len(set(a.bin_mtime)) == 1
                else f" (REPLACED during the run, now of {a.bin_mtime[-1]})") +
             f"; {len(entries)} scenarios (generator seed "
             f"{a.manifest.get('seed')}, {a.manifest.get('count_per_family')} per family)",
             f"- rotor limit {a.rotor_limit:g} rad/s, safety filter {a.filter}, " +
             ("real vehicle (docs/real_vehicle.md: 30 ms motors, MEMS sensors and the estimator, "
              "5-7 ms on every link, the cascaded law)" if a.real_vehicle else
              f"VehicleState -> position_control latency {a.latency_ms:g} ms") +
             (f", extra: {', '.join(a.set)}" if a.set else ""),
             f"- pass: 0 safety violations, not diverged, final error < {PASS_ERROR_M} m", "",
             "| family | scenarios | pass | pass rate | violation steps | diverged | failures "
             "by category |", "|---|---|---|---|---|---|---|"]
    for fam in fams + ["overall"]:
        rs = [rows[e["name"]] for e in entries if fam in ("overall", e["family"])]
        cats = {k: sum(not r["pass"] and r["failure"] == k for r in rs)
                for k in sorted({r["failure"] for r in rs if not r["pass"]})}
        n_pass = sum(r["pass"] for r in rs)
        lines.append(f"| {fam} | {len(rs)} | {n_pass} | {n_pass / len(rs):.3f} | "
                     f"{sum(r['violations'] for r in rs)} | "
                     f"{sum(r['diverged'] is True for r in rs)} | "
                     f"{', '.join(f'{k} {v}' for k, v in cats.items()) or '-'} |")
    fails = [e for e in entries if not rows[e["name"]]["pass"]]
    lines += ["", f"## Failures ({len(fails)})", ""] + ([] if fails else ["None."])
    for e in fails:
        r = rows[e["name"]]
        cmd = shlex.join(command(a, pathlib.Path(a.set_dir) / e["file"], "/tmp/" + e["name"],
                                 a.filter == "on", 10))
        lines += [f"### {e['name']} ({r['failure']})", "", f"- {e['description']}",
                  f"- reason: {r['reason']}",
                  f"- final error {r['final_error_m']} m, min margin {r['min_margin_m']} m, "
                  f"max rotor speed {r['max_rotor_speed_rad_s']} rad/s",
                  f"- avoidability: {r['avoidability']}", f"- reproduce: `{cmd}`", ""]
    path.write_text("\n".join(lines) + "\n")
    return sum(rows[e["name"]]["pass"] for e in entries) / max(len(entries), 1)


if __name__ == "__main__":
    sys.exit(main())
