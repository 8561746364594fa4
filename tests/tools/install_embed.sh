#!/usr/bin/env bash
# pivot installed and embedded (docs/install.md): `cmake --install` of the build into a scratch
# prefix, its layout and its CMake package free of build and source paths; the installed programs
# finding their data under the prefix (and failing, naming the prefix's file, when it is taken
# away); the example host program (docs/examples/host) configured and built out of tree against
# the prefix with Ninja and run: the object perceived within 1 cm and 10° of the truth, parameters
# scored, the same probabilities over Fast DDS, a plan. Then `cpack -G DEB`, the package's
# Depends, the package extracted with dpkg-deb into a scratch root, and the example built against
# that root and run again.
#
# Usage: install_embed.sh BUILD_DIR SCRATCH_DIR DDS_DOMAIN
# Exits 77 (ctest: skipped) only where cmake, ninja, cpack, dpkg-deb or dpkg-shlibdeps is missing.
set -uo pipefail
build="$(cd "$1" && pwd)"
dir="$(mkdir -p "$2" && cd "$2" && pwd)"
domain="$3"
src="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
example="$src/docs/examples/host"
skip=77
unset PIVOT_DATA_DIR  # the lookup without the override is what is tested (set where it is)

for tool in cmake ninja cpack dpkg-deb dpkg-shlibdeps; do
  if ! command -v "$tool" >/dev/null; then
    echo "SKIP: $tool is not installed (tools/setup.sh installs it)"
    exit $skip
  fi
done

fail() {
  echo "install_embed: FAIL: $*"
  exit 1
}
# Runs a command with its output in $dir/$1.log; on failure shows its end and fails.
logged() {
  local name="$1"
  shift
  "$@" >"$dir/$name.log" 2>&1 || { tail -n 40 "$dir/$name.log"; fail "$name: $*"; }
}

rm -rf "$dir"
mkdir -p "$dir"
prefix="$dir/prefix"

# --- cmake --install: the layout.
start=$SECONDS
logged install cmake --install "$build" --prefix "$prefix"
for f in bin/pivot bin/pivot-run bin/pivot-train bin/pivot-dds \
  lib/libpivot_logs.a lib/libpivot_proto.a lib/libpivot_schemas.a lib/libpivot_core.a \
  lib/libpivot_sim.a lib/libpivot_inference.a lib/libpivot_serve.a lib/libpivot_dds_types.a \
  include/pivot/logs/status.hpp include/pivot/perception.hpp include/pivot/planner.hpp \
  include/pivot/sim/task.hpp include/pivot/inference/engine.hpp include/pivot/dds/client.hpp \
  include/pivot/proto/pivot/RunInfo.pb.h include/pivot/proto/foxglove/PointCloud.pb.h \
  share/pivot/sim/panda.urdf share/pivot/models/precondition_skill_medium.pvw \
  share/pivot/proto/pivot/RunInfo.proto share/pivot/idl/precondition.idl \
  lib/cmake/pivot/pivotConfig.cmake lib/cmake/pivot/pivotConfigVersion.cmake \
  lib/cmake/pivot/pivotTargets.cmake; do
  [[ -e "$prefix/$f" ]] || fail "cmake --install did not install $f"
done
# The package names neither the source nor the build tree (the exported targets are relocatable,
# and no compile definition pointing into the sources leaks into them).
if grep -rn -e "$src" -e "$build" "$prefix/lib/cmake/pivot"; then
  fail "the installed CMake package names the source or build tree"
fi
grep -q "INTERFACE_COMPILE_DEFINITIONS" "$prefix/lib/cmake/pivot/pivotTargets.cmake" &&
  fail "an exported target carries compile definitions"
echo "installed into the prefix in $((SECONDS - start)) s"

# --- The installed programs find their data under the prefix.
data="$prefix/share/pivot"
logged scene "$prefix/bin/pivot" sim scene --seed 7 --out "$dir/scene.mcap"
mv "$data/sim/panda.urdf" "$dir/panda.urdf.away"
"$prefix/bin/pivot" sim scene --seed 7 --out "$dir/scene-no-urdf.mcap" >"$dir/no-urdf.log" 2>&1 &&
  fail "pivot sim scene ran without the prefix's panda.urdf"
grep -qF "$data/sim/panda.urdf" "$dir/no-urdf.log" ||
  { cat "$dir/no-urdf.log"; fail "the error does not name the prefix's panda.urdf"; }
mv "$dir/panda.urdf.away" "$data/sim/panda.urdf"
model="$data/models/precondition_skill_medium.pvw"
mv "$model" "$dir/model.away"
"$prefix/bin/pivot" run --seed 2 --max-skills 1 --out "$dir/run.mcap" >"$dir/no-model.log" 2>&1 &&
  fail "pivot run ran without the prefix's model"
grep -qF "$model" "$dir/no-model.log" ||
  { cat "$dir/no-model.log"; fail "the error does not name the prefix's model"; }
