# cluster.sh — a one-node Slurm cluster in a folder, for tests/slurm/run.sh (sourced, bash).
#
#   cluster_start WORK   writes WORK/slurm.conf and a munge key, starts munged, slurmctld and
#                        slurmd (as root, in the foreground of background jobs, so their PIDs
#                        are ours) and waits until the node is idle; exports SLURM_CONF
#   cluster_stop         cancels what is left in the queue, stops the three daemons by PID
#
# Everything lives in WORK: the key, the munge socket, state and spool folders, PID and log
# files; free ports are picked at start, so the machine's own Slurm or munge (if any) is left
# alone. The node has the machine's CPUs, consumable one by one (select/cons_tres, CR_CPU), and
# task/affinity binds each job to the CPUs it was given, as production clusters do.

cluster_pids=()

# A TCP port on 127.0.0.1 that nothing listens on.
cluster_free_port() {
  local port
  for _ in $(seq 50); do
    port=$((20000 + RANDOM % 20000))
    if ! (exec 3<> "/dev/tcp/127.0.0.1/$port") 2> /dev/null; then
      echo "$port"
      return
    fi
  done
  echo "cluster.sh: no free port found" >&2
  return 1
}

cluster_write_conf() {  # WORK NODE CPUS
  local work=$1 node=$2 cpus=$3
  cat > "$work/slurm.conf" << EOF
ClusterName=partsim-test
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$(cluster_free_port)
SlurmdPort=$(cluster_free_port)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$work/munge.socket
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/affinity
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
SchedulerParameters=sched_min_interval=0
MpiDefault=none
ReturnToService=2
MinJobAge=3600
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
}

cluster_start() {
  local work=$1 node cpus
  node=$(hostname -s)
  cpus=$(nproc --all)
  mkdir -p "$work/state" "$work/spool"
  chmod 700 "$work"
  mungekey --create --keyfile="$work/munge.key" 2> /dev/null ||
    { dd if=/dev/urandom of="$work/munge.key" bs=128 count=1 status=none && chmod 600 "$work/munge.key"; }
  munged --foreground --force --socket="$work/munge.socket" --key-file="$work/munge.key" \
    --pid-file="$work/munged.pid" --log-file="$work/munged.log" \
    --seed-file="$work/munged.seed" > "$work/munged.out" 2>&1 &
  cluster_pids+=($!)
  cluster_write_conf "$work" "$node" "$cpus"
  export SLURM_CONF=$work/slurm.conf
  for _ in $(seq 50); do [[ -S $work/munge.socket ]] && break; sleep 0.1; done
  slurmctld -D -i -f "$SLURM_CONF" > "$work/slurmctld.out" 2>&1 &
  cluster_pids+=($!)
  slurmd -D -N "$node" -f "$SLURM_CONF" > "$work/slurmd.out" 2>&1 &
  cluster_pids+=($!)
  local state=""
  for _ in $(seq 150); do
    state=$(sinfo -h -n "$node" -o %T 2> /dev/null || true)
    [[ $state == idle ]] && return 0
    sleep 0.2
  done
  echo "cluster.sh: the node did not become idle in 30 s (state '$state'); logs in $work" >&2
  tail -n 5 "$work"/*.log "$work"/*.out >&2 || true
  return 1
}

cluster_stop() {
  if [[ ${#cluster_pids[@]} -gt 0 ]]; then
    squeue -h -o %i 2> /dev/null | xargs -r scancel 2> /dev/null || true
    local i
    for ((i = ${#cluster_pids[@]} - 1; i >= 0; --i)); do  # slurmd, slurmctld, then munged
      kill "${cluster_pids[i]}" 2> /dev/null || true
      wait "${cluster_pids[i]}" 2> /dev/null || true
    done
  fi
  cluster_pids=()
}
