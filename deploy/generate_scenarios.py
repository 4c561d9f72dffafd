#!/usr/bin/env python3
"""Seeded generator of random scenario files for the safety suite (deploy/safety_suite.py).

  deploy/generate_scenarios.py --seed 1 --count 100 --out out/scenarios
  deploy/generate_scenarios.py --seed 7 --count 10 --out /tmp/set --families static_path,dense_clutter

--count is per family. Each scenario gets its own random.Random, seeded from (--seed, family,
index), so a file does not depend on --count or --families; the same seed gives the same bytes.
Writes one YAML per scenario (the schema of docs/scenario_schema.md, with the vehicle, gains,
fixes and the paper's disturbances of deploy/scenarios/s1_stationary.yaml; the vehicle starts at
rest) and manifest.json (file, family, variant, seed and a one-line description of each).

Families: static_path (spheres on and beside the straight line start -> goal), moving_intercept
(spheres aimed at the nominal path from below, the side or above), start_inside (the vehicle
starts inside one sphere, d(0) in [0.5, 0.95] R, exit by 0.5 s, and only where a vehicle can
leave it ahead of the exit schedule eta(t) R of (11): see exit_problem; plus 1-3 others), waypoint_legs
(2-4 waypoints, spheres beside the legs), dense_clutter (16 static spheres).

The nominal path is the obstacle-free flight of the BLF (12a) with these gains on a point mass.
It is not a 2 m/s line: the 2 m/s limit is on the attractive part of alpha_1 only, and the
-w/c_2 term of (12a) adds a spring, so the vehicle peaks at 3-5 m/s (within 0.15 m of
blf_inprocess on 8-20 m flights).

Fairness (fairness_problems, checked on the rounded values that are written; a rejected draw is
redrawn and its reason printed): start >= 0.5 m from every static sphere surface and >= R + 1 m
from every moving sphere's centre at all times (except the sphere start_inside starts in); goal
and waypoints >= 1.5 m from every sphere surface at all times (sampled every 0.05 s); static
spheres >= 1.5 m apart surface to surface, or one inside the other; obstacle acceleration
<= 10 m/s^2 (intercepting spheres <= 1.5 m/s^2 and <= 1.5 m/s).
A start inside a sphere must be leavable: deep starts are caught by eta(t) R, whose boundary
moves out at 3 R / T_s at first, whatever the vehicle does (exit_problem).
"""
import argparse
import hashlib
import json
import math
import pathlib
import random
import sys

FAMILIES = ("static_path", "moving_intercept", "start_inside", "waypoint_legs", "dense_clutter")
RADIUS_M = (0.5, 3.0)
DISTANCE_M = (8.0, 20.0)
START_CLEAR_M = 0.5         # static sphere surface to the start
MOVING_CLEAR_M = 1.0        # moving sphere: centre stays beyond R + this of start and goal
GOAL_CLEAR_M = 1.5          # every sphere surface to the goal and every waypoint
STATIC_GAP_M = 1.5          # between static sphere surfaces (or full overlap)
MAX_ACCEL_M_S2 = 10.0
INTERCEPT_SPEED_M_S = 1.5
INTERCEPT_ACCEL_M_S2 = 1.5
INSIDE_RATIO = (0.5, 0.95)  # d(0) / R for start_inside, before the exit check below
EXIT_TIME_S = 0.5
# The exit check of a start inside a sphere: eta(t) R of (11) grows at 3 R / T_s at first, so a
# deep start cannot be left in time by any vehicle. Fair: a point mass that starts after a
# dead time and pushes out at half of a thrust-to-weight-2 vehicle's capacity along the outward
# normal (floor 0.2 M g, tilt 60 deg, f_d allowance 0.5 m/s^2) stays EXIT_CLEAR_M ahead.
EXIT_DEAD_S, EXIT_SHARE, EXIT_CLEAR_M = 0.08, 0.5, 0.1
SAMPLE_S = 0.05

