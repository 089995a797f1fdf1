#!/usr/bin/env bash
# Durable trials through the CLI, one algorithm of each trainer family:
#  - kill -9 at several random instants (checkpoints are written at every safe point, so
#    most kills land inside a checkpoint or replay-log write), resume each time, and compare
#    the final progress rows (all but the Time/* columns) and parameters with an
#    uninterrupted run, byte for byte;
#  - SIGTERM: exit 143 within a few seconds, status "interrupted", then the same comparison;
#  - a truncated newest checkpoint: the previous one is used, with a message.
# usage: tests/resume.sh path/to/fdpi [seed for the kill instants] [part]
# part: sac-fdpi, ppo-lag, fcsrl (one family each), other (a trial moved without its replay
# log, a busy trial, another numeric platform, --threads refusals), or all (the default);
# ctest runs the four parts side by side (most of their time is spent in fsync)
set -uo pipefail
F=$1
SEED=${2:-$$}
PART=${3:-all}
case "$PART" in sac-fdpi|ppo-lag|fcsrl|other|all) ;; *) echo "usage: $0 FDPI [SEED] [sac-fdpi|ppo-lag|fcsrl|other|all]" >&2; exit 2 ;; esac
want() { [ "$PART" = all ] || [ "$PART" = "$1" ]; }
RANDOM=$SEED
echo "kill instants drawn with seed $SEED (part $PART)"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0

# progress.csv without the wall-clock columns
rows() { awk -F, 'NR==1{for(i=1;i<=NF;i++) keep[i]=($i !~ /^Time\//)} {s=""; for(i=1;i<=NF;i++) if(keep[i]) s=s $i ","; print s}' "$1"; }

compare() {  # compare <name> <full dir> <resumed dir>
  if ! diff <(rows "$2/progress.csv") <(rows "$3/progress.csv") >/dev/null; then
    echo "FAIL $1: progress rows differ after resume"; fail=1
  elif ! cmp -s "$2/checkpoint.bin" "$3/checkpoint.bin"; then
    echo "FAIL $1: final parameters differ after resume"; fail=1
  elif ! grep -q '"finished"' "$3/status.json"; then
    echo "FAIL $1: resumed trial not finished"; fail=1
  else
    echo "ok   $1: $(($(wc -l < "$3/progress.csv") - 1)) rows and the parameters identical"
  fi
}

family() {  # family <name> <resume-after-SIGTERM option> <fdpi run arguments...>
  local name=$1 term_opt=$2; shift 2
  local full=$tmp/$name-full part=$tmp/$name-part term=$tmp/$name-term
  local t0 t1 ms
  t0=$(date +%s%N)
  "$F" run "$@" --out "$full" >/dev/null 2>&1 || { echo "FAIL $name: uninterrupted run"; fail=1; return; }
  t1=$(date +%s%N)
  ms=$(( (t1 - t0) / 1000000 ))
  echo "     $name: uninterrupted run ${ms} ms"
  # kill -9 three times at random instants, resuming in between
  "$F" run "$@" --out "$part" >/dev/null 2>&1 &
  local pid=$! k
  for k in 1 2 3; do
    local d=$(( ms / 10 + RANDOM % (ms / 3 + 1) ))
    sleep "$(awk -v d="$d" 'BEGIN{printf "%.3f", d/1000}')"
    local killed=0
    if kill -0 $pid 2>/dev/null; then
      kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
      # 137: killed; anything else: it ended on its own just before the kill
      [ $? -eq 137 ] && killed=1
      echo "     $name: kill -9 after ${d} ms ($(grep -o '"status": "[a-z]*"' "$part/status.json"))"
    else
      wait $pid 2>/dev/null
      echo "     $name: finished before the kill at ${d} ms"
    fi
    [ "$k" = 2 ] && [ -f "$part/state/checkpoint.bin" ] && [ -f "$part/state/checkpoint.prev.bin" ] && {
      truncate -s -7 "$part/state/checkpoint.bin"; echo "     $name: newest checkpoint truncated by 7 bytes"; }
    # a killed trial shows as interrupted
    if [ $killed = 1 ] && ! "$F" status "$part" | grep -q interrupted; then
      echo "FAIL $name: killed trial not shown as interrupted"; "$F" status "$part"; fail=1
    fi
    "$F" run --resume "$part" >"$tmp/$name-resume$k.log" 2>&1 &
    pid=$!
  done
  wait $pid || { echo "FAIL $name: last resume exited $?"; cat "$tmp/$name-resume3.log"; fail=1; }
  if [ -f "$tmp/$name-resume3.log" ] && grep -q "damaged" "$tmp"/$name-resume*.log; then
    echo "     $name: the damaged checkpoint was reported and the previous one used"
  fi
  compare "$name kill -9" "$full" "$part"
  # SIGTERM: a checkpoint, exit 143, status interrupted, promptly
  "$F" run "$@" --out "$term" >/dev/null 2>&1 &
  pid=$!
  sleep "$(awk -v d="$ms" 'BEGIN{printf "%.3f", d/3000}')"
  local ts te rc
  ts=$(date +%s%N)
  kill -TERM $pid; wait $pid; rc=$?
  te=$(date +%s%N)
  if [ $rc -ne 143 ]; then echo "FAIL $name: SIGTERM exit code $rc (expected 143)"; fail=1; fi
  grep -q '"interrupted"' "$term/status.json" || { echo "FAIL $name: status after SIGTERM is not interrupted"; fail=1; }
  echo "     $name: SIGTERM -> exit $rc after $(( (te - ts) / 1000000 )) ms"
  # the resume may take another thread count (--threads 2): the rows must not change
  "$F" run --resume "$term" $term_opt >/dev/null 2>&1 || { echo "FAIL $name: resume $term_opt after SIGTERM"; fail=1; }
  if [ -n "$term_opt" ] && ! tail -1 "$term/resumes.log" | grep -q "threads 2 (config.json: 1)"; then
    echo "FAIL $name: resumes.log does not record the thread change: $(tail -1 "$term/resumes.log")"; fail=1
  fi
  compare "$name SIGTERM${term_opt:+, resumed with $term_opt}" "$full" "$term"
  # resuming a finished trial does nothing; a running one is refused
  "$F" run --resume "$term" | grep -q "already finished" || { echo "FAIL $name: resume of a finished trial"; fail=1; }
}

