#!/usr/bin/env bash
# make deps: install the Debian packages the build needs and unpack Box2D's Debian
# source package (for the static libbox2d the fdpi binary links). Idempotent; prints
# nothing when everything is already present.
set -euo pipefail
cd "$(dirname "$0")/.."

PKGS="cmake g++ make pkgconf libeigen3-dev libbox2d-dev libode-dev doctest-dev libbenchmark-dev dpkg-dev file"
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

# Box2D ships in Debian only as a shared library; the static fdpi binary is built
# against Debian's own source package, unpacked here (never vendored in the repo).
if [ ! -f "$BOX2D_DIR/include/box2d/box2d.h" ]; then
  echo "deps: fetching Box2D's Debian source package"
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
  tmp=$(mktemp -d)
  (cd "$tmp" && apt-get source -qq box2d >/dev/null 2>&1)
  dir=$(find "$tmp" -maxdepth 1 -type d -name 'box2d-*' | head -n 1)
  if [ -z "$dir" ] || [ ! -f "$dir/include/box2d/box2d.h" ]; then
    echo "deps: could not unpack Box2D's source package (apt-get source box2d)" >&2
    exit 1
  fi
  mkdir -p .deps
  rm -rf "$BOX2D_DIR"
  mv "$dir" "$BOX2D_DIR"
  rm -rf "$tmp"
fi
