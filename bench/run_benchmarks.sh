#!/usr/bin/env bash
# Benchmarks of the distributed system, in one run (about 3-4 minutes on a 2-core VM):
#   (a) lockstep real-time factor of S1 (60 s simulated) on all-Fast DDS, all-Cyclone and mixed
#       (plant_sim and perception on Cyclone, the rest on Fast DDS), beside the in-process runner;
#   (b) sense-to-actuate latency (VehicleState published -> its RotorCommand back at the plant)
#       of a short real-time S1 run per deployment, flown as a real vehicle flies it: rotors at
#       thrust-to-weight 3 with the safety filter (deploy/scenarios/s1_safety_filter.yaml,
#       docs/safety_filter.md), and the barrier checked at every plant step;
#   (c) one-hop latency of the bus seam (bench/bus_latency.cpp, ping/pong in two processes) per
#       vendor, beside Cyclone's own ddsperf at the same payload size and rate.
# Prints a markdown table per part and writes bench/results/benchmarks.json (every raw output is
# kept in bench/results/runs/).
#
# Usage: bench/run_benchmarks.sh [--lockstep-duration S] [--realtime-duration S] [--skip a,b,c]
#                                [--realtime-scenario FILE]
# Environment: BLF_BUILD_DIR (default build/), BLF_BENCH_DOMAIN_BASE (default 120; the run uses
# 21 consecutive DDS domains from there, one per measurement, so leftovers cannot mix).
#
# All DDS traffic stays on loopback: every process, ddsperf included, gets the shipped configs.
# Background processes are started and stopped only by their PID; an EXIT trap stops any left.
set -uo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
build="${BLF_BUILD_DIR:-$root/build}"
base="${BLF_BENCH_DOMAIN_BASE:-120}"
results="$root/bench/results"
runs="$results/runs"
scenario="$root/deploy/scenarios/s1_stationary.yaml"
realtime_scenario="$root/deploy/scenarios/s1_safety_filter.yaml"
lockstep_s=60
realtime_s=10
skip=""

while [ $# -gt 0 ]; do
  case "$1" in
    --lockstep-duration) lockstep_s="$2"; shift 2 ;;
    --realtime-duration) realtime_s="$2"; shift 2 ;;
    --skip) skip="$2"; shift 2 ;;
    --realtime-scenario) realtime_scenario="$2"; shift 2 ;;
    -h|--help) sed -n '2,22p' "$0"; exit 0 ;;
    *) echo "run_benchmarks: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
if [ "$base" -lt 0 ] || [ $((base + 20)) -gt 232 ]; then
  echo "run_benchmarks: BLF_BENCH_DOMAIN_BASE=$base: domains $base..$((base + 20)) must lie in 0..232" >&2
  exit 2
fi

export FASTRTPS_DEFAULT_PROFILES_FILE="$root/deploy/dds/fastdds_loopback.xml"
export SKIP_DEFAULT_XML_FILE=1
export CYCLONEDDS_URI="file://$root/deploy/dds/cyclonedds_loopback.xml"
for f in "$FASTRTPS_DEFAULT_PROFILES_FILE" "${CYCLONEDDS_URI#file://}"; do
  [ -f "$f" ] || { echo "run_benchmarks: $f missing: refusing to run DDS off loopback" >&2; exit 2; }
done

# --- background processes: by PID only, always cleaned up --------------------------------------
bg_pids=()
stop_pid() {  # stop_pid PID: SIGTERM, up to 3 s, then SIGKILL; reaps it
  local pid=$1 i
  kill -0 "$pid" 2>/dev/null || { wait "$pid" 2>/dev/null; return 0; }
  kill -TERM "$pid" 2>/dev/null
  for i in $(seq 30); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  if kill -0 "$pid" 2>/dev/null; then
    echo "run_benchmarks: pid $pid ignored SIGTERM; SIGKILL" >&2
    kill -KILL "$pid" 2>/dev/null
  fi
  wait "$pid" 2>/dev/null
  return 0
}
cleanup() {
  local pid
  for pid in "${bg_pids[@]}"; do stop_pid "$pid"; done
  bg_pids=()
}
trap cleanup EXIT
trap 'echo "run_benchmarks: interrupted" >&2; exit 130' INT TERM
# wait_pid PID SECONDS: waits for a background process to end by itself; its exit code, or 124
# after stopping it when it did not end in time.
wait_pid() {
  local pid=$1 t=$2 i rc
  for i in $(seq $((t * 10))); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  if kill -0 "$pid" 2>/dev/null; then stop_pid "$pid"; rc=124; else wait "$pid"; rc=$?; fi
  local keep=() p
  for p in "${bg_pids[@]}"; do [ "$p" = "$pid" ] || keep+=("$p"); done
  bg_pids=("${keep[@]+"${keep[@]}"}")
  return $rc
}

