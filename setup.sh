#!/usr/bin/env bash
# ehlc setup: installs the Debian packages the project needs (if any is missing), builds,
# and then does what was asked:
#
#   ./setup.sh          install and build (release preset: build/release)
#   ./setup.sh run      ... then run the default scenario:  build/release/ehlc run
#   ./setup.sh test     ... then build and run the whole test suite: release, ASan+UBSan, TSan,
#                           and the lint (clang-format, clang-tidy, static checks), each stage timed
#   ./setup.sh results  ... then run every experiment and rewrite docs/results.md
#   ./setup.sh bench    ... then run the benchmarks
#
# Needs root or sudo only when a package is missing. tests/lint/check_packages.py fails when the
# build, the tests or the lint use something this list does not bring.
set -euo pipefail
cd "$(dirname "$0")"

PACKAGES=(
  cmake ninja-build g++ pkg-config            # the build
  libeigen3-dev zlib1g-dev                    # the engine
  libcli11-dev libtomlplusplus-dev nlohmann-json3-dev  # the command line, scenario files, JSON
  python3 python3-matplotlib python3-numpy    # the figures (io/plots)
  libgtest-dev libgmock-dev libbenchmark-dev  # tests and benchmarks
  libfuzzylite-dev                            # the benchmark peer and test oracle
  cyclonedds-dev cyclonedds-tools             # DDS: libddsc, idlc (the topic types), ddsperf
  iceoryx                                     # iox-roudi, for bench_dds's shared-memory design
  openssl                                     # DDS Security: the test PKI (security/make_test_pki.sh)
  rt-tests                                    # cyclictest, the latency peer
  stress-ng                                   # the latency benchmark's load (ehlc bench latency)
  systemd libsystemd-dev                      # systemd-analyze (the shipped units checked), sd_notify (ehlc serve)
  clang libclang-rt-14-dev                    # the libFuzzer preset
  clang-format clang-tidy                     # the lint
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

# Stages print their duration as they end, and the summary is printed however the run ends.
stage_times=()
stage() {  # stage NAME COMMAND...
  local name=$1 start=$SECONDS
  shift
  echo "== stage $name"
  "$@"
  stage_times+=("$(printf '%-8s %4d s' "$name" $((SECONDS - start)))")
  echo "== stage $name: $((SECONDS - start)) s"
}
summary() {
  local rc=$?
  [ ${#stage_times[@]} -gt 0 ] || return 0
  echo "== stage times (total ${SECONDS} s$([ $rc -eq 0 ] || echo ", FAILED"))"
  printf '   %s\n' "${stage_times[@]}"
}

export CTEST_PARALLEL_LEVEL=${CTEST_PARALLEL_LEVEL:-$(nproc)}
case "${1:-build}" in
  build) install_packages && build release ;;
  run) install_packages && build release && ./build/release/ehlc run ;;
  results) install_packages && build release && ./build/release/ehlc results ;;
  test)
    trap summary EXIT
    stage setup install_packages
    stage release cmake --workflow --preset release
    stage asan cmake --workflow --preset asan
    stage tsan cmake --workflow --preset tsan
    stage lint cmake --workflow --preset lint
    ;;
  bench)
    install_packages && build release
    for b in build/release/bench/ehlc_bench_*; do "$b"; done
    ;;
  *) echo "usage: $0 [build|run|results|test|bench]" >&2; exit 2 ;;
esac
