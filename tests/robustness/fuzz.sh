#!/usr/bin/env bash
# Builds tests/robustness/fuzz_readers.cpp with clang's libFuzzer (ASan + UBSan) and fuzzes it
# for SECONDS (default 60) from a seed corpus of the repository's own small files. Where clang++
# cannot build libFuzzer targets it skips with a message and exit 77 (ctest reports the test as
# skipped), unless SYNTHRL_REQUIRE_FUZZ=1 (scripts/run-tests): then that is a failure.
#   fuzz.sh [SECONDS]
set -u
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
seconds=${1:-60}
work=$(mktemp -d /tmp/synthrl-fuzz.XXXXXX)
trap 'rm -rf "$work"' EXIT
skip() {
  if [ "${SYNTHRL_REQUIRE_FUZZ:-0}" = 1 ]; then
    echo "fuzz: FAILED: $1 (SYNTHRL_REQUIRE_FUZZ=1; scripts/install-deps installs clang and" \
         "libclang-rt-14-dev)"
    exit 1
  fi
  echo "fuzz: skipped ($1)"; exit 77
}
if ! command -v clang++ >/dev/null; then skip "no clang++"; fi
flags=(-std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
       -I"$root/include" -I"$root/apps/synthrl" -I/usr/include/eigen3
       $(pkg-config --cflags hdf5 2>/dev/null) -DSYNTHRL_HAVE_HDF5)
if ! clang++ "${flags[@]}" "$here/fuzz_readers.cpp" -o "$work/fuzz_readers" \
     $(pkg-config --libs hdf5 2>/dev/null) 2> "$work/build.log"; then
  if grep -q "fuzzer" "$work/build.log" && ! grep -q "error: " "$work/build.log"; then
    skip "clang++ has no libFuzzer"
  fi
  cat "$work/build.log"; echo "fuzz: the target does not build"; exit 1
fi
# Seeds: one file of each kind, its reader's byte first.
mkdir -p "$work/corpus"
seed() { { printf "\\$(printf '%03o' "$1")"; cat "$2"; } > "$work/corpus/$(basename "$2").$1"; }
seed 0 "$root/examples/sweeps/data_ratio.json"
printf '\001update,seconds,loss\n100,1.5,0.25\n200,3,nan\n' > "$work/corpus/progress"
printf '\0021,2,3,4\n5,6,7,8\n' > "$work/corpus/tokens"
printf '\003trajectory,step,state,action,next_state\n0,0,1,2,3\n0,1,3,1,0\n' > "$work/corpus/tr"
{ printf '\004'; head -c 4000 "$root/tests/data/text/vocab.json"; printf '}\0'
  head -50 "$root/tests/data/text/merges.txt"; } > "$work/corpus/bpe"
cd "$work" && ./fuzz_readers -max_total_time="$seconds" -rss_limit_mb=2048 -max_len=8192 \
  -print_final_stats=1 corpus 2>&1 | tail -25
status=${PIPESTATUS[0]}
if [ "$status" -eq 0 ]; then echo "fuzz: no finding in ${seconds} s"
else echo "fuzz: FINDING (exit $status)"; fi
exit "$status"
