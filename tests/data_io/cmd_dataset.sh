#!/usr/bin/env bash
# `synthrl dataset info|convert` (docs/cli.md): JSON on stdout, exit 2 for bad usage or missing
# files, exit 1 for corrupt data, outputs written atomically (no temporary files left).
# usage: cmd_dataset.sh SYNTHRL DATASETS_DIR WORKDIR   (DATASETS_DIR = tests/data/datasets)
set -u
bin=$1 data=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
fail=0
bad() { echo "FAIL: $*"; fail=1; }

# run <expected status> args... ; sets $out and $err
run() {
  local want=$1; shift
  out=$("$bin" "$@" 2>"$work/stderr"); local got=$?
  err=$(cat "$work/stderr")
  [ "$got" -eq "$want" ] || bad "synthrl $* exited $got, expected $want (stderr: $err)"
}
# expect_fragments <json> <file of "key":value lines>
expect_fragments() {
  while IFS= read -r frag; do
    grep -qF -- "$frag" <<<"$1" || bad "JSON lacks $frag: $1"
  done <"$2"
}

run 0 dataset info "$data/tiny_d4rl.hdf5"
expect_fragments "$out" "$data/tiny_d4rl.expect"
grep -q '"valid":true' <<<"$out" || bad "info: not valid: $out"
grep -q 'both terminal and timeout' <<<"$out" || bad "info: problems miss the step with both flags"
grep -q '"metadata/algorithm":"string"' <<<"$out" || bad "info: dtypes miss metadata/algorithm"

for p in "$data/tiny_minari" "$data/tiny_minari/data" "$data/tiny_minari/data/main_data.hdf5"; do
  run 0 dataset info "$p"
  expect_fragments "$out" "$data/tiny_minari.expect"
done

# D4RL -> Minari -> D4RL, and Minari -> D4RL
run 0 dataset convert "$data/tiny_d4rl.hdf5" "$work/m"
grep -q '"to":"minari"' <<<"$out" || bad "convert: $out"
[ -f "$work/m/data/main_data.hdf5" ] && [ -f "$work/m/data/metadata.json" ] || bad "convert: Minari files missing"
run 0 dataset info "$work/m"
grep -q '"transitions":60' <<<"$out" || bad "converted Minari info: $out"
run 0 dataset convert "$work/m" "$work/back.hdf5"
run 0 dataset info "$work/back.hdf5"
expect_fragments "$out" "$data/tiny_d4rl.expect"
run 0 dataset convert "$data/tiny_minari" "$work/from_minari.h5"
run 0 dataset info "$work/from_minari.h5"
grep -q '"format":"d4rl"' <<<"$out" && grep -q "$(grep transitions "$data/tiny_minari.expect")" <<<"$out" || bad "minari->d4rl info: $out"

# usage errors: exit 2 with one line naming the problem
run 2 dataset info "$work/does-not-exist.h5"
grep -q "FILE" <<<"$err" || bad "missing file: stderr '$err' does not name FILE"
run 2 dataset
run 2 dataset info
run 2 dataset convert "$data/tiny_minari" "$work/out.txt"
grep -q "expected a .h5 or .hdf5 file" <<<"$err" || bad "bad OUT: '$err'"
run 2 dataset convert --to csv "$data/tiny_d4rl.hdf5" "$work/x.h5"

# runtime failures: exit 1
printf 'observations,actions\n1,2\n' >"$work/text.hdf5"
run 1 dataset info "$work/text.hdf5"
grep -q "not an HDF5 file" <<<"$err" || bad "text file: '$err'"
head -c 3000 "$data/tiny_d4rl.hdf5" >"$work/truncated.hdf5"
run 1 dataset info "$work/truncated.hdf5"
run 1 dataset convert "$work/truncated.hdf5" "$work/never"
[ ! -e "$work/never" ] || [ -z "$(ls -A "$work/never" 2>/dev/null)" ] || bad "failed convert left output behind"

leftovers=$(find "$work" -name '*.tmp-*')
[ -z "$leftovers" ] || bad "temporary files left: $leftovers"
exit $fail
