#!/usr/bin/env bash
# synthrl generate: the reference Markov-chain file bit for bit, the MDP outputs, exit status 2
# with one line for bad flags, and no output (or temporary) file left behind on failure.
set -u
bin=$1
data=$2
fail=0
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1

out=$("$bin" --quiet generate tokens --scheme mc --states 100 --length 1024 --sequences 256 --out ref.csv) ||
  { echo "FAIL: reference generation"; fail=1; }
want=$(awk '/^csv_md5/ {print $2; exit}' "$data/mc.txt")
got=$(md5sum ref.csv | cut -d' ' -f1)
[ "$got" = "$want" ] || { echo "FAIL: reference CSV md5 $got != $want"; fail=1; }
for k in '"rows":256' '"seconds":' '"rows_per_second":'; do
  grep -q "$k" <<<"$out" || { echo "FAIL: JSON lacks $k: $out"; fail=1; }
done
# --fast and --threads: same distributions, different bits, still 256 lines of 1024 ids.
"$bin" --quiet generate tokens --scheme mc --states 100 --length 1024 --sequences 256 --fast --threads 2 --out fast.csv >/dev/null ||
  { echo "FAIL: fast generation"; fail=1; }
[ "$(wc -l <fast.csv)" -eq 256 ] || { echo "FAIL: fast.csv lines"; fail=1; }
"$bin" --quiet generate tokens --scheme mapping --states 10 --target-states 30 --length 8 --sequences 5 --out map.csv >/dev/null ||
  { echo "FAIL: mapping"; fail=1; }
[ "$(wc -l <map.csv)" -eq 10 ] || { echo "FAIL: map.csv has $(wc -l <map.csv) lines, expected 10"; fail=1; }

# Global flags go before or after the sub-command; progress stays off either way.
err=$("$bin" generate tokens --scheme iid --states 10 --length 8 --sequences 8 --out q.csv --quiet 2>&1 >/dev/null) ||
  { echo "FAIL: --quiet after the sub-command: $err"; fail=1; }
[ -z "$err" ] || { echo "FAIL: --quiet after the sub-command printed: $err"; fail=1; }
[ "$(wc -l <q.csv)" -eq 8 ] || { echo "FAIL: q.csv lines"; fail=1; }
"$bin" generate tokens --scheme iid --states 10 --length 8 --sequences 8 --out q2.csv --noisy 2>/dev/null
[ $? -eq 2 ] || { echo "FAIL: an unknown flag after the sub-command must exit 2"; fail=1; }

"$bin" --quiet generate transitions --scheme mdp --states 100 --actions 100 --trajectories 3 --length 4 --out m.csv >/dev/null ||
  { echo "FAIL: mdp csv"; fail=1; }
[ "$(head -1 m.csv)" = "trajectory,step,state,action,next_state" ] || { echo "FAIL: mdp header"; fail=1; }
[ "$(wc -l <m.csv)" -eq 13 ] || { echo "FAIL: mdp rows"; fail=1; }
if "$bin" version | grep -q '"hdf5":true'; then
  "$bin" --quiet generate transitions --scheme mapping --states 10 --actions 5 --trajectories 2 --length 3 \
    --state-dim 4 --action-dim 2 --temperature inf --out t.h5 >/dev/null || { echo "FAIL: mapping h5"; fail=1; }
  [ -s t.h5 ] || { echo "FAIL: t.h5 missing"; fail=1; }
fi

expect2() {  # expect2 <regex> args...: exit 2, one line on stderr matching regex, no files left
  local re=$1; shift
  rm -f bad.* 2>/dev/null
  local err; err=$("$bin" --quiet "$@" 2>&1 >/dev/null); local st=$?
  [ "$st" -eq 2 ] || { echo "FAIL: synthrl $* exited $st, expected 2 ($err)"; fail=1; }
  [ "$(wc -l <<<"$err")" -eq 1 ] || { echo "FAIL: synthrl $*: more than one stderr line: $err"; fail=1; }
  grep -Eq -- "$re" <<<"$err" || { echo "FAIL: synthrl $*: '$err' !~ /$re/"; fail=1; }
  if ls bad.* >/dev/null 2>&1; then echo "FAIL: synthrl $* left $(ls bad.*)"; fail=1; fi
}
T=(generate tokens --scheme mc --length 16 --sequences 8)
expect2 "states" "${T[@]}" --states 0 --out bad.csv
expect2 "order" "${T[@]}" --states 10 --order 0 --out bad.csv
expect2 "temperature" "${T[@]}" --states 10 --temperature 0 --out bad.csv
expect2 "temperature" "${T[@]}" --states 10 --temperature -1 --out bad.csv
expect2 "temperature" "${T[@]}" --states 10 --temperature nan --out bad.csv
expect2 "batch" "${T[@]}" --states 10 --batch 100 --out bad.csv
expect2 "sequences" generate tokens --scheme mc --states 10 --length 16 --sequences 3000000000 --out bad.csv
expect2 "out" "${T[@]}" --states 10 --out /nonexistent-dir/bad.csv
expect2 "out" "${T[@]}" --states 10 --out bad.txt
expect2 "scheme" generate tokens --scheme zipf --states 10 --length 16 --sequences 8 --out bad.csv
expect2 "target-states" generate tokens --scheme mapping --states 10 --target-states 5 --length 16 --sequences 8 --out bad.csv
expect2 "states" generate tokens --scheme mc --length 16 --sequences 8 --out bad.csv
R=(generate transitions --scheme mdp --actions 10 --trajectories 2 --length 3)
expect2 "states" "${R[@]}" --states 0 --out bad.csv
expect2 "temperature" "${R[@]}" --states 10 --temperature 0 --out bad.csv
expect2 "start" "${R[@]}" --states 10 --start middle --out bad.csv
expect2 "state-dim" "${R[@]}" --states 10 --state-dim 3 --out bad.csv
expect2 "excludes|temperature" "${R[@]}" --states 10 --temperature 1 --policy-temperature 2 --out bad.csv
expect2 "seed" generate transitions --scheme mdp --states 10 --actions 10 --trajectories 5000000 --length 3 --out bad.csv
ls -a | grep -q 'tmp-' && { echo "FAIL: temporary files left: $(ls -a)"; fail=1; }
exit $fail
