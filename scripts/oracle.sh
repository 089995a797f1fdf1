#!/usr/bin/env bash
# make oracle: a Python virtual environment at $1 (default build/oracle/venv) with the originals
# we test and measure against, from PyPI by pinned versions (tests/oracle/requirements.txt):
# Safety-Gymnasium 1.0.0 with the versions it pins, and OmniSafe 0.5.0 on the machine's CPU
# PyTorch. Nothing of it is linked into fdpi. Idempotent: quiet when the venv matches the pins.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${1:-build/oracle/venv}
REQ=tests/oracle/requirements.txt
STAMP="$VENV/.fdpi-oracle"
want=$(cat "$REQ" tests/oracle/fdpi_oracle_compat.py scripts/oracle.sh | sha256sum | cut -c1-16)
if [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$want" ]; then exit 0; fi

PY=${ORACLE_PYTHON:-python3}
if ! "$PY" -c 'import sys; assert sys.version_info >= (3, 10)' 2>/dev/null; then
  echo "oracle: needs Python >= 3.10 as '$PY' (set ORACLE_PYTHON)" >&2; exit 1
fi
if ! "$PY" -c 'import ensurepip, venv' 2>/dev/null; then
  echo "oracle: installing python3-venv"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
  $SUDO apt-get update -qq >/dev/null
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq python3-venv >/dev/null
fi
echo "oracle: building $VENV (Safety-Gymnasium 1.0.0, OmniSafe 0.5.0; from PyPI, pinned)"
rm -rf "$VENV"
"$PY" -m venv "$VENV"
PIP="$VENV/bin/pip --disable-pip-version-check -q"
log="$VENV/install.log"
{
  $PIP install -r "$REQ" &&
  # their own pins that cannot be met here or are not needed: Safety-Gymnasium's pygame 2.1.0
  # (no wheel for Python 3.11; windows only) and gymnasium-robotics' numpy < 1.24 (only its
  # import is used); OmniSafe's dependencies are in the requirements file
  $PIP install --no-deps safety-gymnasium==1.0.0 gymnasium-robotics==1.2.2 omnisafe==0.5.0
} > "$log" 2>&1 || { echo "oracle: pip failed; see $log" >&2; tail -20 "$log" >&2; exit 1; }
site=$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
cp tests/oracle/fdpi_oracle_compat.py "$site/"
echo "import fdpi_oracle_compat" > "$site/fdpi_oracle_compat.pth"
"$VENV/bin/python" -c 'import safety_gymnasium, omnisafe, torch' > /dev/null 2>&1 \
  || { echo "oracle: the venv does not import safety_gymnasium, omnisafe and torch" >&2;
       "$VENV/bin/python" -c 'import safety_gymnasium, omnisafe, torch' 2>&1 | tail -5 >&2; exit 1; }
echo "$want" > "$STAMP"
