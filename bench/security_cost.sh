#!/usr/bin/env bash
# The cost of DDS-Security per vendor (docs/security.md): the lockstep real-time factor of S1 and
# the one-hop latency of the seam, each plain and secure, on loopback only.
#
# Usage: bench/security_cost.sh [--runs N] [--seconds S] [--count C]
#   --runs N      lockstep flights per vendor and setting (default 3; the median is reported)
#   --seconds S   simulated seconds of S1 per flight (default 10)
#   --count C     ping/pong samples per latency run (default 3000, at 500 Hz)
# Writes bench/results/security_cost.json and prints a table. $BLF_BUILD_DIR as in
# run_benchmarks.sh. Every child is tracked by PID and bounded in time.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BLF_BUILD_DIR:-$root/build}
runs=3 seconds=10 count=3000
while [ $# -gt 0 ]; do
  case $1 in
    --runs) runs=$2; shift ;;
    --seconds) seconds=$2; shift ;;
    --count) count=$2; shift ;;
    *) echo "security_cost: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
work=$(mktemp -d /tmp/blf_security_cost.XXXXXX)
bg=()
cleanup() {
  for p in "${bg[@]}"; do kill "$p" 2>/dev/null || true; done
  rm -rf -- "$work"
}
trap cleanup EXIT
"$root/deploy/keystore.sh" "$work/keystore" --tools >/dev/null  # blf_bus_latency's enclave
export FASTRTPS_DEFAULT_PROFILES_FILE=$root/deploy/dds/fastdds_loopback.xml SKIP_DEFAULT_XML_FILE=1
export CYCLONEDDS_URI=file://$root/deploy/dds/cyclonedds_loopback.xml
domain=$((150 + RANDOM % 50))

for vendor in fastdds cyclonedds; do
  for setting in plain secure; do
    secure=()
    [ $setting = secure ] && secure=(--secure "$work/keystore")
    for i in $(seq "$runs"); do
      out=$work/fly_${vendor}_${setting}_$i
      echo "security_cost: lockstep S1 ${seconds} s, $vendor $setting, run $i/$runs" >&2
      timeout -k 5 300 python3 "$root/deploy/launch.py" "$root/deploy/scenarios/s1_stationary.yaml" \
        --out "$out" --vendor "$vendor" --domain $domain --bin-dir "$build/services" --quiet \
        --set duration_s="$seconds" "${secure[@]}" >"$out.log" 2>&1 ||
        { echo "security_cost: flight failed, see below" >&2; tail -5 "$out.log" >&2; exit 1; }
    done
    enclave=()
    [ $setting = secure ] && enclave=(env BLF_SECURITY_ENCLAVE="$work/keystore/enclaves/blf_bus_latency")
    echo "security_cost: one-hop latency, $vendor $setting, $count samples" >&2
    "${enclave[@]}" "$build/bench/blf_bus_latency" pong --vendor $vendor --domain $domain \
      --timeout 60 --match-timeout 20 2>"$work/pong.log" &
    pong=$!
    bg+=("$pong")
    "${enclave[@]}" timeout -k 2 70 "$build/bench/blf_bus_latency" ping --vendor $vendor \
      --domain $domain --rate-hz 500 --count "$count" --warmup 200 --timeout 60 \
      --match-timeout 20 >"$work/hop_${vendor}_$setting.json" 2>"$work/ping.log" ||
      { echo "security_cost: ping failed" >&2; cat "$work/ping.log" >&2; exit 1; }
    wait "$pong" || true
  done
done

python3 - "$work" "$runs" "$root/bench/results/security_cost.json" <<'EOF'
import json, pathlib, platform, statistics, sys, time
work, runs, dest = pathlib.Path(sys.argv[1]), int(sys.argv[2]), pathlib.Path(sys.argv[3])
res = {"date": time.strftime("%Y-%m-%d"), "machine": f"{platform.node()}, "
       f"{len(__import__('os').sched_getaffinity(0))} cores", "vendors": {}}
print("| vendor | setting | lockstep S1 (median of %d) | one-hop median / p99 [us] |" % runs)
print("|---|---|---|---|")
for vendor in ("fastdds", "cyclonedds"):
    v = res["vendors"][vendor] = {}
    for setting in ("plain", "secure"):
        rtf = [json.loads((work / f"fly_{vendor}_{setting}_{i}" / "metrics.json").read_text())
               ["real_time_factor"] for i in range(1, runs + 1)]
        hop = json.loads((work / f"hop_{vendor}_{setting}.json").read_text())["one_hop_us"]
        v[setting] = {"lockstep_rtf": rtf, "lockstep_rtf_median": statistics.median(rtf),
                      "one_hop_us": {k: hop[k] for k in ("median", "p90", "p99", "count")}}
        print(f"| {vendor} | {setting} | {statistics.median(rtf):.2f}x | "
              f"{hop['median']:.1f} / {hop['p99']:.1f} |")
    p, s = v["plain"], v["secure"]
    v["rtf_cost_pct"] = round(100 * (1 - s["lockstep_rtf_median"] / p["lockstep_rtf_median"]), 1)
    v["hop_cost_us"] = round(s["one_hop_us"]["median"] - p["one_hop_us"]["median"], 1)
dest.parent.mkdir(parents=True, exist_ok=True)
dest.write_text(json.dumps(res, indent=2) + "\n")
for vendor, v in res["vendors"].items():
    print(f"{vendor}: secure costs {v['rtf_cost_pct']} % of the lockstep real-time factor and "
          f"{v['hop_cost_us']} us per hop")
print(f"written: {dest}")
EOF
