#!/usr/bin/env bash
# The main job: installs what is missing, builds pivot (Release), and runs its default pipeline:
# the closed task loop (perceive, plan, act, replan) on the default task.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/tools/setup.sh"
cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DPIVOT_BUILD_TESTS=OFF >/dev/null
cmake --build "$root/build" --target pivot
mkdir -p "$root/out"
"$root/build/tools/pivot" run --seed 2 --out "$root/out/run.mcap" --png-dir "$root/out/run" "$@"
"$root/build/tools/pivot" log info "$root/out/run.mcap"
