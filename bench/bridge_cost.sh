#!/usr/bin/env bash
# The cost of blf_bridge (docs/bridge.md) and ros2_mirror (docs/ros2.md) to the lockstep
# real-time factor of S1 on Fast DDS: flights without either; with the bridge and no client; with
# it and one Foxglove client (tests/mcap_check/bridge_check.mjs) subscribed to every channel; with
# the mirror (no ROS 2 reader); with both tools and no client. Runs alternate (plain, bridge,
# client, mirror, both, plain, ...) so that a drift of the machine's speed hits all alike.
# Loopback only.
#
# Usage: bench/bridge_cost.sh [--runs N] [--seconds S]
#   --runs N     flights per setting (default 5; the median is reported)
#   --seconds S  simulated seconds of S1 per flight (default 10)
# Writes bench/results/bridge_cost.json and prints a table. $BLF_BUILD_DIR as in
# run_benchmarks.sh. Every child is tracked by PID and bounded in time.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BLF_BUILD_DIR:-$root/build}
runs=5 seconds=10
while [ $# -gt 0 ]; do
  case $1 in
    --runs) runs=$2; shift ;;
    --seconds) seconds=$2; shift ;;
    *) echo "bridge_cost: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
work=$(mktemp -d /tmp/blf_bridge_cost.XXXXXX)
client=""
cleanup() {
  [ -n "$client" ] && kill "$client" 2>/dev/null || true
  rm -rf -- "$work"
}
trap cleanup EXIT
domain=$((150 + RANDOM % 50))
port=$((20000 + RANDOM % 20000))

fly() {  # SETTING RUN
  local out=$work/fly_$1_$2 extra=()
  case $1 in
    bridge) extra=(--bridge "$port") ;;
    mirror) extra=(--ros2-mirror) ;;
    both) extra=(--bridge "$port" --ros2-mirror) ;;
    client) extra=(--bridge "$port" --bridge-opt=--wait-clients=1)
      timeout -k 5 120 node "$root/tests/mcap_check/bridge_check.mjs" --url "ws://127.0.0.1:$port" \
        --timeout-s 100 >"$out.client.json" 2>&1 &
      client=$! ;;
  esac
  echo "bridge_cost: lockstep S1 ${seconds} s, $1, run $2/$runs" >&2
  timeout -k 5 300 python3 "$root/deploy/launch.py" "$root/deploy/scenarios/s1_stationary.yaml" \
    --out "$out" --vendor fastdds --domain $domain --bin-dir "$build/services" --quiet \
    --set duration_s="$seconds" "${extra[@]}" >"$out.log" 2>&1 ||
    { echo "bridge_cost: flight failed, see below" >&2; tail -5 "$out.log" >&2; exit 1; }
  if [ -n "$client" ]; then
    wait "$client" || { echo "bridge_cost: the client failed:" >&2; cat "$out.client.json" >&2; exit 1; }
    client=""
  fi
}
for i in $(seq "$runs"); do
  for setting in plain bridge client mirror both; do fly $setting "$i"; done
done

python3 - "$work" "$runs" "$seconds" "$root/bench/results/bridge_cost.json" <<'PY'
import json, pathlib, platform, statistics, sys, time
work, runs, seconds, dest = pathlib.Path(sys.argv[1]), int(sys.argv[2]), sys.argv[3], sys.argv[4]
res = {"date": time.strftime("%Y-%m-%d"), "machine": f"{platform.node()} {platform.machine()}",
       "scenario": "s1_stationary", "seconds": float(seconds), "vendor": "fastdds", "runs": runs,
       "real_time_factor": {}}
for s in ("plain", "bridge", "client", "mirror", "both"):
    rtf = [json.loads((work / f"fly_{s}_{i}" / "metrics.json").read_text())["real_time_factor"]
           for i in range(1, runs + 1)]
    res["real_time_factor"][s] = {"median": statistics.median(rtf), "all": rtf}
base = res["real_time_factor"]["plain"]["median"]
print(f"{'setting':8} {'RTF median':>10} {'vs plain':>9}")
for s, v in res["real_time_factor"].items():
    v["vs_plain"] = v["median"] / base - 1
    print(f"{s:8} {v['median']:10.2f} {v['vs_plain'] * 100:+8.1f}%")
pathlib.Path(dest).write_text(json.dumps(res, indent=2) + "\n")
PY
