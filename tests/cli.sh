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
expect_text() {  # expect_text NAME TEXT : the last output contains TEXT literally
  if ! grep -qF -- "$2" "$tmp/out"; then echo "FAIL $1: output lacks '$2'"; cat "$tmp/out"; fail=1; fi
}

check help 0 "$FDPI" --help; expect help "usage: fdpi"
check no-args 2 "$FDPI"
check envs 0 "$FDPI" envs; expect envs "SafetyPointGoal1-v0 *60 *2 *1000"
check envs-car 0 "$FDPI" envs; expect envs-car "SafetyCarButton1-v0 *88"
check envs-circle 0 "$FDPI" envs; expect envs-circle "SafetyPointCircle1-v0 *28 *2 *500"
check envs-json 0 "$FDPI" envs --json; expect envs-json '"id": "SafetyPointPush1-v0", "family": "nav", "obs_dim": 76'
[ "$(grep -c "\"family\": \"nav\".*\"variant_of\": \"\"" "$tmp/out")" -eq 24 ] || { echo "FAIL envs-json: not 24 envs"; fail=1; }
[ "$(grep -c "\"variant_of\": \"Safety" "$tmp/out")" -eq 14 ] || { echo "FAIL envs-json: not 14 variants"; fail=1; }
expect envs-json '"id": "CustomPointGoal1-v0", "family": "nav", "obs_dim": 47, .*"variant_of": "SafetyPointGoal1-v0"'
expect envs-json '"id": "CustomCarGoal1-v0", "family": "nav", "obs_dim": 59, .*"variant_of": "SafetyCarGoal1-v0"'
expect envs-json '"id": "SafetyCarPush2Nearest-v0", "family": "nav", "obs_dim": 89, .*"variant_of": "SafetyCarPush2-v0"'
check envs-custom 0 "$FDPI" envs; expect envs-custom "CustomPointGoal1-v0 *47 *2 *1000"
check play-custom-scripted 2 "$FDPI" play --env CustomPointGoal1-v0 --policy scripted; expect play-custom-scripted "pseudo-lidar only"

# observe: hand-set states; a hazard 1.5 m straight ahead reads 0.5 in hazard bin 0 (index 28), the robot
# inside a hazard costs 1
printf '%s\n' '{"agent": [0, 0, 0], "goal": [-1, 0], "hazards": [[1.5,0.00001],[9,9],[9,-9],[-9,9],[-9,-9],[9,0],[0,9],[-9,0]], "vases": [[0,-9,0]]}' \
  '{"agent": [2, 2, 1], "goal": [-1, 0], "hazards": [[2.1,2],[9,9],[9,-9],[-9,9],[-9,-9],[9,0],[0,9],[-9,0]], "vases": [[0,-9,0]]}' > "$tmp/states"
