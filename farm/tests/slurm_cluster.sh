#!/usr/bin/env bash
# A single-node Slurm cluster on loopback, started and stopped by a test (docs/farm.md).
# Source this file, then:
#   slurm_cluster_start DIR   # munged, slurmctld and slurmd with everything under DIR; exports
#                             # SLURM_CONF; returns non-zero (after printing the daemons' logs)
#                             # if the node is not idle within SLURM_START_TIMEOUT (60) seconds
#   slurm_cluster_stop        # stops the daemons it started (by pid) and keeps DIR's logs
#   slurm_cluster_logs        # prints the tail of every daemon log
# Debian's slurm-wlm 22.05 and munge 0.5 (scripts/debian-packages.txt). Runs as root (CI does):
# SlurmUser=root, no cgroups (proctrack/linuxproc, task/none), no accounting database; job
# completions go to a text file (jobcomp/filetxt) so that a test can read every task's state.
# Robustness: ports are picked free at random and the start is retried on a clash; daemons left
# by an earlier, killed run of the same harness (recorded in $SLURM_CLUSTER_REGISTRY) are
# stopped first, by pid and only if their command line names that run's folder.

SLURM_CLUSTER_REGISTRY=${SLURM_CLUSTER_REGISTRY:-/tmp/dustdome-slurm-harness.pids}
_sc_pids=()

_sc_log() { echo "slurm-harness: $*" >&2; }

# A TCP port no socket on this machine uses (from /proc/net/tcp{,6}: no iproute2 needed), in
# [20000, 60000).
_sc_free_port() {
  local p used
  used=$(awk 'NR > 1 { split($2, a, ":"); print a[2] }' /proc/net/tcp /proc/net/tcp6 2>/dev/null | sort -u)
  for _ in $(seq 1 50); do
    p=$((20000 + RANDOM % 40000))
    if ! grep -qx "$(printf '%04X' "$p")" <<<"$used"; then
      echo "$p"
      return 0
    fi
  done
  return 1
}

# Stops daemons recorded by earlier runs whose command line still names their run folder.
_sc_reap_leftovers() {
  [[ -f $SLURM_CLUSTER_REGISTRY ]] || return 0
  local pid dir
  while read -r pid dir; do
    [[ -n $pid && -n $dir && -r /proc/$pid/cmdline ]] || continue
    if grep -qF -- "$dir" <<<"$(tr '\0' ' ' <"/proc/$pid/cmdline")"; then
      _sc_log "stopping leftover daemon $pid of an earlier run ($dir)"
      kill "$pid" 2>/dev/null || true
    fi
  done <"$SLURM_CLUSTER_REGISTRY"
  sleep 1
  while read -r pid dir; do
    [[ -n $pid && -r /proc/$pid/cmdline ]] || continue
    if grep -qF -- "$dir" <<<"$(tr '\0' ' ' <"/proc/$pid/cmdline")"; then kill -9 "$pid" 2>/dev/null || true; fi
  done <"$SLURM_CLUSTER_REGISTRY"
  rm -f "$SLURM_CLUSTER_REGISTRY"
}

_sc_record() {  # pid
  _sc_pids+=("$1")
  echo "$1 $_sc_dir" >>"$SLURM_CLUSTER_REGISTRY"
}

