#!/usr/bin/env bash
# `synthrl report --stats`, `report --table speed` and `plot --iqm` on hand-made run directories
# whose IQMs, probabilities of improvement and speed-table updates are worked out below.
set -eu
bin=$1
tmp=${KEEP_DIR:-$(mktemp -d)}; [ -n "${KEEP_DIR:-}" ] || trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
# mk <dir> <dataset> <variant> <seed> <f>: five evaluations 0, f-15, f-5, f+5, f+15 at updates
# 1000..5000, so final (mean of the last four) = f and best = f + 15.
mk() {
  local d=$tmp/runs/$1 f=$5 u=0 s; mkdir -p "$d"
  printf '{"dataset":"%s","variant":"%s","seed":%s}\n' "$2" "$3" "$4" > "$d/cell.json"
  echo '{"algorithm":"cql"}' > "$d/config.json"
  echo 'update,seconds,loss,return,normalized_score' > "$d/progress.csv"
  for s in 0 $((f - 15)) $((f - 5)) $((f + 5)) $((f + 15)); do
    u=$((u + 1000)); echo "$u,1.0,0.5,$s,$s" >> "$d/progress.csv"
  done
  printf '{"final":%s,"best":%s,"updates":5000,"seconds":1}\n' "$f" $((f + 15)) > "$d/summary.json"
}
k=0
for f in 10 20 30 40 50; do mk alpha/cql/$k alpha CQL $k $f; k=$((k + 1)); done
for f in 30 40 50 60 70; do mk alpha/mdp/$k alpha CQL+MDP $k $f; k=$((k + 1)); done
for f in 5 5; do mk alpha/iid/$k alpha CQL+IID $k $f; k=$((k + 1)); done
for f in 60 60 70 80; do mk beta/cql/$k beta CQL $k $f; k=$((k + 1)); done
for f in 60 80 90 100; do mk beta/mdp/$k beta CQL+MDP $k $f; k=$((k + 1)); done
for f in 40 40 40; do mk gamma/cql/$k gamma CQL $k $f; k=$((k + 1)); done
for f in 45 45 45; do mk gamma/mdp/$k gamma CQL+MDP $k $f; k=$((k + 1)); done

# IQM drops floor(n/4) runs at each end:
#   alpha CQL {10..50}: (20+30+40)/3 = 30; CQL+MDP {30..70}: 50; CQL+IID {5,5}: 5
#   beta CQL {60,60,70,80}: (60+70)/2 = 65; CQL+MDP {60,80,90,100}: 85
#   gamma: 40 and 45, every run identical, so the CIs are points
#   all datasets, 12 runs pooled (3 dropped each end): CQL (40+40+40+40+50+60)/6 = 45,
#   CQL+MDP (45+45+50+60+60+70)/6 = 55; CQL+IID lacks beta and gamma: no aggregate
# P(CQL+MDP > CQL), wins + ties/2 over n m pairs: alpha 20.5/25 = 0.82, beta 12.5/16 = 0.78125,
#   gamma 1, all datasets (0.82 + 0.78125 + 1)/3 = 0.867083...; P(CQL+IID > CQL) on alpha = 0.
csv=$("$bin" report "$tmp/runs" --stats --format csv)
echo "$csv"
[ "$(head -1 <<<"$csv")" = "dataset,variant,runs,iqm,iqm_low,iqm_high,p_improvement,p_low,p_high" ] ||
  fail "csv header"
