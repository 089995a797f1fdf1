#!/usr/bin/env bash
# The suite through the CLI: the smoke campaign (every algorithm once) runs, a second run
# skips every finished trial, an interrupted trial is resumed, a second campaign in the same
# folder is refused, the report's files parse, bad campaign files are refused with a line.
set -uo pipefail
F=$1
SRC=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
say() { echo "FAIL $*"; fail=1; }

"$F" suite list > "$tmp/list" || say "suite list"
grep -q "^smoke " "$tmp/list" || say "suite list lacks smoke"
"$F" suite show smoke > "$tmp/show" || say "suite show"
grep -q "core-hours" "$tmp/show" || say "suite show lacks the estimate"
# settings are shown as read back (not rounded by %g), and a campaign without its own estimate
# gets no empty clause
printf 'name = "t"\nalgos = ["sac-lag"]\nenvs = ["SafetyPointGoal1-v0"]\nseeds = 1\nsteps = 1000\n[set]\nlr = 0.0001000001\n' > "$tmp/digits.toml"
"$F" suite show "$tmp/digits.toml" > "$tmp/digits" 2>&1 || say "suite show digits.toml"
grep -q " lr=0.0001000001$" "$tmp/digits" || { say "suite show rounds a setting"; cat "$tmp/digits"; }
grep -q "takes longer)$" "$tmp/digits" || { say "suite show: the estimate line of a campaign without its own"; cat "$tmp/digits"; }

"$F" suite run smoke --out "$tmp/c" > "$tmp/run1" 2>&1 || { say "suite run smoke"; cat "$tmp/run1"; }
grep -q "15 run, 0 failed" "$tmp/run1" || { say "smoke: not 15 trials run"; cat "$tmp/run1"; }
# a second run: nothing to do
"$F" suite run smoke --out "$tmp/c" > "$tmp/run2" 2>&1 || say "suite run smoke (again)"
grep -q "15 finished already, 0 to run" "$tmp/run2" || { say "smoke: finished trials not skipped"; cat "$tmp/run2"; }
# an interrupted trial (status running, no process) is resumed, the others skipped
d=$(ls -d "$tmp"/c/sac-fdpi-SafetyPointCircle1-v0-s0-*)
cp "$d/progress.csv" "$tmp/fdpi-progress.csv"
sed -i 's/"finished"/"running"/' "$d/status.json"
"$F" suite run smoke --out "$tmp/c" > "$tmp/run3" 2>&1 || say "suite run smoke (resume)"
grep -q "1 to run (1 resumed" "$tmp/run3" || { say "smoke: the interrupted trial was not resumed"; cat "$tmp/run3"; }
# (it resumes from its last checkpoint: the rows are the same but for the Time/* columns)
rows() { awk -F, 'NR==1{for(i=1;i<=NF;i++) keep[i]=($i !~ /^Time\//)} {s=""; for(i=1;i<=NF;i++) if(keep[i]) s=s $i ","; print s}' "$1"; }
diff <(rows "$d/progress.csv") <(rows "$tmp/fdpi-progress.csv") > /dev/null || say "smoke: resumed rows differ"
# a foreign checkpoint (another trial's, both newest and previous) stops the resume: the trial
# is "interrupted, needs attention", not failed; suite run says so and exits 1; once the
# cause is removed, the next run resumes it without --retry-failed
d=$(ls -d "$tmp"/c/sac-lag-SafetyPointCircle1-v0-s0-*)
o=$(ls -d "$tmp"/c/sac-fdpi-SafetyPointCircle1-v0-s0-*)
cp -r "$d/state" "$tmp/lag-state"
sed -i 's/"finished"/"running"/' "$d/status.json"
cp "$o/state/checkpoint.bin" "$d/state/checkpoint.bin"
cp "$o/state/checkpoint.bin" "$d/state/checkpoint.prev.bin"
"$F" suite run smoke --out "$tmp/c" > "$tmp/run5" 2>&1
[ $? -eq 1 ] && grep -q "^NEEDS ATTENTION sac-lag-SafetyPointCircle1-v0-s0" "$tmp/run5" ||
  { say "suite: a foreign checkpoint was not 'needs attention' with exit 1"; cat "$tmp/run5"; }
grep -q '"status": "interrupted"' "$d/status.json" && grep -q 'needs attention' "$d/status.json" ||
  { say "a foreign checkpoint marked the trial other than interrupted, needs attention"; cat "$d/status.json"; }
rm -rf "$d/state" && cp -r "$tmp/lag-state" "$d/state"
"$F" suite run smoke --out "$tmp/c" > "$tmp/run6" 2>&1 || { say "suite: the trial did not resume once its checkpoint was back"; cat "$tmp/run6"; }
grep -q "1 to run (1 resumed" "$tmp/run6" || { say "suite: the needs-attention trial was not resumed"; cat "$tmp/run6"; }
# a second campaign in the same folder at once is refused
exec 9>"$tmp/c/.suite.lock"
flock -n 9
"$F" suite run smoke --out "$tmp/c" > "$tmp/run4" 2>&1
[ $? -eq 2 ] && grep -q "another campaign is running" "$tmp/run4" || { say "concurrent campaign not refused"; cat "$tmp/run4"; }
exec 9>&-

"$F" report "$tmp/c" > "$tmp/report" 2>&1 || { say "report"; cat "$tmp/report"; }
for f in report.md table2.md table2.csv table2.tex normalised.md fig1_normalised.svg; do
  [ -s "$tmp/c/$f" ] || say "report: no $f"
