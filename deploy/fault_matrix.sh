#!/usr/bin/env bash
# Sets up, builds, and runs the fault matrix (docs/faults.md) into out/fault_matrix (or $1).
# Extra arguments go to deploy/fault_matrix.py.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out="${1:-$root/out/fault_matrix}"
shift $(( $# > 0 ? 1 : 0 ))
"$root/deploy/setup.sh"
"$root/deploy/build.sh"
# Debian's interpreter: python3-matplotlib and python3-numpy come from the setup script.
exec /usr/bin/python3 "$root/deploy/fault_matrix.py" --out "$out" \
  --bin "${BLF_BUILD_DIR:-$root/build}/services/blf_inprocess" "$@"
