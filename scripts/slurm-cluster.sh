#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for CI (needs root and Debian's slurm-wlm
# and munge: `apt-get install slurm-wlm munge`).
#   scripts/slurm-cluster.sh start   # munged, slurmctld, slurmd; waits for the node
#   scripts/slurm-cluster.sh stop    # stops the daemons it started, by their pids
# The pids are kept in target/slurm-cluster/pids; the daemons' logs in /var/log/slurm.
set -euo pipefail
cd "$(dirname "$0")/.."
state=target/slurm-cluster
case "${1:-}" in
start)
  for tool in munged slurmctld slurmd sinfo sbatch; do
    command -v "$tool" > /dev/null || { echo "slurm-cluster: $tool not found (apt-get install slurm-wlm munge)" >&2; exit 1; }
  done
  mkdir -p "$state" /var/spool/slurmctld /var/spool/slurmd /var/log/slurm /run/munge
  chown munge:munge /run/munge
  test -s /etc/munge/munge.key || { echo "slurm-cluster: no /etc/munge/munge.key (the munge package makes it)" >&2; exit 1; }
  sed "s/@HOST@/$(hostname -s)/g" deploy/slurm/ci/slurm.conf.in > /etc/slurm/slurm.conf
  : > "$state/pids"
  runuser -u munge -- munged --pid-file=/run/munge/munged.pid
  for _ in $(seq 50); do test -s /run/munge/munged.pid && break; sleep 0.1; done
  cat /run/munge/munged.pid >> "$state/pids"
  slurmctld
  for _ in $(seq 50); do test -s /run/slurmctld.pid && break; sleep 0.2; done
  cat /run/slurmctld.pid >> "$state/pids"
  slurmd
  for _ in $(seq 50); do test -s /run/slurmd.pid && break; sleep 0.2; done
  cat /run/slurmd.pid >> "$state/pids"
  # the node answers idle within a minute, or the start failed
  for _ in $(seq 60); do
    if sinfo -h -N -o '%T' 2>/dev/null | grep -qx idle; then
      sinfo -N
      exit 0
    fi
    sleep 1
  done
  echo "slurm-cluster: the node did not come up idle in 60 s:" >&2
  sinfo -N >&2 || true
  tail -n 20 /var/log/slurm/slurmctld.log /var/log/slurm/slurmd.log >&2 || true
  exit 1
  ;;
stop)
  test -f "$state/pids" || exit 0
  # slurmd, slurmctld, munged: the reverse order of start
  tac "$state/pids" | while read -r pid; do
    kill "$pid" 2> /dev/null || true
    for _ in $(seq 50); do kill -0 "$pid" 2> /dev/null || break; sleep 0.1; done
  done
  rm -f "$state/pids"
  ;;
*)
  echo "usage: scripts/slurm-cluster.sh start|stop" >&2
  exit 2
  ;;
esac
