#!/usr/bin/env bash
# `synthrl pretrain gpt` / `synthrl train dt` contract: bad flags exit 2 with one line naming
# the problem, a small pre-training run writes its run directory and JSON, resume continues.
set -u
bin=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail=0
expect() {  # expect <status> <stderr-regex> -- args...
  local want=$1 re=$2; shift 3
  local err; err=$("$bin" --quiet "$@" 2>&1 >/dev/null); local got=$?
  if [ "$got" -ne "$want" ]; then echo "FAIL: synthrl $* exited $got, expected $want ($err)"; fail=1; fi
  if [ -n "$re" ] && ! grep -Eq "$re" <<<"$err"; then echo "FAIL: synthrl $*: stderr '$err' !~ /$re/"; fail=1; fi
}
for i in $(seq 1 8); do echo "1,2,3,4,5,6,7,8,$i,0,1,2,3,4,5,6"; done > "$dir/tok.csv"
expect 0 "" -- pretrain gpt --help
expect 0 "" -- train dt --help
expect 2 "out" -- pretrain gpt --data "$dir/tok.csv"
expect 2 "exactly one" -- pretrain gpt --out "$dir/x"
expect 2 "batch" -- pretrain gpt --data "$dir/tok.csv" --batch 0 --out "$dir/x"
expect 2 "schedule" -- pretrain gpt --data "$dir/tok.csv" --schedule cosine --out "$dir/x"
expect 2 "vocab" -- pretrain gpt --data "$dir/tok.csv" --vocab 5 --out "$dir/x"
expect 2 "dataset" -- train dt --dataset "$dir/missing.h5" --env pendulum --out "$dir/y"
expect 2 "env" -- train dt --dataset "$dir/tok.csv" --out "$dir/y"
args=(pretrain gpt --data "$dir/tok.csv" --batch 2 --embed 8 --layers 1 --updates 4 --log-every 2 --out "$dir/p")
out=$("$bin" --quiet "${args[@]}") || { echo "FAIL: pretrain run"; fail=1; }
grep -q '"final_loss"' <<<"$out" || { echo "FAIL: pretrain JSON: $out"; fail=1; }
for f in config.json progress.csv checkpoint.h5 summary.json; do
  [ -f "$dir/p/$f" ] || { echo "FAIL: missing $f"; fail=1; }
done
expect 2 "already holds a run" -- "${args[@]}"
"$bin" --quiet "${args[@]}" --resume > /dev/null || { echo "FAIL: resume"; fail=1; }
# GPT-2 BPE text pre-training with two lanes; one BPE file alone is refused.
text=$(dirname "$0")/../data/text
bpe=(pretrain gpt --data "$text/sample.txt" --text --bpe-vocab "$text/vocab.json" --bpe-merges "$text/merges.txt"
     --context 16 --batch 4 --embed 8 --layers 1 --updates 2 --log-every 1 --threads 2 --out "$dir/bpe")
"$bin" --quiet "${bpe[@]}" > /dev/null || { echo "FAIL: BPE pre-training"; fail=1; }
grep -q '"tokenizer": *"gpt2-bpe"' "$dir/bpe/config.json" || { echo "FAIL: config.json lacks the BPE tokenizer"; fail=1; }
expect 2 "merges.txt" -- pretrain gpt --data "$text/sample.txt" --text --bpe-vocab "$text/vocab.json" --out "$dir/bpe1"
# --fraction-mode reference: int(x * E) of the E trajectories, the same subset for every seed.
"$bin" --quiet collect --env pendulum --kind medium --transitions 2000 --out "$dir/pend.h5" > /dev/null ||
  { echo "FAIL: collect"; fail=1; }
dt_small=(train dt --dataset "$dir/pend.h5" --env pendulum --updates 2 --eval-every 2 --eval-episodes 1
          --batch 4 --embed 8 --layers 1 --data-fraction 0.5 --fraction-mode reference)
for s in 1 2; do
  "$bin" --quiet "${dt_small[@]}" --seed "$s" --out "$dir/ref$s" > /dev/null || { echo "FAIL: reference run"; fail=1; }
  grep -Eq '"trajectories": *5[,}]' "$dir/ref$s/config.json" ||
    { echo "FAIL: reference trajectories (10 episodes, x = 0.5): $(cat "$dir/ref$s/config.json")"; fail=1; }
done
cmp -s <(grep -o '"transitions": *[0-9]*' "$dir/ref1/config.json") \
       <(grep -o '"transitions": *[0-9]*' "$dir/ref2/config.json") || { echo "FAIL: seeds saw other subsets"; fail=1; }
# A token file is not a checkpoint: runtime failure, exit 1 (the dataset is checked first).
expect 1 "" -- train dt --dataset "$dir/p/checkpoint.h5" --env pendulum --init "$dir/tok.csv" --out "$dir/z"
exit $fail