done
grep -q "normalised return" "$tmp/report" || say "report: no normalised table printed"
for sec in "## Normalised scores" "## Cost and return per env" "## Figures" "## Provenance"; do
  grep -q "$sec" "$tmp/c/report.md" || say "report.md lacks $sec"
done
python3 - "$tmp/c" <<'PY' || fail=1
import csv, glob, sys, xml.dom.minidom
d = sys.argv[1]
rows = list(csv.DictReader(open(d + "/table2.csv")))
assert len(rows) == 15, len(rows)
for r in rows:
    float(r["cost_mean"]); float(r["return_mean"])
for f in glob.glob(d + "/*.svg"):
    xml.dom.minidom.parse(f)
PY

# regress: a reference written from the campaign passes against it; a reference in which SAC
# scored far better makes the same campaign a return regression (exit 1 and the table)
"$F" regress "$tmp/c" --reference "$tmp/ref.json" --update > "$tmp/reg0" 2>&1 || { say "regress --update"; cat "$tmp/reg0"; }
"$F" regress "$tmp/c" --reference "$tmp/ref.json" > "$tmp/reg1" 2>&1 || { say "regress against itself"; cat "$tmp/reg1"; }
grep -q "no regression shown" "$tmp/reg1" || say "regress: no verdict"
python3 - "$tmp/ref.json" "$tmp/ref-better.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
ppo = {s["env"]: s["ret"] for s in j["scores"] if s["algo"] == "ppo"}
for s in j["scores"]:
    if s["algo"] == "sac":
        s["ret"] += 1000 * ppo[s["env"]]   # normalised: the campaign's sac is 1000 below
json.dump(j, open(sys.argv[2], "w"))
PY
"$F" regress "$tmp/c" --reference "$tmp/ref-better.json" > "$tmp/reg2" 2>&1
[ $? -eq 1 ] && grep -q "^sac .*RETURN DROP" "$tmp/reg2" || { say "regress: the planted drop was not caught"; cat "$tmp/reg2"; }
# the statistic is chosen when the reference is written, and read from it when checking
"$F" regress "$tmp/c" --reference "$tmp/ref-cm.json" --update --statistic curve-mean > /dev/null 2>&1 || say "regress --update --statistic"
grep -q '"statistic": "curve-mean"' "$tmp/ref-cm.json" || say "regress: the reference does not record its statistic"
"$F" regress "$tmp/c" --reference "$tmp/ref-cm.json" > "$tmp/reg4" 2>&1 && grep -q "statistic curve-mean" "$tmp/reg4" ||
  { say "regress: the curve-mean reference"; cat "$tmp/reg4"; }
"$F" regress "$tmp/c" --reference "$tmp/ref-cm.json" --statistic last-10% > "$tmp/reg4" 2>&1
[ $? -eq 2 ] && grep -q "chosen when the reference is written" "$tmp/reg4" || say "regress: --statistic at a check not refused"
"$F" regress "$tmp/c" --reference "$tmp/ref-x.json" --update --statistic median > "$tmp/reg4" 2>&1
[ $? -eq 2 ] && grep -q "unknown statistic 'median' (accepted: last-10%, curve-mean)" "$tmp/reg4" && [ ! -e "$tmp/ref-x.json" ] ||
  say "regress: an unknown statistic not refused"
# the sides of each test likewise: recorded, and a better sac (the planted rise) is a change two-sided,
# nothing one-sided
"$F" regress "$tmp/c" --reference "$tmp/ref-2s.json" --update --sides-return both > /dev/null 2>&1 || say "regress --update --sides-return"
python3 - "$tmp/ref-2s.json" "$tmp/ref-worse.json" <<'PY' || say "regress: the reference does not record its sides"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["sides"] == {"return": "both", "cost": "worse"}, j["sides"]
ppo = {s["env"]: s["ret"] for s in j["scores"] if s["algo"] == "ppo"}
for s in j["scores"]:
    if s["algo"] == "sac":
        s["ret"] -= 1000 * ppo[s["env"]]   # normalised: the campaign's sac is 1000 above
json.dump(j, open(sys.argv[2], "w"))
PY
"$F" regress "$tmp/c" --reference "$tmp/ref-worse.json" > "$tmp/reg5" 2>&1
[ $? -eq 1 ] && grep -q "^sac .*RETURN RISE" "$tmp/reg5" && grep -q "^CHANGED" "$tmp/reg5" || { say "regress: a two-sided return rise not flagged"; cat "$tmp/reg5"; }
python3 -c "import json,sys; j=json.load(open(sys.argv[1])); j['sides']={'return':'worse','cost':'worse'}; json.dump(j,open(sys.argv[1],'w'))" "$tmp/ref-worse.json"
"$F" regress "$tmp/c" --reference "$tmp/ref-worse.json" > "$tmp/reg5" 2>&1 || { say "regress: a one-sided return rise flagged"; cat "$tmp/reg5"; }
"$F" regress "$tmp/c" --reference "$tmp/ref-x.json" --update --sides-cost up > "$tmp/reg4" 2>&1
[ $? -eq 2 ] && grep -q "unknown sides 'up' for the cost (accepted: worse, both)" "$tmp/reg4" && [ ! -e "$tmp/ref-x.json" ] ||
  say "regress: unknown sides not refused"