CK="--set checkpoint_every=0.001"  # a checkpoint at every safe point
SF="--algo sac-fdpi --env SafetyPointGoal1-v0 --steps 4000 --seed 4 --set warmup=1000 --set eval_every=1000 \
  --set eval_episodes=1 --set hidden=32 --set batch=64 --set buffer=4000 --set dual_threshold=-1 $CK"
PL="--algo ppo-lag --env SafetyPointGoal1-v0 --steps 80000 --seed 4 --set steps_per_epoch=1000 --set hidden=16 \
  --set update_iters=4 $CK"
# shellcheck disable=SC2086
want sac-fdpi && family sac-fdpi "--threads 2" $SF
# shellcheck disable=SC2086
want ppo-lag && family ppo-lag "" $PL
want fcsrl && family fcsrl "--threads 2" --algo fcsrl --env SafetyPointCircle1-v0 --steps 16000 --seed 4 --set hidden=32 \
  --set z_dim=16 --set batch=32 --set buckets=15 --set num_envs=4 --set warmup_episodes=2 --set collect_per_step=8 \
  --set eval_every=1000 --set eval_episodes=1 $CK
if ! want other; then
  [ $fail -eq 0 ] && echo "resume ($PART): all checks passed"
  exit $fail
fi
if [ "$PART" = other ]; then  # the finished trials the checks below start from
  # shellcheck disable=SC2086
  "$F" run $SF --out "$tmp/sac-fdpi-full" >/dev/null 2>&1 || { echo "FAIL other: sac-fdpi run"; exit 1; }
  cp -r "$tmp/sac-fdpi-full" "$tmp/sac-fdpi-term"
  # shellcheck disable=SC2086
  "$F" run $PL --out "$tmp/ppo-lag-term" >/dev/null 2>&1 || { echo "FAIL other: ppo-lag run"; exit 1; }
fi

# a trial moved without its replay log (state/ holds only the checkpoints and replay.actions):
# the resume rebuilds the replay by re-simulating the envs, and the rows do not change
"$F" run $SF --out "$tmp/moved" >/dev/null 2>&1 &
pid=$!
for _ in $(seq 600); do [ "$( { wc -l < "$tmp/moved/progress.csv"; } 2>/dev/null || echo 0)" -ge 4 ] && break; sleep 0.1; done
kill -TERM $pid; wait $pid 2>/dev/null
ls "$tmp/moved/state/"replay.*.log >/dev/null 2>&1 || { echo "FAIL moved: no replay log to drop"; fail=1; }
rm -f "$tmp/moved/state/"replay.*.log
# progress.csv shorter than the checkpoint counts (copied before it): refused, nothing changed
cp "$tmp/moved/progress.csv" "$tmp/moved-progress.csv"
truncate -s 100 "$tmp/moved/progress.csv"
before=$(ls "$tmp/moved/state"; md5sum "$tmp/moved/state/"*)
out=$("$F" run --resume "$tmp/moved" 2>&1); rc=$?
if [ $rc -eq 0 ] || ! echo "$out" | grep -q "rows the trial had written are missing" ||
   [ "$before" != "$(ls "$tmp/moved/state"; md5sum "$tmp/moved/state/"*)" ]; then
  echo "FAIL moved: a short progress.csv gave exit $rc: $out"; fail=1
