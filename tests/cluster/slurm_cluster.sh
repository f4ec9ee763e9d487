#!/usr/bin/env bash
# A single-node Slurm cluster for tests, from Debian 12's slurm-wlm and munge packages:
# slurmctld + slurmd as root, slurm.conf passed through SLURM_CONF, logs in one folder (state and
# spool in a short /tmp/pnslurm.* folder beside it: socket paths are limited to 108 bytes). No
# systemd, no cgroups, no slurmdbd (so no sacct: read job states with scontrol).
#
#   tests/cluster/slurm_cluster.sh start DIR [CPUS]   # writes DIR/slurm.conf, starts the daemons,
#                                                     # waits until the node is idle
#   tests/cluster/slurm_cluster.sh stop DIR           # stops the daemons started in DIR
#   tests/cluster/slurm_cluster.sh available          # exit 0 when the packages are installed
#
# After `start`, run Slurm commands with SLURM_CONF=DIR/slurm.conf. Ports 6817 (slurmctld) and
# 6818 (slurmd) must be free: `start` fails with a message naming the port otherwise.
set -euo pipefail

cmd="${1:-}"
dir="${2:-}"

have_slurm() {
  command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v sbatch >/dev/null &&
    command -v munged >/dev/null
}

port_busy() { ss -ltn 2>/dev/null | awk '{print $4}' | grep -q ":$1\$"; }

start_munge() {
  # munged runs as the munge user with its default socket (the one auth/munge talks to).
  if [[ -S /run/munge/munge.socket.2 ]] && munge -n >/dev/null 2>&1; then return 0; fi
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  chown munge:munge /run/munge /var/log/munge /var/lib/munge
  chmod 0755 /run/munge
  if [[ ! -s /etc/munge/munge.key ]]; then
    mkdir -p /etc/munge
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=128 status=none
    chown munge:munge /etc/munge/munge.key
    chmod 0400 /etc/munge/munge.key
  fi
  runuser -u munge -- /usr/sbin/munged
  for _ in $(seq 50); do munge -n >/dev/null 2>&1 && return 0; sleep 0.1; done
  echo "slurm_cluster: munged did not start" >&2
  return 1
}

case "$cmd" in
  available)
    have_slurm
    ;;
  start)
    [[ -n "$dir" ]] || { echo "usage: $0 start DIR [CPUS]" >&2; exit 2; }
    have_slurm || { echo "slurm_cluster: slurm-wlm / munge not installed (scripts/setup-deps)" >&2; exit 1; }
    cpus="${3:-$(nproc)}"
    for port in 6817 6818; do
      if port_busy "$port"; then
        echo "slurm_cluster: port $port is in use (another slurmctld/slurmd?)" >&2
        exit 1
      fi
    done
    mkdir -p "$dir/log"
    dir="$(cd "$dir" && pwd)"
    # slurmd's step sockets live in the spool folder and a Unix socket path has at most 108
    # bytes: state and spool go to a short folder of their own, removed by `stop`.
    short="$(mktemp -d /tmp/pnslurm.XXXXXX)"
    mkdir -p "$short/state" "$short/spool"
    echo "$short" > "$dir/short_dir"
    mem_mb=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 * 9 / 10 ))
    cat > "$dir/slurm.conf" <<CONF
ClusterName=plantnerf-test
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
SlurmctldPort=6817
SlurmdPort=6818
StateSaveLocation=$short/state
SlurmdSpoolDir=$short/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
DependencyParameters=kill_invalid_depend
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
MinJobAge=3600
KillWait=10
NodeName=node1 NodeHostname=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=debug Nodes=node1 Default=YES MaxTime=INFINITE State=UP
CONF
    start_munge
    export SLURM_CONF="$dir/slurm.conf"
    slurmctld -i
    slurmd -N node1
    for _ in $(seq 120); do
      state=$(sinfo -h -N -o %T 2>/dev/null || true)
      if [[ "$state" == idle* ]]; then echo "slurm_cluster: up in $dir ($cpus CPUs)"; exit 0; fi
      sleep 0.5
    done
    echo "slurm_cluster: node not idle after 60 s (state '${state:-none}'); logs in $dir/log" >&2
    exit 1
    ;;
  stop)
    [[ -n "$dir" ]] || { echo "usage: $0 stop DIR" >&2; exit 2; }
    for daemon in slurmd slurmctld; do
      pidfile="$dir/$daemon.pid"
      [[ -s "$pidfile" ]] || continue
      pid=$(cat "$pidfile")
      kill "$pid" 2>/dev/null || true
      for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -9 "$pid" 2>/dev/null || true
    done
    if [[ -s "$dir/short_dir" ]]; then
      short="$(cat "$dir/short_dir")"
      [[ "$short" == /tmp/pnslurm.* ]] && rm -rf "$short"
    fi
    ;;
  *)
    echo "usage: $0 start DIR [CPUS] | stop DIR | available" >&2
    exit 2
    ;;
esac
