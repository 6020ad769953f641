#!/usr/bin/env bash
# A real single-node Slurm cluster on this machine, for the tests and demos of
# `skylane eval --executor slurm`. Needs root (it installs packages and runs the daemons).
#
#   scripts/slurm-local.sh start    install slurm-wlm and munge when missing, write the
#                                   configuration, start munged, slurmctld and slurmd, and
#                                   wait until the node accepts jobs; ok when already up
#   scripts/slurm-local.sh stop     cancel the cluster's jobs, then stop only the daemons
#                                   this script started (their pids are kept)
#   scripts/slurm-local.sh status   exit 0 when the cluster is up and its node usable
#
# The configuration has no accounting database (accounting_storage/none), so there is no
# sacct: skylane knows finished cells from their own output files.
# Settings (environment):
#   SKYLANE_SLURM_START_TIMEOUT=60  seconds to wait for the node before giving up
set -euo pipefail

state=/run/skylane-slurm
conf=/etc/slurm/slurm.conf
key=/etc/munge/munge.key
logdir=/var/log/slurm
marker="# Written by skylane scripts/slurm-local.sh; it rewrites this file on start."
start_timeout="${SKYLANE_SLURM_START_TIMEOUT:-60}"
node="$(hostname -s)"

die() { echo "slurm-local: $*" >&2; exit 1; }

# The pid kept for a daemon, printed only while it is alive and still that program: a
# stale pid file after a reboot may name an unrelated process, which must never be killed.
our_pid() {
    local name="$1" pid
    [[ -f "$state/$name.pid" ]] || return 1
    pid="$(cat "$state/$name.pid")"
    [[ "$pid" =~ ^[0-9]+$ && -r "/proc/$pid/comm" ]] || return 1
    [[ "$(cat "/proc/$pid/comm")" == "$name" ]] || return 1
    echo "$pid"
}

install_packages() {
    command -v slurmctld > /dev/null && command -v slurmd > /dev/null \
        && command -v munged > /dev/null && command -v sbatch > /dev/null && return 0
    [[ $(id -u) -eq 0 ]] || die "slurm-wlm and munge are missing; run this script as root to install them"
    echo "slurm-local: installing slurm-wlm and munge"
    # Another process may hold the package lock (a parallel setup): wait for it, not fail.
    local apt=(apt-get -o DPkg::Lock::Timeout=600 -qq)
    DEBIAN_FRONTEND=noninteractive "${apt[@]}" update
    DEBIAN_FRONTEND=noninteractive "${apt[@]}" install -y slurm-wlm munge > /dev/null \
        || die "apt-get install slurm-wlm munge failed"
}

make_key() {
    [[ -s "$key" ]] && return 0
    echo "slurm-local: generating $key"
    mkdir -p "$(dirname "$key")"
    dd if=/dev/urandom of="$key" bs=1024 count=1 status=none
    chown munge:munge "$key"
    chmod 400 "$key"
}

# The node's CPUs and memory as slurmd itself detects them, so the node never registers
# with less than slurm.conf promises (which would drain it).
write_conf() {
    if [[ -f "$conf" ]] && ! grep -qxF "$marker" "$conf"; then
        die "$conf exists and was not written by this script; refusing to overwrite it"
    fi
    local cpus mem
    cpus="$(nproc)"
    mem="$(slurmd -C | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p')"
    [[ -n "$mem" ]] || mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 ))
    mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd "$logdir"
    cat > "$conf" <<EOF
$marker
ClusterName=skylane-local
SlurmctldHost=$node
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
# Cores only, not memory, are consumed: a job without --mem must not take the whole node.
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=$logdir/slurmctld.log
SlurmdLogFile=$logdir/slurmd.log
NodeName=$node CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
}

# Starts a daemon in the foreground of its own session (so the caller's signals do not
# reach it) and keeps its pid.
start_daemon() {
    local name="$1"
    shift
    our_pid "$name" > /dev/null && return 0
    setsid "$@" >> "$logdir/$name.out" 2>&1 < /dev/null &
    echo $! > "$state/$name.pid"
}

node_state() { sinfo -h -N -n "$node" -o %t 2> /dev/null | head -n 1; }

wait_for_node() {
    local deadline=$((SECONDS + start_timeout)) st
    while ((SECONDS < deadline)); do
        st="$(node_state)"
        case "$st" in
            idle* | mix* | alloc*) return 0 ;;
            drain* | down* | inval*)
                scontrol update NodeName="$node" State=RESUME > /dev/null 2>&1 || true ;;
        esac
        for name in munged slurmctld slurmd; do
            our_pid "$name" > /dev/null || { tail -n 20 "$logdir/$name.out" "$logdir/$name.log" 2> /dev/null >&2 || true; die "$name exited during start-up (log in $logdir)"; }
        done
        sleep 0.5
    done
    die "node $node not usable after ${start_timeout} s (state '${st:-none}'; logs in $logdir)"
}

up() { our_pid slurmctld > /dev/null && our_pid slurmd > /dev/null && scontrol ping 2> /dev/null | grep -q UP; }

start() {
    if up && [[ "$(node_state)" =~ ^(idle|mix|alloc) ]]; then
        echo "slurm-local: already running on node $node"
        return 0
    fi
    [[ $(id -u) -eq 0 ]] || die "start needs root: the daemons run as root on this single-node cluster"
    install_packages
    make_key
    write_conf
    mkdir -p "$state" /run/munge "$logdir"
    chown munge:munge /run/munge
    # A munged already running (a system service) is used as it is and never stopped.
    if ! our_pid munged > /dev/null && ! munge -n > /dev/null 2>&1; then
        start_daemon munged munged --foreground --force
        local i
        for ((i = 0; i < 50; i++)); do munge -n > /dev/null 2>&1 && break; sleep 0.1; done
        munge -n > /dev/null 2>&1 || die "munged does not answer (log $logdir/munged.out)"
    fi
    start_daemon slurmctld slurmctld -D
    start_daemon slurmd slurmd -D
    wait_for_node
    echo "slurm-local: running on node $node ($(sinfo -h -N -n "$node" -o '%c CPUs, %m MB'))"
}

stop_pid() {
    local pid="$1" i
    kill -TERM "$pid" 2> /dev/null || true
    for ((i = 0; i < 100; i++)); do kill -0 "$pid" 2> /dev/null || return 0; sleep 0.1; done
    kill -KILL "$pid" 2> /dev/null || true
}

stop() {
    if up; then
        # Jobs would outlive slurmd in their slurmstepd; end them while the cluster can.
        squeue -h -o %A | xargs -r scancel 2> /dev/null || true
    fi
    local name pid
    for name in slurmd slurmctld munged; do
        if pid="$(our_pid "$name")"; then
            stop_pid "$pid"
            echo "slurm-local: stopped $name (pid $pid)"
        fi
        rm -f "$state/$name.pid"
    done
}

status() {
    if up; then
        echo "slurm-local: running on node $node, state $(node_state)"
        [[ "$(node_state)" =~ ^(idle|mix|alloc) ]]
    else
        echo "slurm-local: not running"
        return 1
    fi
}

case "${1:-}" in
    start) start ;;
    stop) stop ;;
    status) status ;;
    *) die "usage: $0 start|stop|status" ;;
esac