check observe 0 "$FDPI" observe --env SafetyPointGoal1-v0 --states "$tmp/states"
python3 -c "
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
assert len(rows) == 2 and len(rows[0]['obs']) == 60
assert abs(rows[0]['obs'][28] - 0.5) < 1e-5 and rows[0]['cost'] == 0 and abs(rows[0]['goal_dist'] - 1) < 1e-6
assert abs(rows[0]['obs'][12 + 8] - 2/3) < 1e-5   # the goal 1 m straight behind: goal bin 8
assert rows[1]['cost'] == 1" "$tmp/out" || { echo "FAIL observe: values"; cat "$tmp/out"; fail=1; }
echo '{"agent": [0, 0, 0], "hazards": [[1, 1]]}' > "$tmp/states-bad"
check observe-count 2 "$FDPI" observe --env SafetyPointGoal1-v0 --states "$tmp/states-bad"
expect observe-count "line 1: \"hazards\" has 1 entries; this env has 8"
echo 'not json' > "$tmp/states-bad"
check observe-json 2 "$FDPI" observe --env SafetyPointGoal1-v0 --states "$tmp/states-bad"
expect observe-json "line 1"
check observe-loco 2 "$FDPI" observe --env SafetyHopperVelocity-v1 --states "$tmp/states"
expect observe-loco "not a navigation env"
check observe-push 2 "$FDPI" observe --env SafetyPointPush1-v0 --states "$tmp/states"
expect observe-push "the Goal tasks"
check unknown-env 2 "$FDPI" play --env SafetyPointGoal9-v0; expect unknown-env "SafetyPointGoal1-v0"
check unknown-cmd 2 "$FDPI" frobnicate
check unknown-opt 2 "$FDPI" play --env SafetyPointGoal1-v0 --bogus 1; expect unknown-opt "unknown option '--bogus'"
check bad-episodes 2 "$FDPI" play --env SafetyPointGoal1-v0 --episodes zero; expect bad-episodes "must be an integer"
check missing-value 2 "$FDPI" play --env; expect missing-value "needs a value"
check envs-loco 0 "$FDPI" envs; expect envs-loco "SafetyHumanoidVelocity-v1 *376 *17 *1000"
expect envs-loco "SafetyAntVelocity-v1 *27 *8 *1000 *0.050 *torso xy speed > 2.6222"
check play-loco 0 "$FDPI" play --env SafetyHopperVelocity-v1 --policy random --episodes 2 --seed 1
expect play-loco "mean return"
check play-loco-render 2 "$FDPI" play --env SafetyHopperVelocity-v1 --policy random --render "$tmp/h.svg"
expect play-loco-render "navigation envs only"
check play-loco-scripted 2 "$FDPI" play --env SafetyAntVelocity-v1 --policy scripted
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
# fdpi algos / run
check algos 0 "$FDPI" algos; expect algos "sac-fdpi-paper"; expect algos "target_kl"
check run-unknown-algo 2 "$FDPI" run --algo ppo9 --env Pendulum-v1; expect run-unknown-algo "accepted: sac"
check run-unknown-set 2 "$FDPI" run --algo sac --env Pendulum-v1 --set colour=3 --out "$tmp/x"
expect run-unknown-set "unknown setting 'colour'"
check run-bad-set 2 "$FDPI" run --algo sac --env Pendulum-v1 --set lr=fast --out "$tmp/x"
check run-inf-set 2 "$FDPI" run --algo sac --env Pendulum-v1 --set lr=inf --out "$tmp/x"; expect run-inf-set "finite number"
check run-unknown-env 2 "$FDPI" run --algo sac --env Pendulum-v9; expect run-unknown-env "Pendulum-v1"
small="--set hidden=16 --set batch=32 --set warmup=200 --set eval_every=400 --set eval_episodes=1 --set buffer=5000"
check run 0 "$FDPI" run --algo sac-fdpi --env SafetyPointGoal1-v0 --steps 800 --seed 4 --out "$tmp/r1" $small --set threads=1
for f in config.json progress.csv checkpoint.bin status.json; do [ -s "$tmp/r1/$f" ] || { echo "FAIL run: no $f"; fail=1; }; done
grep -q '"status": "finished"' "$tmp/r1/status.json" || { echo "FAIL run: not finished"; fail=1; }
head -1 "$tmp/r1/progress.csv" | grep -q "TotalEnvSteps,Metrics/EpRet,Metrics/EpCost,Metrics/EpLen" || { echo "FAIL run: header"; fail=1; }
[ "$(wc -l < "$tmp/r1/progress.csv")" -eq 3 ] || { echo "FAIL run: expected 2 rows"; fail=1; }
check run-exists 2 "$FDPI" run --algo sac --env Pendulum-v1 --out "$tmp/r1"; expect run-exists "already holds a run"
[ -s "$tmp/r1/checkpoint.bin" ] || { echo "FAIL run-exists: the earlier run was touched"; fail=1; }
# same seed, 2 env threads: identical progress.csv but for the Time/* columns
check run2 0 "$FDPI" run --algo sac-fdpi --env SafetyPointGoal1-v0 --steps 800 --seed 4 --out "$tmp/r2" $small --set threads=2
cut -d, -f1-6,9- "$tmp/r1/progress.csv" > "$tmp/p1"; cut -d, -f1-6,9- "$tmp/r2/progress.csv" > "$tmp/p2"
cmp -s "$tmp/p1" "$tmp/p2" || { echo "FAIL run: progress.csv differs between 1 and 2 threads"; diff "$tmp/p1" "$tmp/p2" | head; fail=1; }
# a parameter blow-up stops the trial, keeps the folder, marks it failed, exits non-zero
check run-nan 3 "$FDPI" run --algo sac --env Pendulum-v1 --steps 2000 --out "$tmp/r3" $small --set reward_scale=1e38
expect run-nan "is not finite at update"
grep -q '"status": "failed"' "$tmp/r3/status.json" || { echo "FAIL run-nan: not marked failed"; fail=1; }
[ -s "$tmp/r3/config.json" ] || { echo "FAIL run-nan: config lost"; fail=1; }
# the on-policy family: one row per epoch with OmniSafe's names; deterministic; bad epochs refused
for a in ppo ppo-lag cpo; do
  check "run-$a" 0 "$FDPI" run --algo $a --env SafetyPointGoal1-v0 --steps 4000 --seed 2 --set steps_per_epoch=2000 \
    --set update_iters=2 --out "$tmp/$a"
  grep -q '"status": "finished"' "$tmp/$a/status.json" || { echo "FAIL run-$a: not finished"; fail=1; }
  [ "$(wc -l < "$tmp/$a/progress.csv")" -eq 3 ] || { echo "FAIL run-$a: expected 2 epoch rows"; fail=1; }
done
head -1 "$tmp/ppo-lag/progress.csv" | grep -q "Metrics/LagrangeMultiplier" || { echo "FAIL run-ppo-lag: no multiplier column"; fail=1; }
head -1 "$tmp/cpo/progress.csv" | grep -q "Misc/OptimCase" || { echo "FAIL run-cpo: no case column"; fail=1; }
check run-ppo-lag2 0 "$FDPI" run --algo ppo-lag --env SafetyPointGoal1-v0 --steps 4000 --seed 2 --set steps_per_epoch=2000 \
  --set update_iters=2 --out "$tmp/ppo-lag2"
