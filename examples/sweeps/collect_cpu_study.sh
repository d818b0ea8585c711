#!/usr/bin/env bash
# Makes the self-collected, D4RL-like datasets of the CPU study (results/cpu-study/README.md):
#   hopper-medium-replay, hopper-medium-expert, walker2d-medium-replay
# with ARS behaviour policies at fixed seeds and iteration budgets (no wall-clock budget, so the
# files depend only on the seed and the build). Sizes follow D4RL's files: medium-replay at most
# 402k (hopper) / 302k (walker2d) rows, medium-expert 2M rows (1M medium + 1M expert).
# Expert targets: hopper 3600, walker2d 4500 (medium = 1/3 of the target, as in D4RL's recipe);
# the expert is the best evaluated ARS policy within 300 iterations when the target is not reached.
#
#   bash examples/sweeps/collect_cpu_study.sh [SYNTHRL] [OUT_DIR]
# SYNTHRL defaults to build/release/apps/synthrl, OUT_DIR to examples/sweeps/cpu-study-data.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
synthrl=${1:-$here/../../build/release/apps/synthrl}
out=${2:-$here/cpu-study-data}
mkdir -p -- "$out"

collect() {  # name env kind transitions target
  local file="$out/$1.h5"
  if [ -f "$file" ]; then echo "collect_cpu_study: $file exists, kept"; return; fi
  "$synthrl" collect --env "$2" --kind "$3" --transitions "$4" --target "$5" \
    --seed 0 --max-seconds 0 --max-iterations 300 --out "$file" > "$out/$1.json"
  echo "collect_cpu_study: $file"
}

collect hopper-medium-replay   hopper   medium-replay 402000  3600
collect hopper-medium-expert   hopper   medium-expert 2000000 3600
collect walker2d-medium-replay walker2d medium-replay 302000  4500
