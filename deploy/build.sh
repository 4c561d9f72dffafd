#!/usr/bin/env bash
# Configures and builds the project (Release, Ninja, ccache when present) into build/.
# Usage: deploy/build.sh [extra cmake --build args]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${BLF_BUILD_DIR:-$root/build}"
jobs="${BLF_JOBS:-$(nproc)}"
if [ ! -f "$build/build.ninja" ]; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$build" -j "$jobs" "$@"
