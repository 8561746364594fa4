#!/usr/bin/env bash
# The pivot command on bad input: non-zero exit and exactly one line on stderr that says why.
# Usage: cli_errors.sh PIVOT_BINARY SCRATCH_DIR
set -u
pivot="$1"
dir="$2"
mkdir -p "$dir"
fails=0
passes=0

expect_error() {  # expect_error "what it must say" args...
  local want="$1"
  shift
  local err rc lines
  err="$("$pivot" "$@" 2>&1 >/dev/null)"
  rc=$?
  lines="$(printf '%s' "$err" | grep -c '')"
  if [[ $rc -ne 0 && $lines -eq 1 && "$err" == *"$want"* ]]; then
    passes=$((passes + 1))
  else
    echo "FAIL: pivot $* -> rc=$rc, $lines lines: $err (wanted: $want)"
    fails=$((fails + 1))
  fi
}

printf 'not an mcap file at all' >"$dir/garbage.mcap"
"$pivot" demo --out "$dir/good.mcap" >/dev/null || { echo "FAIL: demo"; exit 1; }
head -c 100000 "$dir/good.mcap" >"$dir/cut.mcap"
cp "$dir/good.mcap" "$dir/flipped.mcap"
printf '\xff' | dd of="$dir/flipped.mcap" bs=1 seek=5000 conv=notrunc status=none

expect_error "A subcommand is required" log
expect_error "frobnicate" frobnicate
expect_error "cannot open $dir/none.mcap" log info "$dir/none.mcap"
expect_error "bad magic at byte 0" log validate "$dir/garbage.mcap"
expect_error "bad closing magic" log info "$dir/cut.mcap"
expect_error "CRC mismatch" log validate "$dir/flipped.mcap"
expect_error "IN and OUT must differ" log recover "$dir/cut.mcap" "$dir/cut.mcap"
expect_error "--seed" demo --seed notanumber
expect_error "cannot create /proc/x.mcap" demo --out /proc/x.mcap

# Scenes: a bad scene file names its field; render names a missing camera.
"$pivot" sim scene --seed 3 --out "$dir/s3.mcap" --save-scene "$dir/s3.json" >/dev/null || { echo "FAIL: sim scene"; exit 1; }
sed 's/"depth": 0\./"depth": -0./' "$dir/s3.json" >"$dir/bad.json"
expect_error "shelf.depth must be positive" sim scene --scene "$dir/bad.json" --out "$dir/bad.mcap"
expect_error "no camera named \"nope\"" render "$dir/s3.mcap" --camera nope --out "$dir/r"
if "$pivot" render "$dir/s3.mcap" --camera front --out "$dir/r" >/dev/null && [[ -s "$dir/r/front.png" ]]; then
  passes=$((passes + 1))
else
  echo "FAIL: render of a logged scene"
  fails=$((fails + 1))
fi

# Perception on a logged scene; a log without a cloud is named.
if "$pivot" perceive "$dir/s3.mcap" --out "$dir/p3.mcap" | grep -q "^estimate: " && "$pivot" log validate "$dir/p3.mcap" >/dev/null; then
  passes=$((passes + 1))
else
  echo "FAIL: perceive a logged scene"
  fails=$((fails + 1))
fi
expect_error "has no readable point cloud on /nope" perceive "$dir/s3.mcap" --topic /nope --out "$dir/none.mcap"
# Perception on cloud files: an input that is not .pcd, .ply or .mcap is named by its extension;
# a failure after the reader dropped non-finite points says so (perception counts only its own).
expect_error "$dir/cloud.xyz: unknown extension '.xyz' (perceive reads .pcd, .ply and .mcap files)" perceive "$dir/cloud.xyz" --out "$dir/none.mcap"
expect_error "$dir/cloud.TXT: unknown extension '.TXT' (perceive reads" perceive "$dir/cloud.TXT" --out "$dir/none.mcap"
expect_error "$dir/cloud: no extension (perceive reads" perceive "$dir/cloud" --out "$dir/none.mcap"
printf 'FIELDS x y z\nPOINTS 4\nDATA ascii\nnan 0 0\n0 inf 0\n1 2 3\n4 5 6\n' >"$dir/nan.PCD"
expect_error "perception: the file's 2 non-finite points were dropped by the reader: cloud has 2 finite points" perceive "$dir/nan.PCD" --out "$dir/none.mcap"

