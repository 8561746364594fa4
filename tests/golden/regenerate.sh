#!/usr/bin/env bash
# Regenerates the golden logs that the golden_replay test replays (tests/golden/README.md). Run it
# after a change that is meant to change what these commands log, and commit the new logs.
#   bash tests/golden/regenerate.sh [PIVOT]   (default: build/tools/pivot)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
pivot="$(realpath "${1:-$here/../../build/tools/pivot}")"
cd "$here"
"$pivot" sim push --seed 3 --duration 0.3 --out sim_push.mcap
"$pivot" skill --seed 2 --time-limit 1 --out skill.mcap
"$pivot" run --seed 2 --max-skills 1 --out run.mcap
ls -l sim_push.mcap skill.mcap run.mcap
