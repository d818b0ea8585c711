#!/usr/bin/env bash
# `synthrl env` and `synthrl collect` from the command line: JSON results, determinism, exit codes.
#   cli_env.sh <synthrl binary> <have_hdf5: 0|1>
set -u
bin=$1
have_hdf5=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() { if ! eval "$1"; then echo "FAIL: $1"; fail=1; fi; }
status() { "$bin" "$@" >/dev/null 2>"$tmp/err"; echo $?; }

out=$("$bin" env list)
check '[ "$(grep -o "\"name\"" <<<"$out" | wc -l)" -eq 6 ]'
check 'grep -q "\"name\":\"pendulum\"" <<<"$out"'
check 'grep -q "\"ref_min_score\":-20.272305" <<<"$out"'

a=$("$bin" --quiet env rollout --env Pendulum-v1 --policy scripted --episodes 2 --seed 3)
b=$("$bin" --quiet env rollout --env pendulum --policy scripted --episodes 2 --seed 3)
c=$("$bin" --quiet env rollout --env pendulum --policy scripted --episodes 2 --seed 4)
check '[ "$a" = "$b" ]'
check '[ "$a" != "$c" ]'
check 'grep -q "\"lengths\":\[200,200\]" <<<"$a"'
check 'grep -q "\"normalized_scores\":\[" <<<"$a"'

check '[ "$(status env rollout --env pendulum --policy nosuch.txt --episodes 2)" -eq 2 ]'
check 'grep -q "policy" "$tmp/err"'
check '[ "$(status env rollout --env cartpole --episodes 2)" -eq 2 ]'
check '[ "$(status env rollout --env pendulum --episodes 0)" -eq 2 ]'
check '[ "$(status env rollout --env mountaincar)" -eq 2 ]'
check '[ "$(status collect --env pendulum --kind full-replay --out "$tmp/x.h5")" -eq 2 ]'
check '[ "$(status collect --env pendulum --kind random --out "$tmp/x.csv")" -eq 2 ]'

if [ "$have_hdf5" = 1 ]; then
  j=$("$bin" --quiet collect --env pendulum --kind medium --transitions 600 --seed 1 --out "$tmp/m.h5")
  check '[ -s "$tmp/m.h5" ]'
  check 'grep -q "\"transitions\":600" <<<"$j"'
  check 'grep -q "\"episodes\":3" <<<"$j"'
  check '[ -z "$(ls "$tmp" | grep tmp-)" ]'  # no temporary file left behind
  info=$("$bin" dataset info "$tmp/m.h5")
  check 'grep -q "\"transitions\":600" <<<"$info" || grep -q "600" <<<"$info"'
fi
exit $fail