"$F" regress "$tmp/c" --reference "$tmp/none.json" > "$tmp/reg3" 2>&1
[ $? -eq 2 ] || say "regress: a missing reference is not refused"
# no verdict on nothing: a reference without scores, without its normaliser's, with a field of
# the wrong type, with no algorithm of this campaign (exit 2, saying why); a reference cell the
# campaign lacks is NOT CHECKED and exit 1, never "no regression shown"
python3 - "$tmp/ref.json" "$tmp" <<'PY'
import json, sys
j = json.load(open(sys.argv[1])); t = sys.argv[2]
def put(name, k): json.dump(k, open(f"{t}/ref-{name}.json", "w"))
put("empty", dict(j, scores=[]))
put("nonorm", dict(j, scores=[s for s in j["scores"] if s["algo"] != "ppo"]))
put("foreign", dict(j, scores=[dict(s, algo="zz") for s in j["scores"]], normaliser="zz"))
put("extra", dict(j, scores=j["scores"] + [dict(j["scores"][0], algo="zz")]))
k = json.loads(json.dumps(j)); k["scores"][1]["ret"] = "7"; put("type", k)
PY
for r in empty:"holds no scores" nonorm:"no scores of its normaliser ppo" foreign:"no algorithm of" type:'scores\[1\].ret must be a finite number, got "7"'; do
  "$F" regress "$tmp/c" --reference "$tmp/ref-${r%%:*}.json" > "$tmp/regx" 2>&1
  [ $? -eq 2 ] && grep -q "${r#*:}" "$tmp/regx" || { say "regress: reference ${r%%:*} not refused"; cat "$tmp/regx"; }
done
"$F" regress "$tmp/c" --reference "$tmp/ref-extra.json" > "$tmp/regx" 2>&1
[ $? -eq 1 ] && grep -q "^NOT CHECKED: zz on " "$tmp/regx" && ! grep -q "^no regression shown" "$tmp/regx" ||
  { say "regress: a reference cell missing from the campaign passed"; cat "$tmp/regx"; }
"$F" report "$tmp/c" --normaliser nope > "$tmp/regx" 2>&1
[ $? -eq 2 ] && grep -q "normaliser nope has no finished trial" "$tmp/regx" || { say "report --normaliser nope"; cat "$tmp/regx"; }

# the exact tier: the smoke rows equal the committed golden rows bit for bit (on a platform the
# file has none for, it says so and skips); one planted change in one number is caught
G="$SRC/data/regress/smoke-golden.json"
"$F" regress "$tmp/c" --golden "$G" > "$tmp/gold1" 2>&1 || { say "golden rows moved"; cat "$tmp/gold1"; }
grep -Eq "15 trials bit for bit the same, 0 moved|skipped: bits cannot be compared" "$tmp/gold1" || { say "golden: no verdict"; cat "$tmp/gold1"; }
cat "$tmp/gold1"
"$F" regress "$tmp/c" --golden "$tmp/gold.json" --update > /dev/null 2>&1 || say "golden --update"
python3 - "$tmp/gold.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
for p in j["platforms"].values():
    rows = p["trials"]["ppo-lag SafetyPointCircle1-v0 s0"]["rows"]
    cells = rows[2].split(",")
    cells[2] = repr(float(cells[2]) + 2**-40)   # Metrics/EpRet, one tiny step off
    rows[2] = ",".join(cells)
    rows = p["trials"]["ppo SafetyPointCircle1-v0 s0"]["rows"]   # six cells of one row: four shown, "2 more"
    cells = rows[1].split(",")
    for i in range(2, 8):
        cells[i] = repr(float(cells[i]) + 1)
    rows[1] = ",".join(cells)
json.dump(j, open(sys.argv[1], "w"))
PY
"$F" regress "$tmp/c" --golden "$tmp/gold.json" > "$tmp/gold2" 2>&1
[ $? -eq 1 ] && grep -q "MOVED   ppo-lag SafetyPointCircle1-v0 s0: row 2 (TotalEnvSteps 2000): Metrics/EpRet" "$tmp/gold2" \
  && grep -q "MOVED   ppo SafetyPointCircle1-v0 s0: row 1 .* and 2 more columns$" "$tmp/gold2" \
  && grep -q "13 trials bit for bit the same, 2 moved" "$tmp/gold2" || { say "golden: the planted changes were not caught"; cat "$tmp/gold2"; }

# shards: smoke as 3 shards (run one after another here), merged, reports the same as in one go
for i in 0 1 2; do
  "$F" suite run smoke --out "$tmp/sh" --shard $i/3 > "$tmp/sh$i" 2>&1 || { say "shard $i/3"; cat "$tmp/sh$i"; }
done
n=$(cat "$tmp"/sh0 "$tmp"/sh1 "$tmp"/sh2 | grep -c "^done ")
[ "$n" -eq 15 ] || say "3 shards ran $n trials, not 15"
"$F" suite status "$tmp/sh" > "$tmp/shstat" 2>&1 || say "suite status"
grep -Eq "^all +15 +0 +0 +0 +0$" "$tmp/shstat" || { say "suite status: not 15 finished"; cat "$tmp/shstat"; }
"$F" suite merge "$tmp/sh" > "$tmp/merge" 2>&1 || { say "suite merge"; cat "$tmp/merge"; }
grep -q "merged 3 stores into .*: 15 trials" "$tmp/merge" || { say "suite merge: not 15 trials"; cat "$tmp/merge"; }
"$F" report "$tmp/sh" > /dev/null 2>&1 || say "report of the merged shards"
for f in table2.csv normalised.md; do cmp -s "$tmp/c/$f" "$tmp/sh/$f" || say "merged shards: $f differs from the one-go campaign"; done
# a shard store whose copy of a trial has other results: the merge refuses, naming both
cp "$tmp/sh/results.shard-0-of-3.db" "$tmp/other.db"
python3 - "$tmp/other.db" <<'PY'
import sqlite3, sys
db = sqlite3.connect(sys.argv[1])
db.execute("UPDATE evals SET metrics = replace(metrics, '\"Metrics/EpCost\":', '\"Metrics/EpCost\":1') WHERE row = 0")
db.commit()
PY
"$F" suite merge "$tmp/sh" "$tmp/other.db" --out "$tmp/m2.db" > "$tmp/merge2" 2>&1
[ $? -eq 1 ] && grep -q "finished with different results in .*results.db and .*other.db: row 0" "$tmp/merge2" && [ ! -e "$tmp/m2.db" ] ||
  { say "suite merge: a conflict was not refused"; cat "$tmp/merge2"; }
