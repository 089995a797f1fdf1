#!/usr/bin/env bash
# The cost/return regression check: the `ci` campaign (data/suites/ci.toml), then
# `fdpi regress` against the committed reference (data/regress/ci-reference.json).
#
#   scripts/regress_check.sh                       the build in build/ (what .ci/run does)
#   scripts/regress_check.sh --seeds 10-19         the same binary on other seeds (a false-alarm check)
#   scripts/regress_check.sh --mutation FILE.patch HEAD with the patch applied, built in a
#                                                  temporary clone (a check that regress has teeth)
#
# Options: --out DIR (the campaign folder; default runs/regress-check/<what>), --jobs N,
# --expect fail|pass (exit 0 only when regress gave that verdict; default pass, and fail for
# --mutation). Prints regress's table; exit 0 when the verdict is the expected one, 1 when it
# is not, 2 on bad usage or a build / campaign failure.
set -uo pipefail
SRC=$(cd "$(dirname "$0")/.." && pwd)
REF="$SRC/data/regress/ci-reference.json"
seeds="" mutation="" out="" jobs=$(nproc) expect=""
usage() { echo "usage: $0 [--seeds A-B] [--mutation FILE.patch] [--out DIR] [--jobs N] [--expect fail|pass]" >&2; exit 2; }
while [ $# -gt 0 ]; do
  case "$1" in
    --seeds) seeds=${2:-}; shift 2 || usage ;;
    --mutation) mutation=${2:-}; shift 2 || usage ;;
    --out) out=${2:-}; shift 2 || usage ;;
    --jobs) jobs=${2:-}; shift 2 || usage ;;
    --expect) expect=${2:-}; shift 2 || usage ;;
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

if [ -n "$seeds" ]; then
  [[ "$seeds" =~ ^([0-9]+)-([0-9]+)$ ]] && [ "${BASH_REMATCH[1]}" -le "${BASH_REMATCH[2]}" ] ||
    { echo "--seeds must be A-B with A <= B, got '$seeds'" >&2; exit 2; }
  list=$(seq -s ", " "${BASH_REMATCH[1]}" "${BASH_REMATCH[2]}")
  sed "s/^seeds = .*/seeds = [$list]/" "$campaign" > "$tmp/ci.toml"
  grep -q "^seeds = \[$list\]" "$tmp/ci.toml" || { echo "cannot set the seeds of $campaign" >&2; exit 2; }
  campaign="$tmp/ci.toml"
  what="$what-seeds-$seeds"
fi
[ -z "$out" ] && out="$SRC/runs/regress-check/$what"
mkdir -p "$(dirname "$out")" || exit 2

echo "campaign $campaign -> $out ($jobs jobs)"
start=$(date +%s)
"$F" suite run "$campaign" --out "$out" --jobs "$jobs" > "$out.log" 2>&1 ||
  { tail -20 "$out.log"; echo "the ci campaign did not finish (log: $out.log)" >&2; exit 2; }
echo "campaign finished in $(( $(date +%s) - start )) s"
"$F" regress "$out" --reference "$REF"
rc=$?
[ $rc -eq 2 ] && exit 2
verdict=pass
[ $rc -eq 1 ] && verdict=fail
if [ "$verdict" = "$expect" ]; then
  echo "regress check ($what): verdict $verdict, as expected"
  exit 0
fi
echo "regress check ($what): verdict $verdict, expected $expect"
exit 1
