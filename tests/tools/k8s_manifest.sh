#!/usr/bin/env bash
# tools/k8s/datagen-job.yaml, checked without a cluster: it is an Indexed Job whose completions
# cover its range, and its container's command line, run here as the Job controller would run it
# (JOB_COMPLETION_INDEX set, the manifest's environment with a small range, /data mapped to a
# scratch folder), writes exactly the shard of that index.
# Usage: k8s_manifest.sh PIVOT_BINARY MANIFEST SCRATCH_DIR
set -euo pipefail
pivot="$(readlink -f "$1")"
manifest="$2"
dir="$3"
fail() {
  echo "FAIL: $*"
  exit 1
}
grep -q '^  completionMode: Indexed' "$manifest" || fail "not an Indexed Job"
value() { # the value of env variable $1 in the manifest
  awk -v name="$1" '$0 ~ "- name: " name "$" { getline; sub(/.*value: /, ""); gsub(/"/, ""); print; exit }' "$manifest"
}
completions="$(awk '/^  completions:/ { print $2 }' "$manifest")"
scenes="$(value DATAGEN_SCENES)"
shard_scenes="$(value DATAGEN_SHARD_SCENES)"
[[ "$completions" == $(((scenes + shard_scenes - 1) / shard_scenes)) ]] ||
  fail "completions $completions do not cover $scenes scenes in shards of $shard_scenes"
# The folded (>-) shell line: the lines after "- >-" up to "env:", joined with spaces.
line="$(awk '/- >-/ { on = 1; next } /^ *env:/ { on = 0 } on { sub(/^ +/, ""); printf "%s ", $0 }' "$manifest")"
[[ "$line" == *'--shard "$JOB_COMPLETION_INDEX"'* ]] || fail "the command does not use JOB_COMPLETION_INDEX: $line"
rm -rf "$dir"
mkdir -p "$dir/bin"
ln -s "$pivot" "$dir/bin/pivot"
line="${line//\/data/$dir}"
PATH="$dir/bin:$PATH" JOB_COMPLETION_INDEX=1 DATAGEN_FIRST_SEED=41 DATAGEN_SCENES=4 \
  DATAGEN_SHARD_SCENES=2 DATAGEN_ARGS="--params-per-scene 1" /bin/sh -c "$line" ||
  fail "the manifest's command failed: $line"
shards=("$dir"/pivot-data/*.mcap)
[[ ${#shards[@]} == 1 && "$(basename "${shards[0]}")" == seeds-000000000043-000000000044.mcap ]] ||
  fail "wrote ${shards[*]}, not shard 1 (seeds 43 and 44)"
"$pivot" log validate "${shards[0]}" >/dev/null || fail "the shard does not validate"
echo "k8s_manifest_ok: $completions indexed completions; index 1 wrote $(basename "${shards[0]}")"
