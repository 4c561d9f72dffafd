#!/usr/bin/env python3
"""Draws the figure set of Habibi et al. 2023, Section 4 (Figs. 3-17), for one blfnav run.

    python3 deploy/plot_figures.py RUN_DIR [--scenario FILE] [--diagnostics CSV] [--out-dir DIR]

Reads RUN_DIR/trajectory.csv; writes into --out-dir (default RUN_DIR) and prints each file:
  trajectory_3d.png  vehicle and obstacle paths, start, goal, safety spheres at closest approach
  distance.png       d_i(t) against R_i (eta_i R_i when starting inside), zooms on exit and
                     closest approach
  rotor_speeds.png   the four rotor speeds
  states.png         (a) attitude (b) position error e1 (c) velocity error (d) f_q_hat
  velocity.png       velocity components and norm
  safety_filter.png  when the safety filter is on (docs/safety_filter.md): how much and when it
                     changed the command, its smallest barrier value, BLF against filtered force
R_i, T_s,i (default 0.5 s), goal and vehicle come from --scenario (YAML), else the radii from
RUN_DIR/metrics.json and the goal from p - e1. The in-process runner's controller columns
(e1x_m.., fq_hat) are optional; --diagnostics (ControllerDiagnostics export: sim_time_s,
e1_m_0..2, e2_m_s_0..2, fq_hat, safety_radius_m_k; e1_m[0] style names accepted) fills panels
(b)-(d) without them. A panel without data says so in its title. Exits 2 with a message when
an input is missing or malformed. Debian's python3-numpy, -matplotlib, -yaml; headless (Agg).
"""
import argparse
import csv
import json
import math
import os
import re
import sys

import debian_python

debian_python.require("plot_figures", "numpy", "matplotlib")
import numpy as np  # noqa: E402
import matplotlib  # noqa: E402
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

XYZ = ("x", "y", "z")


def die(msg):
    print(f"plot_figures: {msg}", file=sys.stderr)
    sys.exit(2)


def read_csv(path, what):
    """Columns of a numeric CSV as {name: array}; `a[0]` names become `a_0`, `stamp.x` becomes `x`
    (blf_rec export names); inf becomes nan."""
    try:
        with open(path, newline="") as f:
            rows = [r for r in csv.reader(f) if r]
    except OSError as e:
        die(f"cannot read {what} {path}: {e.strerror}")
    if len(rows) < 3:
        die(f"{what} {path}: needs a header and at least two rows (has {len(rows)} lines)")
    head = [re.sub(r"^stamp\.", "", re.sub(r"\[(\d+)\]", r"_\1", h.strip())) for h in rows[0]]
    bad = [n for n, r in enumerate(rows[1:], 2) if len(r) != len(head)]
    if bad:
        die(f"{what} {path}: row {bad[0]} has {len(rows[bad[0] - 1])} cells, header {len(head)}")
    try:
        data = np.array(rows[1:], dtype=float)
    except ValueError as e:
        die(f"{what} {path}: non-numeric cell ({e})")
    data[~np.isfinite(data)] = np.nan
    return {h: data[:, k] for k, h in enumerate(head)}


def stack(cols, names):
    """The named columns side by side, or None if any is missing."""
    return np.column_stack([cols[n] for n in names]) if all(n in cols for n in names) else None


def load_inputs(a):
    traj = read_csv(os.path.join(a.run_dir, "trajectory.csv"), "trajectory")
    missing = [c for c in ("t_s", "px_m", "py_m", "pz_m") if c not in traj]
    if missing:
        die(f"trajectory {a.run_dir}/trajectory.csv: missing column(s) {', '.join(missing)}")
    diag = read_csv(a.diagnostics, "diagnostics") if a.diagnostics else {}
    if diag and "sim_time_s" not in diag:
        die(f"diagnostics {a.diagnostics}: no sim_time_s column")
    scen, mpath = {}, os.path.join(a.run_dir, "metrics.json")
    if a.scenario:
        try:
            import yaml
            with open(a.scenario) as f:
                scen = yaml.safe_load(f)
        except ImportError:
            die("--scenario needs python3-yaml (deploy/setup.sh)")
        except (OSError, yaml.YAMLError) as e:
            die(f"cannot read scenario {a.scenario}: {e}")
        if not isinstance(scen, dict):
            die(f"scenario {a.scenario}: not a mapping")
    try:
        metrics = json.loads(open(mpath).read()) if os.path.exists(mpath) else {}
    except (OSError, ValueError) as e:  # optional: the figures do without it
        print(f"plot_figures: ignoring {mpath}: {e}", file=sys.stderr)
        metrics = {}
    return traj, diag, scen, metrics