field() { awk -F, -v d="$1" -v v="$2" -v c="$3" '$1 == d && $2 == v {print $c}' <<<"$csv"; }
check() {  # check <dataset> <variant> <runs> <iqm> <p or empty>
  [ "$(field "$1" "$2" 3)" = "$3" ] || fail "$1/$2 runs: $(field "$1" "$2" 3), expected $3"
  [ "$(field "$1" "$2" 4)" = "$4" ] || fail "$1/$2 IQM: $(field "$1" "$2" 4), expected $4"
  [ "$(field "$1" "$2" 7)" = "$5" ] || fail "$1/$2 P: $(field "$1" "$2" 7), expected $5"
}
check alpha CQL 5 30 ""
check alpha CQL+MDP 5 50 0.82
check alpha CQL+IID 2 5 0
check beta CQL 4 65 ""
check beta CQL+MDP 4 85 0.78125
check beta CQL+IID 0 "" ""
check gamma CQL 3 40 ""
check gamma CQL+MDP 3 45 1
check "All datasets" CQL 12 45 ""
check "All datasets" CQL+MDP 12 55 0.867083
check "All datasets" CQL+IID 2 "" ""
[ "$(grep -c . <<<"$csv")" = 13 ] || fail "csv rows: 3 datasets x 3 variants + 3 aggregates"
# Identical runs: the CI is the point. Every CI holds its point; an IQM CI lies within the runs.
grep -qx 'gamma,CQL,3,40,40,40,,,' <<<"$csv" || fail "gamma CQL CI"
grep -qx 'gamma,CQL+MDP,3,45,45,45,1,1,1' <<<"$csv" || fail "gamma CQL+MDP CI"
grep -qx 'alpha,CQL+IID,2,5,5,5,0,0,0' <<<"$csv" || fail "alpha CQL+IID CI"
awk -F, 'NR > 1 && $4 != "" && !($5 <= $4 && $4 <= $6) {bad = 1}
         NR > 1 && $7 != "" && !($8 <= $7 && $7 <= $9) {bad = 1} END {exit bad}' <<<"$csv" ||
  fail "a CI misses its point"
awk -F, '$1 == "alpha" && $2 == "CQL+MDP" {exit !($5 >= 30 && $6 <= 70 && $5 < 50 && $6 > 50)}' \
  <<<"$csv" || fail "alpha CQL+MDP IQM CI outside [30, 70] or degenerate"
awk -F, '$1 == "All datasets" && $2 == "CQL+MDP" {exit !($8 > 0.5 && $9 <= 1 && $8 < $9)}' \
  <<<"$csv" || fail "aggregate P CI"

# Markdown and LaTeX carry the same numbers (IQM 1 decimal, P 2 decimals).
md=$("$bin" report "$tmp/runs" --stats)
echo "$md"
grep -q '^| Average Last Four | variant | runs | IQM \[95% CI\] | P(X > CQL) \[95% CI\] |$' <<<"$md" ||
  fail "markdown header"
grep -Eq '^\| alpha \| CQL\+MDP \| 5 \| 50\.0 \[[0-9.]+, [0-9.]+\] \| 0\.82 \[[0-9.]+, [0-9.]+\] \|$' \
  <<<"$md" || fail "markdown alpha CQL+MDP"
grep -q '^| gamma | CQL+MDP | 3 | 45.0 \[45.0, 45.0\] | 1.00 \[1.00, 1.00\] |$' <<<"$md" ||
  fail "markdown gamma"
grep -Eq '^\| All datasets \| CQL \| 12 \| 45\.0 \[[0-9.]+, [0-9.]+\] \| - \|$' <<<"$md" ||
  fail "markdown aggregate baseline"
grep -q '^| All datasets | CQL+IID | 2 | - | - |$' <<<"$md" || fail "markdown missing aggregate"
grep -q '2000 stratified-bootstrap resamples' <<<"$md" || fail "markdown legend"
tex=$("$bin" report "$tmp/runs" --stats --format latex)
grep -q '^\\begin{tabular}{llrcc}$' <<<"$tex" || fail "latex tabular"
grep -Eq '^All datasets & CQL\+MDP & 12 & 55\.0 \[[0-9.]+, [0-9.]+\] & 0\.87 \[[0-9.]+, [0-9.]+\] \\\\$' \
  <<<"$tex" || fail "latex aggregate row: $tex"
grep -q '^% IQM: mean of the middle 50\\% ' <<<"$tex" || fail "latex legend comment"

