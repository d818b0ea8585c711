#!/usr/bin/env bash
# `synthrl report` and `synthrl plot` on hand-made run directories with known numbers.
set -eu
bin=$1
tmp=${KEEP_DIR:-$(mktemp -d)}; [ -n "${KEEP_DIR:-}" ] || trap 'rm -rf "$tmp"' EXIT
mk() {  # mk <dir> <dataset> <variant> <seed> <s1> <s2> <s3> <s4> <s5>
  local d=$tmp/runs/$1; mkdir -p "$d"
  printf '{"dataset":"%s","variant":"%s","seed":%s}\n' "$2" "$3" "$4" > "$d/cell.json"
  printf 'update,seconds,loss,return,normalized_score\n' > "$d/progress.csv"
  local u=0 best=-1e9 s; shift 4
  for s in "$@"; do u=$((u+1000)); echo "$u,1.0,0.5,$s,$s" >> "$d/progress.csv"; done
  local last4; last4=$(printf '%s\n' "$@" | tail -4 | awk '{t+=$1} END {print t/4}')
  best=$(printf '%s\n' "$@" | sort -g | tail -1)
  printf '{"final":%s,"best":%s,"updates":%s,"seconds":1}\n' "$last4" "$best" "$u" > "$d/summary.json"
}
mk a/0 pendulum CQL 0 10 20 30 40 50        # final 35, best 50
mk a/1 pendulum CQL 1 10 20 30 40 70        # final 40, best 70
mk b/0 pendulum CQL+MDP 0 30 40 50 60 70    # final 55
mk b/1 pendulum CQL+MDP 1 30 40 50 60 90    # final 60
out=$("$bin" report "$tmp/runs")
echo "$out"
grep -q '| pendulum | 37.5 ± 2.5 | \*\*57.5\*\* ± 2.5 |' <<<"$out"
grep -q '| Average | 37.5 ± 2.5 | \*\*57.5\*\* ± 2.5 |' <<<"$out"
best=$("$bin" report "$tmp/runs" --metric best --format csv)
grep -q '^pendulum,CQL+MDP,80,10,2,1$' <<<"$best"
"$bin" report "$tmp/runs" --format latex | grep -q 'textbf{57.5}'
# bad input exits 2 with one line naming the flag
if "$bin" report "$tmp/runs" --metric median 2>/dev/null; then echo "bad metric accepted"; exit 1; fi
"$bin" --quiet plot "$tmp/runs" --out "$tmp/curves.png" | grep -q '"panels":1'
test -s "$tmp/curves.png"
head -c 8 "$tmp/curves.png" | od -An -c | grep -q 'P   N   G'
"$bin" plot "$tmp/runs" --out "$tmp/curves.svg" >/dev/null
grep -q '<svg' "$tmp/curves.svg"
grep -q '^3000 55 5 2$' "$tmp/curves_data/curve1.dat" || grep -q '^3000 50 0 2$' "$tmp/curves_data/curve1.dat"
# speed table: CQL final = 37.5 (mean over seeds), 90% = 33.75; mean curves CQL 10,20,30,40,60 ->
# first >= 33.75 at update 4000; CQL+MDP 30,40,... -> 2000.
speed=$("$bin" report "$tmp/runs" --speed-baseline CQL)
echo "$speed"
grep -q '^| pendulum | 4000 | 2000 |$' <<<"$speed"
if "$bin" report "$tmp/runs" --speed-baseline nope 2>/dev/null; then echo "unknown baseline accepted"; exit 1; fi
echo "report/plot OK"
