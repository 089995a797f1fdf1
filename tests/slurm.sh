#!/usr/bin/env bash
# The suite on a real Slurm (Debian's slurm-wlm and munge): a one-node cluster on this
# machine, started by this script as root; a small campaign (tests/data/slurm-campaign.toml)
# submitted as a job array of 4 shards by `fdpi suite slurm`; one task requeued while one of
# its trials runs; then every trial must have finished exactly once, and the merged store's
# report must equal the same campaign run on one machine, bit for bit (the trials are
# deterministic), as must every trial's progress rows (all but the Time/* columns).
# It stops only the daemons it started, by pid.    Usage: tests/slurm.sh [path/to/fdpi]
set -uo pipefail
SRC=$(cd "$(dirname "$0")/.." && pwd)
F=$(readlink -f "${1:-$SRC/build/fdpi}")
CAMPAIGN="$SRC/tests/data/slurm-campaign.toml"
[ -x "$F" ] || { echo "no fdpi binary at $F (make build first)"; exit 2; }
[ "$(id -u)" -eq 0 ] || { echo "tests/slurm.sh runs the Slurm daemons and so needs root"; exit 2; }

fail=0
say() { echo "FAIL $*"; fail=1; }
step() { echo "== $(date -u +%T) $*"; }

if ! command -v slurmctld > /dev/null || ! command -v munged > /dev/null; then
  step "installing slurm-wlm and munge (Debian)"
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -qq slurm-wlm munge > /dev/null 2>&1 || { apt-get update -qq > /dev/null && apt-get install -y -qq slurm-wlm munge > /dev/null; } ||
    { echo "cannot install slurm-wlm and munge"; exit 2; }
fi

T=$(mktemp -d /tmp/fdpi-slurm-test.XXXXXX)
chmod 755 "$T"
started=()  # pids of the daemons this script started
cleanup() {
  for p in "${started[@]}"; do kill "$p" 2> /dev/null; done
  for p in "${started[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2> /dev/null || break; sleep 0.1; done
    kill -9 "$p" 2> /dev/null
  done
  if [ $fail -eq 0 ]; then rm -rf "$T"; else echo "(kept $T for a look)"; fi
}
trap cleanup EXIT

# munge: the munge user's daemon with the key in munge's default key file
if [ ! -s /etc/munge/munge.key ]; then
  install -d -o munge -g munge -m 0700 /etc/munge
  dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key status=none
  chown munge:munge /etc/munge/munge.key
  chmod 0400 /etc/munge/munge.key
fi
install -d -o munge -g munge -m 0755 /run/munge
install -d -o munge -g munge -m 0700 /var/lib/munge /var/log/munge
if munge -n > /dev/null 2>&1; then
  step "munged already running: used, not stopped"
else
  runuser -u munge -- /usr/sbin/munged --pid-file=/run/munge/fdpi-test-munged.pid || { echo "munged did not start"; exit 2; }
  for _ in $(seq 50); do [ -s /run/munge/fdpi-test-munged.pid ] && break; sleep 0.1; done
  started+=("$(cat /run/munge/fdpi-test-munged.pid)")
  munge -n > /dev/null || { say "munge does not answer"; exit 1; }
fi

# a one-node cluster with 2 CPUs, its state under $T, on ports no other Slurm uses
host=$(hostname -s)
port=$((20000 + RANDOM % 20000))
mkdir -p "$T/state" "$T/spool"
cat > "$T/slurm.conf" << EOF
ClusterName=fdpitest
SlurmctldHost=$host
SlurmUser=root
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
KillWait=60
NodeName=$host CPUs=2 RealMemory=2000 State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$T/slurm.conf"
step "starting slurmctld and slurmd ($SLURM_CONF)"
slurmctld -f "$SLURM_CONF" || { say "slurmctld did not start"; cat "$T/slurmctld.log"; exit 1; }
for _ in $(seq 100); do [ -s "$T/slurmctld.pid" ] && break; sleep 0.1; done
started+=("$(cat "$T/slurmctld.pid")")
slurmd -f "$SLURM_CONF" || { say "slurmd did not start"; cat "$T/slurmd.log"; exit 1; }
for _ in $(seq 100); do [ -s "$T/slurmd.pid" ] && break; sleep 0.1; done
started+=("$(cat "$T/slurmd.pid")")
for _ in $(seq 300); do sinfo -h -N -o %t 2> /dev/null | grep -Eq "^(idle|mix|alloc)" && break; sleep 0.2; done
sinfo -h -N -o "%N %t %c" | grep -Eq "idle|mix|alloc" || { say "the node did not come up"; sinfo; tail -20 "$T/slurmd.log"; exit 1; }
sinfo -N

# the same campaign on one machine, the yardstick
step "the campaign on one machine"
"$F" suite run "$CAMPAIGN" --out "$T/local" --jobs 2 > "$T/local.log" 2>&1 || { say "local campaign"; cat "$T/local.log"; exit 1; }
"$F" report "$T/local" > /dev/null 2>&1 || say "local report"