# --metric best: best = f + 15, alpha CQL {25..65}: IQM (35+45+55)/3 = 45.
"$bin" report "$tmp/runs" --stats --format csv --metric best | grep -q '^alpha,CQL,5,45,' ||
  fail "--metric best"
# --baseline: P(CQL > CQL+MDP) on alpha = 1 - 0.82.
base=$("$bin" report "$tmp/runs" --stats --format csv --baseline CQL+MDP)
awk -F, '$1 == "alpha" && $2 == "CQL" {exit !($7 == 0.18)}' <<<"$base" || fail "--baseline"
awk -F, '$1 == "alpha" && $2 == "CQL+MDP" {exit !($7 == "")}' <<<"$base" || fail "baseline row P"

# Deterministic: the same command twice, and the same runs under other directory names and
# order, give the same bytes; another --seed moves CIs, never points; --bootstrap is used.
[ "$("$bin" report "$tmp/runs" --stats --format csv)" = "$csv" ] || fail "second run differs"
mkdir -p "$tmp/shuffled"
for d in "$tmp"/runs/*/*/*; do
  cp -r "$d" "$tmp/shuffled/z$(printf '%s' "$d" | cksum | cut -d' ' -f1)"
done
[ "$("$bin" report "$tmp/shuffled" --stats --format csv)" = "$csv" ] || fail "order matters"
seed1=$("$bin" report "$tmp/runs" --stats --format csv --seed 1)
[ "$seed1" != "$csv" ] || fail "--seed ignored"
[ "$(cut -d, -f1-4,7 <<<"$seed1")" = "$(cut -d, -f1-4,7 <<<"$csv")" ] || fail "--seed moved points"
[ "$("$bin" report "$tmp/runs" --stats --format csv --bootstrap 50)" != "$csv" ] ||
  fail "--bootstrap ignored"
"$bin" report "$tmp/runs" --stats --bootstrap 50 | grep -q '50 stratified-bootstrap resamples' ||
  fail "legend resamples"

# Bad input exits 2.
expect2() { if "$@" > /dev/null 2>&1; then fail "accepted: $*"; fi
            "$@" > /dev/null 2>&1 || [ $? = 2 ] || fail "exit $? (expected 2): $*"; }
expect2 "$bin" report "$tmp/runs" --stats --baseline nope
expect2 "$bin" report "$tmp/runs" --stats --bootstrap 0
expect2 "$bin" report "$tmp/runs" --stats --table ratio
expect2 "$bin" report "$tmp/runs" --table speed --baseline nope

# Speed table: target = 0.9 x the mean final of CQL; first update of the mean curve at or above:
#   alpha 27: CQL curve 0,15,25,35,45 -> 4000; CQL+MDP 0,35,... -> 2000; CQL+IID 0,-10,0,10,20
#   never; beta 60.75: CQL 0,52.5,62.5 -> 3000, CQL+MDP 0,67.5 -> 2000; gamma 36: CQL 0,25,35,45
#   -> 4000, CQL+MDP 0,30,40 -> 3000.
speed=$("$bin" report "$tmp/runs" --table speed)
echo "$speed"
grep -qx '| updates to 90% of CQL final | CQL | CQL+IID | CQL+MDP |' <<<"$speed" || fail "speed header"
grep -qx '| alpha | 4000 | not reached | 2000 |' <<<"$speed" || fail "speed alpha"
grep -qx '| beta | 3000 | - | 2000 |' <<<"$speed" || fail "speed beta"
grep -qx '| gamma | 4000 | - | 3000 |' <<<"$speed" || fail "speed gamma"
"$bin" report "$tmp/runs" --table speed --format csv | grep -qx 'alpha,CQL+IID,27,,0' ||
  fail "speed csv not reached"
"$bin" report "$tmp/runs" --table speed --format csv | grep -qx 'beta,CQL+MDP,60.75,2000,1' ||
  fail "speed csv"
