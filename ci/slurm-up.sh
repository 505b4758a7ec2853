#!/usr/bin/env bash
# Starts a real single-node Slurm on localhost for the cluster tests (issue 18), the way
# ../shared/notes/slurm-single-node.md (beside the repository) measured it on this kind of
# machine (root, no systemd, Debian): installs slurm-wlm and munge if missing, writes a
# slurm.conf for this host, starts munged, slurmctld and slurmd, and waits until the node is
# idle. Idempotent: daemons already answering are left alone. Leaves the daemons running for
# the tests.
#
# State lives in $PIEZOGAIT_SLURM_STATE (default /var/lib/piezogait-slurm).
set -euo pipefail

STATE=${PIEZOGAIT_SLURM_STATE:-/var/lib/piezogait-slurm}
CONF=/etc/slurm/slurm.conf

say() { echo "slurm-up: $*"; }

# Already up (a second call, or a machine that runs Slurm): nothing to do.
if sinfo -h -o '%t' 2>/dev/null | grep -qE '^(idle|mix|alloc)'; then
    say "already running: $(sinfo -h -o '%N %t %c CPUs' | head -1)"
    exit 0
fi

if [ "$(id -u)" != 0 ]; then
    say "no Slurm is running and starting one needs root (packages, daemons)"
    exit 1
fi

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null || ! command -v sbatch >/dev/null; then
    say "installing slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    apt-get install -y --no-install-recommends slurm-wlm munge >/dev/null 2>&1 \
        || { apt-get update >/dev/null && apt-get install -y --no-install-recommends slurm-wlm munge >/dev/null; }
fi

host=$(hostname -s)


mkdir -p "$STATE"/{ctld,spool/slurmd,log} /etc/slurm

# The node's shape exactly as slurmd sees it, or slurmctld drains the node as "reconfigured".
shape=$(slurmd -C | head -1)
field() { echo "$shape" | tr ' ' '\n' | sed -n "s/^$1=//p"; }
cpus=$(field CPUs); sockets=$(field Sockets); cores=$(field CoresPerSocket)
boards=$(field Boards)
[ -n "$sockets" ] || sockets=$(( ${boards:-1} * $(field SocketsPerBoard) ))
threads=$(field ThreadsPerCore); mem=$(field RealMemory)
mem=$(( mem > 1024 ? mem - 512 : mem ))   # below what slurmd reports

cat >"$CONF" <<CONF
# Written by piezogait ci/slurm-up.sh: a one-node cluster on localhost.
ClusterName=ci
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MinJobAge=300
MailProg=/bin/true
StateSaveLocation=$STATE/ctld
SlurmdSpoolDir=$STATE/spool/slurmd
SlurmctldPidFile=$STATE/slurmctld.pid
SlurmdPidFile=$STATE/slurmd.pid
SlurmctldLogFile=$STATE/log/slurmctld.log
SlurmdLogFile=$STATE/log/slurmd.log
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus Sockets=$sockets CoresPerSocket=$cores ThreadsPerCore=$threads RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF

# munge: the package made the key; the daemons are not started for us (policy-rc.d).
if ! pgrep -x munged >/dev/null; then
    mkdir -p /run/munge && chown munge:munge /run/munge
    runuser -u munge -- munged
fi
pid_alive() { [ -f "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }
pid_alive "$STATE/slurmctld.pid" || slurmctld -i
pid_alive "$STATE/slurmd.pid" || slurmd

for _ in $(seq 1 60); do
    if sinfo -h -o '%t' 2>/dev/null | grep -qE '^(idle|mix|alloc)'; then
        say "up: $(sinfo -h -o '%N %t %c CPUs' | head -1)"
        exit 0
    fi
    sleep 0.5
done
say "the node did not become idle within 30 s:"
sinfo 2>&1 || true
tail -n 20 "$STATE/log/slurmctld.log" "$STATE/log/slurmd.log" 2>&1 || true
exit 1
