#!/usr/bin/env bash
# The main job: set up, build, and fly a paper scenario; prints its metrics and writes
# trajectory.csv and metrics.json into the output folder.
# Usage: deploy/run.sh [scenario.yaml] [output folder]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
scenario="${1:-$root/deploy/scenarios/s3_start_inside.yaml}"
out="${2:-$root/out/$(basename "$scenario" .yaml)}"
"$root/deploy/setup.sh"
"$root/deploy/build.sh" --target blf_inprocess
"${BLF_BUILD_DIR:-$root/build}/services/blf_inprocess" "$scenario" --out "$out"
echo "outputs in $out"