else
  echo "ok   a progress.csv shorter than the checkpoint's count refused (exit $rc), state/ unchanged"
fi
cp "$tmp/moved-progress.csv" "$tmp/moved/progress.csv"
if ! "$F" run --resume "$tmp/moved" >"$tmp/moved-resume.log" 2>&1; then
  echo "FAIL moved: resume without the replay log: $(cat "$tmp/moved-resume.log")"; fail=1
elif ! grep -q "rebuilt by re-simulating the envs" "$tmp/moved-resume.log" ||
     ! grep -q "^  replay: .*rebuilt by re-simulating" "$tmp/moved/resumes.log"; then
  echo "FAIL moved: the rebuild is not reported: $(cat "$tmp/moved-resume.log")"; fail=1
else
  echo "     moved: $(grep -o "the replay's [0-9]* writes were rebuilt" "$tmp/moved-resume.log")"
  compare "sac-fdpi moved without its replay log" "$tmp/sac-fdpi-full" "$tmp/moved"
fi

# a second process on a running trial is refused
"$F" run --algo sac --env Pendulum-v1 --steps 200000 --out "$tmp/busy" >/dev/null 2>&1 &
pid=$!
sleep 1
out=$("$F" run --resume "$tmp/busy" 2>&1); rc=$?
kill -TERM $pid; wait $pid 2>/dev/null
if [ $rc -ne 2 ] || ! echo "$out" | grep -q "still running"; then echo "FAIL busy: resume of a running trial gave $rc: $out"; fail=1; fi

# a trial resumed on another numeric platform (another CPU kind: other kernels, other rounding)
# says so on stderr and in resumes.log, as for another commit
sed -i 's/"platform": "[^"]*"/"platform": "gcc-0.0.0 other-cpu"/' "$tmp/busy/config.json"
"$F" run --resume "$tmp/busy" >"$tmp/busy-resume.log" 2>&1 &
pid=$!
sleep 1
kill -TERM $pid; wait $pid 2>/dev/null
if ! grep -q "started on the numeric platform 'gcc-0.0.0 other-cpu' and is resumed on" "$tmp/busy-resume.log"; then
  echo "FAIL platform: no warning on resume: $(cat "$tmp/busy-resume.log")"; fail=1
elif ! tail -1 "$tmp/busy/resumes.log" | grep -q "(differs from the first, 'gcc-0.0.0 other-cpu')"; then
  echo "FAIL platform: resumes.log does not record it: $(tail -1 "$tmp/busy/resumes.log")"; fail=1
else
  echo "ok   resume on another numeric platform: warned and recorded"
fi

# --threads: only with --resume, an integer >= 1, only for an algorithm with a threads setting;
# each refusal exits 2 and leaves the trial's files as they were
refuse() {  # refuse <what> <expected message part> <fdpi run arguments...>
  local what=$1 msg=$2; shift 2
  local before after out rc
  before=$(cat "$tmp"/ppo-lag-term/resumes.log "$tmp"/ppo-lag-term/status.json "$tmp"/sac-fdpi-term/resumes.log | md5sum)
  out=$("$F" run "$@" 2>&1); rc=$?
  after=$(cat "$tmp"/ppo-lag-term/resumes.log "$tmp"/ppo-lag-term/status.json "$tmp"/sac-fdpi-term/resumes.log | md5sum)
  if [ $rc -ne 2 ] || ! echo "$out" | grep -q -- "$msg" || [ "$before" != "$after" ]; then
    echo "FAIL $what: exit $rc, files changed: $([ "$before" != "$after" ] && echo yes || echo no), said: $out"; fail=1
  else
    echo "ok   $what refused: $out"
  fi
}
# (the sac-fdpi trial is finished, so only its argument check can refuse it before "already finished")
refuse "--threads 0" "must be an integer in \[1, 256\]" --resume "$tmp/sac-fdpi-term" --threads 0
refuse "--threads x" "must be an integer in \[1, 256\]" --resume "$tmp/sac-fdpi-term" --threads x
refuse "--threads on ppo-lag" "has no threads setting" --resume "$tmp/ppo-lag-term" --threads 2
refuse "--threads without --resume" "goes with --resume only" --algo sac --env Pendulum-v1 --threads 2 \
  --out "$tmp/no-such-run"
[ -e "$tmp/no-such-run" ] && { echo "FAIL --threads without --resume created $tmp/no-such-run"; fail=1; }

[ $fail -eq 0 ] && echo "resume ($PART): all checks passed"
exit $fail
