#!/usr/bin/env bash
# Sets up, builds and runs every test (ctest). Extra arguments go to ctest.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/deploy/setup.sh"
"$root/deploy/build.sh"
cd "${BLF_BUILD_DIR:-$root/build}"
ctest --output-on-failure --timeout 300 "$@"