# the job array
step "fdpi suite slurm"
"$F" suite slurm "$CAMPAIGN" --out "$T/array" --shards 4 --cpus 1 --time 10:00 --partition test | tee "$T/slurm.txt"
script="$T/array/slurm/slurm-test.sbatch"
[ -x "$script" ] || { say "no sbatch script"; exit 1; }
grep -q "^#SBATCH --array=0-3$" "$script" || say "the script is not an array of 4"
grep -q "^#SBATCH --requeue$" "$script" || say "the script does not ask for --requeue"
grep -q "^#SBATCH --signal=B:USR1@" "$script" || say "the script asks for no signal before the time limit"
grep -q "^  sbatch $script$" "$T/slurm.txt" || say "suite slurm printed no sbatch line"
job=$(sbatch --parsable "$script") || { say "sbatch refused the script"; exit 1; }
job=${job%%;*}
step "submitted job array $job"

# both sac-lag trials (one per task) running with a checkpoint written: requeue one task the
# way an admin or a preemption does (scontrol requeue: SIGTERM to the job), and send the other
# the signal Slurm sends before the time limit (SIGUSR1 to the batch shell), after which the
# script checkpoints and requeues itself
declare -A task_of
for _ in $(seq 900); do
  task_of=()
  for d in "$T"/array/sac-lag-*; do
    [ -f "$d/progress.csv" ] && [ "$(wc -l < "$d/progress.csv")" -ge 2 ] || continue
    grep -q '"running"' "$d/status.json" 2> /dev/null || continue
    for k in 0 1 2 3; do grep -q "start  $(basename "$d")" "$T/array/slurm/shard-$k.log" 2> /dev/null && task_of[$d]=$k; done
  done
  [ ${#task_of[@]} -eq 2 ] && break
  sleep 0.1
done
[ ${#task_of[@]} -eq 2 ] || { say "the two sac-lag trials were not seen running at once"; squeue; ls "$T/array"; exit 1; }
set -- "${!task_of[@]}"
vtrial=$1 utrial=$2
victim=${task_of[$vtrial]} usr1=${task_of[$utrial]}
step "scontrol requeue ${job}_$victim while $(basename "$vtrial") runs ($(($(wc -l < "$vtrial/progress.csv") - 1)) rows)"
scontrol requeue "${job}_$victim" || say "scontrol requeue"
step "SIGUSR1 to the batch shell of ${job}_$usr1 (the time-limit warning) while $(basename "$utrial") runs"
# (scancel may report "Job can not be altered now" and retry once the task has requeued itself;
# what counts is what the task's log says below)
timeout 20 scancel --batch --signal=USR1 "${job}_$usr1" 2>&1 | head -1

# wait for the whole array (requeued tasks wait out Slurm's begin-time delay)
for _ in $(seq 1800); do
  [ -z "$(squeue -h -j "$job" 2> /dev/null)" ] && break
  sleep 1
done
[ -z "$(squeue -h -j "$job" 2> /dev/null)" ] || { say "the array did not finish in 30 min"; squeue; }
step "array finished"
for k in 0 1 2 3; do echo "--- shard-$k.log"; cat "$T/array/slurm/shard-$k.log"; done

grep -q "SIGTERM: the trials checkpoint" "$T/array/slurm/shard-$victim.log" || say "task $victim saw no SIGTERM"
grep -q "SIGUSR1: the time limit is near" "$T/array/slurm/shard-$usr1.log" || say "task $usr1 saw no SIGUSR1"
for k in $victim $usr1; do
  grep -q "shard $k/4.*start 1" "$T/array/slurm/shard-$k.log" || say "task $k did not start a second time"
  grep -q "shard $k: fdpi suite run exited 143" "$T/array/slurm/shard-$k.log" || say "task $k's trials were not stopped by SIGTERM"
done
grep -q "^resume" "$vtrial/log.txt" || say "the requeued trial was not resumed from its checkpoint"
grep -q "^resume" "$utrial/log.txt" || say "the trial of the task warned of its time limit was not resumed"
"$F" suite status "$T/array" > "$T/status.txt" || say "suite status"
cat "$T/status.txt"
grep -Eq "^all +18 +0 +0 +0 +0$|^all +6 +0 +0 +0 +0$" "$T/status.txt" || say "suite status: not every trial finished"
"$F" suite merge "$T/array" || say "suite merge"
"$F" report "$T/array" > /dev/null 2>&1 || say "report of the merged store"

# every trial ran once: one fresh start in its log, the same rows as on one machine
rows() { awk -F, 'NR==1{for(i=1;i<=NF;i++) keep[i]=($i !~ /^Time\//)} {s=""; for(i=1;i<=NF;i++) if(keep[i]) s=s $i ","; print s}' "$1"; }
n=0
for d in "$T"/local/*/; do
  name=$(basename "$d")
  [ -f "$d/config.json" ] || continue
  n=$((n + 1))
  a="$T/array/$name"
  [ -f "$a/progress.csv" ] || { say "$name: missing from the array's folder"; continue; }
  diff <(rows "$d/progress.csv") <(rows "$a/progress.csv") > /dev/null || say "$name: rows differ from the one-machine run"
  starts=$(grep -c "^run \|^resume " "$a/log.txt")
  fresh=$(grep -c "^run " "$a/log.txt")
  [ "$fresh" -eq 1 ] || say "$name: started from scratch $fresh times"
  echo "$name: $fresh fresh start, $((starts - fresh)) resumes, rows as on one machine"
done
[ $n -eq 6 ] || say "the one-machine campaign has $n trials, not 6"
for f in table2.csv table2.md normalised.md; do
  cmp -s "$T/local/$f" "$T/array/$f" && echo "merged $f = one-machine $f" || { say "$f differs"; diff "$T/local/$f" "$T/array/$f"; }
done

[ $fail -eq 0 ] && echo "slurm: all checks passed"
exit $fail
