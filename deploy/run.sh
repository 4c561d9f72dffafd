#!/usr/bin/env bash
# The main job: set up, build, and fly a paper scenario with the distributed system (five
# services on DDS, lockstep) while the recorder writes every topic to MCAP; prints the metrics
# and draws the paper's figures. Everything goes into the output folder.
# Usage: deploy/run.sh [scenario.yaml] [output folder] [extra deploy/launch.sh options]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
scenario="${1:-$root/deploy/scenarios/s3_start_inside.yaml}"
out="${2:-$root/out/$(basename "$scenario" .yaml)}"
shift $(( $# > 2 ? 2 : $# ))
bin="${BLF_BUILD_DIR:-$root/build}/services"
"$root/deploy/setup.sh"
"$root/deploy/build.sh"
"$root/deploy/launch.sh" "$scenario" --out "$out" --bin-dir "$bin" --record "$@"
"$bin/blf_rec" info "$out/recording.mcap"
"$bin/blf_rec" export "$out/recording.mcap" --out "$out/csv"
python3 "$root/deploy/plot_figures.py" "$out" --scenario "$scenario" \
  --diagnostics "$out/csv/ControllerDiagnostics.csv"
echo "outputs in $out"