# The s1_stationary.yaml blocks, verbatim values (the test compares them with the file).
COMMON = """\
seed: {seed}
rates: {{plant_hz: 1000, attitude_hz: 1000, position_hz: 200, perception_hz: 50}}

vehicle:
  mass_kg: 2.0
  inertia_kg_m2: [1.24e-3, 1.24e-3, 2.48e-3]
  linear_drag_kg_s: 0.01
  angular_drag_kg_m2_s: 0.01
  gravity_m_s2: 9.81
  rotors: {{arm_length_m: 0.1, lift_coeff: 1.0e-5, drag_torque_coeff: 1.0e-7,
           max_speed_rad_s: 0, actuator: rotors}}

initial_state: {{position_m: {start}, velocity_m_s: [0, 0, 0], euler_deg: [0, 0, 0],
                body_rate_rad_s: [0, 0, 0]}}

disturbance:  # the paper's: f_d = sin(t) [0, 0, 1] N, tau_d = sin(t) [1, 1, 1] N m (scaled by fix 2)
  force_N: {{terms: [{{omega_rad_s: 1.0, sin: [0, 0, 1]}}]}}
  torque_N_m: {{terms: [{{omega_rad_s: 1.0, sin: [1, 1, 1]}}]}}

goal: {{waypoints_m: {waypoints}, waypoint_tolerance_m: 0.5, goal_tolerance_m: 0.1, yaw_deg: 0}}

position_control: {{velocity_mode: known, k1: 0.1, k2: 0.001, adapt_leak: 5.0, c1: 1.0, c2: 5.0,
                   alpha_d_m_s: 0.1, tau2_s: 0.5, eps1: 1.0e-6, fq_hat0: 0.1,
                   z2_0_m_s: [0.1, 0.1, 0.1],
                   obstacle_defaults: {{k2: 0.001, c: 3.0, exit_time_s: 0.5}}}}

attitude_control: {{q_diag: [0.01, 0.01, 0.01], gamma1_diag: [1000, 1000, 1000],
                   gamma2_diag: [1, 1, 1], beta1: 1.0, beta2: 1.0, euler_p_gain_1_s: 20.0,
                   p0_diag: [0, 0, 0]}}

fixes:
  thrust_floor: {{enabled: true, u3_min_fraction_of_weight: 0.2, tilt_limit_deg: 60}}
  torque_disturbance_scale: {{enabled: true, scale: 1.0e-3}}
  zero_euler_accel_feedforward: {{enabled: true}}
  attractive_speed_limit: {{enabled: true, max_speed_m_s: 2.0}}
  adaptive_gain_projection: {{enabled: true, v_hat_limit: 1.0}}

chance_constraint: {{enabled: false}}
output: {{trajectory_decimation: 10}}
"""


# --- vectors (plain tuples: the generator needs nothing beyond the standard library) ---------
def add(a, b): return tuple(x + y for x, y in zip(a, b))
def sub(a, b): return tuple(x - y for x, y in zip(a, b))
def mul(a, k): return tuple(x * k for x in a)
def dot(a, b): return sum(x * y for x, y in zip(a, b))
def norm(a): return math.sqrt(dot(a, a))
def unit(a): return mul(a, 1.0 / norm(a))
def r3(a, nd=3): return tuple(round(x, nd) + 0.0 for x in a)
def cross(a, b): return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                         a[0] * b[1] - a[1] * b[0])


def direction(rng, max_elevation_deg=45.0):
    az = rng.uniform(0.0, 2.0 * math.pi)
    el = math.radians(rng.uniform(-max_elevation_deg, max_elevation_deg))
    return (math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el))


def perpendicular(rng, u):
    while True:
        w = direction(rng, 90.0)
        w = sub(w, mul(u, dot(w, u)))
        if norm(w) > 1e-3:
            return unit(w)


# --- obstacles: position = initial + integral of velocity (common/sim/setup.cpp) -------------
def obstacle(p0, radius, const=(0.0, 0.0, 0.0), terms=(), inside=False):
    return {"p0": r3(p0), "R": round(radius, 3), "const": r3(const, 4), "inside": inside,
            "terms": [(round(w, 3), r3(s, 4), r3(c, 4)) for w, s, c in terms]}


def moving(o): return any(o["const"]) or bool(o["terms"])


def position(o, t):
    p = add(o["p0"], mul(o["const"], t))
    for w, s, c in o["terms"]:
        p = add(p, add(mul(s, (1.0 - math.cos(w * t)) / w), mul(c, math.sin(w * t) / w)))
    return p


def velocity(o, t):
    v = o["const"]
    for w, s, c in o["terms"]:
        v = add(v, add(mul(s, math.sin(w * t)), mul(c, math.cos(w * t))))
    return v


def accel(o, t):
    a = (0.0, 0.0, 0.0)
    for w, s, c in o["terms"]:
        a = add(a, mul(sub(mul(s, math.cos(w * t)), mul(c, math.sin(w * t))), w))
    return a


