#!/usr/bin/env bash
# `synthrl demo --quick` with tiny schedules (seconds): the steps run, report.md holds the
# paper's tables, the IQM / probability-of-improvement tables with CIs and a verdict line per
# comparison, and the files index.md lists exist; a second run reuses the collected data.
set -eu
bin=$1
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
small=(--quick --seeds 2 --cql-updates 8 --cql-pretrain 4 --dt-updates 8 --dt-pretrain 4 --transitions 2000)
out=$("$bin" --quiet demo --out "$tmp/d" "${small[@]}")
grep -q '"report":' <<<"$out" || fail "demo JSON: $out"
r=$tmp/d/report.md
for f in index.md report.md cql_curves.png dt_curves.png cql.sweep.json dt.sweep.json data/pendulum-medium.h5; do
  [ -s "$tmp/d/$f" ] || fail "missing $f"
done
grep -q '^| Average Last Four | CQL | CQL+MDP |$' "$r" || fail "CQL table"
grep -q '^| Average Last Four | DT | DT+MC |$' "$r" || fail "DT table"
grep -q '^| All datasets | CQL+MDP | 2 | .* \[.*\] | .* \[.*\] |$' "$r" || fail "CQL stats row"
[ "$(grep -c '^\*\*\(Not significant\|Significant\) at this scale' "$r")" -eq 4 ] || fail "verdicts: $(cat "$r")"
grep -q 'P(CQL+MDP > CQL) = [01]\.[0-9][0-9] \[' "$r" || fail "CQL verdict"
# 2 seeds cannot make a CI exclude 1/2 unless the runs separate completely; the verdict follows
# the CI in either case
line=$(grep 'P(DT+MC > DT)' "$r" | head -1)
lo=$(sed 's/.*\[\([0-9.]*\), .*/\1/' <<<"$line") hi=$(sed 's/.*, \([0-9.]*\)\].*/\1/' <<<"$line")
if awk -v l="$lo" -v h="$hi" 'BEGIN { exit !(l <= 0.5 && h >= 0.5) }'; then
  grep -q '^\*\*Not significant' <<<"$line" || fail "CI [$lo, $hi] includes 1/2: $line"
else
  grep -q '^\*\*Significant' <<<"$line" || fail "CI [$lo, $hi] excludes 1/2: $line"
fi
"$bin" demo --out "$tmp/d" "${small[@]}" 2> "$tmp/err" > /dev/null
grep -q 'collecting' "$tmp/err" && fail "the second run collected again"
echo "demo OK"
