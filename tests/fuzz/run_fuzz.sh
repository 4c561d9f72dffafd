#!/usr/bin/env bash
# Builds the fuzzers with clang (libFuzzer, ASan, UBSan; the main build uses g++) and runs one of
# them for a bounded time on a seed corpus written by our own writer. Stops by itself; exits
# non-zero on any finding (the crashing input is kept in BUILD_DIR/artifacts/).
#   tests/fuzz/run_fuzz.sh [BUILD_DIR [TARGET]]      (default build/fuzz mcap_reader)
#   TARGET: mcap_reader  common/mcap: the strict reader and recover() (mcap_reader_fuzz.cpp)
#           blf_rec      blf_rec's info, export (CDR decoding into CSV) and recover
#                        (services/blf_rec/commands.hpp; blf_rec_fuzz.cpp)
#           reader_cdr   the CDR decoding of every topic at a reader: Fast DDS's type
#                        support, Cyclone DDS's normalizer and ours, then the input checks
#                        (reader_cdr_fuzz.cpp); its type support is generated here too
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
  mcap_reader|blf_rec|reader_cdr) ;;
  *) echo "run_fuzz: unknown target '$target' (mcap_reader, blf_rec or reader_cdr)"; exit 2 ;;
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

# reader_cdr: the vendors' generated type support, compiled here with the same flags.
rstamp=$out/built_reader.stamp
if [ "$target" = reader_cdr ] && { [ ! -f "$rstamp" ] || [ ! -x "$out/reader_cdr_fuzz" ] ||
   [ -n "$(find "$root/idl" "$here" "$root/common/node" "$root/common/bus" \
           -type f -newer "$rstamp" | head -1)" ]; }; then
  echo "run_fuzz: building reader_cdr"
  rm -f "$rstamp"
  touch "$out/built_reader.stamp.new"
  python3 "$root/idl/gen_bindings.py" "$root/idl/blf_msgs.idl" "$out/gen"
  mkdir -p "$out/gen_fastdds" "$out/gen_cyclone" "$out/obj_reader"
  fastddsgen -replace -d "$out/gen_fastdds" "$root/idl/blf_msgs.idl" >"$out/gen_fastdds/log"
  idlc -Wno-implicit-extensibility -o "$out/gen_cyclone" "$root/idl/blf_msgs.idl"
  ccache=$(command -v ccache || true)
  o=$out/obj_reader
  rflags=("${flags[@]}" -isystem /usr/include/eigen3 -fsanitize=fuzzer-no-link)
  $ccache "$cxx" "${rflags[@]}" -I"$out/gen_fastdds" -c "$out/gen_fastdds/blf_msgs.cxx" -o "$o/fast_types.o"
  $ccache "$cxx" "${rflags[@]}" -I"$out/gen_fastdds" -c "$out/gen_fastdds/blf_msgsPubSubTypes.cxx" -o "$o/fast_pubsub.o"
  $ccache "$cxx" "${rflags[@]}" -I"$out/gen_fastdds" -c "$root/common/bus/fastdds/reader_decode.cpp" -o "$o/fast_decode.o"
  ${cxx%++} -g -O1 -fsanitize=address,undefined,fuzzer-no-link -I"$out/gen_cyclone" \
    -c "$out/gen_cyclone/blf_msgs.c" -o "$o/cyc_types.o"
  $ccache "$cxx" "${rflags[@]}" -I"$out/gen_cyclone" -c "$root/common/bus/cyclonedds/reader_decode.cpp" -o "$o/cyc_decode.o"
  $ccache "$cxx" "${rflags[@]}" -c "$root/common/node/input_check.cpp" -o "$o/input_check.o"
  $ccache "$cxx" "${rflags[@]}" -c "$root/common/node/topology.cpp" -o "$o/topology.o"
  "$cxx" "${flags[@]}" -isystem /usr/include/eigen3 -fsanitize=fuzzer "$here/reader_cdr_fuzz.cpp" \
    "$o"/*.o -lfastrtps -lfastcdr -lddsc -o "$out/reader_cdr_fuzz"
  mv "$out/built_reader.stamp.new" "$rstamp"
fi

# mcap_reader keeps the folders it has always used.
corpus=$out/corpus seeds=$out/seeds artifacts=$out/artifacts/
if [ "$target" != mcap_reader ]; then
  corpus=$out/corpus_$target seeds=$out/seeds_$target artifacts=$out/artifacts/$target-
fi
mkdir -p "$corpus" "$out/artifacts"
rm -rf "$seeds"
if [ "$target" = reader_cdr ]; then
  # One seed per topic: its index, a little-endian XCDR1 header and zeros (a valid sample of
  # every type, shorter or longer than the type; the fuzzer grows and trims them).
  mkdir -p "$seeds"
  for i in $(seq 0 15); do
    { printf "\\x$(printf %02x "$i")\\x00\\x01\\x00\\x00"; head -c 600 /dev/zero; } >"$seeds/topic_$i"
  done
else
  "$seeder" "$seeds"
fi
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