def times(duration): return [i * SAMPLE_S for i in range(int(duration / SAMPLE_S) + 1)]


def outward_capacity(n, g=9.81, tw=2.0, floor=0.2, tilt_deg=60.0, fd=0.5):
    """Largest acceleration along unit n [m/s^2] of the thrust set (per unit mass: u_3 >= floor g,
    tilt <= tilt_deg, |u| <= tw g), less gravity and fd: its support function, as in
    common/control/thrust_set.cpp, on the vertical half-plane through n."""
    nr, nz, c = math.hypot(n[0], n[1]), n[2], math.radians(tilt_deg)
    corners = [(floor * g * math.tan(c), floor * g), (tw * g * math.sin(c), tw * g * math.cos(c))]
    best = max(nr * r + nz * w for r, w in corners)
    if nz > 0 and nr <= nz * math.tan(c):
        best = tw * g * math.hypot(nr, nz)
    return best - g * nz - fd


def exit_problem(start, v0, o):
    """Why a start inside o cannot be left ahead of eta(t) R (see EXIT_*), or None."""
    r0 = sub(start, o["p0"])
    d, n = norm(r0), unit(r0)
    a = EXIT_SHARE * outward_capacity(n)
    speed, t, dt, ts = dot(sub(v0, velocity(o, 0.0)), n), 0.0, 0.001, EXIT_TIME_S
    while t <= ts + 0.1:
        eta = 1.0 - (1.0 - t / ts) ** 3 if t < ts else 1.0
        if d < eta * o["R"] + EXIT_CLEAR_M * eta:
            return (f"exit from d(0) = {norm(r0) / o['R']:.2f} R along n_z {n[2]:+.2f} caught by "
                    f"eta(t) R at t = {t:.3f} s")
        if t >= EXIT_DEAD_S:
            speed += a * dt
        d += speed * dt
        t += dt
    return None


def fairness_problems(sc):
    """Every broken fairness rule of the scenario sc (start, waypoints, duration, obstacles)."""
    bad, obs, ts = [], sc["obstacles"], times(sc["duration_s"])
    start, points = sc["start"], sc["waypoints"]
    dist = norm(sub(points[-1], start))
    if not DISTANCE_M[0] <= dist <= DISTANCE_M[1]:
        bad.append(f"start-goal distance {dist:.2f} m outside {DISTANCE_M}")
    for i, o in enumerate(obs, 1):
        R = o["R"]
        if not RADIUS_M[0] <= R <= RADIUS_M[1]:
            bad.append(f"sphere {i}: radius {R} outside {RADIUS_M}")
        track = [position(o, t) for t in ts] if moving(o) else [o["p0"]]
        if o["inside"]:
            ratio = norm(sub(start, o["p0"])) / R
            if not INSIDE_RATIO[0] <= ratio <= INSIDE_RATIO[1]:
                bad.append(f"sphere {i}: start at d(0) = {ratio:.3f} R, not in {INSIDE_RATIO}")
            why = exit_problem(start, sc.get("v0", (0.0, 0.0, 0.0)), o)
            if why:
                bad.append(f"sphere {i}: {why}")
        elif moving(o):
            d = min(norm(sub(start, p)) for p in track)
            if d < R + MOVING_CLEAR_M:
                bad.append(f"moving sphere {i} (R {R}) comes within {d:.2f} m of the start")
        elif norm(sub(start, o["p0"])) - R < START_CLEAR_M:
            bad.append(f"sphere {i}: start {norm(sub(start, o['p0'])) - R:.2f} m from its surface")
        for k, w in enumerate(points):
            d = min(norm(sub(w, p)) for p in track)
            need = max(R + GOAL_CLEAR_M, R + MOVING_CLEAR_M if moving(o) else 0.0)
            if d < need:
                what = "goal" if k == len(points) - 1 else f"waypoint {k + 1}"
                bad.append(f"sphere {i} (R {R}) within {d - R:.2f} m of the {what} surface")
        a = max(norm(accel(o, t)) for t in ts) if o["terms"] else 0.0
        if a > MAX_ACCEL_M_S2:
            bad.append(f"sphere {i}: acceleration {a:.1f} m/s^2")
    statics = [(i, o) for i, o in enumerate(obs, 1) if not moving(o)]
    for n, (i, a) in enumerate(statics):
        for j, b in statics[n + 1:]:
            d = norm(sub(a["p0"], b["p0"]))
            gap = d - a["R"] - b["R"]
            if gap < STATIC_GAP_M and d + min(a["R"], b["R"]) > max(a["R"], b["R"]):
                bad.append(f"spheres {i} and {j}: gap {gap:.2f} m < {STATIC_GAP_M} m")
    return bad