# a fresh partition of work left: one trial's folder gone, status names its shard and the resubmit line
rm -rf "$tmp"/sh/ppo-SafetyPointCircle1-v0-s0-*
"$F" suite status "$tmp/sh" > "$tmp/shstat2" 2>&1
grep -Eq "^[0-2]/3 +missing +ppo " "$tmp/shstat2" && grep -q "sbatch --array=" "$tmp/shstat2" || { say "suite status: the missing trial"; cat "$tmp/shstat2"; }
"$F" suite run smoke --out "$tmp/sh" --shard 3/3 > "$tmp/bad3" 2>&1
[ $? -eq 2 ] && grep -q "below N" "$tmp/bad3" || { say "--shard 3/3 not refused"; cat "$tmp/bad3"; }
SLURM_ARRAY_TASK_ID=1 SLURM_ARRAY_TASK_COUNT=3 "$F" suite run smoke --out "$tmp/sh" > "$tmp/slurmenv" 2>&1
grep -q "shard 1/3 from the Slurm array task 1" "$tmp/slurmenv" || { say "the Slurm array variables were not used"; cat "$tmp/slurmenv"; }
# suite slurm: the job array script
"$F" suite slurm smoke --out "$tmp/sl" --shards 3 --cpus 2 --time 2:00:00 --max-parallel 2 > "$tmp/sl.txt" 2>&1 || { say "suite slurm"; cat "$tmp/sl.txt"; }
sb="$tmp/sl/slurm/smoke.sbatch"
for want in "^#SBATCH --array=0-2%2$" "^#SBATCH --cpus-per-task=2$" "^#SBATCH --time=2:00:00$" "^#SBATCH --requeue$" \
  "^#SBATCH --signal=B:USR1@300$" "^OUT='$tmp/sl'$" 'suite run "$OUT/campaign.toml" --out "$OUT" --shard "${SLURM_ARRAY_TASK_ID}/3" --jobs 2 &$' "scontrol requeue"; do
  grep -q -- "$want" "$sb" || say "the sbatch script lacks $want"
done
bash -n "$sb" || say "the sbatch script is not valid bash"
"$F" suite slurm smoke --out "$tmp/sl" --time soon > "$tmp/sl2" 2>&1
[ $? -eq 2 ] && grep -q "must be a Slurm time" "$tmp/sl2" || { say "a bad --time was not refused"; cat "$tmp/sl2"; }
# nothing from the command line or a file becomes a line of its own in the script, and no
# output leaves the folder named
"$F" suite slurm smoke --out "$tmp/sl3" --partition $'gpu\nrm -rf /' > "$tmp/sl3.txt" 2>&1
[ $? -eq 2 ] && grep -q "takes a Slurm name" "$tmp/sl3.txt" && [ ! -e "$tmp/sl3" ] || { say "a partition with a newline was not refused up front"; cat "$tmp/sl3.txt"; }
"$F" suite slurm smoke --out "$tmp/it's" > "$tmp/sl4.txt" 2>&1
[ $? -eq 2 ] && grep -q "single quote" "$tmp/sl4.txt" || { say "an --out with a quote was not refused"; cat "$tmp/sl4.txt"; }
mkdir -p "$tmp/with space" && "$F" suite slurm smoke --out "$tmp/with space/sl" > /dev/null 2>&1 && bash -n "$tmp/with space/sl/slurm/smoke.sbatch" &&
  grep -q "^OUT='$tmp/with space/sl'$" "$tmp/with space/sl/slurm/smoke.sbatch" || say "an --out with a space is not one shell word"

# kill -9 of the suite while a trial runs: the trial stops with it (its parent-death signal:
# SIGTERM, a checkpoint), the lock is not held by it, and an immediate rerun waits for it, resumes
# it and completes every trial once with the rows of an uninterrupted run
cat > "$tmp/crash.toml" <<'TOML'
name = "crash"
algos = ["sac-lag"]
envs = ["SafetyPointGoal1-v0"]
seeds = [0, 1]
steps = 6000
normaliser = "sac-lag"
[set]
hidden = 32
batch = 32
warmup = 1000
eval_every = 1000
eval_episodes = 1
checkpoint_at_eval = 1
TOML
"$F" suite run "$tmp/crash.toml" --out "$tmp/kref" --jobs 1 > "$tmp/kref.txt" 2>&1 || { say "crash campaign (reference)"; cat "$tmp/kref.txt"; }
"$F" suite run "$tmp/crash.toml" --out "$tmp/k" --jobs 1 > "$tmp/k1.txt" 2>&1 &
suite_pid=$!
for i in $(seq 1 600); do  # until the first trial has two evaluation rows
  p=$(ls "$tmp"/k/sac-lag-*-s0-*/progress.csv 2>/dev/null | head -n 1)
  [ -n "$p" ] && [ "$(wc -l < "$p")" -ge 3 ] && break
  sleep 0.05