def obstacles(t, p, traj, diag, scen, metrics):
    """Per obstacle, in column order: path, d, R_i(t), bound (eta_i R_i or R_i), exit, and the
    samples where the vehicle must be outside (`after`)."""
    ids = [int(m.group(1)) for m in (re.fullmatch(r"obs(\d+)_x_m", c) for c in traj) if m]
    defaults = (scen.get("position_control") or {}).get("obstacle_defaults") or {}
    from_scen = {o.get("id"): o for o in scen.get("obstacles") or []}
    from_metrics = {o.get("id"): o for o in metrics.get("obstacles") or []}
    out = []
    for k, i in enumerate(ids):
        path = stack(traj, [f"obs{i}_{c}_m" for c in XYZ])
        if path is None:
            continue
        o, m = from_scen.get(i, {}), from_metrics.get(i, {})
        r0 = o.get("safety_radius_m", m.get("safety_radius_m"))
        if r0 is None and f"safety_radius_m_{k}" in diag:
            r0 = np.nanmedian(diag[f"safety_radius_m_{k}"])
        rv = o.get("radius_variation") or {}  # Remark 10: R_i(t) = R_i + a sin(w t)
        radius = None if r0 is None else float(r0) + float(rv.get("amplitude_m", 0)) * np.sin(
            float(rv.get("omega_rad_s", 0)) * t)
        d = np.linalg.norm(p - path, axis=1)
        ts = float(o.get("exit_time_s", defaults.get("exit_time_s", 0.5)))
        inside = radius is not None and (bool(m.get("started_inside")) or d[0] < radius[0])
        eta = 1.0 - (1.0 - np.clip(t / ts, 0, 1)) ** 3 if ts > 0 else np.ones_like(t)
        exit_t, exit_src = m.get("exit_time_s"), "metrics.json, plant rate"
        if inside and exit_t is None:
            out_idx = np.nonzero(d >= radius)[0]
            exit_t, exit_src = (t[out_idx[0]] if len(out_idx) else None), "first sample d >= R"
        after = t >= exit_t if inside and exit_t is not None else np.full(len(t), not inside)
        out.append(dict(id=i, path=path, d=d, R=radius, bound=eta * radius if inside else radius,
                        inside=inside, Ts=ts, exit=exit_t, exit_src=exit_src, after=after))
    return out


def series(traj, diag, tnames, dnames, label):
    """(t, Y, label) from trajectory columns, else from diagnostics columns, else None."""
    y = stack(traj, tnames)
    if y is not None:
        return traj["t_s"], y, label
    y = stack(diag, dnames)
    return (diag["sim_time_s"], y, label + " (diagnostics)") if y is not None else None


def spike_limits(y):
    """The 0.5-99.5 % range of y, widened a little, when a few spikes would flatten the rest."""
    lo, hi = np.nanpercentile(y, [0.5, 99.5])
    if hi <= lo or np.nanmax(y) - np.nanmin(y) < 3.0 * (hi - lo):
        return None
    return lo - 0.15 * (hi - lo), hi + 0.15 * (hi - lo)


def colour(k):
    return plt.cm.tab10((k + 1) % 10)


def style(ax, ylabel, title, legend=True, ncol=1, loc="best", **kw):
    ax.set_xlabel("t [s]"), ax.set_ylabel(ylabel), ax.set_title(title, fontsize=10, **kw)
    ax.grid(alpha=0.3)
    if legend:
        ax.legend(fontsize=8, ncol=ncol, loc=loc)


def finish(fig, out_dir, name, title, tight=True):
    fig.suptitle(title)
    if tight:
        fig.tight_layout()
    fig.savefig(os.path.join(out_dir, name), dpi=130)
    plt.close(fig)
    print(os.path.join(out_dir, name))


