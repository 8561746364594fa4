#!/usr/bin/env bash
# The shipped precondition model on executions it never saw: `pivot datagen` runs pivot's skill
# on fresh seeds (labels from the contact engine's outcomes, not from any model), then
# `pivot train --evaluate` scores every sample with the runtime engine. The model must rank
# successes above failures (ROC area) and beat the trivial classifier's balanced accuracy of 0.5
# by a margin. The seeds are past every range the shipped model was trained on. Where this CPU has
# the bf16 path, its probabilities on the same inputs must stay within the bound docs/inference.md
# states for this model (largest difference 0.02, at most 1 % of decisions at 0.5 changed).
# Usage: shipped_model_metrics.sh PIVOT_BINARY MODEL.pvw SCRATCH_DIR MIN_ROC_AREA MIN_BALANCED
set -euo pipefail
pivot="$1"
model="$2"
dir="$3"
min_auc="$4"
min_balanced="$5"
rm -rf "$dir"
mkdir -p "$dir"
"$pivot" datagen --out "$dir/shards" --first-seed 90001 --scenes 60 --shard-scenes 30 \
  --workers 2 --params-per-scene 20 --executed-only
if out="$("$pivot" train --evaluate "$model" "$dir/shards" --threads 2 --compare-isa avx512bf16 2>&1)"; then
  echo "$out"
  largest="$(sed -n 's/.*largest \([0-9.e+-]*\);.*/\1/p' <<<"$out")"
  flips="$(sed -n 's/.*; \([0-9]*\) of \([0-9]*\) decisions.*/\1 \2/p' <<<"$out")"
  [ -n "$largest" ] && [ -n "$flips" ] || { echo "FAIL: no bf16 comparison in the output"; exit 1; }
  awk -v l="$largest" -v f="$flips" 'BEGIN { split(f, x, " ");
    if (l + 0 > 0.02) { printf "FAIL: bf16 moved a probability by %s > 0.02\n", l; exit 1 }
    if (x[1] * 100 > x[2]) { printf "FAIL: bf16 changed %s of %s decisions\n", x[1], x[2]; exit 1 }
    printf "bf16 within its bound: largest %s, %s of %s decisions\n", l, x[1], x[2] }'
  line="$(head -1 <<<"$out")"
elif grep -q "not available\|not supported" <<<"$out"; then
  echo "bf16 comparison skipped: $out"
  line="$("$pivot" train --evaluate "$model" "$dir/shards" --threads 2 | head -1)"
  echo "$line"
else
  echo "$out"
  exit 1
fi
auc="$(sed -n 's/.*ROC area \([0-9.]*\).*/\1/p' <<<"$line")"
balanced="$(sed -n 's/.*balanced accuracy \([0-9.]*\).*/\1/p' <<<"$line")"
[ -n "$auc" ] && [ -n "$balanced" ] || { echo "FAIL: no metrics in the output"; exit 1; }
awk -v a="$auc" -v b="$balanced" -v ma="$min_auc" -v mb="$min_balanced" 'BEGIN {
  if (a + 0 < ma + 0) { printf "FAIL: ROC area %s < %s\n", a, ma; exit 1 }
  if (b + 0 < mb + 0) { printf "FAIL: balanced accuracy %s < %s\n", b, mb; exit 1 }
  printf "shipped_model_ok: ROC area %s >= %s, balanced accuracy %s >= %s\n", a, ma, b, mb }'