# --- the nominal path: the obstacle-free BLF (12a) of these gains on a point mass ------------
def nominal_path(start, waypoints, duration, dt=0.005):
    """Positions every dt of the flight without obstacles, and the time it reaches the goal."""
    m, k1, k2, leak, c1, c2, ad, tau2 = 2.0, 0.1, 0.001, 5.0, 1.0, 5.0, 0.1, 0.5
    x, v, z2, fq, wi = tuple(start), (0.0, 0.0, 0.0), (0.1, 0.1, 0.1), 0.1, 0
    ez, ek = math.exp(-dt / tau2), math.exp(-leak * dt)
    out, arrival = [], None
    for k in range(int(round(duration / dt)) + 1):
        t = k * dt
        out.append(x)
        if wi < len(waypoints) - 1 and norm(sub(x, waypoints[wi])) < 0.5:
            wi += 1
        e1, e2 = sub(x, waypoints[wi]), sub(v, z2)
        if arrival is None and wi == len(waypoints) - 1 and norm(e1) < 0.1:
            arrival = t
        att = mul(e1, -(k1 + 0.5 * c1))
        if norm(att) > 2.0:
            att = mul(att, 2.0 / norm(att))
        s = math.sqrt(dot(e2, e2) + ad * ad)
        acc = tuple(-(z2[i] - att[i]) / tau2 - k2 * e2[i] - c1 * e1[i] / c2 - fq * e2[i] / s
                    for i in range(3))
        acc = add(acc, (0.0, 0.0, math.sin(t) / m))  # f_d
        z2 = add(att, mul(sub(z2, att), ez))
        fq = fq * ek + c2 * dot(e2, e2) / s / leak * (1.0 - ek)
        x, v = add(add(x, mul(v, dt)), mul(acc, 0.5 * dt * dt)), add(v, mul(acc, dt))
    return out, dt, (arrival if arrival is not None else duration)


def duration_for(arrival_s):
    return max(40, 10 * math.ceil((2.0 * arrival_s + 20.0) / 10.0))


# --- families ---------------------------------------------------------------------------------
def endpoints(rng):
    goal = r3(tuple(rng.uniform(-5.0, 5.0) for _ in range(3)))
    return r3(add(goal, mul(direction(rng), rng.uniform(*DISTANCE_M)))), goal


def beside(rng, a, b, on_line):
    """A static sphere on the segment a-b, or offset from it by less than R + 1 m."""
    R = rng.uniform(*RADIUS_M)
    c = add(a, mul(sub(b, a), rng.uniform(0.15, 0.85)))
    off = 0.0 if on_line else rng.uniform(0.2, R + 1.0)
    return obstacle(add(c, mul(perpendicular(rng, unit(sub(b, a))), off)), R), off


def intercept(rng, path, dt, start, goal, variant):
    """A moving sphere at the nominal path's point of progress f at the time it gets there."""
    R, u, f = rng.uniform(*RADIUS_M), unit(sub(goal, start)), rng.uniform(0.15, 0.85)
    dist = norm(sub(goal, start))
    k = next(i for i, p in enumerate(path) if dot(sub(p, start), u) >= f * dist)
    t_hit, p_hit = k * dt, path[k]
    if variant == "side":
        h = unit((-u[1], u[0], 0.0)) if math.hypot(u[0], u[1]) > 1e-6 else (1.0, 0.0, 0.0)
        ang = rng.uniform(-math.pi / 3, math.pi / 3) + (math.pi if rng.random() < 0.5 else 0.0)
        d = add(mul(h, math.cos(ang)), mul(unit((u[0], u[1], 0.0)), math.sin(ang)))
    else:
        tilt, az = math.radians(rng.uniform(0.0, 30.0)), rng.uniform(0.0, 2.0 * math.pi)
        up = 1.0 if variant == "below" else -1.0
        d = (math.sin(tilt) * math.cos(az), math.sin(tilt) * math.sin(az), up * math.cos(tilt))
    speed = rng.uniform(0.5, INTERCEPT_SPEED_M_S)
    const, terms = mul(d, speed), []
    room = INTERCEPT_SPEED_M_S - speed
    if room > 0.1 and rng.random() < 0.5:  # a sideways wobble: |v| <= 1.5 m/s, |a| <= 1.5 m/s^2
        w = rng.uniform(0.3, 1.0)
        amp = rng.uniform(0.05, min(room, INTERCEPT_ACCEL_M_S2 / w) / math.sqrt(2.0))
        e = perpendicular(rng, d)
        terms = [(round(w, 3), mul(e, amp), mul(unit(cross(d, e)), amp))]
    o = obstacle((0.0, 0.0, 0.0), R, const, terms)
    o["p0"] = r3(sub(p_hit, position(o, t_hit)))  # at p_hit at t_hit
    return o, f"R {o['R']} at {f:.2f} of the path at t* {t_hit:.2f} s, {speed:.2f} m/s"


