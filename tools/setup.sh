#!/usr/bin/env bash
# Installs what pivot needs from Debian's packages (and, with --tests, the npm packages its tests use).
# Idempotent and quick when everything is already there: it only calls apt-get for missing packages.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"

# One list: build tools, then libraries by the part that needs them (docs/dependencies.md says why).
packages=(
  build-essential cmake ninja-build pkg-config
  libzstd-dev liblz4-dev libprotobuf-dev protobuf-compiler libcli11-dev nlohmann-json3-dev
  libeigen3-dev libembree-dev liburdfdom-dev libosmesa6-dev libpng-dev
  libtorch-dev libopenblas0-pthread
  libfastrtps-dev libfastcdr-dev fastddsgen  # inference/dds: the precondition server
  coinor-libipopt-dev  # core: the HFVC synthesis QPs
  libfcl-dev  # sim: pick-and-place collision checks of the arm against the shelf and the object
  libpcl-dev libopencv-dev  # core: perception's cloud conditioning and depth-image filtering
)
test_packages=(
  libgtest-dev libgmock-dev nodejs npm
  clang libclang-rt-dev  # tests/fuzz: libFuzzer targets (tools/fuzz.sh)
  time                   # tests/tools/cli_regressions.sh: peak memory of each pivot run
  slurm-wlm munge  # the one-node Slurm cluster of tests/tools/slurm_datagen.sh
)

want_tests=0
[[ "${1:-}" == "--tests" ]] && want_tests=1
((want_tests)) && packages+=("${test_packages[@]}")

missing=()
for p in "${packages[@]}"; do
  status="$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)"
  [[ "$status" == "installed" ]] || missing+=("$p")
done
# A Node.js that did not come from Debian (already on PATH) serves as well as Debian's.
if command -v node >/dev/null && command -v npm >/dev/null; then
  filtered=()
  for p in "${missing[@]}"; do [[ "$p" == nodejs || "$p" == npm ]] || filtered+=("$p"); done
  missing=("${filtered[@]}")
fi

if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# The independent MCAP reader the tests run (pinned by tests/node/package-lock.json).
if ((want_tests)); then
  cd "$root/tests/node"
  if [[ ! -d node_modules/@mcap/core || package-lock.json -nt node_modules/.package-lock.json ]]; then
    echo "setup: installing the npm packages of tests/node"
    npm ci --no-audit --no-fund --loglevel=error
  fi
fi