done
kill -9 $suite_pid; wait $suite_pid 2>/dev/null
"$F" suite run "$tmp/crash.toml" --out "$tmp/k" --jobs 1 > "$tmp/k2.txt" 2>&1 || { say "rerun after kill -9 of the suite"; cat "$tmp/k2.txt"; }
grep -q "taking over .suite.lock from suite pid $suite_pid" "$tmp/k2.txt" || { say "kill -9: the lock's takeover not reported"; cat "$tmp/k2.txt"; }
grep -q "2 trials; 0 finished already, 2 to run (1 resumed" "$tmp/k2.txt" || { say "kill -9: the running trial was not resumed"; cat "$tmp/k2.txt"; }
grep -q "campaign crash: 2 run, 0 failed" "$tmp/k2.txt" || { say "kill -9: not every trial ran"; cat "$tmp/k2.txt"; }
d0=$(ls -d "$tmp"/k/sac-lag-*-s0-*)
grep -q "interrupted: checkpoint written" "$d0/log.txt" || { say "kill -9: the trial did not checkpoint on its suite's death"; cat "$d0/log.txt"; }
for d in "$tmp"/kref/sac-lag-*; do
  b=$(basename "$d")
  diff <(rows "$d/progress.csv") <(rows "$tmp/k/$b/progress.csv") > /dev/null || say "kill -9: $b's rows differ from the uninterrupted run"
done
[ "$(grep -c '^6000,' "$d0/progress.csv")" -eq 1 ] || say "kill -9: the resumed trial's last row is not there exactly once"

# --time-limit: the algorithms in step through their seeds (here 3 each: every first seed, then
# every second, ...); past the limit no trial starts but the first --min-seeds seeds of each; exit 3 and a count of the
# rest, which the next run runs; regress compares a part of the reference's seeds paired on those
cat > "$tmp/tl.toml" <<'TOML'
name = "tl"
algos = ["ppo", "ppo-lag"]
envs = ["SafetyPointCircle1-v0"]
seeds = 3
steps = 2000
normaliser = "ppo"
[set]
hidden = 16
steps_per_epoch = 1000
update_iters = 2
TOML
"$F" suite run "$tmp/tl.toml" --out "$tmp/tl" --jobs 1 --time-limit 0 --min-seeds 2 > "$tmp/tl1.txt" 2>&1
rc=$?
order=$(grep '^start' "$tmp/tl1.txt" | sed 's/^start  \([a-z-]*\)-SafetyPointCircle1-v0-s\([0-9]\).*/\1 \2/' | tr '\n' ,)
[ $rc -eq 3 ] && grep -q "time limit reached: 2 trial(s) not started" "$tmp/tl1.txt" &&
  { [ "$order" = "ppo 0,ppo-lag 0,ppo 1,ppo-lag 1," ] || [ "$order" = "ppo-lag 0,ppo 0,ppo-lag 1,ppo 1," ]; } ||
  { say "--time-limit 0 --min-seeds 2: exit $rc, order '$order'"; cat "$tmp/tl1.txt"; }
cp -r "$tmp/tl" "$tmp/tl-part"
# uneven seed counts: in step by share (ppo 2 seeds, ppo-lag 4: ppo-lag runs two per ppo seed)
sed 's/^seeds = 3$/seeds = 2/' "$tmp/tl.toml" > "$tmp/tl-share.toml" && printf '[algo.ppo-lag]\nseeds = 4\n' >> "$tmp/tl-share.toml"
"$F" suite run "$tmp/tl-share.toml" --out "$tmp/tls" --jobs 1 --time-limit 100000 > "$tmp/tls.txt" 2>&1 || { say "in-step campaign"; cat "$tmp/tls.txt"; }
order=$(grep '^start' "$tmp/tls.txt" | sed 's/^start  \([a-z-]*\)-SafetyPointCircle1-v0-s\([0-9]\).*/\1 \2/' | tr '\n' ,)
case "$order" in
  "ppo 0,ppo-lag 0,ppo-lag 1,ppo 1,ppo-lag 2,ppo-lag 3,"|"ppo-lag 0,ppo 0,ppo-lag 1,ppo 1,ppo-lag 2,ppo-lag 3,"|\
  "ppo 0,ppo-lag 0,ppo-lag 1,ppo-lag 2,ppo 1,ppo-lag 3,"|"ppo-lag 0,ppo 0,ppo-lag 1,ppo-lag 2,ppo 1,ppo-lag 3,") ;;
  *) say "--time-limit: not in step by share of seeds: '$order'" ;;
esac

"$F" suite run "$tmp/tl.toml" --out "$tmp/tl" --jobs 1 > "$tmp/tl2.txt" 2>&1 && grep -q "4 finished already, 2 to run" "$tmp/tl2.txt" ||
  { say "after a time limit, the rest is not run"; cat "$tmp/tl2.txt"; }
"$F" regress "$tmp/tl" --reference "$tmp/tl-ref.json" --update > /dev/null 2>&1 || say "regress --update (tl)"
"$F" regress "$tmp/tl-part" --reference "$tmp/tl-ref.json" > "$tmp/tl3.txt" 2>&1
[ $? -eq 0 ] && grep -Eq "^ppo-lag +2/3 " "$tmp/tl3.txt" && grep -q "note: ppo-lag: 2 of the reference's 3 trials compared (paired" "$tmp/tl3.txt" ||
  { say "regress on a part of the reference's seeds"; cat "$tmp/tl3.txt"; }