def fig_trajectory(t, p, obs, goal, title, out_dir):
    fig = plt.figure(figsize=(10, 11))
    ax = fig.add_subplot(projection="3d")
    # The view: the vehicle's path, the obstacles' starts and spheres; paths beyond are cut.
    near = [int(np.nanargmin(o["d"])) for o in obs]
    box = np.vstack([p] + [o["path"][[0]] for o in obs] + ([] if goal is None else [goal[None]])
                    + [o["path"][[j]] + s * o["R"][j] for o, j in zip(obs, near)
                       if o["R"] is not None for s in (-1, 1)])
    lo, hi = np.nanmin(box, axis=0) - 1, np.nanmax(box, axis=0) + 1
    ax.plot(*p.T, color="black", lw=1.8, label="vehicle")
    ax.scatter(*p[0], s=70, color="tab:green", depthshade=False, label="start $p(0)$")
    if goal is not None:
        ax.scatter(*goal, s=220, marker="*", color="tab:red", depthshade=False, label="goal $x_d$")
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 25), np.linspace(0, np.pi, 13))
    sphere = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)])
    for k, (o, j) in enumerate(zip(obs, near)):
        c, path, i = colour(k), o["path"].copy(), o["id"]
        cut = np.any((path < lo) | (path > hi), axis=1)
        path[cut] = np.nan
        label = f"obstacle {i} path" + (" (cut at the view)" if cut.any() else "")
        if o["R"] is not None:
            ax.plot_wireframe(*(o["path"][j][:, None, None] + o["R"][j] * sphere), color=c,
                              lw=0.5, alpha=0.5)
            label += f",\nsphere $R_{{{i}}}$ = {o['R'][j]:.3g} m at t = {t[j]:.2f} s"
        ax.plot(*path.T, ls="--", lw=1.2, color=c, label=label)
        ax.scatter(*o["path"][0], s=25, marker="s", color=c, depthshade=False)
        ax.plot(*np.c_[p[j], o["path"][j]], ls=":", color=c, lw=1.0)
        ax.scatter(*p[j], s=30, marker="x", color=c, depthshade=False)
    ax.set(xlim=(lo[0], hi[0]), ylim=(lo[1], hi[1]), zlim=(lo[2], hi[2]),
           xlabel="x [m]", ylabel="y [m]", zlabel="z [m]")
    ax.set_box_aspect(hi - lo)  # equal scales: spheres look round
    ax.view_init(elev=18, azim=-55)
    fig.legend(loc="lower center", ncol=3, fontsize=8.5, frameon=False)
    fig.subplots_adjust(left=0, right=1, bottom=0.1, top=0.93)
    finish(fig, out_dir, "trajectory_3d.png", f"{title}: 3D trajectory of the vehicle and the "
           "obstacles\nsquares: obstacle starts; spheres and x: obstacle and vehicle at the "
           "closest approach", tight=False)


def closest_approach(obs):
    """(k, j, d - R) at the smallest local minimum of d_k - R_k where the vehicle must be
    outside (not at the exit itself, where the margin is zero by definition)."""
    best = None
    for k, o in enumerate(obs):
        if o["R"] is not None and len(o["d"]) > 2:
            m = np.where(o["after"], o["d"] - o["R"], np.inf)
            loc = (m[1:-1] <= m[:-2]) & (m[1:-1] <= m[2:]) & np.isfinite(m[:-2])
            for j in list(np.nonzero(loc)[0] + 1) + ([] if o["inside"] else [0, len(m) - 1]):
                if np.isfinite(m[j]) and (best is None or m[j] < best[2]):
                    best = (k, j, m[j])
    return best