"$bin" report "$tmp/runs" --table speed --format latex | grep -qx 'alpha & 4000 & not reached & 2000 \\\\' ||
  fail "speed latex"
# Against CQL+MDP at 50%: alpha 25 -> CQL 3000 (25 >= 25), CQL+MDP 2000.
"$bin" report "$tmp/runs" --table speed --baseline CQL+MDP --speed-fraction 0.5 |
  grep -qx '| alpha | 3000 | not reached | 2000 |' || fail "speed --baseline"

# LaTeX escaping: labels holding \ _ % & # $ { } ~ ^ come out as text, never as markup.
w=$tmp/weird/r0; mkdir -p "$w"
cat > "$w/cell.json" <<'EOF'
{"dataset": "hop_per%&#|", "variant": "x+{~^}\\$", "seed": 0}
EOF
cp "$tmp/runs/alpha/cql/0/summary.json" "$tmp/runs/alpha/cql/0/progress.csv" "$w/"
w=$tmp/weird/r1; mkdir -p "$w"
cat > "$w/cell.json" <<'EOF'
{"dataset": "hop_per%&#|", "variant": "base\\end{tabular}", "seed": 0}
EOF
cp "$tmp/runs/alpha/cql/1/summary.json" "$tmp/runs/alpha/cql/1/progress.csv" "$w/"
tex=$("$bin" report "$tmp/weird" --stats --format latex)
echo "$tex"
grep -qF 'hop\_per\%\&\#|' <<<"$tex" || fail "latex dataset escaping"
grep -qF 'x+\{\textasciitilde{}\textasciicircum{}\}\textbackslash{}\$' <<<"$tex" ||
  fail "latex variant escaping"
grep -qF 'base\textbackslash{}end\{tabular\}' <<<"$tex" || fail "latex baseline escaping"
[ "$(grep -c 'end{tabular}' <<<"$tex")" = 1 ] || fail "a label closed the tabular"
if grep -q 'hop_per' <<<"$tex"; then fail "unescaped _"; fi
for t in main speed; do
  "$bin" report "$tmp/weird" --table $t --format latex | grep -qF 'hop\_per\%\&\#|' ||
    fail "latex escaping in --table $t"
done
"$bin" report "$tmp/weird" --stats | grep -qF '| hop_per%&#\| |' || fail "markdown | escaping"

# plot --iqm: one panel; CQL and CQL+MDP (CQL+IID lacks beta and gamma). At update 5000 the 12
# CQL scores f + 15 pooled {25,35,45,55,55,55,55,65,75,75,85,95} give IQM 360/6 = 60; at update
# 1000 every score is 0, so the band is the point.
"$bin" --quiet plot "$tmp/runs" --iqm --out "$tmp/iqm.svg" > "$tmp/plot.json"
grep -q '"curves":2' "$tmp/plot.json" || fail "plot --iqm JSON: $(cat "$tmp/plot.json")"
grep -q '<svg' "$tmp/iqm.svg" || fail "no svg"
grep -q '(CQL)$' "$tmp/iqm_data/iqm0.dat" || fail "iqm0 is not CQL"
grep -qx '1000 0 0 0 12' "$tmp/iqm_data/iqm0.dat" || fail "IQM at 1000: $(cat "$tmp/iqm_data/iqm0.dat")"
awk '$1 == 5000 {exit !($2 == 60 && $3 <= 60 && $4 >= 60 && $3 < $4 && $5 == 12)}' \
  "$tmp/iqm_data/iqm0.dat" || fail "IQM at 5000: $(cat "$tmp/iqm_data/iqm0.dat")"
cp "$tmp/iqm_data/iqm1.dat" "$tmp/first.dat"
"$bin" --quiet plot "$tmp/runs" --iqm --out "$tmp/iqm.svg" > /dev/null
cmp -s "$tmp/first.dat" "$tmp/iqm_data/iqm1.dat" || fail "plot --iqm not deterministic"
echo "report --stats / --table speed / plot --iqm OK"