# The skill: bad requests are refused with the reason; a run writes a log whose result decodes.
expect_error "--param 99999 is not in 0.." skill --seed 3 --truth --param 99999 --out "$dir/skill.mcap"
expect_error "--time-limit must be in (0, 60]" skill --seed 3 --time-limit 0 --out "$dir/skill.mcap"
expect_error "noise must be non-negative" skill --seed 3 --position-noise -1 --out "$dir/skill.mcap"
if "$pivot" skill --seed 3 --truth --out "$dir/skill.mcap" | grep -q "precondition" &&
   "$pivot" log cat "$dir/skill.mcap" --topic /skill/result | grep -q "precondition_satisfied\|parameter_type"; then
  passes=$((passes + 1))
else
  echo "FAIL: pivot skill run and its logged result"
  fails=$((fails + 1))
fi

# Data generation and merging: bad options and inputs are named.
expect_error "datagen: --out is required" datagen --scenes 3
expect_error "datagen: --scenes must be 1 or more" datagen --out "$dir/dg"
expect_error "datagen: shard 5 is past the last one (2 shards of 2 scenes cover 4 scenes)" datagen --out "$dir/dg" --scenes 4 --shard-scenes 2 --shard 5
expect_error "params_per_scene is -1, not 0 (all) or more" datagen --out "$dir/dg" --scenes 1 --params-per-scene -1
expect_error "needs 0 < min <= max" datagen --out "$dir/dg" --scenes 1 --scale-min 1.4
expect_error "datagen stats: $dir/none: no such file or folder" datagen stats "$dir/none"
expect_error "merge: $dir/none.mcap: no such file or folder" log merge "$dir/m.mcap" "$dir/none.mcap"
expect_error "merge: the output $dir/good.mcap is also an input" log merge "$dir/good.mcap" "$dir/good.mcap"
expect_error "bad closing magic" log merge "$dir/m.mcap" "$dir/good.mcap" "$dir/cut.mcap"

# Deterministic: the same command line gives the same log, byte for byte (the log records its
# command line, so both runs write demo.mcap, each in its own folder).
mkdir -p "$dir/again1" "$dir/again2"
(cd "$dir/again1" && "$pivot" demo --seed 4 --out demo.mcap >/dev/null) && (cd "$dir/again2" && "$pivot" demo --seed 4 --out demo.mcap >/dev/null)
if cmp -s "$dir/again1/demo.mcap" "$dir/again2/demo.mcap"; then
  passes=$((passes + 1))
else
  echo "FAIL: two runs of the same seed wrote different logs"
  fails=$((fails + 1))
fi

# pivot run: bad task files, modes and models, each one line naming what was wrong.
printf '{"scene": {}, "goal": {"position": [0, 1], "quaternion_xyzw": [0, 0, 0, 1]}}' >"$dir/bad_task.json"
"$pivot" run --seed 3 --max-skills 1 --out "$dir/run3.mcap" --save-task "$dir/task3.json" >/dev/null ||
  { echo "FAIL: pivot run --seed 3"; fails=$((fails + 1)); }
"$pivot" sim scene --seed 3 --out "$dir/scene3.mcap" --save-scene "$dir/scene3.json" >/dev/null
printf '{"scene": %s, "goal": {"position": [0, 0.4, 0.2], "quaternion_xyzw": [0, 0, 0, 2]}}' \
  "$(cat "$dir/scene3.json")" >"$dir/bad_quat.json"
printf '{"scene": %s, "goal": {"position": [3, 0.4, 0.2], "quaternion_xyzw": [0, 0, 0, 1]}}' \
  "$(cat "$dir/scene3.json")" >"$dir/far_goal.json"
printf 'garbage' >"$dir/bad.pvw"
expect_error "cannot open task file $dir/none.json" run --task "$dir/none.json"
expect_error "task: scene" run --task "$dir/bad_task.json"
expect_error "goal.quaternion_xyzw must have unit norm" run --task "$dir/bad_quat.json"
expect_error "goal: the object at the goal penetrates the shelf or leaves it" run --task "$dir/far_goal.json"
expect_error "unknown planner mode 'fast'" run --seed 3 --mode fast
expect_error "model $dir/bad.pvw" run --seed 3 --model "$dir/bad.pvw"
expect_error "mode est-primitive uses no model" run --seed 3 --mode est-primitive --model "$dir/bad.pvw"
expect_error "planner: budget must be positive" run --seed 3 --budget 0 --out "$dir/run_bad.mcap"

# Recovering the cut file works and the result validates.
if "$pivot" log recover "$dir/cut.mcap" "$dir/recovered.mcap" >/dev/null && "$pivot" log validate "$dir/recovered.mcap" >/dev/null; then
  passes=$((passes + 1))
else
  echo "FAIL: recover of a cut demo log"
  fails=$((fails + 1))
fi
echo "cli: $passes passed, $fails failed"
exit $((fails > 0))
