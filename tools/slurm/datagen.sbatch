#!/usr/bin/env bash
# pivot datagen as a Slurm job array: array task i writes shard i of a seed range into a folder
# that every node sees (docs/datagen.md). The range comes from the environment:
#
#   sbatch --array=0-99 --export=ALL,PIVOT=/opt/pivot/bin/pivot,DATAGEN_OUT=/shared/pivot-data,\
#   DATAGEN_FIRST_SEED=1,DATAGEN_SCENES=10000,DATAGEN_SHARD_SCENES=100 tools/slurm/datagen.sbatch
#
# DATAGEN_OUT (required): the shared output folder. DATAGEN_SCENES (required), DATAGEN_FIRST_SEED
# (1), DATAGEN_SHARD_SCENES (10): the range and its shards; the array is 0 to
# ceil(scenes / shard scenes) - 1. DATAGEN_ARGS: more `pivot datagen` options (the same for every
# task, e.g. "--params-per-scene 20"). PIVOT: the pivot binary (default: pivot on PATH).
#
# Retries: a failed attempt is run again in place, up to DATAGEN_ATTEMPTS (3) attempts, each
# DATAGEN_RETRY_DELAY (5) seconds after the last. Each attempt skips its shard if a finished copy
# validates and redoes a partial one, so a task never counts half a shard. --requeue lets Slurm
# start the task again on another node when its node fails; the same rule makes that safe. A
# task that is still failing after its attempts exits 1; `sbatch --array=<those indices>` with
# the same environment finishes the dataset, and shards already done are skipped.
#SBATCH --job-name=pivot-datagen
#SBATCH --cpus-per-task=1
#SBATCH --mem-per-cpu=2G
#SBATCH --time=04:00:00
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=pivot-datagen-%A_%a.out
set -uo pipefail

: "${DATAGEN_OUT:?DATAGEN_OUT must name the shared output folder}"
: "${DATAGEN_SCENES:?DATAGEN_SCENES must give the number of scenes of the range}"
: "${SLURM_ARRAY_TASK_ID:?submit this as a job array (sbatch --array=0-N)}"
pivot="${PIVOT:-pivot}"
attempts="${DATAGEN_ATTEMPTS:-3}"

for ((attempt = 1; attempt <= attempts; attempt++)); do
  echo "datagen: array task ${SLURM_ARRAY_TASK_ID}, attempt ${attempt} of ${attempts}," \
    "on $(hostname), restart count ${SLURM_RESTART_COUNT:-0}"
  # DATAGEN_ARGS is split into words on purpose: it holds options.
  # shellcheck disable=SC2086
  if "$pivot" datagen --quiet --out "$DATAGEN_OUT" --first-seed "${DATAGEN_FIRST_SEED:-1}" \
    --scenes "$DATAGEN_SCENES" --shard-scenes "${DATAGEN_SHARD_SCENES:-10}" \
    --shard "$SLURM_ARRAY_TASK_ID" ${DATAGEN_ARGS:-}; then
    echo "datagen: array task ${SLURM_ARRAY_TASK_ID} done"
    exit 0
  fi
  echo "datagen: array task ${SLURM_ARRAY_TASK_ID}, attempt ${attempt} failed" >&2
  ((attempt < attempts)) && sleep "${DATAGEN_RETRY_DELAY:-5}"
done
echo "datagen: array task ${SLURM_ARRAY_TASK_ID} failed ${attempts} times" >&2
exit 1
