#!/usr/bin/env bash
# bench_update's UpdateOnTrial: FDPI_BENCH_TRIAL names a trial folder whose state checkpoint
# the benchmark times the update on; folders it cannot use are refused with exit 2.
set -u
FDPI=$1
BENCH=$2
fail=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
small="--set hidden=16 --set batch=32 --set warmup=200 --set eval_every=400 --set eval_episodes=1 --set buffer=5000"
run() {  # run NAME EXPECTED_EXIT TRIAL_DIR BENCH_ARGS... ; output in $tmp/out
  local name=$1 want=$2 dir=$3; shift 3
  FDPI_BENCH_TRIAL=$dir "$BENCH" "$@" >"$tmp/out" 2>&1
  local got=$?
  if [ "$got" -ne "$want" ]; then echo "FAIL $name: exit $got, expected $want"; cat "$tmp/out"; fail=1; fi
}
expect() { if ! grep -qF -- "$2" "$tmp/out"; then echo "FAIL $1: output lacks '$2'"; cat "$tmp/out"; fail=1; fi; }

"$FDPI" run --algo sac-fdpi --env SafetyPointGoal1-v0 --steps 3000 --out "$tmp/fd" $small >/dev/null 2>&1 \
  || { echo "FAIL: the SAC-FDPI trial did not run"; exit 1; }
"$FDPI" run --algo ppo --env SafetyPointGoal1-v0 --steps 4000 --out "$tmp/ppo" --set hidden=16 >/dev/null 2>&1 \
  || { echo "FAIL: the PPO trial did not run"; exit 1; }
# the newest state checkpoint is at 2800 of 3000 (checkpoints at the evaluations)
run on-trial 0 "$tmp/fd" --benchmark_filter=UpdateOnTrial --benchmark_min_time=0.01
expect on-trial "UpdateOnTrial/sac-fdpi/SafetyPointGoal1-v0/at:2800/threads:1"
expect on-trial "updates/s="
# without the variable there is no such row
"$BENCH" --benchmark_list_tests >"$tmp/out" 2>&1
if grep -q UpdateOnTrial "$tmp/out"; then echo "FAIL no-var: UpdateOnTrial listed without FDPI_BENCH_TRIAL"; fail=1; fi
run no-trial 2 "$tmp/nothing-here" --benchmark_list_tests
expect no-trial "holds no trial"
run on-policy 2 "$tmp/ppo" --benchmark_list_tests
expect on-policy "is a ppo trial; this needs SAC-FPI or SAC-FDPI"
mkdir -p "$tmp/nostate" && cp "$tmp/fd/config.json" "$tmp/nostate/"
run no-state 2 "$tmp/nostate" --benchmark_list_tests
expect no-state "holds no state checkpoint"
[ ! -e "$tmp/nostate/state" ] || { echo "FAIL no-state: it wrote into the run folder"; fail=1; }
[ $fail -eq 0 ] && echo "bench_trial: all checks passed"
exit $fail
