#!/usr/bin/env bash
# Configures and builds one flavour of rotahrs into build/<flavour>.
#   scripts/build.sh release   Release, warnings as errors (the default)
#   scripts/build.sh asan      clang, AddressSanitizer + UndefinedBehaviorSanitizer
set -euo pipefail
cd "$(dirname "$0")/.."
flavour=${1:-release}
jobs=$(nproc)
case "$flavour" in
  release)
    cmake -S . -B build/release -DCMAKE_BUILD_TYPE=Release -DROTAHRS_WERROR=ON >/dev/null ;;
  asan)
    CC=clang CXX=clang++ cmake -S . -B build/asan -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DROTAHRS_SANITIZE=ON -DROTAHRS_WERROR=ON -DROTAHRS_BUILD_BENCH=OFF >/dev/null ;;
  *) echo "build.sh: unknown flavour '$flavour' (release, asan)" >&2; exit 2 ;;
esac
cmake --build "build/$flavour" -j"$jobs"