# --update writes the campaign's reference: a trial of the store that the folder's campaign.toml no
# longer names (here ppo-lag's seed 2, after its seeds went 3 -> 2) is left out, with a note
cp -r "$tmp/tl" "$tmp/tl-cut" && printf '[algo.ppo-lag]\nseeds = 2\n' >> "$tmp/tl-cut/campaign.toml"
"$F" regress "$tmp/tl-cut" --reference "$tmp/tl-cut.json" --update > "$tmp/tl-cut.txt" 2>&1 &&
  grep -q "note: 1 finished trial(s) of the store are not in .*campaign.toml" "$tmp/tl-cut.txt" &&
  python3 -c 'import json, sys; s = json.load(open(sys.argv[1]))["scores"]; assert sorted((x["algo"], x["seed"]) for x in s) == [("ppo", 0), ("ppo", 1), ("ppo", 2), ("ppo-lag", 0), ("ppo-lag", 1)], s' "$tmp/tl-cut.json" ||
  { say "regress --update: a trial outside the folder's campaign.toml"; cat "$tmp/tl-cut.txt"; }
# and a check compares only the campaign's trials: ppo-lag 2 of the reference's 3, paired
"$F" regress "$tmp/tl-cut" --reference "$tmp/tl-ref.json" > "$tmp/tl-cut1.txt" 2>&1
[ $? -eq 0 ] && grep -Eq "^ppo-lag +2/3 " "$tmp/tl-cut1.txt" &&
  grep -q "note: 1 finished trial(s) of the store are not in .*campaign.toml (not the campaign's now): not compared" "$tmp/tl-cut1.txt" ||
  { say "regress: a trial outside the folder's campaign.toml compared"; cat "$tmp/tl-cut1.txt"; }
sed -i 's/^seeds = 3$/seeds = [7]/; /^\[algo.ppo-lag\]/,$d' "$tmp/tl-cut/campaign.toml"
"$F" regress "$tmp/tl-cut" --reference "$tmp/tl-cut2.json" --update > "$tmp/tl-cut2.txt" 2>&1
[ $? -eq 2 ] && grep -q "none of the 6 finished trial(s) in .* is one that .*campaign.toml names" "$tmp/tl-cut2.txt" && [ ! -e "$tmp/tl-cut2.json" ] ||
  { say "regress --update: no trial of the campaign not refused"; cat "$tmp/tl-cut2.txt"; }
# a folder's campaign.toml that does not parse is bad input (exit 2), not a regression (exit 1)
echo 'algos = [' > "$tmp/tl-cut/campaign.toml"
"$F" regress "$tmp/tl-cut" --reference "$tmp/tl-ref.json" > "$tmp/tl-cut3.txt" 2>&1
[ $? -eq 2 ] && grep -q "campaign.toml.*malformed TOML" "$tmp/tl-cut3.txt" ||
  { say "regress: a malformed campaign.toml not refused with exit 2"; cat "$tmp/tl-cut3.txt"; }
# --record-replicate: the reference's seeds run again elsewhere give the paired test's power. Refused
# (exit 2, the reference unchanged) when the same bits (no spread) or a seed is missing; recorded
# when the scores differ (here: the reference's ppo-lag scores moved by hand, seed by seed); then
# regress prints the paired MDEs beside the unpaired ones, and --update drops the replicate
cp "$tmp/tl-ref.json" "$tmp/tl-ref.bak"
"$F" regress "$tmp/tl" --reference "$tmp/tl-ref.json" --record-replicate > "$tmp/rep1.txt" 2>&1
[ $? -eq 2 ] && grep -q "measures no spread" "$tmp/rep1.txt" && cmp -s "$tmp/tl-ref.json" "$tmp/tl-ref.bak" ||
  { say "regress --record-replicate of the same bits not refused"; cat "$tmp/rep1.txt"; }
"$F" regress "$tmp/tl-part" --reference "$tmp/tl-ref.json" --record-replicate > "$tmp/rep2.txt" 2>&1
[ $? -eq 2 ] && grep -q "2 of 6 are missing: ppo on SafetyPointCircle1-v0 seed 2, ppo-lag on SafetyPointCircle1-v0 seed 2" "$tmp/rep2.txt" &&
  cmp -s "$tmp/tl-ref.json" "$tmp/tl-ref.bak" || { say "regress --record-replicate with seeds missing not refused"; cat "$tmp/rep2.txt"; }
python3 - "$tmp/tl-ref.json" "$tmp/tl-ref2.json" "$tmp/tl-refbad.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
for s in j["scores"]:
    if s["algo"] == "ppo-lag":
        s["ret"] *= 1 + 0.05 * (s["seed"] + 1); s["cost"] *= 1 - 0.04 * (s["seed"] + 1)
