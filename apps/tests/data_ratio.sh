#!/usr/bin/env bash
# The paper's data-ratio study end to end: examples/sweeps/data_ratio.json (2 fractions x 2 seeds x
# CQL / CQL+MDP on a small collected Pendulum dataset), stable run-directory names, pre-training
# shared across fractions, the `report --table ratio` table, and that each fraction really
# trained on its share of the transitions. Also `train dt --data-fraction` and bad input.
set -eu
bin=$1 example=$2
tmp=${KEEP_DIR:-$(mktemp -d)}; [ -n "${KEEP_DIR:-}" ] || trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
num() { grep -o "\"$2\": *-\?[0-9.]*" "$1" | head -1 | sed 's/.*: *//'; }  # num FILE KEY
expect2() {  # expect2 <stderr-regex> args...: exit status 2 and a line matching the regex
  local re=$1; shift
  local err rc
  set +e; err=$("$bin" "$@" 2>&1 >/dev/null); rc=$?; set -e
  [ "$rc" -eq 2 ] || fail "synthrl $* exited $rc, expected 2 ($err)"
  grep -Eq -- "$re" <<<"$err" || fail "synthrl $*: stderr '$err' !~ /$re/"
}

# the example's grid with even shorter schedules (this test also runs under the sanitizers)
sed -e 's/"updates": 200/"updates": 20/' -e 's/"eval-every": 100/"eval-every": 10/' \
    -e 's/"eval-episodes": 2/"eval-episodes": 1/' -e 's/"updates": 50/"updates": 10/' "$example" > "$tmp/data_ratio.json"
grep -q '"updates": 20,' "$tmp/data_ratio.json" && grep -q '"eval-every": 10,' "$tmp/data_ratio.json" || fail "example schedule changed"
cd "$tmp"
# 10 episodes of 200 steps
"$bin" --quiet collect --env pendulum --kind medium --transitions 2000 --seed 0 --out pendulum_medium.h5 >/dev/null
"$bin" --quiet sweep data_ratio.json --jobs 2 | grep -q '"cells":8,"failed":\[\]' || fail "sweep did not run 8 cells"
runs=$tmp/runs/data-ratio
d=$runs/pendulum-medium
for v in CQL CQL+MDP; do
  for s in 0 1; do
    # full-data cells keep the names they always had; fraction cells get frac<x>
    test -s "$d/$v/seed$s/summary.json" || fail "missing $v/seed$s"
    test -s "$d/$v/frac0.25/seed$s/summary.json" || fail "missing $v/frac0.25/seed$s"
    full=$d/$v/seed$s/config.json part=$d/$v/frac0.25/seed$s/config.json
    [ "$(num "$full" data_fraction)" = 1 ] && [ "$(num "$part" data_fraction)" = 0.25 ] || fail "$v seed$s fractions"
    # the example uses the paper's rule: int(0.25 n) of the n transitions, the same for every seed
    [ "$(num "$full" episodes)" = 10 ] || fail "$v seed$s episodes"
    grep -Eq '"fraction_mode": *"reference"' "$part" || fail "$v seed$s fraction_mode"
    tf=$(num "$full" transitions) tp=$(num "$part" transitions)
    [ "$tp" = $((tf / 4)) ] || fail "$v seed$s transitions $tp, expected int(0.25 * $tf)"
    [ "$(num "$d/$v/frac0.25/seed$s/summary.json" transitions)" = "$tp" ] || fail "summary.json transitions"
  done
done
# pre-training does not see the offline data: one per seed, shared by both fractions
[ "$(find "$runs/_pretrain" -mindepth 1 -maxdepth 1 -type d | wc -l)" -eq 2 ] || fail "pre-training runs: $(ls "$runs/_pretrain")"
grep '"init"' "$d/CQL+MDP/seed0/config.json" > "$tmp/i1"
grep '"init"' "$d/CQL+MDP/frac0.25/seed0/config.json" > "$tmp/i2"
cmp -s "$tmp/i1" "$tmp/i2" || fail "fractions do not share the pre-training"
grep -q '_pretrain' "$tmp/i1" || fail "CQL+MDP without pre-training"
# finished cells are found again under the same names
"$bin" --quiet sweep data_ratio.json | grep -q '"skipped":8' || fail "re-run did not skip the 8 finished cells"

# the ratio table: rows dataset + Average, a column group per variant, a column per fraction
table=$("$bin" report "$runs" --table ratio)
echo "$table"
grep -qx '| Average Last Four | CQL 25% | CQL 100% | CQL+MDP 25% | CQL+MDP 100% |' <<<"$table" || fail "ratio header"
[ "$(grep -c '^| ' <<<"$table")" -eq 3 ] || fail "ratio rows"
for row in pendulum-medium Average; do
  line=$(grep "^| $row |" <<<"$table") || fail "no row $row"
  [ "$(grep -o ' ± ' <<<"$line" | wc -l)" -eq 4 ] || fail "row $row: $line"
