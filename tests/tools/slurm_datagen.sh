#!/usr/bin/env bash
# tools/slurm/datagen.sbatch on a real one-node Slurm cluster started here: munged, slurmctld and
# slurmd on localhost with a key, configuration and state of their own in the scratch folder. A
# 4-task job array writes 4 shards (the first attempt of task 1 is killed mid-shard, so its retry
# loop and the redo of the partial shard run for real); the merged shards must equal a
# single-process run of the same range sample by sample, and each shard must be byte-identical to
# the same shard written by one process. Every daemon started here is stopped, also on failure.
#
# Usage: slurm_datagen.sh PIVOT_BINARY SBATCH_SCRIPT SCRATCH_DIR
# Exits 77 (ctest: skipped) where slurm-wlm and munge are not installed and cannot be, or where
# the test does not run as root (slurmd must).
set -uo pipefail
pivot="$(readlink -f "$1")"
script="$(readlink -f "$2")"
dir="$(mkdir -p "$3" && cd "$3" && pwd)"
skip=77

need_all() { command -v munged && command -v mungekey && command -v slurmctld && command -v slurmd &&
  command -v sbatch && command -v squeue && command -v scontrol; } >/dev/null
if ! need_all && [[ $(id -u) -eq 0 ]] && command -v apt-get >/dev/null; then
  echo "installing slurm-wlm and munge"
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends slurm-wlm munge \
    >/dev/null 2>&1 || true
fi
if ! need_all; then
  echo "SKIP: slurm-wlm and munge are not installed (tools/setup.sh --tests installs them)"
  exit $skip
fi
if [[ $(id -u) -ne 0 ]]; then
  echo "SKIP: a one-node Slurm cluster needs root (slurmd runs jobs as their users)"
  exit $skip
fi

rm -rf "$dir"
mkdir -p "$dir"/{munge,state,spool,log,out,single,single-shards}
chmod 700 "$dir/munge"
daemons=()   # pids of every daemon this script started
job=""

