#!/usr/bin/env bash
# `synthrl env rollout --policy CHECKPOINT`: a CQL run's deterministic actor and a DT run's
# return-conditioned episodes reproduce the runs' own evaluation returns exactly when given the
# evaluation's reset seeds; other checkpoints and files are rejected with exit 2.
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
field() { grep -o "\"$1\":[^,}]*" "$T/out" | head -1 | cut -d: -f2; }
last_return() {  # the "return" column of the last progress row of run $1
  awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == "return") c = i } END { print $c }' "$1/progress.csv"
}
run 0 "$BIN" --quiet collect --env pendulum --kind expert --transitions 1200 --out "$T/pend.h5"
run 0 "$BIN" --quiet generate transitions --scheme mdp --states 10 --actions 10 --trajectories 4 \
  --length 100 --out "$T/mdp.csv"
run 0 "$BIN" --quiet pretrain cql --data "$T/mdp.csv" --env pendulum --updates 20 --log-every 10 \
  --hidden 16,16 --batch 32 --out "$T/pre"
# One evaluation (index 0) of 2 episodes: CQL resets episode k with episode_seed(seed ^ "eval", k).
run 0 "$BIN" --quiet train cql --dataset "$T/pend.h5" --env pendulum --init "$T/pre" --updates 30 \
  --eval-every 30 --eval-episodes 2 --hidden 16,16 --batch 32 --seed 4 --out "$T/cql"
run 0 "$BIN" --quiet env rollout --env pendulum --policy "$T/cql" --episodes 2 --seed $((4 ^ 0x6576616c))
[ "$(field policy_kind)" = '"cql"' ] || fail "kind: $(cat "$T/out")"
[ "$(field mean_return)" = "$(last_return "$T/cql")" ] ||
  fail "CQL rollout $(field mean_return) != the run's evaluation $(last_return "$T/cql")"
cp "$T/out" "$T/a.json"
run 0 "$BIN" --quiet env rollout --env Pendulum-v1 --policy "$T/cql/checkpoint.h5" --episodes 2 --seed $((4 ^ 0x6576616c))
cmp -s "$T/a.json" <(sed 's#/checkpoint.h5##' "$T/out") || fail "rollout not repeatable: $(cat "$T/a.json" "$T/out")"

# DT (baseline and pre-trained): evaluation seed = seed * 1000003 + update.
run 0 "$BIN" --quiet generate tokens --scheme mc --states 20 --length 256 --sequences 32 --out "$T/tok.csv"
run 0 "$BIN" --quiet pretrain gpt --data "$T/tok.csv" --updates 4 --batch 4 --layers 2 --embed 32 --out "$T/gpt"
run 0 "$BIN" --quiet train dt --dataset "$T/pend.h5" --env pendulum --init "$T/gpt/checkpoint.h5" \
  --updates 12 --warmup 1 --eval-every 12 --eval-episodes 2 --batch 8 --context 5 --seed 2 --out "$T/dtp"
run 0 "$BIN" --quiet train dt --dataset "$T/pend.h5" --env pendulum --updates 12 --warmup 1 \
  --eval-every 12 --eval-episodes 2 --batch 8 --context 5 --embed 32 --layers 1 --seed 2 \
  --data-fraction 0.5 --out "$T/dtb"
for r in dtp dtb; do
  run 0 "$BIN" --quiet env rollout --env pendulum --policy "$T/$r" --episodes 2 --seed $((2 * 1000003 + 12))
  [ "$(field policy_kind)" = '"dt"' ] || fail "kind: $(cat "$T/out")"
  [ "$(field mean_return)" = "$(last_return "$T/$r")" ] ||
    fail "DT rollout of $r $(field mean_return) != the run's evaluation $(last_return "$T/$r")"
done

# The DT state statistics come from the run's dataset; when it has moved, --dataset supplies it.
mv "$T/pend.h5" "$T/moved.h5"
run 2 "$BIN" --quiet env rollout --env pendulum --policy "$T/dtp" --episodes 1
grep -q -- '--dataset' "$T/err" || fail "no hint at --dataset: $(cat "$T/err")"
run 0 "$BIN" --quiet env rollout --env pendulum --policy "$T/dtp" --episodes 2 --seed $((2 * 1000003 + 12)) \
  --dataset "$T/moved.h5"
[ "$(field mean_return)" = "$(last_return "$T/dtp")" ] || fail "DT rollout with --dataset"

# Bad policies: another env, a pre-training checkpoint, a file that is no policy.
run 2 "$BIN" --quiet env rollout --env mountaincar --policy "$T/cql" --episodes 1
grep -q 'policy environment' "$T/err" || fail "env mismatch message: $(cat "$T/err")"
run 2 "$BIN" --quiet env rollout --env pendulum --policy "$T/pre" --episodes 1
grep -q 'pre-training' "$T/err" || fail "pre-training message: $(cat "$T/err")"
run 2 "$BIN" --quiet env rollout --env pendulum --policy "$T/gpt" --episodes 1
run 2 "$BIN" --quiet env rollout --env pendulum --policy "$T/moved.h5" --episodes 1
run 2 "$BIN" --quiet env rollout --env pendulum --policy "$T/mdp.csv" --episodes 1
grep -q 'random, scripted' "$T/err" || fail "choices not named: $(cat "$T/err")"
run 0 "$BIN" --quiet env rollout --env pendulum --policy random --episodes 1
[ "$(field policy_kind)" = '"random"' ] || fail "random policy: $(cat "$T/out")"
echo OK