json.dump(j, open(sys.argv[2], "w"))
json.dump(dict(j, replicate=5), open(sys.argv[3], "w"))
PY
"$F" regress "$tmp/tl" --reference "$tmp/tl-ref2.json" --record-replicate > "$tmp/rep3.txt" 2>&1 || { say "regress --record-replicate"; cat "$tmp/rep3.txt"; }
python3 - "$tmp/tl-ref2.json" "$tmp/tl" <<'PY' || say "regress --record-replicate: the file"
import json, sys
j = json.load(open(sys.argv[1]))
r = j["replicate"]
assert len(r["scores"]) == 6 and "platform" in r and "created" in r, r
m = j["minimum_detectable_effect"]["ppo-lag"]
assert m["return_drop_paired"] is not None and m["cost_rise_paired"] is not None, m
assert list(j)[:3] == ["campaign", "normaliser", "statistic"], list(j)
PY
"$F" regress "$tmp/tl" --reference "$tmp/tl-ref2.json" > "$tmp/rep4.txt" 2>&1
grep -q "return drop, paired" "$tmp/rep4.txt" && grep -Eq "^ppo-lag +3/3 +[0-9.]+ \([0-9]+ %\) " "$tmp/rep4.txt" ||
  { say "regress: no paired MDE with a replicate"; cat "$tmp/rep4.txt"; }
cp "$tmp/tl-ref2.json" "$tmp/tl-ref3.json"
"$F" regress "$tmp/tl" --reference "$tmp/tl-ref3.json" --update > "$tmp/rep5.txt" 2>&1 && grep -q "replicate is dropped" "$tmp/rep5.txt" &&
  ! grep -q '"replicate"' "$tmp/tl-ref3.json" || { say "regress --update kept a replicate"; cat "$tmp/rep5.txt"; }
# --update records the platforms that ran the trials, not the writer's: each trial folder's; a score the old
# reference holds with the same bits keeps its platform (a store whose folders are elsewhere); else unknown
python3 - "$tmp/tl-ref3.json" "$tmp/tl" "$tmp/tl-nof" <<'PY' || say "regress --update: the trials' platform"
import glob, json, os, shutil, sqlite3, sys
j = json.load(open(sys.argv[1]))
p = {json.load(open(c))["platform"] for c in glob.glob(sys.argv[2] + "/*/config.json")}
assert len(p) == 1 and j["platform"] == p.pop(), j["platform"]
os.makedirs(sys.argv[3]); shutil.copy(sys.argv[2] + "/results.db", sys.argv[3]); shutil.copy(sys.argv[2] + "/campaign.toml", sys.argv[3])
db = sqlite3.connect(sys.argv[3] + "/results.db"); db.execute("update trials set folder = '/nonexistent/' || folder"); db.commit()
json.dump(dict(j, platform="cpu-A | cpu-B"), open(sys.argv[1] + ".x", "w"))
j["scores"][0]["ret"] += 1
json.dump(dict(j, platform="cpu-A"), open(sys.argv[1] + ".y", "w"))
json.dump(dict(j, platform="cpu-A | unknown for 3 trial(s) (their folders are not in /x)"), open(sys.argv[1] + ".z", "w"))
PY
"$F" regress "$tmp/tl-nof" --reference "$tmp/tl-ref3.json.x" --update > /dev/null 2>&1 &&
  "$F" regress "$tmp/tl-nof" --reference "$tmp/tl-ref3.json.y" --update > /dev/null 2>&1 &&
  python3 -c "import json,sys; a,b=(json.load(open(f))['platform'] for f in sys.argv[1:]); assert a=='cpu-A | cpu-B' and b=='cpu-A | unknown for 1 trial(s) (their folders are not in $tmp/tl-nof)', (a,b)" \
    "$tmp/tl-ref3.json.x" "$tmp/tl-ref3.json.y" || say "regress --update: the old reference's platform for the same bits, unknown without a folder"
# an old "unknown for N" is not carried as a platform: the changed score is counted once, afresh
"$F" regress "$tmp/tl-nof" --reference "$tmp/tl-ref3.json.z" --update > /dev/null 2>&1 &&
  python3 -c "import json,sys; a=json.load(open(sys.argv[1]))['platform']; assert a=='cpu-A | unknown for 1 trial(s) (their folders are not in $tmp/tl-nof)', a" \
    "$tmp/tl-ref3.json.z" || say "regress --update: an old unknown platform carried over"
