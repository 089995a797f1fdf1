#!/usr/bin/env bash
# The cost/return regression check: the `ci` campaign (data/suites/ci.toml), then
# `fdpi regress` against the committed reference (data/regress/ci-reference.json).
#
#   scripts/regress_check.sh                       the build in build/ (what .ci/run does)
#   scripts/regress_check.sh --seed-offset 100     the same binary on other seeds: every seed of the
#                                                  campaign (and of each algorithm's own grid) + 100
#                                                  (a false-alarm check, unpaired)
#   scripts/regress_check.sh --mutation FILE.patch HEAD with the patch applied, built in a
#                                                  temporary clone (a check that regress has teeth)
#
#   scripts/regress_check.sh --mutation P --algos sac-lag   only those algorithms' trials; the verdict
#                                                  is "fail" when one of them is flagged (a patch's
#                                                  first line "algos: a, b" gives them by default)
#
# Options: --out DIR (the campaign folder; default runs/regress-check/<what>), --jobs N,
# --time-limit S and --min-seeds K (passed to `fdpi suite run`: no trial starts after S seconds
# but the first K seeds of each algorithm; regress then compares the seeds that finished),
# --expect fail|pass (exit 0 only when regress gave that verdict; default pass, and fail for
# --mutation). Prints regress's table; exit 0 when the verdict is the expected one, 1 when it
# is not, 2 on bad usage or a build / campaign failure.
set -uo pipefail
SRC=$(cd "$(dirname "$0")/.." && pwd)
REF="$SRC/data/regress/ci-reference.json"
offset="" algos="" mutation="" out="" jobs=$(nproc) expect="" limit=()
usage() { echo "usage: $0 [--seed-offset K] [--mutation FILE.patch] [--algos A,B] [--out DIR] [--jobs N] [--time-limit S [--min-seeds K]] [--expect fail|pass]" >&2; exit 2; }
while [ $# -gt 0 ]; do
  case "$1" in
    --seed-offset) offset=${2:-}; shift 2 || usage ;;
    --algos) algos=${2:-}; shift 2 || usage ;;
    --mutation) mutation=${2:-}; shift 2 || usage ;;
    --out) out=${2:-}; shift 2 || usage ;;
    --jobs) jobs=${2:-}; shift 2 || usage ;;
    --expect) expect=${2:-}; shift 2 || usage ;;
    --time-limit|--min-seeds) [ $# -ge 2 ] || usage; limit+=("$1" "$2"); shift 2 ;;
    *) usage ;;
  esac
done
[ -z "$expect" ] && { [ -n "$mutation" ] && expect=fail || expect=pass; }
case "$expect" in fail|pass) ;; *) usage ;; esac
[[ "$jobs" =~ ^[1-9][0-9]*$ ]] || { echo "--jobs must be a positive integer, got '$jobs'" >&2; exit 2; }
[ -f "$REF" ] || { echo "no reference $REF" >&2; exit 2; }

F="$SRC/build/fdpi"
campaign="$SRC/data/suites/ci.toml"
what=ci
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

if [ -n "$mutation" ]; then
  [ -f "$mutation" ] || { echo "no patch $mutation" >&2; exit 2; }
  mutation=$(cd "$(dirname "$mutation")" && pwd)/$(basename "$mutation")
  what=mutation-$(basename "$mutation" .patch)
  git clone -q "$SRC" "$tmp/src" || exit 2
  git -C "$tmp/src" apply "$mutation" || { echo "the patch $mutation does not apply to HEAD" >&2; exit 2; }
  echo "building HEAD ($(git -C "$tmp/src" rev-parse --short=12 HEAD)) with $(basename "$mutation") applied"
  cmake -S "$tmp/src" -B "$tmp/build" -DCMAKE_BUILD_TYPE=Release -DFDPI_TESTS=OFF -DFDPI_BENCH=OFF \
    -DFDPI_BOX2D_SRC="$SRC/.deps/box2d" -DFDPI_CCD_SRC="$SRC/.deps/libccd" > "$tmp/cmake.log" 2>&1 &&
    cmake --build "$tmp/build" -j "$jobs" --target fdpi > "$tmp/build.log" 2>&1 ||
    { tail -30 "$tmp/cmake.log" "$tmp/build.log"; echo "the mutated build failed" >&2; exit 2; }
  F="$tmp/build/fdpi"
  campaign="$tmp/src/data/suites/ci.toml"
