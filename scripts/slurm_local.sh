#!/usr/bin/env bash
# A single-node Slurm on this machine, for testing rigcal's job-array path for real
# (tests/tools/cli_test.cc, Cli.StudyShardsAsSlurmJobArray...; docs/studies.md, "Shards").
#   scripts/slurm_local.sh start DIR   # munged + slurmctld + slurmd, all state and logs in DIR
#   export SLURM_CONF=DIR/slurm.conf   # then sbatch / squeue / sinfo talk to it
#   scripts/slurm_local.sh stop DIR
# Nothing outside DIR is touched: its own munge key and socket, ports chosen free, the node is this
# host at 127.0.0.1 with its cores. Exit status of start: 0 running, 2 Slurm or munge not installed
# (scripts/setup.sh installs them), 3 a daemon did not come up (its log's last lines are printed).
set -uo pipefail
cmd=${1:?usage: slurm_local.sh start|stop DIR}
dir=${2:?usage: slurm_local.sh start|stop DIR}

stop() {
  for name in slurmd slurmctld munged; do
    [ -f "$dir/$name.pid" ] || continue
    pid=$(cat "$dir/$name.pid")
    kill "$pid" 2>/dev/null
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null
    rm -f "$dir/$name.pid"
  done
}

fail() {  # fail STATUS MESSAGE [DAEMON]: the daemon's own log and its stderr's last lines follow
  echo "slurm_local: $2" >&2
  for f in "$dir/log/${3:-none}.log" "$dir/log/${3:-none}.err"; do [ -s "$f" ] && tail -n 15 "$f" >&2; done
  stop
  exit "$1"
}

# Daemons get no terminal and no pipe of the caller's: a test reading this script's output through a
# pipe would otherwise wait for the daemons to end.
daemon() {  # daemon NAME ARGS...
  local name=$1; shift
  "$name" "$@" </dev/null >"$dir/log/$name.err" 2>&1 || fail 3 "$name did not start" "$name"
}

free_port() {  # a TCP port nothing listens on, from the ephemeral-free range 20000-29999
  while :; do
    port=$((20000 + RANDOM % 10000))
    (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null || { echo "$port"; return; }
  done
}

if [ "$cmd" = stop ]; then stop; exit 0; fi
[ "$cmd" = start ] || { echo "usage: slurm_local.sh start|stop DIR" >&2; exit 1; }
for exe in munged slurmctld slurmd sbatch sinfo; do
  command -v "$exe" >/dev/null || PATH=$PATH:/usr/sbin command -v "$exe" >/dev/null ||
    fail 2 "$exe is not installed (scripts/setup.sh --tests installs slurm-wlm and munge)"
done
export PATH=$PATH:/usr/sbin
mkdir -p "$dir"/{state,spool,log} || fail 3 "cannot create $dir"
dir=$(cd "$dir" && pwd)
# munged refuses a socket path over 108 bytes (sun_path); say so instead of its own message.
[ ${#dir} -lt 80 ] || fail 3 "$dir is too long for munge's socket path"

head -c 1024 /dev/urandom >"$dir/munge.key" && chmod 400 "$dir/munge.key"
daemon munged --socket="$dir/munge.sock" --key-file="$dir/munge.key" --pid-file="$dir/munged.pid" \
  --log-file="$dir/log/munged.log" --seed-file="$dir/munge.seed"

user=$(id -un)
host=$(hostname -s)
cat >"$dir/slurm.conf" <<EOF
ClusterName=rigcallocal
SlurmctldHost=$host(127.0.0.1)
AuthType=auth/munge
AuthInfo=socket=$dir/munge.sock
CredType=cred/munge
SlurmUser=$user
SlurmdUser=$user
SlurmctldPort=$(free_port)
SlurmdPort=$(free_port)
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
MpiDefault=none
SchedulerType=sched/builtin
# A job whose dependency is met waits for the main scheduling loop (60 s by default); 1 s here.
SchedulerParameters=sched_interval=1
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=local Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$dir/slurm.conf"
daemon slurmctld
daemon slurmd
for _ in $(seq 100); do
  state=$(sinfo -h -o %t 2>/dev/null)
  [ "$state" = idle ] && { echo "export SLURM_CONF=$dir/slurm.conf"; exit 0; }
  sleep 0.2
done
fail 3 "the node did not become idle within 20 s (sinfo: ${state:-no answer})" slurmd