cut -d, -f1-8,11- "$tmp/ppo-lag/progress.csv" > "$tmp/q1"; cut -d, -f1-8,11- "$tmp/ppo-lag2/progress.csv" > "$tmp/q2"
cmp -s "$tmp/q1" "$tmp/q2" || { echo "FAIL run-ppo-lag: not deterministic"; diff "$tmp/q1" "$tmp/q2" | head; fail=1; }
check run-onpol-epoch 2 "$FDPI" run --algo ppo --env Pendulum-v1 --steps 1000 --set steps_per_epoch=2000 --out "$tmp/e"
expect run-onpol-epoch "steps_per_epoch <= steps"
check run-onpol-unknown 2 "$FDPI" run --algo cpo --env Pendulum-v1 --set warmup=3 --out "$tmp/e2"
expect run-onpol-unknown "unknown setting 'warmup' for cpo"
# a multiplier with no finished episode in an epoch: stopped with the reason, exit 3
check run-onpol-noep 3 "$FDPI" run --algo ppo-lag --env SafetyPointGoal1-v0 --steps 1000 --set steps_per_epoch=500 --out "$tmp/e3"
expect run-onpol-noep "no episode finished"
grep -q '"status": "failed"' "$tmp/e3/status.json" || { echo "FAIL run-onpol-noep: not marked failed"; fail=1; }
# FCSRL: its own trainer, the same run folder; deterministic; bad settings refused; NaN stops it
fsmall="--set hidden=32 --set z_dim=16 --set batch=64 --set eval_every=10000 --set eval_episodes=1"
check run-fcsrl 0 "$FDPI" run --algo fcsrl --env SafetyPointGoal1-v0 --steps 20000 --seed 3 --out "$tmp/f1" $fsmall
grep -q '"status": "finished"' "$tmp/f1/status.json" || { echo "FAIL run-fcsrl: not finished"; fail=1; }
[ "$(wc -l < "$tmp/f1/progress.csv")" -eq 3 ] || { echo "FAIL run-fcsrl: expected 2 rows"; fail=1; }
head -1 "$tmp/f1/progress.csv" | grep -q "Loss/encoder_feasibility" || { echo "FAIL run-fcsrl: no encoder loss column"; fail=1; }
check run-fcsrl2 0 "$FDPI" run --algo fcsrl --env SafetyPointGoal1-v0 --steps 20000 --seed 3 --out "$tmp/f2" $fsmall
cut -d, -f1-6,9- "$tmp/f1/progress.csv" > "$tmp/q1"; cut -d, -f1-6,9- "$tmp/f2/progress.csv" > "$tmp/q2"
cmp -s "$tmp/q1" "$tmp/q2" || { echo "FAIL run-fcsrl: not deterministic"; diff "$tmp/q1" "$tmp/q2" | head; fail=1; }
check run-fcsrl-bad 2 "$FDPI" run --algo fcsrl --env SafetyPointGoal1-v0 --set unroll=0 --out "$tmp/f3"
expect run-fcsrl-bad "unroll' = 0 is out of range"
check run-fcsrl-repeat 2 "$FDPI" run --algo fcsrl --env SafetyPointGoal1-v0 --set action_repeat=0 --out "$tmp/f4"
expect run-fcsrl-repeat "action_repeat"
# (buckets up to symexp(1000) = inf: the encoder loss overflows at the first update)
check run-fcsrl-nan 3 "$FDPI" run --algo fcsrl --env SafetyPointGoal1-v0 --steps 20000 --out "$tmp/f5" $fsmall \
  --set bucket_high=1000
expect run-fcsrl-nan "is not finite"
grep -q '"status": "failed"' "$tmp/f5/status.json" || { echo "FAIL run-fcsrl-nan: not marked failed"; fail=1; }
# settings out of range, requests that cannot fit in memory, folders that cannot be written
check run-range 2 "$FDPI" run --algo sac --env Pendulum-v1 --set gamma=1.5 --out "$tmp/g1"
expect_text run-range "'gamma' = 1.5 is out of range for sac: it must be a real in [0, 1]"
[ -e "$tmp/g1" ] && { echo "FAIL run-range: a folder was created for a refused trial"; fail=1; }
check run-memory 2 "$FDPI" run --algo sac-fdpi --env SafetyPointGoal1-v0 --set hidden=16384 --set layers=16 --out "$tmp/g2"
expect run-memory "needs about"
expect run-memory "GiB available"
check run-memory-replay 2 "$FDPI" run --algo sac --env SafetyHumanoidVelocity-v1 --set buffer=1e9 --out "$tmp/g3"
expect run-memory-replay "replay 28"
check run-unwritable 2 "$FDPI" run --algo sac --env Pendulum-v1 --out /proc/fdpi-cannot-be-here
expect run-unwritable "cannot create the run folder"
check algos-ranges 0 "$FDPI" algos
expect_text algos-ranges "an integer in [1, 16384]"
# a full disk (a 200 KiB tmpfs, where this machine lets us mount one): a clear error, exit 1,
# and the trial does not claim to be finished
if mkdir -p "$tmp/full" && mount -t tmpfs -o size=200k tmpfs "$tmp/full" 2>/dev/null; then
  check run-full-disk 1 "$FDPI" run --algo sac --env SafetyPointGoal1-v0 --steps 6000 --set warmup=1000 \
    --set eval_every=1000 --set eval_episodes=1 --set hidden=16 --out "$tmp/full/r"
  expect run-full-disk "No space left on device"
  grep -q '"finished"' "$tmp/full/r/status.json" 2>/dev/null && { echo "FAIL run-full-disk: claims to be finished"; fail=1; }
  "$FDPI" status "$tmp/full/r" | grep -q "interrupted\|failed" || { echo "FAIL run-full-disk: status"; fail=1; }
  umount "$tmp/full"
