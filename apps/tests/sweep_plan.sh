#!/usr/bin/env bash
# `synthrl sweep`: grid expansion, stable run-directory names, pre-training shared by content
# hash (never across seeds unless pretrain_seed is fixed), the Slurm job-array script, bad input.
set -eu
bin=$1
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
cat > "$tmp/sweep.json" <<'JSON'
{
  "name": "cql test", "out": "runs", "algorithm": "cql",
  "datasets": [{"name": "pendulum-medium", "file": "pm.h5", "env": "pendulum"},
               {"name": "pendulum-expert", "file": "/data/pe.h5", "env": "pendulum"}],
  "variants": [{"name": "CQL"},
               {"name": "CQL+MDP", "generate": {"scheme": "mdp", "states": 10, "actions": 10,
                                                "trajectories": 5, "length": 20},
                "pretrain": {"updates": 50}, "train": {"updates": 300}}],
  "seeds": [0, 1],
  "train": {"updates": 200, "eval-every": 100, "safe-q": true},
  "slurm": {"time": "02:00:00", "mem": "2G", "partition": "cpu", "max_parallel": 4}
}
JSON
plan=$("$bin" sweep "$tmp/sweep.json" --dry-run --jobs 2)
/usr/bin/python3 - "$plan" "$tmp" <<'PY'
import json, sys
p = json.loads(sys.argv[1]); tmp = sys.argv[2]
cells = p["cells"]
assert len(cells) == 8, len(cells)
assert p["threads_per_run"] >= 1
c0 = cells[0]
# paths stay relative to the sweep file's folder (steps run there), absolute ones absolute
assert c0["dir"] == "runs/pendulum-medium/CQL/seed0", c0["dir"]
assert "pretrain" not in c0
t = c0["train"]
assert t[:7] == ["--quiet", "train", "cql", "--dataset", "pm.h5", "--env", "pendulum"], t
assert "--safe-q" in t and t[t.index("--updates") + 1] == "200" and t[-4:] == ["--seed", "0", "--out", c0["dir"]]
mdp = [c for c in cells if c["variant"] == "CQL+MDP"]
assert all(c["train"][c["train"].index("--updates") + 1] == "300" for c in mdp)   # variant override
hashes = {(c["dataset"], c["seed"]): c["pretrain"]["hash"] for c in mdp}
# same env and seed -> shared across datasets; different seeds -> different pre-training
assert hashes[("pendulum-medium", 0)] == hashes[("pendulum-expert", 0)]
assert hashes[("pendulum-medium", 0)] != hashes[("pendulum-medium", 1)]
g = mdp[0]["pretrain"]["generate"]
assert g[:3] == ["--quiet", "generate", "transitions"] and "--states" in g, g
pr = mdp[0]["pretrain"]["pretrain"]
assert pr[:4] == ["--quiet", "pretrain", "cql", "--data"] and "--env" in pr, pr
assert "--init" in mdp[0]["train"]
assert cells[4]["dataset"] == "pendulum-expert" and cells[4]["train"][4] == "/data/pe.h5"
assert mdp[0]["pretrain"]["dir"].startswith("runs/_pretrain/"), mdp[0]["pretrain"]["dir"]
print("plan OK")
PY
# --out on the command line is taken relative to where the command runs
over=$(cd "$tmp" && "$bin" sweep sweep.json --dry-run --out elsewhere)
grep -q "\"dir\":\"$tmp/elsewhere/pendulum-medium/CQL/seed0\"" <<<"$over"
"$bin" sweep "$tmp/sweep.json" --slurm "$tmp/job.sbatch" | grep -q '"array_tasks":8'
grep -q '^#SBATCH --array=0-7%4$' "$tmp/job.sbatch"
grep -q '^#SBATCH --partition=cpu$' "$tmp/job.sbatch"
grep -q '^#SBATCH --time=02:00:00$' "$tmp/job.sbatch"
grep -q -- '--cell "$SLURM_ARRAY_TASK_ID"' "$tmp/job.sbatch"
bash -n "$tmp/job.sbatch"
# bad input: exit 2 with a line naming the problem
echo '{"algorithm": "ppo", "datasets": [], "variants": [], "seeds": []}' > "$tmp/bad.json"
set +e
err=$("$bin" sweep "$tmp/bad.json" 2>&1 >/dev/null); rc=$?
set -e
[ "$rc" -eq 2 ] && grep -q "algorithm (got ppo, expected cql or dt)" <<<"$err"
echo '{"algorithm": "cql", "datasets": [{"file": "x.h5", "env": "hopper"}], "variants": [{"name": "a"}]}' > "$tmp/bad2.json"
set +e
err=$("$bin" sweep "$tmp/bad2.json" 2>&1 >/dev/null); rc=$?
set -e
[ "$rc" -eq 2 ] && grep -q 'missing key "seeds"' <<<"$err"
echo "sweep plan OK"
