#!/usr/bin/env bash
# Builds the fuzzers with clang (libFuzzer, ASan, UBSan; the main build uses g++) and runs one of
# them for a bounded time on a seed corpus written by our own writer. Stops by itself; exits
# non-zero on any finding (the crashing input is kept in BUILD_DIR/artifacts/).
#   tests/fuzz/run_fuzz.sh [BUILD_DIR [TARGET]]      (default build/fuzz mcap_reader)
#   TARGET: mcap_reader  common/mcap: the strict reader and recover() (mcap_reader_fuzz.cpp)
#           blf_rec      blf_rec's info, export (CDR decoding into CSV) and recover
#                        (services/blf_rec/commands.hpp; blf_rec_fuzz.cpp)
#   FUZZ_SECONDS=60 (run time), FUZZ_BUDGET (if set: build + run stay within this many seconds,
#   at least 15 s of fuzzing), FUZZ_CXX=clang++
# Both targets are built together (they share the objects); the message bindings are generated
# here from idl/blf_msgs.idl, so no main build is needed.
set -euo pipefail
start=$SECONDS
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
out=$(mkdir -p "${1:-$root/build/fuzz}" && cd "${1:-$root/build/fuzz}" && pwd)
target=${2:-mcap_reader}
case "$target" in
  mcap_reader|blf_rec) ;;
  *) echo "run_fuzz: unknown target '$target' (mcap_reader or blf_rec)"; exit 2 ;;
esac
secs=${FUZZ_SECONDS:-60}
cxx=${FUZZ_CXX:-clang++}
command -v "$cxx" >/dev/null || { echo "run_fuzz: $cxx not found (deploy/setup.sh installs clang)"; exit 1; }

flags=(-std=c++20 -g -O1 -fno-omit-frame-pointer "-fsanitize=address,undefined"
       -fno-sanitize-recover=undefined -I"$root/common" -I"$root/services" -I"$out/gen"
       -I"$root/idl")
seeder=$out/make_mcap_seeds
stamp=$out/built.stamp  # touched when a build starts, kept if it succeeds
stale=1
if [ -f "$stamp" ] && [ -x "$out/mcap_reader_fuzz" ] && [ -x "$out/blf_rec_fuzz" ] &&
   [ -x "$seeder" ] &&
   [ -z "$(find "$root/common/mcap" "$root"/services/blf_rec/commands.* "$root/idl" "$here" \
           -type f -newer "$stamp" | head -1)" ]; then
  stale=0
fi
if [ $stale -eq 1 ]; then
  echo "run_fuzz: building with $("$cxx" --version | head -1)"
  rm -f "$stamp"
  touch "$out/build.stamp.new"
  python3 "$root/idl/gen_bindings.py" "$root/idl/blf_msgs.idl" "$out/gen"
  ccache=$(command -v ccache || true)
  mkdir -p "$out/obj" "$out/obj_rec"
  rm -f "$out"/obj/*.o "$out"/obj_rec/*.o
  for f in "$root"/common/mcap/*.cpp "$root/services/blf_rec/commands.cpp"; do
    # two at a time; a failed compile fails the link
    dir=$out/obj
    [ "$f" = "$root/services/blf_rec/commands.cpp" ] && dir=$out/obj_rec
    $ccache "$cxx" "${flags[@]}" -fsanitize=fuzzer-no-link -c "$f" \
      -o "$dir/$(basename "$f" .cpp).o" &
    while [ "$(jobs -rp | wc -l)" -ge 2 ]; do wait -n || true; done
  done
  wait
  "$cxx" "${flags[@]}" -fsanitize=fuzzer "$here/mcap_reader_fuzz.cpp" "$out"/obj/*.o -lzstd \
    -o "$out/mcap_reader_fuzz"
  "$cxx" "${flags[@]}" -fsanitize=fuzzer "$here/blf_rec_fuzz.cpp" "$out"/obj_rec/*.o \
    "$out"/obj/*.o -lzstd -o "$out/blf_rec_fuzz"
  "$cxx" "${flags[@]}" "$here/make_seeds.cpp" "$out"/obj/*.o -lzstd -o "$seeder"
  mv "$out/build.stamp.new" "$stamp"
fi

# mcap_reader keeps the folders it has always used.
corpus=$out/corpus seeds=$out/seeds artifacts=$out/artifacts/
if [ "$target" != mcap_reader ]; then
  corpus=$out/corpus_$target seeds=$out/seeds_$target artifacts=$out/artifacts/$target-
fi
mkdir -p "$corpus" "$out/artifacts"
rm -rf "$seeds"
"$seeder" "$seeds"
base=/dev/shm
[ -d "$base" ] && [ -w "$base" ] || base=${TMPDIR:-/tmp}
scratch=$(mktemp -d "$base/blf_${target}_fuzz.XXXXXX")  # recover() and export write here
trap 'rm -rf "$scratch"' EXIT
if [ -n "${FUZZ_BUDGET:-}" ]; then
  left=$((FUZZ_BUDGET - (SECONDS - start)))
  if [ "$left" -lt "$secs" ]; then secs=$((left > 15 ? left : 15)); fi
fi
echo "run_fuzz: $target ${secs}s on $(find "$seeds" -type f | wc -l) seeds + $(find "$corpus" -type f | wc -l) corpus files"
BLF_FUZZ_SCRATCH=$scratch "$out/${target}_fuzz" -max_total_time="$secs" -timeout=10 \
  -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 -artifact_prefix="$artifacts" \
  "$corpus" "$seeds"