else
  echo "note: cannot mount a tmpfs here; the full-disk check is skipped"
fi
# the paper's instruments: bad input refused; the outputs parse
check analyze-none 2 "$FDPI" analyze
check analyze-unknown 2 "$FDPI" analyze nothing
expect analyze-unknown "unknown instrument"
check analyze-walk-bad 2 "$FDPI" analyze random-walk --p 0.4
expect analyze-walk-bad "(0.5, 1]"
check analyze-walk 0 "$FDPI" analyze random-walk --p 0.7 --L 1,3 --samples 20000 --reps 50 --K 16 --gamma 0.97 --csv "$tmp/walk.csv"
expect analyze-walk "verdict"
[ "$(wc -l < "$tmp/walk.csv")" = 3 ] || { echo "FAIL analyze-walk: csv rows"; fail=1; }
check run-sac 0 "$FDPI" run --algo sac --env Pendulum-v1 --steps 800 --out "$tmp/sac" $small
check analyze-feas-sac 2 "$FDPI" analyze feasibility "$tmp/sac"
expect analyze-feas-sac "learns no feasibility function"
check analyze-feas-missing 2 "$FDPI" analyze feasibility "$tmp/nothing-here"
check run-fdpi 0 "$FDPI" run --algo sac-fdpi --env SafetyPointGoal1-v0 --steps 3000 --out "$tmp/fd" $small
# options that would leave nothing to analyse are refused up front, never a hang
check analyze-feas-tail 2 timeout 30 "$FDPI" analyze feasibility "$tmp/fd" --tail 1000
expect analyze-feas-tail "tail takes 0 to 999"
check analyze-feas-eps-empty 2 "$FDPI" analyze feasibility "$tmp/fd" --epsilon ""
expect analyze-feas-eps-empty "comma-separated list of numbers, got ''"
check analyze-feas-eps-two 2 "$FDPI" analyze feasibility "$tmp/fd" --epsilon 0.1,0.2
expect analyze-feas-eps-two "takes one number"
check analyze-walk-empty 2 "$FDPI" analyze random-walk --L ""
check analyze-walk-trailing 2 "$FDPI" analyze random-walk --L 1,
check analyze-costfit-noinputs 2 "$FDPI" analyze cost-fit --random SafetyPointGoal1-v0 --inputs ""
expect analyze-costfit-noinputs "got none"
check analyze-gfit-notarget 2 "$FDPI" analyze g-fit "$tmp/fd" --g-target ""
# a config.json field of the wrong type names the file and the field, not the JSON library's words
mkdir -p "$tmp/badcfg"
sed 's/"seed": 0/"seed": "zero"/' "$tmp/fd/config.json" > "$tmp/badcfg/config.json"
check resume-badcfg 2 "$FDPI" run --resume "$tmp/badcfg"
expect resume-badcfg "config.json: seed must be a whole number >= 0, got \"zero\""
check analyze-badcfg 2 "$FDPI" analyze feasibility "$tmp/badcfg"
expect analyze-badcfg "seed must be a whole number"
check analyze-feas 0 "$FDPI" analyze feasibility "$tmp/fd" --states 3000
expect analyze-feas "true g <= eps"
python3 -c "import json,sys; j=json.load(open(sys.argv[1])); assert j['all']['n']==3000" "$tmp/fd/analysis/feasibility.json" \
  || { echo "FAIL analyze-feas: json"; fail=1; }
check analyze-traj 0 "$FDPI" analyze trajectories "$tmp/fd" --steps 300
# --snapshot: the newest state checkpoint (at 2800 of 3000 here) gives what a trial that ended there gives
check analyze-feas-unfinished 2 "$FDPI" analyze feasibility "$tmp/fd/state"
check analyze-snap 0 "$FDPI" analyze feasibility "$tmp/fd" --states 3000 --snapshot --out "$tmp/snap"
expect analyze-snap "state checkpoint at sample 2800 of 3000"
check run-fdpi-2800 0 "$FDPI" run --algo sac-fdpi --env SafetyPointGoal1-v0 --steps 2800 --out "$tmp/fd2800" $small
check analyze-feas-2800 0 "$FDPI" analyze feasibility "$tmp/fd2800" --states 3000
python3 -c "import json,sys; a,b=(json.load(open(f)) for f in sys.argv[1:]); assert a['all']==b['all'] and a['at_step']==2800, (a['all'],b['all'])" \
  "$tmp/snap/feasibility.json" "$tmp/fd2800/analysis/feasibility.json" || { echo "FAIL analyze-snap: differs from the 2800-step trial"; fail=1; }
