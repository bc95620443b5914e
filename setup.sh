#!/usr/bin/env bash
# motopt quick start (Debian 12, as root).
#   ./setup.sh run    install missing Debian packages, build, run the main job (the HRP-2 kick)
#   ./setup.sh test   install missing Debian packages, build, run the tests (what .ci/run calls)
#   ./setup.sh deps   only install missing packages (Debian's, Chromium for the tests, and src/viewer/web's npm packages)
set -euo pipefail
cd "$(dirname "$0")"
mode=${1:-run}

PKGS=(build-essential cmake pkg-config git libeigen3-dev coinor-libipopt-dev libscotch-dev liburdfdom-dev libtinyxml2-dev
      libsqlite3-dev sqlite3 libcli11-dev nlohmann-json3-dev libxxhash-dev libtomlplusplus-dev libopenblas0-serial
      libboost-dev libyaml-cpp-dev liborocos-kdl-dev libkdl-parser-dev libgtest-dev libbenchmark-dev
      openmpi-bin libopenmpi-dev python3-matplotlib python3-numpy python3-pandas bc)
# Only for the tests: the page of `motopt view` is checked in headless Chromium.
TEST_PKGS=(chromium fonts-liberation)

install_missing() {
  local missing=()
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if ((${#missing[@]})); then
    echo "setup: installing ${missing[*]}" >&2
    if [ "$(id -u)" != 0 ]; then echo "setup: run as root to install packages" >&2; exit 1; fi
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi
}

# The page of `motopt view`: the npm packages of src/viewer/web (three.js, uPlot, esbuild), pinned
# by its package-lock.json, installed by `npm ci` when missing or older than the lock file. npm from
# Debian when there is none. Without them (no network) motopt builds without the page.
viewer_packages() {
  local web=src/viewer/web
  [ -f "$web/package-lock.json" ] || return 0
  [ "$web/node_modules/.package-lock.json" -nt "$web/package-lock.json" ] && return 0
  if ! command -v npm >/dev/null; then
    if [ "$(id -u)" != 0 ]; then echo "setup: no npm: run as root to install it (motopt view needs it)" >&2; return 0; fi
    echo "setup: installing npm" >&2
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends npm
  fi
  if ! (cd "$web" && npm ci --no-audit --no-fund); then
    echo "setup: npm ci in $web failed: motopt builds without the page of motopt view" >&2
    [ "$mode" != test ] || exit 1   # the tests check the page
  fi
}

build() {
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build build -j"$(nproc)"
}

install_missing "${PKGS[@]}"
[ "$mode" != test ] && [ "$mode" != deps ] || install_missing "${TEST_PKGS[@]}"
viewer_packages
case "$mode" in
  deps) ;;
  run)  build; ./build/motopt run studies/kick.toml ;;
  test) build; cd build && ctest --output-on-failure -j"$(nproc)" ;;
  *) echo "usage: $0 [run|test|deps]" >&2; exit 2 ;;
esac
