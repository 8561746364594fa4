#!/usr/bin/env bash
# pivot's libFuzzer targets (tests/fuzz): builds them with clang in a configure of their own (the
# main build is not touched), replays the seed corpora and every saved crash under
# tests/fuzz/regressions/<target>/, then fuzzes each target for a bounded time.
#
#   bash tools/fuzz.sh [--seconds N] [TARGET...]    # default 60 s each; targets: mcap cloud scene urdf weights
#
# A crash stops the script with the input's path: copy it into tests/fuzz/regressions/<target>/
# (so every later run replays it) and fix the reader. New inputs libFuzzer finds stay in
# $PIVOT_FUZZ_BUILD_DIR/corpus (not in the repository).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${PIVOT_FUZZ_BUILD_DIR:-$root/build-fuzz}"
seconds=60
targets=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
    *) targets+=("$1"); shift ;;
  esac
done
[[ ${#targets[@]} -gt 0 ]] || targets=(mcap cloud scene urdf weights)

cmake -S "$root/tests/fuzz" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ >/dev/null
cmake --build "$build" --target $(printf 'fuzz_%s ' "${targets[@]}")

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
mkdir -p "$build/artifacts"
status=0
passed=0
for t in "${targets[@]}"; do
  bin="$build/fuzz_$t"
  seeds="$root/tests/fuzz/corpus/$t"
  regressions="$root/tests/fuzz/regressions/$t"
  work="$build/corpus/$t"
  mkdir -p "$work"
  extra=()
  # The MCAP conformance corpus seeds the MCAP target where it is present (it stays in shared/).
  if [[ $t == mcap && -d "$root/../shared/conformance/mcap" ]]; then extra+=("$root/../shared/conformance/mcap"); fi
  common=(-rss_limit_mb=2048 -timeout=10 -max_len=65536 -artifact_prefix="$build/artifacts/$t-")
  # Every seed and every saved crash must run clean.
  replay=("$seeds")
  [[ -d "$regressions" ]] && replay+=("$regressions")
  if ! "$bin" "${common[@]}" -runs=0 "${replay[@]}" >"$build/$t-replay.log" 2>&1; then
    echo "fuzz_$t: a seed or saved regression fails; see $build/$t-replay.log" >&2
    tail -30 "$build/$t-replay.log" >&2
    status=1
    continue
  fi
  if [[ $seconds -eq 0 ]]; then
    echo "fuzz_$t: seeds and saved regressions replayed clean"
    passed=$((passed + 1))
    continue
  fi
  start=$(date +%s)
  if "$bin" "${common[@]}" -max_total_time="$seconds" -print_final_stats=1 \
      "$work" "$seeds" "${extra[@]}" >"$build/$t-fuzz.log" 2>&1; then
    runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$build/$t-fuzz.log" | grep -o '[0-9]*$' || echo "?")
    echo "fuzz_$t: $(( $(date +%s) - start )) s, $runs runs, corpus $(ls "$work" | wc -l) inputs, no crash"
    passed=$((passed + 1))
  else
    echo "fuzz_$t: CRASH after $(( $(date +%s) - start )) s; input:" >&2
    grep -o "$build/artifacts/$t-[^ ]*" "$build/$t-fuzz.log" | head -1 >&2 || true
    tail -40 "$build/$t-fuzz.log" >&2
    status=1
  fi
done
echo "fuzz: $passed passed, $(( ${#targets[@]} - passed )) failed"
exit $status