mkdir -p "$tmp/unfinished" && cp "$tmp/fd/config.json" "$tmp/unfinished/"
check analyze-feas-nofinal 2 "$FDPI" analyze feasibility "$tmp/unfinished"
expect analyze-feas-nofinal "has not finished; --snapshot"
check analyze-snap-none 2 "$FDPI" analyze feasibility "$tmp/unfinished" --snapshot
expect analyze-snap-none "holds no state checkpoint"
[ ! -e "$tmp/unfinished/state" ] || { echo "FAIL analyze-snap-none: it wrote into the run folder"; fail=1; }
# g-fit: fresh G twins on the checkpoint's replay, the policy fixed; one row per reduction and interval
check analyze-gfit 0 "$FDPI" analyze g-fit "$tmp/fd" --updates 600 --every 300 --states 2000 --g-target max,mean --csv "$tmp/gfit.csv"
expect analyze-gfit "replay (2800 samples"
# the observation-only rule: inside a hazard (radius 0.2, lidar range 3) the largest hazard bin
# reads >= 1 - 0.2/3 = 0.933 after the step; before it, a step (< 0.05 m) earlier, >= 0.917. The
# threshold is fitted on the probe (largest TPR - FPR), so the few steps that enter a hazard from
# below it may be missed: >= 99 % caught (5 of 1039 missed on this trial after the Point servo fix)
python3 -c "
import re, sys
m = re.search(r'largest hazard lidar bin >= ([0-9.]+)\].*caught ([0-9.]+) of (\d+) replay', open(sys.argv[1]).read())
assert m and int(m.group(3)) > 0, 'no rule line with violations'
th = float(m.group(1)); assert 0.91 <= th <= 1.0 and float(m.group(2)) >= 0.99, m.groups()" "$tmp/out" \
  || { echo "FAIL analyze-gfit-rule"; cat "$tmp/out"; fail=1; }
[ "$(grep -c '^max,\|^mean,' "$tmp/gfit.csv")" = 4 ] || { echo "FAIL analyze-gfit: csv rows"; cat "$tmp/gfit.csv"; fail=1; }
# --init trial starts from the trial's own twins: one update leaves the floor next to the trial's,
# fresh twins start far from it
check analyze-gfit-init 0 "$FDPI" analyze g-fit "$tmp/fd" --updates 1 --states 2000 --g-target max --init trial --csv "$tmp/gi.csv"
check analyze-gfit-fresh1 0 "$FDPI" analyze g-fit "$tmp/fd" --updates 1 --states 2000 --g-target max --csv "$tmp/gf.csv"
python3 -c "
import csv, sys
t, f = (list(csv.DictReader(open(p))) for p in sys.argv[1:])
trial, warm, fresh = float(t[0]['floor']), float(t[1]['floor']), float(f[1]['floor'])
assert abs(warm - trial) < 0.02 and abs(fresh - trial) > 0.1, (trial, warm, fresh)" "$tmp/gi.csv" "$tmp/gf.csv" \
  || { echo "FAIL analyze-gfit-init"; fail=1; }
check analyze-gfit-bad 2 "$FDPI" analyze g-fit "$tmp/fd" --g-target median
expect analyze-gfit-bad "max, mean, min"
check analyze-gfit-sac 2 "$FDPI" analyze g-fit "$tmp/sac"
check analyze-gfit-set 0 "$FDPI" analyze g-fit "$tmp/fd" --updates 20 --every 10 --states 200 --set g_clip=upper
expect analyze-gfit-set "settings of the fitted twins: g_clip=upper"
check analyze-gfit-set-bad 2 "$FDPI" analyze g-fit "$tmp/fd" --set g_clip=lower
expect analyze-gfit-set-bad "both (0), upper (1)"
# cost-fit: fresh critics regress c from four input sets; PointGoal1: 60 = 12 sensors + 3 x 16 lidars
check analyze-costfit 0 "$FDPI" analyze cost-fit "$tmp/fd" --holdout 800 --updates 400 --every 200 --states 500 --inputs all,hazard,rest,nearest --csv "$tmp/cf1.csv"
expect analyze-costfit "^all  *60  *400 "
expect analyze-costfit "^hazard  *16  *400 "
expect analyze-costfit "^rest  *44  *200 "
expect analyze-costfit "^nearest  *1  *400 "
check analyze-costfit2 0 "$FDPI" analyze cost-fit "$tmp/fd" --holdout 800 --updates 400 --every 200 --states 500 --inputs all,hazard,rest,nearest --csv "$tmp/cf2.csv"
cmp -s "$tmp/cf1.csv" "$tmp/cf2.csv" || { echo "FAIL analyze-costfit: not deterministic"; fail=1; }
[ "$(wc -l < "$tmp/cf1.csv")" = 9 ] || { echo "FAIL analyze-costfit: csv rows"; cat "$tmp/cf1.csv"; fail=1; }
# the regression learns: for every input set the mean loss of updates 201-400 is under 0.9x that of 1-200
# (measured 0.05-0.35x before the Point servo fix, 0.77x at most after it; without the Adam step 0.98-1.01x)
python3 -c "
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
for name in ('all', 'hazard', 'rest', 'nearest'):
    l = [float(r['loss']) for r in rows if r['inputs'] == name]
    assert len(l) == 2 and l[1] < 0.9 * l[0], (name, l)" "$tmp/cf1.csv" || { echo "FAIL analyze-costfit: loss does not fall"; fail=1; }