done
csv=$("$bin" report "$runs" --table ratio --format csv --metric best)
[ "$(wc -l <<<"$csv")" -eq 9 ] || fail "csv lines: $csv"
head -1 <<<"$csv" | grep -qx 'dataset,variant,fraction,mean,std,seeds,best' || fail "csv header"
[ "$(grep -c '^pendulum-medium,CQL\(+MDP\)\?,\(0.25\|1\),[^,]*,[^,]*,2,[01]$' <<<"$csv")" -eq 4 ] || fail "csv cells: $csv"
# the csv mean of a cell is the mean over its two seeds' summary.json
b0=$(num "$d/CQL/frac0.25/seed0/summary.json" best) b1=$(num "$d/CQL/frac0.25/seed1/summary.json" best)
want=$(awk -v a="$b0" -v b="$b1" 'BEGIN { printf "%.6g", (a + b) / 2 }')
grep -q "^pendulum-medium,CQL,0.25,$want," <<<"$csv" || fail "CQL 0.25 mean != $want: $csv"
"$bin" report "$runs" --table ratio --format latex | grep -q 'multicolumn{2}{c}{CQL+MDP}' || fail "latex groups"
# the main table never pools fractions
"$bin" report "$runs" | grep -q '| Average Last Four | CQL | CQL frac0.25 | CQL+MDP | CQL+MDP frac0.25 |' || fail "main table labels"

# DT records its fraction too; random episodes come from the seed (deterministic); the reference
# rule keeps int(0.5 E) trajectories whatever the seed
dt() { "$bin" --quiet train dt --dataset pendulum_medium.h5 --env pendulum --updates 4 --eval-every 2 \
         --eval-episodes 1 --embed 16 --layers 1 --batch 4 --context 5 "$@" >/dev/null; }
dt --data-fraction 0.5 --fraction-mode random --seed 3 --out dt_a
dt --data-fraction 0.5 --fraction-mode random --seed 3 --out dt_b
[ "$(num dt_a/config.json episodes)" = 5 ] && [ "$(num dt_a/config.json transitions)" = 1000 ] || fail "dt episodes/transitions"
cut -d, -f1,3- dt_a/progress.csv > a.csv; cut -d, -f1,3- dt_b/progress.csv > b.csv
cmp -s a.csv b.csv || fail "same seed, different random-fraction runs"
grep -q '"fraction_mode": "random"' dt_a/config.json || fail "dt fraction_mode"
dt --data-fraction 0.5 --fraction-mode reference --seed 3 --out dt_r3
dt --data-fraction 0.5 --fraction-mode reference --seed 4 --out dt_r4
[ "$(num dt_r3/config.json episodes)" = 5 ] || fail "dt reference episodes"
[ "$(num dt_r3/config.json transitions)" = "$(num dt_r4/config.json transitions)" ] || fail "dt reference subset"

# bad input: exit 2 naming the problem
expect2 'data-fraction.*expected a number in \(0, 1\]' train cql --dataset pendulum_medium.h5 --env pendulum --data-fraction 0 --out bad
expect2 'data-fraction.*expected a number in \(0, 1\]' train dt --dataset pendulum_medium.h5 --env pendulum --data-fraction 1.5 --out bad
expect2 'fraction-mode' train cql --dataset pendulum_medium.h5 --env pendulum --fraction-mode last --out bad
expect2 'data fraction on resume \(got 1 first, expected 0.5 random' train dt --dataset pendulum_medium.h5 --env pendulum \
  --updates 6 --eval-every 2 --eval-episodes 1 --embed 16 --layers 1 --batch 4 --context 5 --seed 3 --out dt_a --resume
expect2 'table' report "$runs" --table nope
sed 's/"data_fraction": \[0.25, 1\]/"data_fraction": [0, 1]/' data_ratio.json > bad1.json
expect2 'data_fraction \(got 0, expected a number in \(0, 1\]\)' sweep bad1.json --dry-run
sed 's/"data_fraction": \[0.25, 1\]/"data_fraction": [0.5, 0.5]/' data_ratio.json > bad2.json
expect2 'distinct fractions' sweep bad2.json --dry-run
sed 's/"fraction-mode": "reference"/"data-fraction": 0.5/' data_ratio.json > bad3.json
expect2 'train.data-fraction.*top-level "data_fraction" axis' sweep bad3.json --dry-run
echo "data ratio OK"
