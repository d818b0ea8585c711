#!/usr/bin/env bash
# `synthrl analyze` on tiny real runs: CQL forward-dynamics pre-training + fine-tuning, a GPT
# pre-training + DT fine-tuning. Every layer appears, cosines lie in [-1, 1], a checkpoint
# compared with itself gives exactly 1, the pre-training comparison keeps only shared layers.
set -u
BIN="$1"
T="$(mktemp -d)"
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
run() {  # run CODE cmd...   (stdout in $T/out)
  local want="$1"; shift
  "$@" > "$T/out" 2> "$T/err"
  local got=$?
  [ "$got" = "$want" ] || { cat "$T/err" >&2; fail "exit $got (expected $want): $*"; }
}
in_range() {  # every non-empty cosine (columns 4, 5) of a CSV table in [-1, 1]
  awk -F, 'NR > 1 { for (i = 4; i <= 5; ++i) if ($i != "" && ($i < -1 || $i > 1)) bad = 1 } END { exit bad }' "$1"
}
SMALL=(--hidden 16,16 --batch 32)
run 0 "$BIN" --quiet collect --env pendulum --kind expert --transitions 1200 --out "$T/pend.h5"
run 0 "$BIN" --quiet generate transitions --scheme mdp --states 10 --actions 10 --trajectories 4 \
  --length 100 --out "$T/mdp.csv"
run 0 "$BIN" --quiet pretrain cql --data "$T/mdp.csv" --env pendulum --updates 30 --log-every 10 \
  "${SMALL[@]}" --seed 3 --out "$T/pre"
run 0 "$BIN" --quiet train cql --dataset "$T/pend.h5" --env pendulum --init "$T/pre" --updates 40 \
  --eval-every 40 --eval-episodes 1 "${SMALL[@]}" --out "$T/ft"

# PT vs FT: the critics only (the actor is not pre-trained), every layer with both cosines.
run 0 "$BIN" analyze --before "$T/pre" --after "$T/ft/checkpoint.h5" --dataset "$T/pend.h5" --format csv
cp "$T/out" "$T/pt.csv"
head -1 "$T/pt.csv" | grep -qx 'layer,tensors,params,weight_cosine,feature_cosine' || fail "header: $(head -1 "$T/pt.csv")"
for q in qf1 qf2; do
  for l in fc0 fc1; do
    grep -Eq "^$q\.$l,2,[0-9]+,-?[0-9.e-]+,-?[0-9.e-]+$" "$T/pt.csv" || fail "no weight+feature row $q.$l: $(cat "$T/pt.csv")"
  done
  for l in last_fc_layer hidden_to_next_obs; do
    grep -Eq "^$q\.$l,2,[0-9]+,-?[0-9.e-]+,$" "$T/pt.csv" || fail "no weight row $q.$l"
  done
done
grep -q '^policy' "$T/pt.csv" && fail "pre-training comparison lists the actor"
grep -q '^all,' "$T/pt.csv" || fail "no overall row"
[ "$(grep -c . "$T/pt.csv")" = 10 ] || fail "rows: $(cat "$T/pt.csv")"
in_range "$T/pt.csv" || fail "cosine outside [-1, 1]: $(cat "$T/pt.csv")"
# fine-tuning moved the weights: not every cosine is 1
awk -F, 'NR > 1 && $4 != "" && $4 != 1 { moved = 1 } END { exit !moved }' "$T/pt.csv" || fail "nothing moved"

# RI vs FT: the initial weights (critics: the pre-training run's, seed 3; actor: the run's own);
# the Q head is untouched by pre-training, so its cosine equals the PT vs FT one exactly.
run 0 "$BIN" analyze --before init --after "$T/ft" --dataset "$T/pend.h5" --format csv
cp "$T/out" "$T/ri.csv"
for l in policy.fc0 policy.fc1 policy.last_fc_layer; do grep -q "^$l," "$T/ri.csv" || fail "RI: no $l"; done
in_range "$T/ri.csv" || fail "RI cosine outside [-1, 1]"
[ "$(grep '^qf1.last_fc_layer,' "$T/ri.csv")" = "$(grep '^qf1.last_fc_layer,' "$T/pt.csv")" ] ||
  fail "Q head differs between RI and PT: $(grep last_fc "$T/ri.csv" "$T/pt.csv")"

# A checkpoint against itself: exactly 1 everywhere (weights and features).
run 0 "$BIN" analyze --before "$T/ft" --after "$T/ft" --dataset "$T/pend.h5" --format csv --plot "$T/same.png"
awk -F, 'NR > 1 { if ($4 != "1" || ($5 != "" && $5 != "1")) bad = 1 } END { exit bad }' "$T/out" ||
  fail "identical checkpoints: $(cat "$T/out")"