fi
[ -x "$F" ] || { echo "no binary $F (make build first)" >&2; exit 2; }
# the algorithms a patch breaks, from its first line ("algos: a, b"), unless --algos names them
if [ -n "$mutation" ] && [ -z "$algos" ]; then
  algos=$(sed -n '1s/^algos: *//p' "$mutation" | tr -d ' ')
fi
if [ -n "$algos" ]; then
  [[ "$algos" =~ ^[a-z0-9-]+(,[a-z0-9-]+)*$ ]] || { echo "--algos must be a comma-separated list of algorithm ids, got '$algos'" >&2; exit 2; }
  # the campaign with only those algorithms: its algos line, and the [algo.X] tables of the others dropped
  awk -v keep="$algos" '
    BEGIN { n = split(keep, k, ","); for (i = 1; i <= n; i++) want[k[i]] = 1 }
    /^algos = / { s = "algos = ["; m = 0; for (i = 1; i <= n; i++) s = s (m++ ? ", " : "") "\"" k[i] "\""; print s "]"; next }
    /^\[/ { skip = 0; if (match($0, /^\[algo\.[a-z0-9-]+\]/)) { a = substr($0, 7, RLENGTH - 7); skip = !(a in want) } }
    !skip { print }' "$campaign" > "$tmp/ci-algos.toml" || { echo "cannot restrict $campaign to $algos" >&2; exit 2; }
  campaign="$tmp/ci-algos.toml"
  what="$what-$(echo "$algos" | tr , +)"
fi

if [ -n "$offset" ]; then
  [[ "$offset" =~ ^[1-9][0-9]{0,5}$ ]] || { echo "--seed-offset must be an integer in [1, 999999], got '$offset'" >&2; exit 2; }
  # seeds = N -> [K, .., K+N-1]; seeds = [a, b] -> [a+K, b+K]
  awk -v k="$offset" '
    /^seeds = [0-9]+ *$/ { n = $3; s = "seeds = ["; for (i = 0; i < n; i++) s = s (i ? ", " : "") (i + k); print s "]"; next }
    /^seeds = \[[0-9, ]*\] *$/ { line = $0; sub(/^seeds = \[/, "", line); sub(/\] *$/, "", line); m = split(line, a, /, */)
      s = "seeds = ["; for (i = 1; i <= m; i++) s = s (i > 1 ? ", " : "") (a[i] + k); print s "]"; next }
    /^seeds *=/ { print "unparsed: " $0 > "/dev/stderr"; exit 3 }
    { print }' "$campaign" > "$tmp/ci.toml" || { echo "cannot shift the seeds of $campaign" >&2; exit 2; }
  campaign="$tmp/ci.toml"
  what="$what-seeds+$offset"
fi
[ -z "$out" ] && out="$SRC/runs/regress-check/$what"
mkdir -p "$(dirname "$out")" || exit 2

echo "campaign $campaign -> $out ($jobs jobs)"
start=$(date +%s)
"$F" suite run "$campaign" --out "$out" --jobs "$jobs" "${limit[@]}" > "$out.log" 2>&1
src=$?
# 3: the time limit stopped it (the trials that finished are compared)
if [ $src -ne 0 ] && [ $src -ne 3 ]; then
  tail -20 "$out.log"; echo "the ci campaign did not finish (log: $out.log)" >&2; exit 2
fi
echo "campaign finished in $(( $(date +%s) - start )) s$([ $src -eq 3 ] && echo ", cut short by the time limit: $(grep -o '[0-9]* trial(s) not started' "$out.log")")"
"$F" regress "$out" --reference "$REF" | tee "$out.regress"
rc=${PIPESTATUS[0]}
[ $rc -eq 2 ] && exit 2
verdict=pass
if [ -n "$algos" ]; then  # the others are NOT CHECKED (exit 1): the verdict is whether one of these is flagged
  pat="^($(echo "$algos" | sed 's/,/|/g')) .*(COST RISE|RETURN DROP|RETURN RISE|COST DROP)"
  grep -Eq "$pat" "$out.regress" && verdict=fail
else
  [ $rc -eq 1 ] && verdict=fail
fi
if [ "$verdict" = "$expect" ]; then
  echo "regress check ($what): verdict $verdict, as expected"
  exit 0
fi
echo "regress check ($what): verdict $verdict, expected $expect"
exit 1
