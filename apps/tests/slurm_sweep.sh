#!/usr/bin/env bash
# A sweep run for real on Slurm: a one-node cluster on localhost (slurm_local.sh), the job-array
# script from `synthrl sweep --slurm`, `sbatch --wait`, then every cell's summary.json and the
# report. Tiny CQL cells on a collected Pendulum dataset (2 variants x 2 seeds + shared pre-training).
set -euo pipefail
bin=$(readlink -f "$1")
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d /tmp/synthrl-slurm-sweep.XXXXXX); trap 'rm -rf "$tmp"' EXIT
"$bin" --quiet collect --env pendulum --kind medium --transitions 2000 --seed 0 --out "$tmp/pm.h5" >/dev/null
cat > "$tmp/sweep.json" <<JSON
{
  "name": "slurm-test", "out": "runs", "algorithm": "cql",
  "datasets": [{"name": "pendulum-medium", "file": "pm.h5", "env": "pendulum"}],
  "variants": [{"name": "CQL"},
               {"name": "CQL+MDP", "generate": {"scheme": "mdp", "states": 10, "actions": 10,
                                                "trajectories": 10, "length": 20},
                "pretrain": {"updates": 20, "hidden": "16,16", "batch": 32}}],
  "seeds": [0, 1], "pretrain_seed": 0,
  "train": {"updates": 24, "eval-every": 6, "eval-episodes": 1, "hidden": "16,16", "batch": 32},
  "slurm": {"time": "00:10:00", "mem": "500M", "cpus": 1}
}
JSON
"$bin" sweep "$tmp/sweep.json" --slurm "$tmp/job.sbatch" | grep -q '"array_tasks":4'
if ! timeout 600 bash "$here/slurm_local.sh" sbatch --wait "$tmp/job.sbatch"; then
  echo "the job array failed:"; cat "$tmp"/runs/slurm/*.log 2>/dev/null; find "$tmp/runs" -name log.txt -exec tail -3 {} +; exit 1
fi
for v in CQL CQL+MDP; do
  for s in 0 1; do
    test -s "$tmp/runs/pendulum-medium/$v/seed$s/summary.json" || { echo "missing summary for $v seed $s"; cat "$tmp"/runs/slurm/*.log; exit 1; }
  done
done
test "$(ls "$tmp/runs/_pretrain" | grep -cv '\.lock$')" -eq 1   # one shared pre-training
"$bin" report "$tmp/runs" | grep -q '^| pendulum-medium | '
# A second submission finds every cell finished and does nothing.
timeout 300 bash "$here/slurm_local.sh" sbatch --wait "$tmp/job.sbatch"
grep -h '"status":"skipped"' "$tmp"/runs/slurm/*.log | wc -l | grep -q '^4$'
echo "slurm sweep OK"