say() { printf '%s\n' "$*"; }
part_loads=""
part_start() {  # part_start LETTER TITLE: a header with the load average (noise check)
  local l
  l=$(cut -d' ' -f1-3 /proc/loadavg)
  part_loads="$part_loads$1=$l;"
  say "== ($1) $2 [load average $l]"
}
skipped() { case ",$skip," in *",$1,"*) return 0 ;; *) return 1 ;; esac; }

# --- build if needed -----------------------------------------------------------------------------
targets=(plant_sim perception position_control attitude_control mixer blf_inprocess blf_bus_latency)
bins=("$build"/services/{plant_sim,perception,position_control,attitude_control,mixer,blf_inprocess}
      "$build/bench/blf_bus_latency")
missing=0
for b in "${bins[@]}"; do [ -x "$b" ] || missing=1; done
if [ $missing = 1 ]; then
  say "== building ${targets[*]} (deploy/build.sh)"
  BLF_BUILD_DIR="$build" flock /tmp/blf_build.lock "$root/deploy/build.sh" --target "${targets[@]}" ||
    { echo "run_benchmarks: build failed" >&2; exit 1; }
fi
command -v ddsperf >/dev/null || say "warning: ddsperf not found (cyclonedds-tools): part (c) runs without it"

mkdir -p "$runs"
rm -rf "${runs:?}"/*
started=$(date +%s)
load_before=$(cut -d' ' -f1-3 /proc/loadavg)
say "== blfnav benchmarks, $(date -Is), $(nproc) cores, load average $load_before"
if awk -v l="${load_before%% *}" 'BEGIN { exit !(l > 0.5) }'; then
  say "warning: load average above 0.5: another heavy process may skew the numbers"
fi

# --- (a) lockstep real-time factor ----------------------------------------------------------------
# name | launcher vendor arguments
# Shared memory (docs/dds.md): Fast DDS's SHM transport with data sharing; Cyclone over iceoryx,
# whose RouDi the launcher starts and stops by PID.
deployments=("fastdds|--vendor fastdds"
             "cyclonedds|--vendor cyclonedds"
             "mixed|--vendor fastdds --vendor-of plant_sim=cyclonedds --vendor-of perception=cyclonedds"
             "fastdds_shm|--vendor fastdds --transport shm"
             "cyclonedds_shm|--vendor cyclonedds --transport shm")
launch_run() {  # launch_run MODE NAME DOMAIN DURATION VENDOR-ARGS...
  local mode=$1 name=$2 domain=$3 dur=$4 out="$runs/${1}_$2"
  shift 4
  mkdir -p "$out"
  "$root/deploy/launch.sh" "${run_scenario:-$scenario}" "$@" --mode "$mode" --out "$out" --domain "$domain" \
    --bin-dir "$build/services" \
    --set "duration_s=$dur" --quiet >"$out/launch.log" 2>&1
  local rc=$?
  echo "$rc" >"$out/launch_rc"
  return $rc
}
metric() {  # metric FILE PYTHON-EXPR-ON-m
  python3 -c "import json,sys; m=json.load(open(sys.argv[1])); print($2)" "$1" 2>/dev/null || echo "?"
}

if ! skipped a; then
  part_start a "lockstep real-time factor, S1, ${lockstep_s} s simulated"
  i=0
  for d in "${deployments[@]}"; do
    name=${d%%|*}; args=${d#*|}
    say "[a] lockstep $name (domain $((base + i))) ..."
    t0=$(date +%s%N)
    # shellcheck disable=SC2086
    launch_run lockstep "$name" $((base + i)) "$lockstep_s" $args
    rc=$?
    f="$runs/lockstep_$name/metrics.json"
    say "[a]   exit $rc, $(metric "$f" '"%.2fx real time, %.1f s wall" % (m["real_time_factor"], m["wall_time_s"])') (launcher total $((($(date +%s%N) - t0) / 1000000)) ms)"
    i=$((i + 1))
  done
  say "[a] in-process runner ..."
  mkdir -p "$runs/inprocess"
  "$build/services/blf_inprocess" "$scenario" --out "$runs/inprocess" --set "duration_s=$lockstep_s" \
    >"$runs/inprocess/run.log" 2>&1
  echo $? >"$runs/inprocess/rc"
  say "[a]   exit $(cat "$runs/inprocess/rc"), $(metric "$runs/inprocess/metrics.json" '"%.0fx real time" % m["real_time_factor"]')"
fi

# --- (b) real-time sense-to-actuate latency ---------------------------------------------------------
if ! skipped b; then
  part_start b "real-time S1, ${realtime_s} s: sense-to-actuate latency ($(basename "$realtime_scenario"))"
  run_scenario="$realtime_scenario"
  i=5
  for d in "${deployments[@]}"; do
    name=${d%%|*}; args=${d#*|}
    say "[b] realtime $name (domain $((base + i))) ..."
    # shellcheck disable=SC2086
    launch_run realtime "$name" $((base + i)) "$realtime_s" $args
    rc=$?
    say "[b]   exit $rc, $(metric "$runs/realtime_$name/metrics.json" '"p50 %.3f ms, p99 %.3f ms, max %.3f ms (%d samples), %d violation steps" % (tuple(m["state_to_rotor_command_latency_ms"][k] for k in ("p50","p99","max","count")) + (m["safety_violations"],))')"
    i=$((i + 1))
  done
  unset run_scenario
fi

# --- (c) one-hop latency: our seam vs ddsperf ------------------------------------------------------
seam_run() {  # seam_run NAME DOMAIN PING-VENDOR PONG-VENDOR RATE COUNT WARMUP
  local name=$1 dom=$2 pv=$3 qv=$4 rate=$5 count=$6 warm=$7 out="$runs/seam_$1"
  "$build/bench/blf_bus_latency" pong --vendor "$qv" --domain "$dom" --timeout 60 \
    --match-timeout 15 2>"$out.pong.log" &
  local pong=$!
  bg_pids+=("$pong")
  timeout -k 2 60 "$build/bench/blf_bus_latency" ping --vendor "$pv" --domain "$dom" \
    --rate-hz "$rate" --count "$count" --warmup "$warm" --timeout 50 --match-timeout 15 \
    >"$out.json" 2>"$out.ping.log"
  local rc=$?
  wait_pid "$pong" 5
  local prc=$?
  echo "$rc $prc" >"$out.rc"
  say "[c]   ping exit $rc, pong exit $prc: $(metric "$out.json" '"one-hop median %.1f us, p90 %.1f, p99 %.1f (%d samples, %d lost; write() median %.1f us)" % (m["one_hop_us"]["median"], m["one_hop_us"]["p90"], m["one_hop_us"]["p99"], m["one_hop_us"]["count"], m["lost"], m["write_call_us"]["median"])')"
}
ddsperf_run() {  # ddsperf_run NAME DOMAIN SECONDS [RATE]: ping/pong, KS topic, 168 B, waitset
  local name=$1 dom=$2 dur=$3 rate=${4:-} out="$runs/ddsperf_$1"
  if ! command -v ddsperf >/dev/null; then say "[c]   skipped: no ddsperf"; return 0; fi
  ddsperf -i "$dom" -D $((dur + 20)) pong waitset >"$out.pong.log" 2>&1 &
  local pong=$!
  bg_pids+=("$pong")
  # shellcheck disable=SC2086
  timeout -k 2 $((dur + 20)) ddsperf -i "$dom" -D "$dur" -Qminmatch:1 -Qinitwait:10 \
    ping $rate size 168 waitset >"$out.log" 2>&1
  local rc=$?
  stop_pid "$pong"  # ddsperf pong runs until -D; it has done its part
  local keep=() p
  for p in "${bg_pids[@]}"; do [ "$p" = "$pong" ] || keep+=("$p"); done
  bg_pids=("${keep[@]+"${keep[@]}"}")
  echo "$rc" >"$out.rc"
  say "[c]   ddsperf exit $rc: $(grep -c ' size 168 ' "$out.log") one-second reports (the first is discarded as warm-up)"
}

if ! skipped c; then
  part_start c "one-hop latency (RTT/2), VehicleState 168 B out, echo back"
  # Our Cyclone seam and ddsperf alternate in two rounds per load, so that drift of this noisy VM
  # hits both alike; the ratio uses the mean of the two rounds on each side.
  d=$((base + 10))
  for r in 1 2; do
    say "[c] round $r: seam cyclonedds, 1 kHz (domain $d) ..."
    seam_run "cyc_1khz_r$r" $d cyclonedds cyclonedds 1000 5000 500; d=$((d + 1))
    say "[c] round $r: ddsperf (Cyclone), 1 kHz, 6 s (domain $d) ..."
    ddsperf_run "1khz_r$r" $d 6 1kHz; d=$((d + 1))
  done
  say "[c] seam fastdds, 1 kHz (domain $d) ..."
  seam_run fast_1khz $d fastdds fastdds 1000 5000 500; d=$((d + 1))
  say "[c] seam fastdds ping / cyclonedds pong, 1 kHz (domain $d) ..."
  seam_run mixed_1khz $d fastdds cyclonedds 1000 5000 500; d=$((d + 1))
  for r in 1 2; do
    say "[c] round $r: seam cyclonedds, closed loop (domain $d) ..."
    seam_run "cyc_closed_r$r" $d cyclonedds cyclonedds 0 20000 2000; d=$((d + 1))
    say "[c] round $r: ddsperf (Cyclone), closed loop, 4 s (domain $d) ..."
    ddsperf_run "closed_r$r" $d 4; d=$((d + 1))
  done
  say "[c] seam fastdds, closed loop (domain $d) ..."
  seam_run fast_closed $d fastdds fastdds 0 20000 2000
fi

load_after=$(cut -d' ' -f1-3 /proc/loadavg)
elapsed=$(($(date +%s) - started))
say "== done in ${elapsed} s; load average before $load_before, after $load_after"
say ""

# --- tables and benchmarks.json -----------------------------------------------------------------------
RUNS="$runs" OUT="$results/benchmarks.json" LOCKSTEP_S="$lockstep_s" REALTIME_S="$realtime_s" \
LOAD_BEFORE="$load_before" LOAD_AFTER="$load_after" PART_LOADS="$part_loads" ELAPSED="$elapsed" NPROC="$(nproc)" \
BENCH_DATE="$(date -u +%Y-%m-%dT%H:%MZ)" \
python3 - <<'EOF'
import json, os, pathlib, re, statistics

runs = pathlib.Path(os.environ["RUNS"])

def load(p):
    try:
        return json.loads(pathlib.Path(p).read_text())
    except (OSError, ValueError):
        return None

def read(p, default="?"):
    try:
        return pathlib.Path(p).read_text().strip()
    except OSError:
        return default

def fmt(x, spec):
    return "n/a" if x is None else format(x, spec)

out = {"date": os.environ["BENCH_DATE"],
       "machine": {"cores": int(os.environ["NPROC"]),
                   "load_average_before": os.environ["LOAD_BEFORE"],
                   "load_average_after": os.environ["LOAD_AFTER"],
                   "load_average_at_part_start": dict(
                       x.split("=", 1) for x in os.environ["PART_LOADS"].split(";") if x)},
       "elapsed_s": int(os.environ["ELAPSED"]),
       # Issue 13's targets for this VM (issue 3 asked 3x Fast DDS, 10x Cyclone, p99 0.5 ms).
       "targets": {"lockstep_rtf_cyclonedds_min": 25, "lockstep_rtf_fastdds_min": 8,
                   "seam_overhead_max": 0.10, "sense_to_actuate_p99_ms_max_cyclonedds": 0.15,
                   "sense_to_actuate_p99_ms_max_fastdds": 0.3}}
VENDORS = {"fastdds": "all Fast DDS", "cyclonedds": "all Cyclone DDS",
           "mixed": "mixed (plant_sim, perception on Cyclone; rest Fast DDS)",
           "fastdds_shm": "all Fast DDS, shared memory", "cyclonedds_shm": "all Cyclone DDS, iceoryx"}

# Hops on the lockstep critical path per plant step: VehicleState -> attitude_control ->
# ThrustTorque -> mixer -> RotorCommand (3), plus one at each 5th step (AttitudeSetpoint from
# position_control) and one more at each 20th (ObstacleTrack from perception).
HOPS = 3 + 1 / 5 + 1 / 20

def outcome(m, rc):
    """Launcher exit code, and whether (and when) the flight diverged."""
    if m.get("diverged"):
        return f"{rc}: diverged at {m.get('diverged_time_s', '?')} s ({m.get('diverged_reason', '')})"
    return f"{rc}: flown"

# (a)
if (runs / "inprocess").exists() or any(runs.glob("lockstep_*")):
    print(f"### (a) Lockstep real-time factor, S1, {os.environ['LOCKSTEP_S']} s simulated\n")
    print("| deployment | real-time factor | wall [s] | step wall [µs] | implied per hop [µs] | target | verdict | exit |")
    print("|---|---|---|---|---|---|---|---|")
    part = {}
    for name, label in VENDORS.items():
        m = load(runs / f"lockstep_{name}" / "metrics.json")
        rc = read(runs / f"lockstep_{name}" / "launch_rc")
        if m is None or "real_time_factor" not in m:
            part[name] = {"exit_code": rc, "error": "no metrics"}
            print(f"| {label} | failed | | | | | | {rc} |")
            continue
        rtf, wall = m["real_time_factor"], m["wall_time_s"]
        step_us = wall / max(1, m["sim_steps"]) * 1e6
        target = {"fastdds": 8, "cyclonedds": 25, "fastdds_shm": 8, "cyclonedds_shm": 25}.get(name)
        verdict = "-" if target is None else ("PASS" if rtf >= target else "MISS")
        part[name] = {"real_time_factor": rtf, "wall_time_s": wall, "sim_steps": m["sim_steps"],
                      "step_wall_us": step_us, "implied_per_hop_us": step_us / HOPS,
                      "target_min": target, "verdict": verdict, "exit_code": rc,
                      "diverged": m.get("diverged"), "vendors": m.get("deployment", {}).get("vendors")}
        print(f"| {label} | {rtf:.2f}x | {wall:.1f} | {step_us:.0f} | {step_us / HOPS:.0f} | "
              f"{'>= %dx' % target if target else '-'} | {verdict} | {outcome(m, rc)} |")
    m = load(runs / "inprocess" / "metrics.json")
    if m is not None:
        rc = read(runs / "inprocess" / "rc")
        step_us = m.get("wall_time_s", 0) / max(1, m.get("sim_steps", 1)) * 1e6
        part["inprocess"] = {"real_time_factor": m.get("real_time_factor"),
                             "wall_time_s": m.get("wall_time_s"), "step_wall_us": step_us,
                             "exit_code": rc, "diverged": m.get("diverged")}
        print(f"| in-process runner (blf_inprocess, writes trajectory.csv) | "
              f"{fmt(m.get('real_time_factor'), '.0f')}x | {fmt(m.get('wall_time_s'), '.2f')} | "
              f"{step_us:.1f} | - | - | - | {outcome(m, rc)} |")
    print(f"\nImplied per hop = step wall time / {HOPS:.2f} hops on the critical path per plant "
          "step (3, +1 every 5th step via position_control, +1 every 20th via perception).\n")
    out["lockstep"] = part

# (b)
if any(runs.glob("realtime_*")):
    print(f"### (b) Real-time S1 ({os.environ['REALTIME_S']} s): sense-to-actuate latency "
          "(VehicleState published -> its RotorCommand at plant_sim)\n")
    print("| deployment | p50 [ms] | p99 [ms] | max [ms] | samples | steps on held command | target p99 | verdict | violation steps | exit |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    part = {}
    for name, label in VENDORS.items():
        m = load(runs / f"realtime_{name}" / "metrics.json")
        rc = read(runs / f"realtime_{name}" / "launch_rc")
        lat = (m or {}).get("state_to_rotor_command_latency_ms")
        if not lat or "p99" not in lat:
            part[name] = {"exit_code": rc, "error": "no latency in metrics"}
            print(f"| {label} | failed | | | | | | | | {rc} |")
            continue
        p99_max = 0.15 if name.startswith("cyclonedds") else 0.3  # mixed: Fast DDS's
        verdict = "PASS" if lat["p99"] <= p99_max else "MISS"
        part[name] = dict(lat, steps_on_held_command=m.get("steps_on_held_command"),
                          flown_s=m.get("duration_s"), diverged=m.get("diverged"),
                          diverged_time_s=m.get("diverged_time_s"),
                          safety_violations=m.get("safety_violations"),
                          target_p99_ms=p99_max, verdict=verdict, exit_code=rc,
                          quantiles_ms=m.get("state_to_rotor_command_latency_quantiles_ms"))
        print(f"| {label} | {lat['p50']:.3f} | {lat['p99']:.3f} | {lat['max']:.3f} | {lat['count']} | "
              f"{m.get('steps_on_held_command', '?')} | <= {p99_max} | {verdict} | "
              f"{m.get('safety_violations', '?')} | {outcome(m, rc)} |")
    print()
    out["realtime"] = part

# (c)
LINE = re.compile(r"^\[\d+\]\s+([\d.]+)\s+\S+ size (\d+) mean ([\d.]+)us min ([\d.]+)us "
                  r"50% ([\d.]+)us 90% ([\d.]+)us 99% ([\d.]+)us max ([\d.]+)us cnt (\d+)")
STATS = ("median", "p90", "p99", "max")

def ddsperf(name):
    """ddsperf prints one-hop (RTT/2) percentiles per second; the first second is warm-up. The
    summary is the count-weighted mean of the per-second percentiles, and the largest max."""
    try:
        text = (runs / f"ddsperf_{name}.log").read_text(errors="replace")
    except OSError:
        return None
    rows = [tuple(float(x) for x in mm.groups()) for mm in map(LINE.match, text.splitlines()) if mm]
    rows = rows[1:]
    n = sum(r[8] for r in rows)
    if not n:
        return {"exit_code": read(runs / f"ddsperf_{name}.rc"), "error": "no ping reports"}
    w = lambda i: sum(r[i] * r[8] for r in rows) / n
    return {"seconds": len(rows), "count": int(n), "median": w(4), "p90": w(5), "p99": w(6),
            "max": max(r[7] for r in rows), "mean": w(2),
            "exit_code": read(runs / f"ddsperf_{name}.rc")}

def seam(name):
    m = load(runs / f"seam_{name}.json")
    if m is None or not m.get("one_hop_us", {}).get("count"):
        return {"exit_codes": read(runs / f"seam_{name}.rc"), "error": "no output"}
    return dict(m["one_hop_us"], lost=m["lost"], write_call_median_us=m["write_call_us"].get("median"),
                exit_codes=read(runs / f"seam_{name}.rc"), qos=m["qos"])

def pooled(rounds):
    """Mean over rounds of each statistic (max: the largest); None unless every round worked."""
    if not rounds or any(r is None or "median" not in r for r in rounds):
        return None
    p = {k: sum(r[k] for r in rounds) / len(rounds) for k in ("median", "p90", "p99")}
    p["max"] = max(r["max"] for r in rounds)
    p["count"] = sum(r["count"] for r in rounds)
    wc = [r.get("write_call_median_us") for r in rounds]
    if all(x is not None for x in wc):
        p["write_call_median_us"] = sum(wc) / len(wc)
    return p

if any(runs.glob("seam_*")) or any(runs.glob("ddsperf_*")):
    print("### (c) One-hop latency (RTT/2) in µs: VehicleState 168 B out, echo back, reliable\n")
    print("| load | path | median | p90 | p99 | max | samples | write() median | median / ddsperf | target | verdict |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    part = {}
    def row(load_label, label, r, ratio_s="-", target="-", verdict="-"):
        if r is None or "median" not in r:
            print(f"| {load_label} | {label} | failed | | | | | | | | |")
            return
        wc = r.get("write_call_median_us")
        print(f"| {load_label} | {label} | {r['median']:.1f} | {r['p90']:.1f} | {r['p99']:.1f} | "
              f"{r['max']:.0f} | {r['count']} | {'-' if wc is None else '%.1f' % wc} | {ratio_s} | "
              f"{target} | {verdict} |")
    for load_key, load_label in (("1khz", "1 kHz"), ("closed", "closed loop")):
        cyc = [seam(f"cyc_{load_key}_r{i}") for i in (1, 2)]
        ref = [ddsperf(f"{load_key}_r{i}") for i in (1, 2)]
        cyc_p, ref_p = pooled(cyc), pooled(ref)
        res = {"seam_cyclonedds_rounds": cyc, "ddsperf_rounds": ref,
               "seam_cyclonedds": cyc_p, "ddsperf": ref_p}
        ok = ref_p is not None
        for i in (0, 1):
            rs = "-"
            if cyc[i] and "median" in cyc[i] and ref[i] and "median" in ref[i]:
                rs = f"{cyc[i]['median'] / ref[i]['median']:.2f} (round {i + 1})"
            row(load_label, f"seam Cyclone DDS, round {i + 1}", cyc[i], rs)
            row(load_label, f"ddsperf (Cyclone), round {i + 1}", ref[i])
        if cyc_p and ok:
            ratio = cyc_p["median"] / ref_p["median"]
            verdict = "PASS" if ratio <= 1.10 else "MISS"
            res.update(ratio=ratio, ratio_p90=cyc_p["p90"] / ref_p["p90"],
                       ratio_p99=cyc_p["p99"] / ref_p["p99"], verdict=verdict)
            row(load_label, "**seam Cyclone DDS, mean of rounds**", cyc_p, f"**{ratio:.2f}**",
                "<= 1.10", f"**{verdict}**")
            row(load_label, "**ddsperf (Cyclone), mean of rounds**", ref_p)
        others = [("seam_fastdds", "seam Fast DDS", f"fast_{load_key}")]
        if load_key == "1khz":
            others.append(("seam_fastdds_ping_cyclonedds_pong", "seam Fast DDS ping / Cyclone pong",
                           "mixed_1khz"))
        for key, label, run in others:
            r = seam(run)
            rs = "-"
            if "median" in r and ok:
                r["ratio_to_ddsperf_cross_implementation"] = r["median"] / ref_p["median"]
                rs = f"{r['ratio_to_ddsperf_cross_implementation']:.2f} (cross-impl.)"
            row(load_label, label, r, rs)
            res[key] = r
        part[load_key] = res
    print("\nddsperf: KS topic, size 168, ping/pong in waitset mode, reliable; its per-second "
          "percentiles, count-weighted, first second dropped. Seam: blf_bus_latency, lockstep QoS "
          "(reliable, keep-last 64), percentiles over all samples after the warm-up; write() is "
          "the time spent in Writer::write. Closed loop: the next ping on each echo, as in "
          "lockstep. Target: the seam adds <= 10 % to Cyclone's own one-hop latency; the Fast DDS "
          "ratio compares two implementations and has no target.\n")
    out["one_hop_latency_us"] = part

pathlib.Path(os.environ["OUT"]).write_text(json.dumps(out, indent=2) + "\n")
print(f"Written: {os.environ['OUT']}")
EOF

# The summary figure (bench/plot_summary.py): real-time factor per deployment and transport, and
# the latency distributions.
python3 "$root/bench/plot_summary.py" --results "$results/benchmarks.json" --out "$results/summary.png" ||
  say "warning: no summary figure (bench/plot_summary.py)"
