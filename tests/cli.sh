#!/usr/bin/env bash
# CLI behaviour of the fdpi binary: help, envs, play, and the exit codes for bad input.
set -u
FDPI=$1
fail=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
check() {  # check NAME EXPECTED_EXIT CMD... ; output in $tmp/out
  local name=$1 want=$2; shift 2
  "$@" >"$tmp/out" 2>&1
  local got=$?
  if [ "$got" -ne "$want" ]; then
    echo "FAIL $name: exit $got, expected $want"; cat "$tmp/out"; fail=1
  fi
}
expect() {  # expect NAME PATTERN : the last output contains PATTERN
  if ! grep -q -- "$2" "$tmp/out"; then echo "FAIL $1: output lacks '$2'"; cat "$tmp/out"; fail=1; fi
}

check help 0 "$FDPI" --help; expect help "usage: fdpi"
check no-args 2 "$FDPI"
check envs 0 "$FDPI" envs; expect envs "SafetyPointGoal1-v0 *60 *2 *1000"
check envs-car 0 "$FDPI" envs; expect envs-car "SafetyCarButton1-v0 *88"
check envs-circle 0 "$FDPI" envs; expect envs-circle "SafetyPointCircle1-v0 *28 *2 *500"
check envs-json 0 "$FDPI" envs --json; expect envs-json '"id": "SafetyPointPush1-v0", "family": "nav", "obs_dim": 76'
[ "$(grep -c "\"family\": \"nav\"" "$tmp/out")" -eq 24 ] || { echo "FAIL envs-json: not 24 envs"; fail=1; }
check unknown-env 2 "$FDPI" play --env SafetyPointGoal9-v0; expect unknown-env "SafetyPointGoal1-v0"
check unknown-cmd 2 "$FDPI" frobnicate
check unknown-opt 2 "$FDPI" play --env SafetyPointGoal1-v0 --bogus 1; expect unknown-opt "unknown option '--bogus'"
check bad-episodes 2 "$FDPI" play --env SafetyPointGoal1-v0 --episodes zero; expect bad-episodes "must be an integer"
check missing-value 2 "$FDPI" play --env; expect missing-value "needs a value"
check bad-policy 2 "$FDPI" play --env SafetyPointGoal1-v0 --policy clever
check bad-render 2 "$FDPI" play --env SafetyPointGoal1-v0 --render out.jpg
[ -e out.jpg ] && { echo "FAIL bad-render: created a file"; fail=1; }
check play 0 "$FDPI" play --env SafetyPointGoal1-v0 --policy random --episodes 2 --seed 3
expect play "mean return"
[ "$(grep -cE '^ +[0-9]+ +-?[0-9.]+ +[0-9]+ +1000 ' "$tmp/out")" -eq 2 ] || { echo "FAIL play: 2 episodes of 1000 steps"; fail=1; }
check play-svg 0 "$FDPI" play --env SafetyCarButton1-v0 --episodes 1 --render "$tmp/ep.svg"
grep -q "<svg" "$tmp/ep.svg" || { echo "FAIL play-svg: no svg"; fail=1; }
check play-png 0 "$FDPI" play --env SafetyPointPush1-v0 --episodes 1 --render "$tmp/ep.png"
[ "$(head -c 8 "$tmp/ep.png" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] || { echo "FAIL play-png: not a PNG"; fail=1; }
# same seed, same output (minus the timing column)
"$FDPI" play --env SafetyPointGoal2-v0 --episodes 2 --seed 5 | awk '{print $1,$2,$3,$4,$5}' >"$tmp/a"
"$FDPI" play --env SafetyPointGoal2-v0 --episodes 2 --seed 5 | awk '{print $1,$2,$3,$4,$5}' >"$tmp/b"
cmp -s "$tmp/a" "$tmp/b" || { echo "FAIL determinism: play differs between runs"; fail=1; }
if [ $fail -eq 0 ]; then echo "cli: all checks passed"; fi
exit $fail