def distance_panel(ax, t, o, c):
    i, d = o["id"], o["d"]
    j = int(np.nanargmin(d))
    ax.plot(t, d, color=c, lw=1.5, label=f"$d_{{{i}}}(t)$")
    ax.plot(t[j], d[j], "o", color=c, ms=5)
    head, bad = f"obstacle {i}: min $d$ = {d[j]:.3f} m at t = {t[j]:.2f} s", 0
    if o["R"] is None:
        head += "\n($R_i$ unknown: pass --scenario or keep metrics.json)"
    else:
        ax.plot(t, o["R"], "k--", lw=1, label=f"$R_{{{i}}}$ = {np.nanmedian(o['R']):.3g} m")
        if o["inside"]:
            ax.plot(t, o["bound"], ":", color="tab:red", lw=1.6, label=rf"$\eta_{{{i}}} R_{{{i}}}$")
            head += (f"\nstarts inside ($d(0)$ = {d[0]:.3f} m), exits at {o['exit']:.3f} s"
                     if o["exit"] is not None else "\nstarts inside and NEVER EXITS")
        ax.fill_between(t, 1e-3, o["bound"], color=c, alpha=0.12, lw=0)
        bad = int(np.sum((d < o["bound"]) | (o["after"] & (d < o["R"]))))  # R_i after an exit
        head += f", {bad} samples INSIDE the bound" if bad else ", never inside the bound"
    # Log scale: d spans tens of metres, and the gap to R_i must stay visible.
    lo = 0.6 * min(np.nanmin(d), np.inf if o["R"] is None else np.nanmin(o["R"]))
    hi = 1.5 * np.nanmax(d)
    ticks = [m * 10.0 ** e for e in range(-2, 5) for m in (1, 2, 5) if lo <= m * 10.0 ** e <= hi]
    ax.set(yscale="log", ylim=(lo, hi), xlim=(t[0], t[-1]))
    ax.set_yticks(ticks, [f"{v:g}" for v in ticks])
    ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    style(ax, "distance [m] (log)", head, color="tab:red" if bad else "black")


def exit_zoom(ax, t, obs, inside):
    """The first T_s: d_i, R_i and eta_i R_i at every sample, and the exit time."""
    sel = t <= t[0] + max([0.2] + [1.2 * obs[k]["Ts"] for k in inside]
                          + [2 * (obs[k]["exit"] or 0) for k in inside])
    for k in inside:
        o, c, i = obs[k], colour(k), obs[k]["id"]
        ax.plot(t[sel], o["d"][sel], ".-", color=c, ms=4, lw=1.3, label=f"$d_{{{i}}}$ (samples)")
        ax.plot(t[sel], o["R"][sel], "k--", lw=1, label=f"$R_{{{i}}}$")
        ax.plot(t[sel], o["bound"][sel], ":", color="tab:red", lw=1.8,
                label=rf"$\eta_{{{i}}} R_{{{i}}}$, $\eta = 1-(1-t/T_s)^3$")
        ax.axvline(o["Ts"], color="grey", ls="-.", lw=1, label=f"$T_{{s,{i}}}$ = {o['Ts']:g} s")
        m = np.where(t < (np.inf if o["exit"] is None else o["exit"]), o["d"] - o["bound"], np.inf)
        j = int(np.argmin(m))
        if np.isfinite(m[j]):
            ax.annotate(rf"closest to $\eta_{{{i}}} R_{{{i}}}$: {m[j]:.3f} m at t = {t[j]:.2f} s",
                        (t[j], o["d"][j]), (0.03, 0.08), textcoords="axes fraction",
                        fontsize=8.5, arrowprops=dict(arrowstyle="->", color="grey"))
        if o["exit"] is not None:
            ax.axvline(o["exit"], color=c, lw=1.2)
            ax.annotate(f"exit $T^*_{{{i}}}$ = {o['exit']:.3f} s \n({o['exit_src']}) ",
                        (o["exit"], 0.93), xycoords=("data", "axes fraction"), ha="right",
                        va="top", fontsize=8.5, color=c)
    ax.set(ylim=(0, 1.6 * max(np.nanmax(obs[k]["R"][sel]) for k in inside)),
           xlim=(t[0], t[sel][-1]))
    style(ax, "distance [m]", "zoom: starting inside, the exit before $T_s$", loc="lower right")


def margin_zoom(ax, t, obs, close, after_exit):
    k, j, mj = close
    o, c, i = obs[k], colour(k), obs[k]["id"]
    sel = np.abs(t - t[j]) <= max(0.5, 0.025 * (t[-1] - t[0]))
    margin = (o["d"] - o["R"])[sel]
    ax.plot(t[sel], margin, color=c, lw=1.5, label=f"$d_{{{i}}} - R_{{{i}}}$")
    ax.axhline(0, color="k", ls="--", lw=1, label="safety bound $d = R$")
    ax.plot(t[j], mj, "o", color=c)
    ax.annotate(f"min margin {mj:.4g} m\nat t = {t[j]:.2f} s", (t[j], mj), (12, 12),
                textcoords="offset points", fontsize=8.5)
    top = np.nanmax(margin)
    ax.set(ylim=(min(mj, 0) - 0.1 * top, 1.1 * top), xlim=(t[sel][0], t[sel][-1]))
    style(ax, "margin $d - R$ [m]",
          f"zoom: closest approach{' after the exit' if after_exit else ''}, obstacle {i}")


