#!/usr/bin/env bash
# Starts a one-node Slurm cluster on this machine (munged + slurmctld + slurmd from Debian's
# slurm-wlm, state in a temporary directory), then runs COMMAND with SLURM_CONF exported and
# stops the cluster again. Needs root (slurmd runs jobs as their user).
#   apps/tests/slurm_local.sh COMMAND [ARGS...]
set -euo pipefail
for b in slurmctld slurmd sbatch munged; do
  command -v "$b" >/dev/null || { echo "slurm_local: $b not found (install slurm-wlm munge)"; exit 1; }
done
work=$(mktemp -d /tmp/synthrl-slurm.XXXXXX)
host=$(hostname -s)
port=$((20000 + RANDOM % 20000))
export SLURM_CONF=$work/slurm.conf
cat > "$SLURM_CONF" <<CONF
ClusterName=synthrl-test
SlurmctldHost=$host
SlurmUser=root
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
NodeName=$host CPUs=$(nproc) RealMemory=4000 State=UNKNOWN
PartitionName=cpu Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
mkdir -p "$work/state" "$work/spool"
started_munge=0
if ! munge -n >/dev/null 2>&1; then
  if [ ! -s /etc/munge/munge.key ]; then
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 2>/dev/null
    chown munge:munge /etc/munge/munge.key 2>/dev/null || true
    chmod 400 /etc/munge/munge.key
  fi
  mkdir -p /run/munge && chown munge:munge /run/munge 2>/dev/null || true
  munged --force
  started_munge=1
fi
cleanup() {
  [ -f "$work/slurmd.pid" ] && kill "$(cat "$work/slurmd.pid")" 2>/dev/null || true
  [ -f "$work/slurmctld.pid" ] && kill "$(cat "$work/slurmctld.pid")" 2>/dev/null || true
  [ "$started_munge" = 1 ] && pkill -x munged 2>/dev/null || true
  sleep 1
  rm -rf "$work"
}
trap cleanup EXIT
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 1 30); do
  sinfo -h -o '%T' 2>/dev/null | grep -Eq 'idle|mix' && break
  sleep 1
done
sinfo -h -o '%T' | grep -Eq 'idle|mix' || { echo "slurm_local: node never became idle"; cat "$work"/*.log; exit 1; }
"$@"