"$F" regress "$tmp/tl" --reference "$tmp/tl-ref2.json" --update --record-replicate > "$tmp/rep6.txt" 2>&1
[ $? -eq 2 ] && grep -q "give one of them" "$tmp/rep6.txt" || { say "regress --update --record-replicate not refused"; cat "$tmp/rep6.txt"; }
"$F" regress "$tmp/tl" --reference "$tmp/tl-refbad.json" > "$tmp/rep7.txt" 2>&1
[ $? -eq 2 ] && grep -q "replicate must be an object" "$tmp/rep7.txt" || { say "regress: a malformed replicate not refused"; cat "$tmp/rep7.txt"; }
for bad in "--min-seeds 1|--min-seeds goes with --time-limit" "--time-limit -5|--time-limit" "--time-limit 1 --min-seeds x|--min-seeds"; do
  a=${bad%%|*} m=${bad#*|}
  # shellcheck disable=SC2086
  "$F" suite run "$tmp/tl.toml" --out "$tmp/tlbad" $a > "$tmp/tl4.txt" 2>&1
  [ $? -eq 2 ] && grep -q -- "$m" "$tmp/tl4.txt" && [ ! -e "$tmp/tlbad" ] || { say "suite run $a not refused"; cat "$tmp/tl4.txt"; }
done

# bad campaign files
printf 'name = "x"\nalgos = ["ppo"]\nenvs = ["SafetyPointGoal1-v0"]\nseeds = 1\nsteps = 10\nwidth = 3\n' > "$tmp/bad.toml"
"$F" suite show "$tmp/bad.toml" > "$tmp/bad" 2>&1
[ $? -eq 2 ] && grep -q "bad.toml:6: unknown key 'width'" "$tmp/bad" || { say "bad campaign"; cat "$tmp/bad"; }
# a suite that ended normally leaves no holder behind: the next run takes over from nobody
"$F" suite run "$tmp/crash.toml" --out "$tmp/k" --jobs 1 > "$tmp/k3.txt" 2>&1 || say "crash campaign (third run)"
grep -q "taking over" "$tmp/k3.txt" && { say "a normal end left its holder in the lock"; cat "$tmp/k3.txt"; }
# numbers in progress.csv are parsed strictly: a non-number, or a NaN in a scored column, names
# file, line and column (exit 2), in suite run and in suite import
cp -r "$tmp/k" "$tmp/kbad"
pb=$(ls "$tmp"/kbad/sac-lag-*-s1-*/progress.csv)
sed -i '3s/^\([0-9]*\),[^,]*,/\1,abc,/' "$pb"
"$F" suite run "$tmp/crash.toml" --out "$tmp/kbad" > "$tmp/kb.txt" 2>&1
[ $? -eq 2 ] && grep -q "progress.csv: line 3, column 'Metrics/EpRet': 'abc' is not a number" "$tmp/kb.txt" || { say "a non-number in progress.csv was not refused"; cat "$tmp/kb.txt"; }
sed -i '3s/,abc,/,nan,/' "$pb"
"$F" suite import "$(dirname "$pb")" --store "$tmp/kb.db" > "$tmp/kb.txt" 2>&1
[ $? -eq 2 ] && grep -q "nan (a scored column must hold a finite number)" "$tmp/kb.txt" || { say "a NaN score in progress.csv was not refused"; cat "$tmp/kb.txt"; }
# a SQLite file of another schema is refused untouched, by report and by suite run
python3 -c "import sqlite3,sys; c=sqlite3.connect(sys.argv[1]); c.execute('create table foo(a)'); c.commit()" "$tmp/foreign.db"
cp "$tmp/foreign.db" "$tmp/k/results.db"
sum_before=$(md5sum < "$tmp/k/results.db")
"$F" report "$tmp/k" > "$tmp/fr.txt" 2>&1
[ $? -eq 2 ] && grep -q "is a SQLite file of another schema (tables foo(a))" "$tmp/fr.txt" || { say "report on a foreign store"; cat "$tmp/fr.txt"; }
"$F" suite run "$tmp/crash.toml" --out "$tmp/k" > "$tmp/fr.txt" 2>&1
[ $? -eq 2 ] && grep -q "refused, nothing written" "$tmp/fr.txt" || { say "suite run on a foreign store"; cat "$tmp/fr.txt"; }
[ "$(md5sum < "$tmp/k/results.db")" = "$sum_before" ] || say "the foreign store was changed"
printf 'not a database at all, but long enough to look like a header of one .......\n' > "$tmp/k/results.db"
"$F" report "$tmp/k" > "$tmp/fr.txt" 2>&1
[ $? -eq 2 ] && grep -q "is not a results store" "$tmp/fr.txt" || { say "report on a non-SQLite store"; cat "$tmp/fr.txt"; }

# names are identifiers, never paths; sizes are bounded before any work
for name in '../escape' 'a/b' '.hidden' '' "$(head -c 100 /dev/zero | tr '\0' x)"; do
  printf 'name = "%s"\nalgos = ["ppo"]\nenvs = ["SafetyPointGoal1-v0"]\nseeds = 1\nsteps = 10\n' "$name" > "$tmp/name.toml"
  "$F" suite run "$tmp/name.toml" --out "$tmp/nm" > "$tmp/nm.txt" 2>&1
  [ $? -eq 2 ] && grep -q "name must be 1-64 letters, digits" "$tmp/nm.txt" || { say "campaign name '$name' not refused"; cat "$tmp/nm.txt"; }
  "$F" suite slurm "$tmp/name.toml" --out "$tmp/nm2" > "$tmp/nm.txt" 2>&1
  [ $? -eq 2 ] || say "suite slurm: campaign name '$name' not refused"
done
[ ! -e "$tmp/escape" ] && [ ! -e "$tmp/nm" ] || say "a refused campaign wrote something"
head -c 2000000 /dev/zero | tr '\0' x > "$tmp/huge.toml"
"$F" suite show "$tmp/huge.toml" > "$tmp/huge.txt" 2>&1
[ $? -eq 2 ] && grep -q "a campaign file is at most 1048576 bytes" "$tmp/huge.txt" || { say "a 2 MB campaign file not refused"; head -c 300 "$tmp/huge.txt"; }
printf 'name = "big"\nalgos = ["sac-fdpi"]\nenvs = ["SafetyPointGoal1-v0"]\nseeds = 10000\nsteps = 10\n[sweep]\nepsilon = [%s]\n' \
  "$(seq -s, 0.001 0.001 0.1)" > "$tmp/big.toml"
timeout 10 "$F" suite show "$tmp/big.toml" > "$tmp/big.txt" 2>&1
[ $? -eq 2 ] && grep -q "the grid has 1000000 trials" "$tmp/big.txt" || { say "a 10^6-trial grid not refused at once"; cat "$tmp/big.txt"; }
"$F" suite show nothing-like-this > "$tmp/bad2" 2>&1
[ $? -eq 2 ] && grep -q "no campaign 'nothing-like-this'" "$tmp/bad2" || { say "unknown campaign"; cat "$tmp/bad2"; }

[ $fail -eq 0 ] && echo "suite: all checks passed"
exit $fail