mv "$dir/model.away" "$model"
# `pivot serve` (pivot-dds, run from pivot's folder) defaults to the prefix's model.
logged serve-help "$prefix/bin/pivot" serve --help
grep -qF "$model" "$dir/serve-help.log" || fail "pivot serve's default model is not the prefix's"
# PIVOT_DATA_DIR overrides the lookup, also for the build tree's programs.
PIVOT_DATA_DIR="$dir/nowhere" "$build/tools/pivot" sim scene --seed 7 --out "$dir/x.mcap" \
  >"$dir/env.log" 2>&1 && fail "pivot ran with PIVOT_DATA_DIR naming no folder"
grep -qF "$dir/nowhere/sim/panda.urdf" "$dir/env.log" ||
  { cat "$dir/env.log"; fail "PIVOT_DATA_DIR is not where pivot looked"; }
echo "the installed programs find their data under the prefix"

# --- The example host program, out of tree against a prefix: configure, build, run, check.
# Usage: host_check NAME PREFIX_PATH DDS_DOMAIN
host_check() {
  local name="$1" prefix_path="$2" dds="$3" bdir="$dir/host-$1" out="$dir/host-$1.out"
  local t0=$SECONDS
  logged "host-$name-configure" cmake -S "$example" -B "$bdir" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_PREFIX_PATH="$prefix_path"
  grep -qx "pivot_DIR:PATH=$prefix_path/lib/cmake/pivot" "$bdir/CMakeCache.txt" ||
    fail "$name: find_package(pivot) did not find the package under $prefix_path"
  # Every include directory of the build is the prefix's or the system's.
  local bad
  bad="$(grep -oE '(-I|-isystem )[^ ]+' "$bdir/build.ninja" | sed -E 's/^(-I|-isystem )//' |
    sort -u | grep -v -e "^$prefix_path/" -e "^/usr/")"
  [[ -z "$bad" ]] || fail "$name: the example includes from outside the prefix: $bad"
  logged "host-$name-build" cmake --build "$bdir" -j2
  echo "$name: example configured and built in $((SECONDS - t0)) s"
  t0=$SECONDS
  logged "host-$name-run" "$bdir/pivot_host" --seed 2 --dds-domain "$dds"
  cp "$dir/host-$name-run.log" "$out"
  cat "$out"
  grep -qx "data: $prefix_path/share/pivot" "$out" || fail "$name: the data is not the package's"
  # Perceived within 1 cm and 10° of the truth.
  local line pos rot
  line="$(grep '^perceived: ' "$out")" || fail "$name: no estimate"
  pos="$(sed -E 's/.*position error ([0-9.]+) mm.*/\1/' <<<"$line")"
  rot="$(sed -E 's/.*rotation error ([0-9.]+) deg.*/\1/' <<<"$line")"
  awk -v p="$pos" -v r="$rot" 'BEGIN { exit !(p < 10 && r < 10) }' ||
    fail "$name: perceived $pos mm and $rot deg from the truth"
  grep -qE '^parameters: [0-9]+ generated, [1-9][0-9]* with room for the hand' "$out" ||
    fail "$name: no parameter offered"
  grep -qE '^best 1: p = (0|1)\.[0-9]{3} ' "$out" || fail "$name: no scored parameter"
  # The server's probabilities are the in-process engine's.
  local diff
  diff="$(sed -nE 's/^dds: [1-9][0-9]* probabilities from the server, largest difference (.*)$/\1/p' "$out")"
  [[ -n "$diff" ]] || fail "$name: no scores over DDS"
  awk -v d="$diff" 'BEGIN { exit !(d < 1e-5) }' || fail "$name: DDS scores differ by $diff"
  grep -qE '^plan: (found|partial), [1-9][0-9]* actions' "$out" || fail "$name: no plan"
  grep -qE '^  1\. [a-z]+-[a-z]+ p = ' "$out" || fail "$name: the plan's first action is not printed"
  echo "$name: example ran in $((SECONDS - t0)) s"
}
host_check prefix "$prefix" "$domain"

# --- cpack -G DEB: the package, its Depends, extracted into a scratch root, the example again.
t0=$SECONDS
logged cpack cpack -G DEB --config "$build/CPackConfig.cmake" -B "$dir/deb"
deb="$(ls "$dir"/deb/pivot_*.deb 2>/dev/null | head -n 1)"
[[ -n "$deb" ]] || fail "cpack wrote no pivot_*.deb"
depends="$(dpkg-deb -f "$deb" Depends)"
echo "Depends: $depends"
for p in libzstd-dev liblz4-dev libprotobuf-dev nlohmann-json3-dev libeigen3-dev libembree-dev \
  liburdfdom-dev libosmesa6-dev libpng-dev libfcl-dev coinor-libipopt-dev libpcl-dev \
  libopencv-dev libfastrtps-dev libfastcdr-dev pkg-config; do
  grep -qE "(^|, )$p( |,|$)" <<<"$depends" || fail "the package does not depend on $p"
done
[[ "$(dpkg-deb -f "$deb" Version)" == 0.1.0 ]] || fail "the package's version is not 0.1.0"
root="$dir/root"
logged extract dpkg-deb -x "$deb" "$root"
[[ -x "$root/usr/bin/pivot" && -f "$root/usr/share/pivot/models/precondition_skill_medium.pvw" ]] ||
  fail "the package does not hold /usr/bin/pivot and the shipped model"
echo "packaged and extracted in $((SECONDS - t0)) s"
host_check deb "$root/usr" "$((domain + 1))"

echo "install_embed_ok"
