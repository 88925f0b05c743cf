#!/bin/bash
# Starts (or stops) a single-node Slurm on this machine, for testing `babble plan --format slurm`
# with a real sbatch (crates/babble/tests/cli_plan_reduce.rs, `BABBLE_TEST_SLURM=1`).
#
#   sudo apt-get install -y slurm-wlm munge   # Debian/Ubuntu packages
#   sudo tools/slurm-local.sh start           # munged, slurmctld, slurmd; waits until idle
#   sudo tools/slurm-local.sh stop
#
# Everything lives under $SLURM_LOCAL_DIR (default /tmp/babble-slurm): config, state, spool,
# logs, pid files. The node is this host with all its CPUs and 90 % of its memory; no cgroups
# (proctrack/linuxproc, task/none), so it also runs in containers without systemd.
set -euo pipefail

dir=${SLURM_LOCAL_DIR:-/tmp/babble-slurm}
host=$(hostname -s)
conf=$dir/slurm.conf

stop() {
    for name in slurmd slurmctld munged; do
        if [ -f "$dir/$name.pid" ]; then
            kill "$(cat "$dir/$name.pid")" 2>/dev/null || true
            rm -f "$dir/$name.pid"
        fi
    done
}

start() {
    mkdir -p "$dir"/{state,spool,log,munge}
    chmod 700 "$dir/munge"
    if [ ! -f "$dir/munge/munge.key" ]; then
        dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
        chmod 400 "$dir/munge/munge.key"
    fi
    munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
        --pid-file="$dir/munged.pid" --log-file="$dir/log/munged.log" --seed-file="$dir/munge/seed"
    cpus=$(nproc)
    mem_mb=$(awk '/MemTotal/ { printf "%d", $2 / 1024 * 0.9 }' /proc/meminfo)
    cat > "$conf" <<EOF
ClusterName=babble-local
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
MpiDefault=none
NodeName=$host CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
    export SLURM_CONF=$conf
    slurmctld -f "$conf"
    slurmd -f "$conf"
    for _ in $(seq 60); do
        if sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then
            echo "slurm is up: export SLURM_CONF=$conf"
            return 0
        fi
        sleep 1
    done
    echo "slurm did not come up; see $dir/log/" >&2
    sinfo >&2 || true
    return 1
}

case ${1:-start} in
    start) stop; start ;;
    stop) stop ;;
    *) echo "usage: $0 [start|stop]" >&2; exit 2 ;;
esac