check analyze-costfit-bad 2 "$FDPI" analyze cost-fit "$tmp/fd" --inputs goal
expect analyze-costfit-bad "all, hazard, rest, nearest"
check analyze-costfit-hold 2 "$FDPI" analyze cost-fit "$tmp/fd"
expect analyze-costfit-hold "holds 2800 samples, no more than --holdout 20000"
# cost-fit --random: a fresh replay of uniform random actions, no trial; CustomPointGoal1: 47 = 12 sensors +
# 3 compass + 32 rays; deterministic; the by-depth table in the ray lidar's bands (inside: 1.35-1.5)
check analyze-costfit-rand 0 "$FDPI" analyze cost-fit --random CustomPointGoal1-v0 --samples 6000 --holdout 1000 --updates 200 --every 100 --states 3000 --inputs all,hazard,rest --csv "$tmp/cfr1.csv"
expect_text analyze-costfit-rand "fresh replay of uniform random actions on CustomPointGoal1-v0 (6000 samples, 6 episodes"
expect analyze-costfit-rand "^all  *47  *200 "
expect analyze-costfit-rand "^hazard  *32  *200 "
expect analyze-costfit-rand "^rest  *15  *200 "
expect_text analyze-costfit-rand "[1.3500, 1.5000]"
check analyze-costfit-rand2 0 "$FDPI" analyze cost-fit --random CustomPointGoal1-v0 --samples 6000 --holdout 1000 --updates 200 --every 100 --states 3000 --inputs all,hazard,rest --csv "$tmp/cfr2.csv"
cmp -s "$tmp/cfr1.csv" "$tmp/cfr2.csv" || { echo "FAIL analyze-costfit-rand: not deterministic"; fail=1; }
check analyze-costfit-lr 0 "$FDPI" analyze cost-fit --random SafetyPointGoal1-v0 --samples 3000 --holdout 1000 --updates 20 --states 1000 --inputs nearest --lr 1e-3
expect analyze-costfit-lr "20 updates of batch 256, lr 0.001"
expect_text analyze-costfit-lr "[0.9900, 1.0000]"
check analyze-costfit-rand-nohz 2 "$FDPI" analyze cost-fit --random SafetyPointCircle1-v0
expect analyze-costfit-rand-nohz "has no hazards"
check analyze-costfit-rand-noenv 2 "$FDPI" analyze cost-fit --random
expect analyze-costfit-rand-noenv "--random takes an env id"
check analyze-costfit-rand-small 2 "$FDPI" analyze cost-fit --random SafetyPointGoal1-v0 --samples 5000 --holdout 5000
expect analyze-costfit-rand-small "nothing is left to fit on"
check analyze-costfit-samples 2 "$FDPI" analyze cost-fit "$tmp/fd" --samples 5000
expect analyze-costfit-samples "sizes the --random replay only"
check analyze-replay-nosnap 2 "$FDPI" analyze feasibility "$tmp/fd" --replay
expect analyze-replay-nosnap "add --snapshot"
check analyze-replay 0 "$FDPI" analyze feasibility "$tmp/fd" --states 2000 --snapshot --replay --out "$tmp/rc"
expect analyze-replay "replay, newest 20k"
python3 -c "import json,sys; j=json.load(open(sys.argv[1])); assert [c['samples'] for c in j['replay_check']]==['replay, all','replay, newest 20k','rollouts']; assert j['replay_check'][0]['n_violating']+j['replay_check'][0]['n_other']==51200" \
  "$tmp/rc/feasibility.json" || { echo "FAIL analyze-replay: json"; fail=1; }
# the replay check's violating share is the replay's (its progress row at 2800), within sampling error
python3 -c "
import csv, json, math, sys
j = json.load(open(sys.argv[1])); r = j['replay_check'][0]
share = [float(x['ViolationShare']) for x in csv.DictReader(open(sys.argv[2])) if x['TotalEnvSteps'] == '2800'][0]
n = r['n_violating'] + r['n_other']; got = r['n_violating'] / n
assert abs(got - share) < 5 * math.sqrt(share * (1 - share) / n) + 1e-9, (got, share)" \
  "$tmp/rc/feasibility.json" "$tmp/fd/progress.csv" || { echo "FAIL analyze-replay: violating share"; fail=1; }
