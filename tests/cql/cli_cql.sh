#!/usr/bin/env bash
# Command-line contract of `synthrl pretrain cql` and `synthrl train cql` (docs/cli.md): run
# directories, JSON on stdout, --resume, --init from a pre-training run, exit codes.
set -u
BIN="$1"
T="$(mktemp -d)"
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
expect_status() {  # expect_status CODE cmd...
  local want="$1"; shift
  "$@" > "$T/out" 2> "$T/err"
  local got=$?
  [ "$got" = "$want" ] || { cat "$T/err" >&2; fail "exit $got (expected $want): $*"; }
}
SMALL=(--hidden 16,16 --batch 32)

expect_status 0 "$BIN" --quiet collect --env pendulum --kind expert --transitions 1200 --out "$T/pend.h5"
expect_status 0 "$BIN" --quiet collect --env mountaincar --kind expert --transitions 1200 --out "$T/mc.h5"
expect_status 0 "$BIN" --quiet generate transitions --scheme mdp --states 10 --actions 10 \
  --trajectories 4 --length 100 --out "$T/mdp.csv"

# Pre-training writes a run directory with both critics.
expect_status 0 "$BIN" --quiet pretrain cql --data "$T/mdp.csv" --env pendulum --updates 30 \
  --log-every 10 --hidden 16,16 --batch 32 --out "$T/pre"
for f in config.json progress.csv checkpoint.h5 summary.json; do
  [ -f "$T/pre/$f" ] || fail "pretrain cql did not write $f"
done
grep -q '"updates":30' "$T/out" || fail "pretrain cql JSON: $(cat "$T/out")"

# Training from the pre-trained critics, then an interrupted + resumed run.
expect_status 0 "$BIN" --quiet train cql --dataset "$T/pend.h5" --env pendulum --init "$T/pre" \
  --updates 40 --eval-every 20 --eval-episodes 1 "${SMALL[@]}" --out "$T/run"
grep -q '"final"' "$T/out" || fail "train cql JSON: $(cat "$T/out")"
[ -f "$T/run/summary.json" ] || fail "no summary.json"
[ "$(grep -c . "$T/run/progress.csv")" = 3 ] || fail "progress.csv rows: $(cat "$T/run/progress.csv")"

expect_status 0 "$BIN" --quiet train cql --dataset "$T/pend.h5" --env pendulum --init "$T/pre" \
  --updates 20 --eval-every 20 --eval-episodes 1 "${SMALL[@]}" --out "$T/run2"
expect_status 2 "$BIN" --quiet train cql --dataset "$T/pend.h5" --env pendulum --init "$T/pre" \
  --updates 40 --eval-every 20 --eval-episodes 1 "${SMALL[@]}" --out "$T/run2"   # no --resume
expect_status 0 "$BIN" --quiet train cql --dataset "$T/pend.h5" --env pendulum --init "$T/pre" \
  --updates 40 --eval-every 20 --eval-episodes 1 "${SMALL[@]}" --out "$T/run2" --resume
cut -d, -f1,3- "$T/run/progress.csv" > "$T/a.csv"
cut -d, -f1,3- "$T/run2/progress.csv" > "$T/b.csv"
cmp -s "$T/a.csv" "$T/b.csv" || fail "resumed progress differs: $(diff "$T/a.csv" "$T/b.csv")"

# --fraction-mode reference: int(x * n) of the n transitions, one subset whatever the seed.
json_int() { grep -o "\"$1\": *[0-9]*" "$2" | head -1 | cut -d: -f2 | tr -d " "; }
M=$(json_int transitions "$T/run/config.json")
for s in 1 2; do
  expect_status 0 "$BIN" --quiet train cql --dataset "$T/pend.h5" --env pendulum --updates 2 \
    --eval-every 2 --eval-episodes 1 "${SMALL[@]}" --data-fraction 0.25 --fraction-mode reference \
    --seed "$s" --out "$T/ref$s"
  grep -Eq '"fraction_mode": *"reference"' "$T/ref$s/config.json" || fail "mode: $(cat "$T/ref$s/config.json")"
  [ "$(json_int transitions "$T/ref$s/config.json")" = $((M / 4)) ] ||
    fail "reference transitions $(json_int transitions "$T/ref$s/config.json"), expected $((M / 4)) of $M"
done
expect_status 2 "$BIN" --quiet train cql --dataset "$T/pend.h5" --env pendulum --updates 2 \
  --data-fraction 0.25 --fraction-mode nearest --out "$T/x0"

# Bad input: exit 2 for usage and mismatched dims, 1 for a checkpoint of another architecture.
expect_status 2 "$BIN" train cql --dataset "$T/pend.h5" --env pendulum --out "$T/x" --threads 0
expect_status 2 "$BIN" train cql --dataset "$T/pend.h5" --env pendulum
expect_status 2 "$BIN" --quiet train cql --dataset "$T/mc.h5" --env pendulum --updates 1 --out "$T/x1"
grep -q "dims" "$T/err" || fail "dims message: $(cat "$T/err")"
expect_status 1 "$BIN" --quiet train cql --dataset "$T/pend.h5" --env pendulum --init "$T/pre" \
  --updates 1 --hidden 8,8 --batch 32 --out "$T/x2"
grep -q "shape" "$T/err" || fail "architecture message: $(cat "$T/err")"
expect_status 2 "$BIN" pretrain cql --data "$T/mdp.csv" --out "$T/x3"   # no --env, no dims
echo OK