def fig_distance(t, obs, title, out_dir):
    n, inside, close = len(obs), [k for k, o in enumerate(obs) if o["inside"]], closest_approach(obs)
    zooms = [z for z, on in (("exit", inside), ("close", close)) if on]
    nrow = max(1, math.ceil(n / 2))
    fig = plt.figure(figsize=(12, 2.9 * nrow + 3.4 * bool(zooms) + 0.6), layout="constrained")
    gs = fig.add_gridspec(nrow + bool(zooms), 2)
    if n == 0:
        fig.add_subplot(gs[0, :]).set_title("no obstacle columns (obs<ID>_x_m) in trajectory.csv")
    for k, o in enumerate(obs):
        distance_panel(fig.add_subplot(gs[k // 2, k % 2] if n > 1 else gs[0, :]), t, o, colour(k))
    for z, slot in zip(zooms, [gs[-1, :]] if len(zooms) == 1 else [gs[-1, 0], gs[-1, 1]]):
        if z == "exit":
            exit_zoom(fig.add_subplot(slot), t, obs, inside)
        else:
            margin_zoom(fig.add_subplot(slot), t, obs, close, bool(inside))
    finish(fig, out_dir, "distance.png", f"{title}: distance to the obstacles and their bounds",
           tight=False)


def two_panels(t, y, labels, ylabel, name, title, head, out_dir, detail=None, refs=()):
    """(a) the whole run and, when `detail` is ("y", limits) or ("t", t0), (b) a detail."""
    fig, axes = plt.subplots(2 if detail else 1, 1, figsize=(11, 7.5 if detail else 4.5),
                             squeeze=False)
    for n, ax in enumerate(axes[:, 0]):
        if y is None:
            ax.set_title(head, color="tab:red")
            continue
        for k, lab in enumerate(labels):
            norm = lab == r"$\|v\|$"
            ax.plot(t, y[:, k], lw=1.3 if norm else 0.9, label=lab, color="k" if norm else f"C{k}")
        for value, lab, ls in refs:
            ax.axhline(value, color="grey", ls=ls, lw=1, label=lab)
        ax.set_xlim(t[0], t[-1])
        text = ("(a) " if detail else "") + head
        if n == 1 and detail[0] == "y":
            ax.set_ylim(*detail[1])
            text = "(b) detail: y limited to the 0.5-99.5 % range of the samples"
        elif n == 1:
            lo, hi = np.nanmin(y[t >= detail[1]]), np.nanmax(y[t >= detail[1]])
            ax.set(xlim=(detail[1], t[-1]), ylim=(lo - 0.1 * (hi - lo), hi + 0.1 * (hi - lo)))
            text = f"(b) detail: from t = {detail[1]:.2f} s (goal reached) on"
        style(ax, ylabel, text, ncol=len(labels) + len(refs), loc="upper right")
    finish(fig, out_dir, name, title)


def panel(ax, s, unit, missing, names=XYZ):
    """Components of a series (t, Y, label); the title says so when there is none."""
    if s is None:
        ax.text(0.5, 0.5, "no data", ha="center", va="center", transform=ax.transAxes)
        return style(ax, unit, missing, legend=False, color="tab:red")
    t, y, label = s
    for k in range(y.shape[1]):
        ax.plot(t, y[:, k], lw=1.1, label=names[k])
    lim = spike_limits(y)
    if lim is not None:
        ax.set_ylim(*lim)
        r, c = np.unravel_index(np.nanargmax(np.abs(y)), y.shape)
        label += f"\n(y clipped: peak {y[r, c]:.4g} at t = {t[r]:.2f} s)"
    ax.set_xlim(t[0], t[-1])
    style(ax, unit, label, legend=y.shape[1] > 1, ncol=3, loc="upper right")


def fig_states(t, traj, diag, goal, scen, title, out_dir):
    fig, ax = plt.subplots(2, 2, figsize=(13, 8.5))
    att = stack(traj, ("roll_rad", "pitch_rad", "yaw_rad"))
    att = None if att is None else (t, np.degrees(att), "(a) attitude (Euler angles)")
    panel(ax[0, 0], att, "angle [deg]", "(a) attitude: no roll/pitch/yaw columns",
          ("roll", "pitch", "yaw"))
    e1 = series(traj, diag, ("e1x_m", "e1y_m", "e1z_m"), ("e1_m_0", "e1_m_1", "e1_m_2"),
                "(b) position error $e_1 = p - x_d$")
    wps = (scen.get("goal") or {}).get("waypoints_m") or []
    if e1 is None and wps:  # x_d from the scenario: exact for a single waypoint
        e1 = (t, stack(traj, ("px_m", "py_m", "pz_m")) - goal,
              "(b) position error $p - x_d$" + (" (to the final goal)" if len(wps) > 1 else ""))
    panel(ax[0, 1], e1, "[m]", "(b) position error: no e1 columns; pass --diagnostics")
    e2 = series(traj, diag, ("e2x_m_s", "e2y_m_s", "e2z_m_s"),
                ("e2_m_s_0", "e2_m_s_1", "e2_m_s_2"), "(c) velocity error $e_2$")
    v = stack(traj, ("vx_m_s", "vy_m_s", "vz_m_s"))
    if e2 is None and v is not None:
        e2 = (t, v, "(c) velocity error $v - v_d = v$ ($x_d$ fixed)")
    panel(ax[1, 0], e2, "[m/s]", "(c) velocity error: no velocity columns")
    fq = series(traj, diag, ("fq_hat",), ("fq_hat",), r"(d) disturbance estimate $\hat f_q$")
    panel(ax[1, 1], fq, "[m/s$^2$]", r"(d) $\hat f_q$: not in trajectory.csv; pass --diagnostics")
    finish(fig, out_dir, "states.png",
           f"{title}: attitude, position error, velocity error and disturbance estimate")


def fig_rotors(t, traj, scen, metrics, title, out_dir):
    w = stack(traj, [f"rotor{k}_rad_s" for k in range(1, 5)])
    veh = scen.get("vehicle") or {}
    rot, refs, head = veh.get("rotors") or {}, [], "no rotor<k>_rad_s columns in trajectory.csv"
    if "mass_kg" in veh and rot.get("lift_coeff"):
        hover = math.sqrt(veh["mass_kg"] * veh.get("gravity_m_s2", 9.81) / (4 * rot["lift_coeff"]))
        refs.append((hover, f"hover {hover:.0f} rad/s", "--"))
    if rot.get("max_speed_rad_s"):
        refs.append((rot["max_speed_rad_s"], "rotor limit", ":"))
    if w is not None:
        r, c = np.unravel_index(np.nanargmax(w), w.shape)
        head = f"max {w[r, c]:.0f} rad/s in the samples (rotor {c + 1}, t = {t[r]:.2f} s)"
        if metrics.get("max_rotor_speed_rad_s") is not None:
            head += f"; {metrics['max_rotor_speed_rad_s']:.0f} rad/s at plant rate (metrics.json)"
    lim = None if w is None else spike_limits(w)
    two_panels(t, w, [f"rotor {k}" for k in range(1, 5)], "rotor speed [rad/s]",
               "rotor_speeds.png", f"{title}: rotor speeds", head, out_dir,
               detail=lim and ("y", lim), refs=refs)


def fig_velocity(t, traj, metrics, title, out_dir):
    v = stack(traj, ("vx_m_s", "vy_m_s", "vz_m_s"))
    v = v if v is None else np.c_[v, np.linalg.norm(v, axis=1)]
    t0 = metrics.get("time_to_goal_s")
    detail = ("t", t0) if v is not None and t0 is not None and t0 < 0.9 * t[-1] else None
    two_panels(t, v, ["$v_x$", "$v_y$", "$v_z$", r"$\|v\|$"], "velocity [m/s]", "velocity.png",
               f"{title}: velocity vector", "components and norm" if v is not None
               else "no vx_m_s/vy_m_s/vz_m_s columns in trajectory.csv", out_dir, detail=detail)


def fig_safety_filter(traj, diag, metrics, title, out_dir):
    """When and how much the safety filter changed the BLF command; from trajectory.csv's filter
    columns (in-process), else the ControllerDiagnostics export. Drawn only when the run has it."""
    src = traj if "filter_change_N" in traj else diag if "filter_change_N" in diag else None
    if src is None:
        return
    t = src["t_s"] if src is traj else src["sim_time_s"]
    change, active = src["filter_change_N"], src.get("filter_active")
    fallback = src.get("filter_fallback")
    fig, ax = plt.subplots(3, 1, figsize=(10, 10), sharex=True)
    ax[0].plot(t, change, color=colour(0), lw=1, label=r"$\|u_{filtered} - u_{BLF}\|$")
    if active is not None and np.any(active > 0):
        ax[0].fill_between(t, 0, np.nanmax(change) * 1.05, where=active > 0, color="orange",
                           alpha=0.25, step="mid", label="a constraint binds")
    if fallback is not None and np.any(fallback > 0):
        ax[0].plot(t[fallback > 0], change[fallback > 0], "rx", ms=4, label="fallback (braking)")
    sf = metrics.get("safety_filter") or {}
    head = (f"active {sf.get('active_steps')} of {sf.get('steps')} position steps, "
            f"fallback {sf.get('fallback_steps')}, largest change "
            f"{sf.get('max_command_change_N', float('nan')):.2f} N") if sf.get("enabled") else ""
    style(ax[0], "command change [N]", f"(a) the change of the command. {head}")
    hmin = src.get("filter_min_barrier_m_s")
    if hmin is not None:
        ax[1].plot(t, hmin, color=colour(1), lw=1, label=r"$\min_i h_i$")
        ax[1].axhline(0.0, color="k", lw=0.8, ls="--")
        lim = spike_limits(hmin)
        ax[1].set_ylim(*(lim or (min(-0.5, np.nanmin(hmin)), min(np.nanmax(hmin), 20.0))))
    style(ax[1], "barrier [m/s]", "(b) smallest braking-distance barrier (>= 0: a braking "
          "manoeuvre exists)", legend=hmin is not None)
    blf = stack(src, [f"u_blf_{c}_N" for c in XYZ])
    cmd = stack(src, [f"u_cmd_{c}_N" for c in XYZ])
    if blf is not None and cmd is not None:
        for k, c in enumerate(XYZ):
            ax[2].plot(t, blf[:, k], color=colour(k), lw=0.8, ls=":", label=f"$u_{c}$ BLF (12a)")
            ax[2].plot(t, cmd[:, k], color=colour(k), lw=1.1, label=f"$u_{c}$ filtered")
        lim = spike_limits(np.r_[blf.ravel(), cmd.ravel()])
        if lim:
            ax[2].set_ylim(*lim)
    style(ax[2], "force [N], world", "(c) BLF command (12a) against the one sent (filtered, less "
          "the disturbance observer's estimate when it is on)" if blf is not None
          else "(c) no u_blf/u_cmd columns (in-process trajectory.csv has them)",
          legend=blf is not None, ncol=3)
    finish(fig, out_dir, "safety_filter.png", f"{title}: safety filter")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", help="run folder with trajectory.csv (and metrics.json)")
    ap.add_argument("--scenario", help="scenario YAML: safety radii, exit times T_s, goal, vehicle")
    ap.add_argument("--diagnostics", help="ControllerDiagnostics CSV export for panels (b)-(d)")
    ap.add_argument("--out-dir", help="where to write the PNGs (default: RUN_DIR)")
    a = ap.parse_args()
    traj, diag, scen, metrics = load_inputs(a)
    out_dir = a.out_dir or a.run_dir
    os.makedirs(out_dir, exist_ok=True)
    title = scen.get("name") or metrics.get("scenario") or os.path.basename(
        os.path.abspath(a.run_dir))
    t, p = traj["t_s"], stack(traj, ("px_m", "py_m", "pz_m"))
    wps = (scen.get("goal") or {}).get("waypoints_m")
    e1 = series(traj, diag, ("e1x_m", "e1y_m", "e1z_m"), ("e1_m_0", "e1_m_1", "e1_m_2"), "")
    goal = (np.array(wps[-1], dtype=float) if wps else None if e1 is None  # x_d = p - e1
            else np.array([np.interp(e1[0][-1], t, p[:, k]) for k in range(3)]) - e1[1][-1])
    obs = obstacles(t, p, traj, diag, scen, metrics)
    fig_trajectory(t, p, obs, goal, title, out_dir)
    fig_distance(t, obs, title, out_dir)
    fig_states(t, traj, diag, goal, scen, title, out_dir)
    fig_rotors(t, traj, scen, metrics, title, out_dir)
    fig_velocity(t, traj, metrics, title, out_dir)
    fig_safety_filter(traj, diag, metrics, title, out_dir)


if __name__ == "__main__":
    main()
