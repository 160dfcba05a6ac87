#!/usr/bin/env bash
# A single-node Slurm on this (Debian) machine, to try the README's job-array recipe
# (README.md#sharding-across-machines) without a cluster. Run it as root:
#
#     sudo scripts/slurm-local.sh          # installs, configures, starts; waits for the node
#     sinfo                                # PARTITION local, the node idle
#
# What it does, step by step:
#   1. installs Debian's Slurm (slurmctld, slurmd, the client commands) and munge, the
#      authentication Slurm uses, if they are missing;
#   2. writes /etc/slurm/slurm.conf: this host is both the controller and the only compute
#      node, with the CPUs and memory `slurmd -C` finds; processes are tracked by
#      proctrack/linuxproc and tasks bound by task/none, so no cgroups are needed (containers
#      often have none to give), and there is no accounting database;
#   3. starts munged, slurmctld and slurmd as plain daemons (no systemd needed);
#   4. waits until `sinfo` shows the node idle.
#
# It leaves an existing /etc/slurm/slurm.conf alone unless that file was written by this
# script (it starts with the line below), and does nothing where Slurm already answers.
# To stop it all: kill the daemons by the pid files /run/slurmctld.pid, /run/slurmd.pid and
# /run/munge/munged.pid.
set -euo pipefail

marker="# written by drmap's scripts/slurm-local.sh"
conf=/etc/slurm/slurm.conf

if [ "$(id -u)" -ne 0 ]; then
  echo "slurm-local.sh: run as root (it installs packages and starts daemons)" >&2
  exit 1
fi

# 1. packages
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null ||
   ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends slurmctld slurmd slurm-client munge >/dev/null
fi

# Already up (a second run, or a machine that has Slurm): nothing to do.
if scontrol ping 2>/dev/null | grep -q 'is UP' &&
   sinfo -h -o '%T' 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then
  echo "slurm-local.sh: Slurm is already running:"
  sinfo
  exit 0
fi

# 2. configuration. The node line is what slurmd itself detects (CPUs, sockets, cores,
# memory); the host is reached at 127.0.0.1 so that no name resolution is needed.
host="$(hostname -s)"
node="$(slurmd -C | head -n 1)"                 # NodeName=HOST CPUs=… RealMemory=…
if [ -e "$conf" ] && ! head -n 1 "$conf" | grep -qF "$marker"; then
  echo "slurm-local.sh: $conf exists and was not written by this script; leaving it alone" >&2
  exit 1
fi
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
cat >"$conf" <<EOF
$marker
ClusterName=local
SlurmctldHost=$host(127.0.0.1)
# The daemons and the jobs run as root here: a local try-out, not a shared cluster.
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
# No cgroups: track processes by their parent pids, bind tasks to nothing.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
# A node that went down (the machine rebooted) comes back by itself.
ReturnToService=2
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF

# 3. daemons. munged runs as its own user, with its key from the package
# (/etc/munge/munge.key, created at install).
mkdir -p /run/munge /var/log/munge /var/lib/munge
chown munge:munge /run/munge /var/log/munge /var/lib/munge
chmod 0755 /run/munge
if ! munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1; then
  runuser -u munge -- /usr/sbin/munged
fi
for _ in $(seq 50); do
  munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1 && break
  sleep 0.2
done
munge -n </dev/null | unmunge >/dev/null   # fails the script if munge does not work

if ! scontrol ping 2>/dev/null | grep -q 'is UP'; then
  slurmctld -c                                # -c: start without old state
fi
if ! { [ -f /run/slurmd.pid ] && kill -0 "$(cat /run/slurmd.pid)" 2>/dev/null; }; then
  slurmd
fi

# 4. wait for the node (a minute at most)
for _ in $(seq 120); do
  state="$(sinfo -h -n "$host" -o '%T' 2>/dev/null || true)"
  case "$state" in
    idle*) break ;;
    down*|drain*) scontrol update NodeName="$host" State=RESUME 2>/dev/null || true ;;
  esac
  sleep 0.5
done
if ! sinfo -h -n "$host" -o '%T' | grep -q '^idle'; then
  echo "slurm-local.sh: the node did not come up idle:" >&2
  sinfo >&2 || true
  tail -n 20 /var/log/slurm/slurmctld.log /var/log/slurm/slurmd.log >&2 || true
  exit 1
fi
echo "slurm-local.sh: Slurm is up on $host:"
sinfo