def add_spheres(sc, n, draw, log, tries=200):
    """Adds n spheres from draw(); each draw that breaks fairness is logged and redrawn."""
    for _ in range(n):
        for _ in range(tries):
            o, note = draw()
            bad = fairness_problems({**sc, "obstacles": sc["obstacles"] + [o]})
            if not bad:
                sc["obstacles"].append(o)
                sc["notes"].append(note)
                break
            log(bad[0])
        else:
            return False
    return True


def build(family, rng, log):
    start, goal = endpoints(rng)
    waypoints, variant = [goal], ""
    if family == "waypoint_legs":
        waypoints, p, heading = [], start, direction(rng)
        for _ in range(rng.randint(2, 4)):
            heading = unit(add(heading, mul(direction(rng), 1.5)))
            p = r3(add(p, mul(heading, rng.uniform(5.0, 12.0))))
            waypoints.append(p)
        dist = norm(sub(p, start))
        if not DISTANCE_M[0] <= dist <= DISTANCE_M[1]:
            log(f"waypoints end {dist:.2f} m from the start, outside {DISTANCE_M}")
            return None, ""
    path, dt, arrival = nominal_path(start, waypoints, 60.0)
    sc = {"start": start, "waypoints": waypoints, "duration_s": duration_for(arrival),
          "obstacles": [], "notes": []}
    legs = list(zip([start] + waypoints[:-1], waypoints))

    def static(on_line, leg=None):
        o, off = beside(rng, *(leg or legs[0]), on_line)
        return o, f"R {o['R']} " + ("on the line" if on_line else f"{off:.2f} m off it")

    ok = True
    if family == "static_path":
        ok = (add_spheres(sc, rng.randint(1, 2), lambda: static(True), log) and
              add_spheres(sc, rng.randint(1, 3), lambda: static(False), log))
    elif family == "moving_intercept":
        variant = rng.choice(["below", "side", "above"])
        ok = add_spheres(sc, rng.randint(1, 3),
                         lambda: intercept(rng, path, dt, start, goal, variant), log)
    elif family == "start_inside":
        def inside():
            R, ratio = rng.uniform(*RADIUS_M), rng.uniform(*INSIDE_RATIO)
            c = add(start, mul(direction(rng, 90.0), ratio * R))
            const = mul(direction(rng, 90.0), rng.uniform(0.2, 1.0)) if rng.random() < 0.5 \
                else (0.0, 0.0, 0.0)
            o = obstacle(c, R, const, inside=True)
            how = f"moving {norm(const):.2f} m/s" if any(const) else "static"
            return o, f"start inside R {o['R']} at d(0) {ratio:.2f} R, {how}"
        ok = add_spheres(sc, 1, inside, log)
        for _ in range(rng.randint(1, 3)):
            kind = rng.choice(["on", "off", "below", "side", "above"])
            draw = (lambda k=kind: static(k == "on")) if kind in ("on", "off") else \
                (lambda k=kind: intercept(rng, path, dt, start, goal, k))
            ok = ok and add_spheres(sc, 1, draw, log)
    elif family == "waypoint_legs":
        for leg in legs:
            ok = ok and add_spheres(sc, rng.randint(1, 2),
                                    lambda leg=leg: static(rng.random() < 0.4, leg), log)
    elif family == "dense_clutter":
        def clutter():
            R = rng.uniform(*RADIUS_M)
            c = add(add(start, mul(sub(goal, start), rng.uniform(-0.1, 1.1))),
                    mul(direction(rng, 90.0), rng.uniform(0.0, 6.0)))
            return obstacle(c, R), f"R {round(R, 2)}"
        ok = add_spheres(sc, 16, clutter, log, tries=400)
    return (sc, variant) if ok else (None, variant)


