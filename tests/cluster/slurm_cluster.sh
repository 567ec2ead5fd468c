#!/usr/bin/env bash
# The sharded stages through a real Slurm (issue 19): a one-node cluster on this machine
# (Debian slurm-wlm + munge; munged, slurmctld and slurmd with a generated slurm.conf in a
# temporary folder), a --quick repository's ink, tink and metrics stages submitted as arrays of
# 4 shards, and the result compared, interaction by interaction, with the single-machine build.
# Usage: slurm_cluster.sh OAKINK_EXE. Exit 77 (skipped) without Slurm or without root.
set -euo pipefail
OAKINK=$1
export PATH="$PATH:/usr/sbin:/sbin"
for p in munged mungekey slurmctld slurmd sbatch squeue scontrol; do
  command -v "$p" >/dev/null || { echo "SKIP: $p is not installed (scripts/setup.sh installs slurm-wlm and munge)"; exit 77; }
done
[[ $(id -u) -eq 0 ]] || { echo "SKIP: a local Slurm cluster needs root (munged, slurmd)"; exit 77; }

T=$(mktemp -d /tmp/oakink-slurm.XXXXXX)
stop() {
  for f in "$T/slurmd.pid" "$T/slurmctld.pid" "$T/munge/munged.pid"; do
    [[ -s $f ]] && kill "$(cat "$f")" 2>/dev/null || true
  done
  sleep 1
  rm -rf "$T"
}
trap stop EXIT
fail() {
  echo "FAIL: $*"
  for f in "$T"/log/*.log "$T"/b/cluster/logs/*; do [[ -f $f ]] && { echo "== $f"; tail -n 30 "$f"; }; done
  exit 1
}

mkdir -p "$T/munge" "$T/state" "$T/spool" "$T/log"
chmod 700 "$T/munge"
mungekey -c -k "$T/munge/munge.key" -f >/dev/null 2>&1 || dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 2>/dev/null
chmod 400 "$T/munge/munge.key"
munged --force --key-file="$T/munge/munge.key" --socket="$T/munge/munge.socket" --pid-file="$T/munge/munged.pid" \
  --log-file="$T/munge/munged.log" --seed-file="$T/munge/seed" || fail "munged did not start"

HOST=$(hostname -s)
CPUS=$(nproc)
PORT=$((20000 + RANDOM % 20000))
cat > "$T/slurm.conf" <<CONF
ClusterName=oakinktest
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
AuthType=auth/munge
AuthInfo=socket=$T/munge/munge.socket
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
MinJobAge=3600
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=2000 State=UNKNOWN
PartitionName=oakink Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$T/slurm.conf"
slurmctld || fail "slurmctld did not start"
slurmd || fail "slurmd did not start"
for _ in $(seq 60); do
  sinfo -h -o "%t" 2>/dev/null | grep -q idle && break
  sleep 0.5
done
sinfo -h -o "%t" | grep -q idle || fail "the node did not come up: $(sinfo 2>&1)"
echo "slurm: one node ($HOST, $CPUS CPUs) up on port $PORT"

# The single-machine build, and the same build through Slurm.
"$OAKINK" build-repo --quick --repo "$T/a" --until quality --no-progress >/dev/null 2>&1 || fail "single-machine build"
"$OAKINK" build-repo --quick --repo "$T/b" --until oak --no-progress >/dev/null 2>&1 || fail "oak stage"
"$OAKINK" slurm submit --repo "$T/b" --shards 4 --cpus-per-task 1 --time 00:20:00 || fail "submit"
state=running
for _ in $(seq 600); do
  out=$("$OAKINK" slurm status --repo "$T/b" 2>&1 || true)
  if grep -q '^done' <<<"$out"; then state=done; break; fi
  if grep -q '^failed' <<<"$out"; then state=failed; break; fi
  sleep 1
done
echo "$out"
[[ $state == done ]] || fail "the Slurm build ended $state"
"$OAKINK" shard compare "$T/a" "$T/b" || fail "the Slurm build differs from the single-machine build"
# The merged stages are recorded: a build with the same options skips them.
"$OAKINK" build-repo --quick --repo "$T/b" --until quality --no-progress 2>&1 | grep -c "done earlier, skipped" | grep -qx 4 \
  || fail "build-repo did not skip the stages merged from Slurm"
echo "PASS: the Slurm build equals the single-machine build"