stop_all() {
  local rc=$?
  if [[ -n "$job" ]]; then
    scancel "$job" 2>/dev/null
    for _ in $(seq 1 50); do [[ -z "$(squeue -h -j "$job" 2>/dev/null)" ]] && break; sleep 0.2; done
  fi
  # The daemons in the reverse order of their start: slurmd, slurmctld, munged.
  for ((i = ${#daemons[@]} - 1; i >= 0; i--)); do
    local pid="${daemons[i]}"
    kill -TERM "$pid" 2>/dev/null || continue
    for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null
    wait "$pid" 2>/dev/null
  done
  if ((rc != 0)); then
    for f in "$dir"/log/*.log "$dir"/log/task-*.out "$dir"/munge/munged.log; do
      [[ -f "$f" ]] && { echo "--- $f"; tail -n 30 "$f"; }
    done
  fi
  exit "$rc"
}
trap stop_all EXIT
trap 'exit 1' INT TERM

fail() {
  echo "FAIL: $*"
  exit 1
}

# Ports nothing listens on.
free_port() {
  local p
  while :; do
    p=$((20000 + RANDOM % 30000))
    ss -ltnH "sport = :$p" 2>/dev/null | grep -q . || { echo "$p"; return; }
  done
}
ctld_port="$(free_port)"
slurmd_port="$(free_port)"
while [[ "$slurmd_port" == "$ctld_port" ]]; do slurmd_port="$(free_port)"; done

# munge: a key and a socket of our own.
mungekey --create --keyfile "$dir/munge/munge.key" --force >/dev/null 2>&1 ||
  dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
chmod 600 "$dir/munge/munge.key"
munged --foreground --force --key-file "$dir/munge/munge.key" --socket "$dir/munge/socket" \
  --pid-file "$dir/munge/munged.pid" --log-file "$dir/munge/munged.log" \
  --seed-file "$dir/munge/seed" >/dev/null 2>&1 &
daemons+=($!)
for _ in $(seq 1 50); do [[ -S "$dir/munge/socket" ]] && break; sleep 0.1; done
[[ -S "$dir/munge/socket" ]] || fail "munged did not start"

host="$(hostname -s)"
cpus="$(nproc)"
memory="$(slurmd -C 2>/dev/null | grep -o 'RealMemory=[0-9]*' | cut -d= -f2)"
memory="${memory:-1000}"
conf="$dir/slurm.conf"
cat >"$conf" <<CONF
ClusterName=pivottest
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/socket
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
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
MinJobAge=600
KillWait=5
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$conf"

slurmctld -D -c -f "$conf" >/dev/null 2>&1 &
daemons+=($!)
slurmd -D -f "$conf" >/dev/null 2>&1 &
daemons+=($!)
state=""
for _ in $(seq 1 150); do
  state="$(sinfo -h -n "$host" -o %T 2>/dev/null | head -1)"
  [[ "$state" == idle* ]] && break
  sleep 0.2
done
[[ "$state" == idle* ]] || fail "the node did not come up (state '$state')"
echo "slurm: node $host idle with $cpus CPUs (slurmctld port $ctld_port, slurmd $slurmd_port)"

# The pivot the tasks run: the real one, except that array task 1's first attempt is killed once
# its own shard (seeds 23–24, the second of the four below) has bytes on disk, as a node failure
# would kill it. (Waiting for any task's shard raced: task 0's could fill first, and task 1 was
# killed before it had written anything, so its retry had no partial shard to redo.)
wrapper="$dir/pivot-killed-once"
cat >"$wrapper" <<WRAP
#!/usr/bin/env bash
if [[ "\$SLURM_ARRAY_TASK_ID" == 1 && ! -e "$dir/killed-once" ]]; then
  touch "$dir/killed-once"
  "$pivot" "\$@" &
  pid=\$!
  for _ in \$(seq 1 3000); do
    [[ -s "$dir/out/seeds-000000000023-000000000024.mcap.tmp" ]] && break
    sleep 0.01
  done
  kill -KILL "\$pid"
  wait "\$pid"
  exit 137
fi
exec "$pivot" "\$@"
WRAP
chmod +x "$wrapper"

first=21 scenes=8 shard=2 args="--params-per-scene 2"
# The tasks need far less memory than the script's default request; ask for little, so that any
# machine runs two at once.
job="$(sbatch --parsable --array=0-3 --mem-per-cpu=200M --output="$dir/log/task-%a.out" \
  --export="ALL,PIVOT=$wrapper,DATAGEN_OUT=$dir/out,DATAGEN_FIRST_SEED=$first,DATAGEN_SCENES=$scenes,DATAGEN_SHARD_SCENES=$shard,DATAGEN_ARGS=$args,DATAGEN_RETRY_DELAY=0" \
  "$script")" || fail "sbatch refused the job"
echo "slurm: submitted array job $job"
for _ in $(seq 1 900); do
  [[ -z "$(squeue -h -j "$job" 2>/dev/null)" ]] && break
  sleep 0.2
done
[[ -z "$(squeue -h -j "$job" 2>/dev/null)" ]] || fail "the array did not finish in 180 s"
states="$(scontrol -o show job "$job" | grep -o 'JobState=[A-Z_]*' | sort | uniq -c)"
echo "slurm: $states"
completed="$(scontrol -o show job "$job" | grep -c 'JobState=COMPLETED')"
[[ "$completed" == 4 ]] || fail "$completed of 4 array tasks completed"
job=""
grep -q "attempt 2 of 3" "$dir/log/task-1.out" || fail "task 1 was not retried"
grep -q "redone: a partial shard left by a stopped writer" "$dir/log/task-1.out" ||
  fail "task 1's retry did not redo the partial shard"
ls "$dir"/out/*.tmp >/dev/null 2>&1 && fail "a .tmp shard was left behind"
[[ "$(ls "$dir"/out/*.mcap | wc -l)" == 4 ]] || fail "not 4 shards"

# One process, the same range: one shard of all 8 scenes, and the same 4 shards.
"$pivot" datagen --quiet --out "$dir/single" --first-seed $first --scenes $scenes \
  --shard-scenes $scenes $args >/dev/null || fail "single-process run"
"$pivot" datagen --quiet --out "$dir/single-shards" --first-seed $first --scenes $scenes \
  --shard-scenes $shard $args >/dev/null || fail "single-process run in shards"
for f in "$dir"/single-shards/*.mcap; do
  cmp -s "$f" "$dir/out/$(basename "$f")" || fail "$(basename "$f") differs from the one-process shard"
done
"$pivot" log merge "$dir/merged.mcap" "$dir/out" | tee "$dir/merge.txt" || fail "merge"
grep -q "of 4 logs (2 schemas, 2 channels, 0 attachments, 4 metadata)" "$dir/merge.txt" ||
  fail "the merge did not keep one schema and channel per kind and every shard's record"
"$pivot" log validate "$dir/merged.mcap" >/dev/null || fail "the merged log does not validate"
"$pivot" log cat "$dir/merged.mcap" --topic /train/sample >"$dir/merged.txt" || fail "cat merged"
"$pivot" log cat "$dir"/single/*.mcap --topic /train/sample >"$dir/single.txt" || fail "cat single"
n="$(wc -l <"$dir/single.txt")"
((n > 0)) || fail "the single-process run wrote no samples"
cmp -s "$dir/merged.txt" "$dir/single.txt" || {
  diff "$dir/merged.txt" "$dir/single.txt" | head -5
  fail "the merged dataset differs from the single-process run"
}
echo "slurm_datagen_ok: 4 array tasks (one retried after a kill), $n samples equal to one process's"
