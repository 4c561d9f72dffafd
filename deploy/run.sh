#!/usr/bin/env bash
# The main job: set up, build, and fly a paper scenario with the distributed system (five
# services on DDS, lockstep); prints its metrics and writes everything into the output folder.
# Usage: deploy/run.sh [scenario.yaml] [output folder] [extra deploy/launch.sh options]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
scenario="${1:-$root/deploy/scenarios/s3_start_inside.yaml}"
out="${2:-$root/out/$(basename "$scenario" .yaml)}"
shift $(( $# > 2 ? 2 : $# ))
"$root/deploy/setup.sh"
"$root/deploy/build.sh"
"$root/deploy/launch.sh" "$scenario" --out "$out" --bin-dir "${BLF_BUILD_DIR:-$root/build}/services" "$@"
