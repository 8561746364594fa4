#!/usr/bin/env bash
# The golden_replay test: replays every golden log into SCRATCH and fails on any divergence.
# Bit for bit, except where the inference engine takes its scalar path (PIVOT_INFERENCE_ISA=ref,
# or a CPU without AVX2): then the scores differ by float rounding, measured below 5e-7, and the
# replay compares within 1e-6 (tests/golden/README.md).
#   bash replay_golden.sh PIVOT GOLDEN_DIR SCRATCH
set -uo pipefail
pivot="$1" golden="$2" scratch="$3"
rm -rf "$scratch" && mkdir -p "$scratch"
tolerance=()
if [[ "${PIVOT_INFERENCE_ISA:-}" == ref ]] || ! grep -qw avx2 /proc/cpuinfo; then
  tolerance=(--tolerance 1e-6)
fi
failed=0
for log in "$golden"/*.mcap; do
  name="$(basename "$log")"
  if "$pivot" replay "$log" --out "$scratch/$name" "${tolerance[@]}"; then
    echo "golden: $name ok"
  else
    echo "golden: $name DIVERGED (bash tests/golden/regenerate.sh if the change is meant)"
    failed=1
  fi
done
[[ $failed == 0 ]] && echo golden_replay_ok
exit $failed