head -c 8 "$T/same.png" | od -An -c | grep -q 'P   N   G' || fail "no PNG plot"
[ -s "$T/same_data/analysis.dat" ] || fail "no plot data"
run 0 "$BIN" analyze --before "$T/pre" --after "$T/ft" --format markdown
grep -q '^| qf1.fc0 | 2 | ' "$T/out" || fail "markdown: $(cat "$T/out")"
run 0 "$BIN" analyze --before "$T/pre" --after "$T/ft" --format latex
grep -q 'qf1.last\\_fc\\_layer' "$T/out" || fail "latex: $(cat "$T/out")"

# DT: GPT pre-training -> DT; the pre-training shares the blocks, ln_f and wpe only.
run 0 "$BIN" --quiet generate tokens --scheme mc --states 20 --length 256 --sequences 32 --out "$T/tok.csv"
# (a learning rate of 1e-12 leaves the pre-trained weights at the pre-training's random init)
run 0 "$BIN" --quiet pretrain gpt --data "$T/tok.csv" --updates 4 --batch 4 --layers 2 --embed 32 \
  --lr 1e-12 --seed 7 --out "$T/gpt"
run 0 "$BIN" --quiet train dt --dataset "$T/pend.h5" --env pendulum --init "$T/gpt/checkpoint.h5" \
  --updates 20 --warmup 1 --eval-every 20 --eval-episodes 1 --batch 8 --context 5 --out "$T/dt"
run 0 "$BIN" analyze --before "$T/gpt" --after "$T/dt" --dataset "$T/pend.h5" --samples 40 --format csv
cp "$T/out" "$T/dt.csv"
for l in transformer.h.0 transformer.h.1 transformer.ln_f; do
  grep -Eq "^$l,[0-9]+,[0-9]+,-?[0-9.e-]+,-?[0-9.e-]+$" "$T/dt.csv" || fail "DT: no row $l: $(cat "$T/dt.csv")"
done
grep -Eq '^embed_timestep,1,[0-9]+,-?[0-9.e-]+,$' "$T/dt.csv" || fail "DT: no wpe row"
grep -q '^embed_state' "$T/dt.csv" && fail "DT: embed_state is not pre-trained"
in_range "$T/dt.csv" || fail "DT cosine outside [-1, 1]"
# RI vs FT of a pre-trained DT starts from the pre-training run's own initial weights, which
# the nearly frozen pre-training kept: the shared rows agree with PT vs FT.
run 0 "$BIN" analyze --before init --after "$T/dt" --format csv
for l in transformer.h.0 transformer.h.1 transformer.ln_f embed_timestep; do
  ri=$(grep "^$l," "$T/out" | cut -d, -f4); pt=$(grep "^$l," "$T/dt.csv" | cut -d, -f4)
  awk -v a="$ri" -v b="$pt" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(a != "" && d < 1e-6) }' ||
    fail "DT RI vs FT $l: $ri, PT vs FT: $pt"
done
grep -q '^embed_state,' "$T/out" || fail "DT RI lacks embed_state"
run 0 "$BIN" analyze --before "$T/dt" --after "$T/dt" --dataset "$T/pend.h5" --samples 40 --format csv
awk -F, 'NR > 1 { if ($4 != "1" || ($5 != "" && $5 != "1")) bad = 1 } END { exit bad }' "$T/out" ||
  fail "identical DT checkpoints: $(cat "$T/out")"
grep -q '^embed_state,' "$T/out" || fail "DT self-comparison lacks embed_state"

# A baseline DT: RI vs FT has every layer, its own head included; a GPT --before is refused.
run 0 "$BIN" --quiet train dt --dataset "$T/pend.h5" --env pendulum --updates 20 --warmup 1 \
  --eval-every 20 --eval-episodes 1 --batch 8 --context 5 --embed 32 --layers 1 --out "$T/dtb"
run 0 "$BIN" analyze --before init --after "$T/dtb" --dataset "$T/pend.h5" --samples 40 --format csv
for l in transformer.h.0 transformer.ln_f embed_timestep embed_state predict_action; do
  grep -q "^$l," "$T/out" || fail "baseline DT: no row $l: $(cat "$T/out")"
done
in_range "$T/out" || fail "baseline DT cosine outside [-1, 1]"
run 2 "$BIN" analyze --before "$T/gpt" --after "$T/dtb"

# Bad input: usage errors exit 2, a file that is not a checkpoint exits 1.
run 2 "$BIN" analyze --before "$T/nope" --after "$T/ft"
run 2 "$BIN" analyze --before init --after "$T/ft" --format html
run 2 "$BIN" analyze --before init --after "$T/pre"            # pre-training is not a fine-tuned run
run 2 "$BIN" analyze --before "$T/gpt" --after "$T/ft"          # GPT weights vs a CQL run
run 2 "$BIN" analyze --before init --after "$T/ft" --plot "$T/x.jpg"
run 1 "$BIN" analyze --before "$T/pend.h5" --after "$T/ft"
grep -q 'analyze\|checkpoint' "$T/err" || fail "error message: $(cat "$T/err")"
echo OK
