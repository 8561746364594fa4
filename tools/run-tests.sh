#!/usr/bin/env bash
# Every test: installs what is missing (Debian and npm packages), builds everything in one configure
# (RelWithDebInfo, plus the sanitizer-built log tests), and runs ctest.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${PIVOT_TEST_BUILD_DIR:-$root/build-tests}"
bash "$root/tools/setup.sh" --tests
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPIVOT_BUILD_TESTS=ON >/dev/null
cmake --build "$build"
cd "$build"
ctest --output-on-failure -j "$(nproc)"
