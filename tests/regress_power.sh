#!/usr/bin/env bash
# The regression gate on the committed `ci` campaigns (data/results/ci and, run on other seeds by
# the same commit, data/results/ci-seeds100) against the committed reference:
# - the campaign the reference was written from passes, and so do the other seeds (unpaired);
# - the synthetic shifts are flagged on the algorithm they are made on, against the reference's
#   own campaign (paired by seed): the reference's per-seed costs of SAC-FDPI halved (the
#   campaign shows twice its cost), SAC-Lag's divided by 1.67, PPO-Lag's returns divided by 0.75
#   (the campaign shows three quarters of its return);
# - against the other seeds (unpaired, Welch) SAC-FDPI's doubled cost is flagged (the doubling is
#   4x its MDE); the other two are near their unpaired MDEs, so their verdicts are printed, not
#   required (SAC-Lag's cost x1.67 on the 10 seeds against 24: +0.20, p 0.0057, not flagged at
#   Holm's 0.005; PPO-Lag's return x0.75 is flagged; docs/suite.md, "Teeth and false alarms");
# - the reference's own seeds run on another numeric platform (data/results/ci-avx2, the
#   reference's replicate: AVX2 where the reference ran on AVX-512, and for SAC-Lag, whose
#   reference ran on AVX2, libxsmm's AVX kernels) pass unchanged, paired by seed with bits that
#   differ for the off-policy learners, and all three shifts are flagged there (paired, a real
#   test: not the same bits on both sides).
set -uo pipefail
F=$1
SRC=$(cd "$(dirname "$0")/.." && pwd)
REF="$SRC/data/regress/ci-reference.json"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
say() { echo "FAIL $*"; fail=1; }

for camp in ci ci-seeds100 ci-avx2; do
  d="$SRC/data/results/$camp"
  [ -f "$d/results.db" ] || { say "no committed campaign $d"; continue; }
  "$F" regress "$d" --reference "$REF" > "$tmp/base" 2>&1 || { say "$camp: the unchanged campaign does not pass"; cat "$tmp/base"; }
  for shift in "sac-fdpi:cost:2" "sac-lag:cost:1.67" "ppo-lag:ret:0.75"; do
    IFS=: read -r algo key factor <<< "$shift"
    python3 - "$REF" "$tmp/ref-shifted.json" "$algo" "$key" "$factor" <<'PY'
import json, sys
ref, out, algo, key, factor = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4], float(sys.argv[5])
j = json.load(open(ref))
for s in j["scores"]:
    if s["algo"] == algo:
        s[key] /= factor  # the campaign then shows factor x the reference's value
json.dump(j, open(out, "w"))
PY
    "$F" regress "$d" --reference "$tmp/ref-shifted.json" > "$tmp/out" 2>&1
    rc=$?
    want="COST RISE"; [ "$key" = ret ] && want="RETURN DROP"
    if [ $rc -eq 1 ] && grep -Eq "^$algo .*$want" "$tmp/out"; then
      echo "$camp: $algo $key x$factor flagged"
    elif [ "$camp" = ci-seeds100 ] && [ "$algo" != sac-fdpi ]; then
      echo "$camp: $algo $key x$factor not flagged (unpaired; within its MDE): $(grep -E "^$algo " "$tmp/out")"
    else
      say "$camp: $algo $key x$factor not flagged (exit $rc)"; cat "$tmp/out"
    fi
  done
done
[ $fail -eq 0 ] && echo "regress power: all checks passed"
exit $fail
