#!/usr/bin/env bash
# ehlc setup: installs the Debian packages the project needs (if any is missing), builds,
# and then does what was asked:
#
#   ./setup.sh          install and build (release preset: build/release)
#   ./setup.sh run      ... then run the default scenario:  build/release/ehlc run
#   ./setup.sh test     ... then build and run the whole test suite: release, ASan+UBSan, TSan
#   ./setup.sh bench    ... then run the benchmarks
#
# Needs root or sudo only when a package is missing.
set -euo pipefail
cd "$(dirname "$0")"

PACKAGES=(
  cmake ninja-build g++ pkg-config
  libeigen3-dev zlib1g-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libfuzzylite-dev
  libcli11-dev libtomlplusplus-dev nlohmann-json3-dev
  python3-matplotlib python3-numpy
  clang libclang-rt-14-dev
  rt-tests
)

install_packages() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "setup: installing ${missing[*]}"
  local sudo=()
  [ "$(id -u)" -eq 0 ] || sudo=(sudo)
  "${sudo[@]}" apt-get update -q
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
}

build() {  # build PRESET
  cmake --preset "$1" >/dev/null
  cmake --build --preset "$1"
}

test_preset() {  # test PRESET
  build "$1"
  ctest --preset "$1" -j "$(nproc)"
}

install_packages
case "${1:-build}" in
  build) build release ;;
  run) build release && ./build/release/ehlc run ;;
  results) build release && ./build/release/ehlc results ;;
  test)
    test_preset release
    test_preset asan
    test_preset tsan
    ;;
  bench)
    build release
    for b in build/release/bench/ehlc_bench_*; do "$b"; done
    ;;
  *) echo "usage: $0 [build|run|results|test|bench]" >&2; exit 2 ;;
esac
