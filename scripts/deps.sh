#!/usr/bin/env bash
# make deps: install the Debian packages the build needs and unpack the Debian source
# packages of Box2D and libccd (Debian ships both only as shared libraries; the static
# fdpi binary builds them from these sources). Idempotent; prints
# nothing when everything is already present.
set -euo pipefail
cd "$(dirname "$0")/.."

PKGS="cmake g++ make pkgconf libeigen3-dev pybind11-dev python3-dev python3-numpy python3-pytest libbox2d-dev libode-dev libccd-dev doctest-dev libbenchmark-dev zlib1g-dev nlohmann-json3-dev libsqlite3-dev libtomlplusplus-dev libboost-math-dev libxsmm-dev python3 dpkg-dev file"
BOX2D_DIR=.deps/box2d

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO=sudo

missing=""
for p in $PKGS; do
  if [ "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)" != "install ok installed" ]; then
    missing="$missing $p"
  fi
done

updated=0
apt_update() {
  if [ $updated -eq 0 ]; then
    $SUDO apt-get update -qq >/dev/null
    updated=1
  fi
}

if [ -n "$missing" ]; then
  echo "deps: installing$missing"
  apt_update
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq $missing >/dev/null
fi

# Box2D and libccd ship in Debian only as shared libraries (libode.a needs libccd's
# MPR routines); the static fdpi binary builds both from Debian's own source packages,
# unpacked here (never vendored in the repo).
deb_src_ready=0
fetch_source() {  # fetch_source <source package> <target dir> <file that proves it>
  local pkg=$1 target=$2 marker=$3
  [ -f "$target/$marker" ] && return 0
  echo "deps: fetching $pkg's Debian source package"
  if [ $deb_src_ready -eq 0 ]; then
    src_list=/etc/apt/sources.list.d/fdpi-deb-src.sources
    if ! grep -rqs '^Types:.*deb-src' /etc/apt/sources.list.d/ && ! grep -qs '^deb-src' /etc/apt/sources.list; then
      $SUDO tee "$src_list" >/dev/null <<'SRC'
Types: deb-src
URIs: http://deb.debian.org/debian
Suites: bookworm
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
SRC
      updated=0
    fi
    apt_update
    deb_src_ready=1
  fi
  local tmp dir
  tmp=$(mktemp -d)
  (cd "$tmp" && apt-get source -qq "$pkg" >/dev/null 2>&1)
  dir=$(find "$tmp" -maxdepth 1 -type d -name "$pkg-*" | head -n 1)
  if [ -z "$dir" ] || [ ! -f "$dir/$marker" ]; then
    echo "deps: could not unpack $pkg's source package (apt-get source $pkg)" >&2
    exit 1
  fi
  mkdir -p .deps
  rm -rf "$target"
  mv "$dir" "$target"
  rm -rf "$tmp"
}

fetch_source box2d "$BOX2D_DIR" include/box2d/box2d.h
fetch_source libccd .deps/libccd src/mpr.c
