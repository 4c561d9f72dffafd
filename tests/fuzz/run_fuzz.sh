#!/usr/bin/env bash
# Builds the MCAP reader fuzzer with clang (libFuzzer, ASan, UBSan; the main build uses g++) and
# runs it for a bounded time on a seed corpus written by our own writer. Stops by itself; exits
# non-zero on any finding (the crashing input is kept in BUILD_DIR/artifacts/).
#   tests/fuzz/run_fuzz.sh [BUILD_DIR]      (default build/fuzz)
#   FUZZ_SECONDS=60 (run time), FUZZ_BUDGET (if set: build + run stay within this many seconds,
#   at least 15 s of fuzzing), FUZZ_CXX=clang++
set -euo pipefail
start=$SECONDS
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
out=$(mkdir -p "${1:-$root/build/fuzz}" && cd "${1:-$root/build/fuzz}" && pwd)
secs=${FUZZ_SECONDS:-60}
cxx=${FUZZ_CXX:-clang++}
command -v "$cxx" >/dev/null || { echo "run_fuzz: $cxx not found (deploy/setup.sh installs clang)"; exit 1; }

flags=(-std=c++20 -g -O1 -fno-omit-frame-pointer "-fsanitize=address,undefined"
       -fno-sanitize-recover=undefined -I"$root/common")
fuzzer=$out/mcap_reader_fuzz
seeder=$out/make_mcap_seeds
stale=1
if [ -x "$fuzzer" ] && [ -x "$seeder" ] &&
   [ -z "$(find "$root/common/mcap" "$here" -type f -newer "$fuzzer" | head -1)" ]; then
  stale=0
fi
if [ $stale -eq 1 ]; then
  echo "run_fuzz: building with $("$cxx" --version | head -1)"
  ccache=$(command -v ccache || true)
  mkdir -p "$out/obj"
  rm -f "$out"/obj/*.o
  for f in "$root"/common/mcap/*.cpp; do  # two at a time; a failed compile fails the link
    $ccache "$cxx" "${flags[@]}" -fsanitize=fuzzer-no-link -c "$f" \
      -o "$out/obj/$(basename "$f" .cpp).o" &
    while [ "$(jobs -rp | wc -l)" -ge 2 ]; do wait -n || true; done
  done
  wait
  "$cxx" "${flags[@]}" -fsanitize=fuzzer "$here/mcap_reader_fuzz.cpp" "$out"/obj/*.o -lzstd -o "$fuzzer"
  "$cxx" "${flags[@]}" "$here/make_seeds.cpp" "$out"/obj/*.o -lzstd -o "$seeder"
fi

mkdir -p "$out/corpus" "$out/artifacts"
rm -rf "$out/seeds"
"$seeder" "$out/seeds"
base=/dev/shm
[ -d "$base" ] && [ -w "$base" ] || base=${TMPDIR:-/tmp}
scratch=$(mktemp -d "$base/blf_mcap_fuzz.XXXXXX")  # recover() writes its files here
trap 'rm -rf "$scratch"' EXIT
if [ -n "${FUZZ_BUDGET:-}" ]; then
  left=$((FUZZ_BUDGET - (SECONDS - start)))
  if [ "$left" -lt "$secs" ]; then secs=$((left > 15 ? left : 15)); fi
fi
echo "run_fuzz: ${secs}s on $(find "$out/seeds" -type f | wc -l) seeds + $(find "$out/corpus" -type f | wc -l) corpus files"
BLF_FUZZ_SCRATCH=$scratch "$fuzzer" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 \
  -max_len=65536 -print_final_stats=1 -artifact_prefix="$out/artifacts/" "$out/corpus" "$out/seeds"