def fmt(x):
    s = f"{x:.4f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def vec(v): return "[" + ", ".join(fmt(x) for x in v) + "]"


def yaml_text(name, family, seed, description, sc):
    lines = [f"# Generated by deploy/generate_scenarios.py, family {family}, seed {seed}.",
             "# Checked fair: start, goal and waypoints clear of every sphere "
             "(deploy/generate_scenarios.py).",
             f"name: {name}", f'description: "{description}"', f"duration_s: {sc['duration_s']}"]
    body = COMMON.format(seed=seed, start=vec(sc["start"]),
                         waypoints="[" + ", ".join(vec(w) for w in sc["waypoints"]) + "]")
    obs = ["obstacles:"]
    for i, o in enumerate(sc["obstacles"], 1):
        item = f"  - {{id: {i}, initial_position_m: {vec(o['p0'])}, "
        if moving(o):
            terms = ", ".join(f"{{omega_rad_s: {fmt(w)}, sin: {vec(s)}, cos: {vec(c)}}}"
                              for w, s, c in o["terms"])
            item += f"velocity_m_s: {{constant: {vec(o['const'])}" + \
                (f", terms: [{terms}]" if terms else "") + "}, "
        item += f"safety_radius_m: {fmt(o['R'])}"
        item += f", exit_time_s: {fmt(EXIT_TIME_S)}}}" if o["inside"] else "}"
        obs.append(item)
    return "\n".join(lines) + "\n" + body + "\n" + "\n".join(obs) + "\n"


def scenario_seed(seed, family, index):
    h = hashlib.sha256(f"{seed}:{family}:{index}".encode()).digest()
    return int.from_bytes(h[:6], "big")


def generate(seed, count, families, out, quiet=False, verbose=False):
    out.mkdir(parents=True, exist_ok=True)
    entries = []
    for family in families:
        for index in range(count):
            s = scenario_seed(seed, family, index)
            rng, rejected = random.Random(s), []
            sc = None
            while sc is None:
                sc, variant = build(family, rng, rejected.append)
                if sc is None:
                    rejected.append("no fair placement: whole scenario redrawn")
            assert not fairness_problems(sc), fairness_problems(sc)
            name = f"{family}_{variant + '_' if variant else ''}{index:03d}"
            dist = norm(sub(sc["waypoints"][-1], sc["start"]))
            desc = (f"{family}{' from ' + variant if variant else ''}: {dist:.1f} m, "
                    f"{len(sc['waypoints'])} waypoint(s), {len(sc['obstacles'])} spheres; "
                    + "; ".join(sc["notes"][:4]) + ("; ..." if len(sc["notes"]) > 4 else ""))
            (out / f"{name}.yaml").write_text(yaml_text(name, family, s, desc, sc))
            entries.append({"file": f"{name}.yaml", "name": name, "family": family,
                            "variant": variant, "seed": s, "description": desc,
                            "duration_s": sc["duration_s"], "rejected_draws": len(rejected)})
            if verbose:
                print("\n".join(f"{name}: rejected: {r}" for r in rejected), file=sys.stderr)
            elif rejected and not quiet:
                print(f"{name}: {len(rejected)} draw(s) rejected, e.g. {rejected[0]}"
                      + (f"; {rejected[-1]}" if len(rejected) > 1 else ""), file=sys.stderr)
    manifest = {"generator": "deploy/generate_scenarios.py", "seed": seed,
                "count_per_family": count, "families": list(families), "scenarios": entries}
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1, sort_keys=True) + "\n")
    return entries


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--seed", type=int, required=True)
    p.add_argument("--count", type=int, required=True, help="scenarios per family")
    p.add_argument("--out", required=True)
    p.add_argument("--families", default=",".join(FAMILIES), help="comma list of " +
                   ", ".join(FAMILIES))
    p.add_argument("--quiet", action="store_true", help="do not print the rejected draws")
    p.add_argument("--verbose", action="store_true", help="print every rejected draw's reason")
    a = p.parse_args(argv)
    fams = a.families.split(",")
    for f in fams:
        if f not in FAMILIES:
            p.error(f"--families: unknown family '{f}' (one of {', '.join(FAMILIES)})")
    if a.count < 1 or a.seed < 0:
        p.error("--count must be >= 1 and --seed >= 0")
    entries = generate(a.seed, a.count, fams, pathlib.Path(a.out), a.quiet, a.verbose)
    print(f"wrote {len(entries)} scenarios and manifest.json to {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
