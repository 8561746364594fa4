#!/usr/bin/env bash
# Every test: installs what is missing (Debian and npm packages), builds everything in one configure
# (RelWithDebInfo, plus the sanitizer-built log tests), runs ctest, then builds the libFuzzer
# targets with clang in a configure of their own and fuzzes each for a short bounded time
# (PIVOT_FUZZ_SECONDS, 20 s by default; 0 replays the seeds and saved crashes only).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${PIVOT_TEST_BUILD_DIR:-$root/build-tests}"
bash "$root/tools/setup.sh" --tests
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPIVOT_BUILD_TESTS=ON >/dev/null
cmake --build "$build"
# A test that fails is run once more, and the run fails only if it fails again: the DDS delivery
# test has crashed once in many runs (docs/serve.md, "Known flake"), and a flake must not hide
# every other result. Its first failure is still printed in full.
(cd "$build" && ctest --output-on-failure -j "$(nproc)" --repeat until-pass:2)
PIVOT_FUZZ_BUILD_DIR="$build/fuzz" bash "$root/tools/fuzz.sh" --seconds "${PIVOT_FUZZ_SECONDS:-20}"