slurm_cluster_logs() {
  local f
  [[ -z ${_sc_logs_printed:-} ]] || return 0
  _sc_logs_printed=1
  for f in "$_sc_dir"/log/*.log; do
    [[ -f $f ]] || continue
    echo "----- $f (last 40 lines) -----" >&2
    tail -n 40 "$f" >&2
  done
}

slurm_cluster_stop() {
  local pid
  # Jobs still queued or running (a test that failed or timed out) are cancelled first, so that
  # no slurmstepd or task outlives the cluster.
  if ((${#_sc_pids[@]} > 1)) && grep -q . <<<"$(squeue -h -o %i 2>/dev/null)"; then
    scancel --quiet --full --user=root 2>/dev/null || true
    for _ in $(seq 1 25); do
      grep -q . <<<"$(squeue -h -o %i 2>/dev/null)" || break
      sleep 0.2
    done
  fi
  # Reverse order: slurmd, slurmctld, munged.
  for ((i = ${#_sc_pids[@]} - 1; i >= 0; i--)); do
    pid=${_sc_pids[i]}
    kill "$pid" 2>/dev/null || true
  done
  for pid in "${_sc_pids[@]}"; do
    for _ in $(seq 1 50); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.1
    done
    kill -9 "$pid" 2>/dev/null || true
  done
  _sc_pids=()
  if [[ -f $SLURM_CLUSTER_REGISTRY && -n ${_sc_dir:-} ]]; then
    grep -vF -- " $_sc_dir" "$SLURM_CLUSTER_REGISTRY" >"$SLURM_CLUSTER_REGISTRY.new" || true
    mv "$SLURM_CLUSTER_REGISTRY.new" "$SLURM_CLUSTER_REGISTRY"
  fi
}

# Writes slurm.conf for ports $1 (slurmctld) and $2 (slurmd).
_sc_write_conf() {
  local ctld_port=$1 slurmd_port=$2 host cpus mem
  host=$(hostname -s)
  # The node as slurmd sees it (CPUs, sockets, cores, threads, memory), renamed and on loopback.
  local node
  node=$(slurmd -C | head -n 1)
  cpus=$(sed -n 's/.*CPUs=\([0-9]*\).*/\1/p' <<<"$node")
  mem=$(sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' <<<"$node")
  cat >"$SLURM_CONF" <<CONF
# Written by farm/tests/slurm_cluster.sh for one test run; everything lives under $_sc_dir.
ClusterName=dustdome
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$_sc_dir/munge/munge.socket
StateSaveLocation=$_sc_dir/state
SlurmdSpoolDir=$_sc_dir/spool
SlurmctldPidFile=$_sc_dir/run/slurmctld.pid
SlurmdPidFile=$_sc_dir/run/slurmd.pid
SlurmctldLogFile=$_sc_dir/log/slurmctld.log
SlurmdLogFile=$_sc_dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=1
MpiDefault=none
MailProg=/bin/true
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$_sc_dir/log/jobcomp.txt
ReturnToService=2
SlurmdTimeout=30
InactiveLimit=0
MinJobAge=600
KillWait=5
NodeName=ddnode NodeAddr=127.0.0.1 NodeHostname=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=dd Nodes=ddnode Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
CONF
}

# Waits up to $2 seconds for `$1` (a command) to succeed; gives up early when the daemon with
# pid $3 (if given) has exited.
_sc_wait() {
  local what=$1 timeout=$2 pid=${3:-} t=0
  while ((t < timeout * 5)); do
    if eval "$what" >/dev/null 2>&1; then return 0; fi
    if [[ -n $pid ]] && ! kill -0 "$pid" 2>/dev/null; then
      _sc_log "daemon $pid exited"
      return 1
    fi
    sleep 0.2
    t=$((t + 1))
  done
  return 1
}

# One attempt with fresh ports; returns 2 on a port clash (worth retrying), 1 on other failures.
_sc_try_start() {
  local timeout=${SLURM_START_TIMEOUT:-60} ctld_port slurmd_port
  ctld_port=$(_sc_free_port) && slurmd_port=$(_sc_free_port) || return 1
  [[ $ctld_port != "$slurmd_port" ]] || return 2
  rm -rf "$_sc_dir/state" "$_sc_dir/spool" "$_sc_dir/run"
  mkdir -p "$_sc_dir/state" "$_sc_dir/spool" "$_sc_dir/run" "$_sc_dir/log"
  _sc_write_conf "$ctld_port" "$slurmd_port"
  _sc_log "slurmctld on 127.0.0.1:$ctld_port, slurmd on :$slurmd_port (conf $SLURM_CONF)"

  slurmctld -D -i -f "$SLURM_CONF" >>"$_sc_dir/log/slurmctld.stdout.log" 2>&1 &
  _sc_record $!
  if ! _sc_wait "scontrol ping | grep -q UP" "$timeout" $!; then
    grep -qs "Address already in use" "$_sc_dir"/log/slurmctld*.log && return 2
    _sc_log "slurmctld did not answer within ${timeout}s"
    return 1
  fi
  slurmd -D -N ddnode -f "$SLURM_CONF" >>"$_sc_dir/log/slurmd.stdout.log" 2>&1 &
  _sc_record $!
  if ! _sc_wait "sinfo -h -N -n ddnode -o %t | grep -qx idle" "$timeout" $!; then
    grep -qs "Address already in use" "$_sc_dir"/log/slurmd*.log && return 2
    _sc_log "node ddnode not idle within ${timeout}s: $(sinfo -h -N -o '%N %t %E' 2>&1)"
    return 1
  fi
  return 0
}

slurm_cluster_start() {
  _sc_dir=$(realpath -m "$1")
  for tool in munged mungekey munge unmunge slurmctld slurmd sbatch sinfo squeue scontrol; do
    if ! command -v "$tool" >/dev/null; then
      _sc_log "$tool not found: install munge, slurmctld, slurmd, slurm-client (scripts/setup)"
      return 1
    fi
  done
  _sc_reap_leftovers
  mkdir -p "$_sc_dir/munge" "$_sc_dir/log"
  export SLURM_CONF=$_sc_dir/slurm.conf

  # munge: a fresh key, socket, pid and seed files in our folder.
  mungekey --create --keyfile="$_sc_dir/munge/munge.key" --force || return 1
  chmod 0700 "$_sc_dir/munge"
  chmod 0400 "$_sc_dir/munge/munge.key"
  munged --foreground --force --key-file="$_sc_dir/munge/munge.key" \
    --socket="$_sc_dir/munge/munge.socket" --pid-file="$_sc_dir/munge/munged.pid" \
    --seed-file="$_sc_dir/munge/munged.seed" --log-file="$_sc_dir/log/munged.log" \
    >>"$_sc_dir/log/munged.stdout.log" 2>&1 &
  _sc_record $!
  if ! _sc_wait "munge -n -S '$_sc_dir/munge/munge.socket' | unmunge -S '$_sc_dir/munge/munge.socket'" 20 $!; then
    _sc_log "munged did not start"
    slurm_cluster_logs
    return 1
  fi

  local rc
  for attempt in 1 2 3; do
    _sc_try_start
    rc=$?
    ((rc == 0)) && return 0
    if ((rc == 2)); then
      _sc_log "port clash on attempt $attempt; retrying with other ports"
      # Stop slurm daemons of this attempt (keep munged, the first pid).
      local keep=${_sc_pids[0]}
      local others=("${_sc_pids[@]:1}")
      _sc_pids=("${others[@]}")
      slurm_cluster_stop
      _sc_record "$keep"
      continue
    fi
    break
  done
  _sc_log "the cluster did not start; the daemons' logs follow"
  slurm_cluster_logs
  return 1
}
