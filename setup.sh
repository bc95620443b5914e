#!/usr/bin/env bash
# motopt quick start (Debian 12, as root).
#   ./setup.sh run    install missing Debian packages, build, run the main job (the HRP-2 kick)
#   ./setup.sh test   install missing Debian packages, build, run the tests (what .ci/run calls)
#   ./setup.sh deps   only install missing packages
set -euo pipefail
cd "$(dirname "$0")"
mode=${1:-run}

PKGS=(build-essential cmake pkg-config git libeigen3-dev coinor-libipopt-dev liburdfdom-dev libtinyxml2-dev
      libsqlite3-dev sqlite3 libcli11-dev nlohmann-json3-dev libxxhash-dev libtomlplusplus-dev libopenblas0-serial
      libboost-dev libyaml-cpp-dev liborocos-kdl-dev libkdl-parser-dev libgtest-dev libbenchmark-dev
      openmpi-bin libopenmpi-dev python3-matplotlib python3-numpy python3-pandas bc)

install_missing() {
  local missing=()
  for p in "${PKGS[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if ((${#missing[@]})); then
    echo "setup: installing ${missing[*]}" >&2
    if [ "$(id -u)" != 0 ]; then echo "setup: run as root to install packages" >&2; exit 1; fi
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi
}

build() {
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build build -j"$(nproc)"
}

install_missing
case "$mode" in
  deps) ;;
  run)  build; ./build/motopt run studies/kick.toml ;;
  test) build; cd build && ctest --output-on-failure -j"$(nproc)" ;;
  *) echo "usage: $0 [run|test|deps]" >&2; exit 2 ;;
esac