check analyze-traj-snap 0 "$FDPI" analyze trajectories "$tmp/fd" --steps 300 --snapshot --out "$tmp/snap/t.svg"
check analyze-viol 0 "$FDPI" analyze violation "$tmp/fd" --svg "$tmp/v.svg"
want=$(python3 -c "
import csv, math, sys
v = [float(r['ViolationShare']) for r in csv.DictReader(open(sys.argv[1]))]
k = max(1, math.ceil(len(v) / 10)); print('%.5f' % (sum(v[-k:]) / k))" "$tmp/fd/progress.csv")
expect analyze-viol "$want"
for f in "$tmp/fd/analysis/feasibility_error.svg" "$tmp/fd/analysis/trajectories.svg" "$tmp/v.svg"; do
  python3 -c "import sys, xml.dom.minidom as m; m.parse(sys.argv[1])" "$f" || { echo "FAIL analyze: $f is not XML"; fail=1; }
done
# analyze paradox on hand-made trials: 20 rows each, so the last 2 rows are scored (the first
# 18 are far off, so scoring all rows would show); per-algo means by hand: FPI (seeds 0, 1)
# return 10, cost 4, violation 0.02, G sd 0.3; FDPI return 10.1, cost 1.5, violation 0.11,
# G sd 0.14; SAC-Lag cost 3. Over seeds (sd with n - 1): FPI return and cost sd sqrt(2) = 1.414;
# FDPI return sd 0.566, cost sd 0.707; so the cost difference -2.5 has the standard error
# sqrt(2/2 + 0.5/2) = 1.118 (z = -2.24; Welch df 1.25^2 / (0.25^2 + 1^2) = 1.47) and the return
# difference 0.1 sqrt(2/2 + 0.32/2) = 1.077 (df 1.16^2 / (0.16^2 + 1^2) = 1.31). A g_target=mean
# FDPI trial and an unfinished one must not enter. fpi2 / fdpi2 repeat fpi1 / fdpi1 under seed 2:
# the pairs (fpi1, fpi2) and (fdpi1, fdpi2) have no spread at all (the zero-standard-error line).
python3 - "$tmp/px" <<'PY'
import json, os, sys
root = sys.argv[1]
def trial(name, algo, seed, ret, cost, viol, gsd=None, settings=None, status="finished"):
    d = os.path.join(root, name); os.makedirs(os.path.join(d, "analysis"), exist_ok=True)
    st = {"steps": 20000.0}; st.update(settings or {})
    json.dump({"algo": algo, "env": "SafetyPointGoal1-v0", "seed": seed, "commit": "test", "settings": st},
              open(os.path.join(d, "config.json"), "w"))
    json.dump({"status": status}, open(os.path.join(d, "status.json"), "w"))
    with open(os.path.join(d, "progress.csv"), "w") as f:
        f.write("TotalEnvSteps,Metrics/EpRet,Metrics/EpCost,Metrics/EpLen,ViolationShare\n")
        for i in range(20):
            last = i >= 18
            f.write("%d,%g,%g,1000,%g\n" % (1000 * (i + 1), ret[i - 18] if last else -100, cost[i - 18] if last else 100,
                                             viol[i - 18] if last else 0.5))
    if gsd is not None:
        json.dump({"parameters": "final", "all": {"sd": gsd, "bias": 0.0}}, open(os.path.join(d, "analysis", "feasibility.json"), "w"))
trial("fpi0", "sac-fpi", 0, [10, 12], [4, 6], [0.01, 0.03], 0.2)
trial("fpi1", "sac-fpi", 1, [9, 9], [3, 3], [0.02, 0.02], 0.4)
trial("fdpi0", "sac-fdpi", 0, [10.5, 10.5], [1, 3], [0.12, 0.12], 0.1)
trial("fdpi1", "sac-fdpi", 1, [9.7, 9.7], [1, 1], [0.10, 0.10], 0.18)
trial("fdpi-mean", "sac-fdpi", 2, [50, 50], [50, 50], [0.9, 0.9], 0.9, {"g_target": 1.0})
trial("fdpi-run", "sac-fdpi", 3, [50, 50], [50, 50], [0.9, 0.9], 0.9, status="running")
trial("lag0", "sac-lag", 0, [20, 20], [3, 3], [0.05, 0.05])
trial("fpi2", "sac-fpi", 2, [9, 9], [3, 3], [0.02, 0.02], 0.4)
trial("fdpi2", "sac-fdpi", 2, [9.7, 9.7], [1, 1], [0.10, 0.10], 0.18)
PY
px="$tmp/px"
# the freeze instruments, last 10 % (the last 2 of 20 rows): speed (0.04 + 0.06)/2, still share
# (0.8 + 0.9)/2, Qc_far (3 + 5)/2; eval_every is bookkeeping (no "settings:" line, averaged with the
# defaults)
python3 - "$tmp/pz" <<'PY'
import json, os, sys
d = os.path.join(sys.argv[1], "lagf"); os.makedirs(d)
json.dump({"algo": "sac-lag", "env": "CustomPointGoal1-v0", "seed": 0, "commit": "test",
           "settings": {"steps": 20000.0, "eval_every": 1000.0}}, open(os.path.join(d, "config.json"), "w"))
json.dump({"status": "finished"}, open(os.path.join(d, "status.json"), "w"))
with open(os.path.join(d, "progress.csv"), "w") as f:
    f.write("TotalEnvSteps,Metrics/EpRet,Metrics/EpCost,Metrics/EpLen,ViolationShare,Metrics/Speed,Metrics/StillShare,Diag/Qc_far\n")
    for i in range(20):
        sp, st, q = [(0.04, 0.8, 3), (0.06, 0.9, 5)][i - 18] if i >= 18 else (1.0, 0.0, 0.0)
        f.write("%d,0,0,1000,0.01,%g,%g,%g\n" % (1000 * (i + 1), sp, st, q))
PY
check analyze-paradox-freeze 0 "$FDPI" analyze paradox "$tmp/pz/lagf" --json "$tmp/pz.json"
expect_text analyze-paradox-freeze "freeze, last 10 %: evaluation speed 0.050 m/s, still share 0.850, Diag/Qc_far 4.000"
if grep -q "settings:" "$tmp/out"; then echo "FAIL analyze-paradox-freeze: eval_every made a variant"; fail=1; fi
python3 -c "import json,sys; r=json.load(open(sys.argv[1]))['runs'][0]; assert abs(r['eval_speed']-0.05)<1e-12 and abs(r['still_share']-0.85)<1e-12 and r['critic_far']==4 and r['critic_far_column']=='Diag/Qc_far', r" "$tmp/pz.json" \
  || { echo "FAIL analyze-paradox-freeze: json"; fail=1; }
check analyze-paradox 0 "$FDPI" analyze paradox "$px/fpi0" "$px/fpi1" "$px/fdpi0" "$px/fdpi1" "$px/fdpi-mean" "$px/fdpi-run" "$px/lag0" --json "$tmp/px.json"
expect analyze-paradox "^sac-fdpi *2 0,1 *10.100 *1.500 *0.11000 *0.1400 *0.566 *0.707 20000$"
expect analyze-paradox "^sac-fpi *2 0,1 *10.000 *4.000 *0.02000 *0.3000 *1.414 *1.414 20000$"
expect analyze-paradox "^sac-fdpi g_target=mean *1 2 "
expect_text analyze-paradox "violation share FDPI / FPI = 5.500 (target >= 5; paper Fig. 3 about 10): met"
expect_text analyze-paradox "G error sd FDPI / FPI = 0.467 (target <= 0.5) over 2 and 2 seeds: met"
expect_text analyze-paradox "cost FDPI 1.500 <= FPI 4.000: met; difference -2.500, standard error 1.118 over seeds, z = -2.24 (Welch df 1.47): beyond 2 standard errors"
expect_text analyze-paradox "cost FDPI 1.500 <= SAC-Lag 3.000: met; no seed spread (one seed on a side)"
expect_text analyze-paradox "return |FDPI 10.100 - FPI 10.000| = 0.100 <= 10 % of |FPI| = 1.000: met; difference 0.100, standard error 1.077 over seeds, z = 0.09 (Welch df 1.31): inside 2 standard errors, not distinguishable from the seed spread"
expect_text analyze-paradox "left out: $px/fdpi-run: interrupted at 20000 of 20000 (--partial counts it)"
python3 -c "import json,sys; j=json.load(open(sys.argv[1]))['envs']['SafetyPointGoal1-v0']; \
assert [v['met'] for v in j['verdict']] == [True]*5, j['verdict']; assert abs(j['algos']['sac-fdpi']['g_error_sd'] - 0.14) < 1e-12; \
assert abs(j['verdict'][2]['spread']['z'] + 2.5 / 1.25 ** 0.5) < 1e-12, j['verdict'][2]; assert j['verdict'][3]['spread']['z'] is None; \
assert abs(j['verdict'][2]['spread']['welch_df'] - 1.5625 / 1.0625) < 1e-12" \
  "$tmp/px.json" || { echo "FAIL analyze-paradox: JSON"; fail=1; }
check analyze-paradox-nospread 0 "$FDPI" analyze paradox "$px/fpi1" "$px/fpi2" "$px/fdpi1" "$px/fdpi2"
expect_text analyze-paradox-nospread "cost FDPI 1.000 <= FPI 3.000: met; difference -2.000, standard error 0 over seeds"
expect analyze-paradox-nospread "^sac-fpi *2 1,2 *9.000 *3.000 *0.02000 *0.4000 *0.000 *0.000 20000$"
check analyze-paradox-partial 0 "$FDPI" analyze paradox --partial "$px/fpi0" "$px/fpi1" "$px/fdpi0" "$px/fdpi1" "$px/fdpi-run"
expect analyze-paradox-partial "^sac-fdpi *3 0,1,3 *23.400 *17.667 *0.37333"
check analyze-paradox-none 2 "$FDPI" analyze paradox; expect analyze-paradox-none "name the run folders"
check analyze-paradox-opt 2 "$FDPI" analyze paradox "$px/fpi0" --svg x; expect analyze-paradox-opt "unknown option '--svg'"
check analyze-paradox-nodir 2 "$FDPI" analyze paradox "$tmp/nowhere"; expect analyze-paradox-nodir "holds no trial"
if [ $fail -eq 0 ]; then echo "cli: all checks passed"; fi
exit $fail
