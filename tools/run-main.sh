#!/usr/bin/env bash
# The main job: installs what is missing, builds pivot (Release), and runs its default pipeline.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/tools/setup.sh"
cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DPIVOT_BUILD_TESTS=OFF >/dev/null
cmake --build "$root/build" --target pivot
mkdir -p "$root/out"
"$root/build/tools/pivot" demo --out "$root/out/demo.mcap" "$@"
