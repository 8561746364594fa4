#!/usr/bin/env bash
# The regression inputs (../shared/regressions) through the pivot command as a user runs it: each
# run ends within its time limit, under 1 GiB resident, with exit status 0 and nothing on stderr
# or non-zero and exactly one line on stderr that says what was wrong.
# Usage: cli_regressions.sh PIVOT_BINARY SHARED_DIR SCRATCH_DIR
set -u
pivot="$1"
reg="$2/regressions"
dir="$3"
mkdir -p "$dir"
if [[ ! -d "$reg/mcap" ]]; then
  echo "cli_regressions: skipped: no regression inputs at $reg (a user's clone)"
  exit 0
fi
fails=0
passes=0
limit_kb=$((1024 * 1024))

# run SECONDS WANT args...: WANT "ok" (exit 0, stderr empty) or a phrase the one error line holds.
run() {
  local seconds="$1" want="$2"
  shift 2
  local err rc lines rss
  err="$(/usr/bin/time -f 'rss_kb=%M' -o "$dir/time.txt" timeout "$seconds" "$pivot" "$@" 2>&1 >/dev/null)"
  rc=$?
  rss="$(grep -o 'rss_kb=[0-9]*' "$dir/time.txt" | grep -o '[0-9]*' || echo 0)"
  lines="$(printf '%s' "$err" | grep -c '')"
  local ok=0
  if [[ $want == ok ]]; then
    [[ $rc -eq 0 && $lines -eq 0 ]] && ok=1
  else
    [[ $rc -ne 0 && $rc -ne 124 && $lines -eq 1 && "$err" == *"$want"* ]] && ok=1
  fi
  if [[ $ok -eq 1 && $rss -lt $limit_kb ]]; then
    passes=$((passes + 1))
  else
    echo "FAIL: pivot $* -> rc=$rc, ${rss} kB, $lines lines: $err (wanted: $want)"
    fails=$((fails + 1))
  fi
}

# MCAP: every file through info, validate, cat and recover. Each says something on one line or
# succeeds; validate's verdict is in tests/logs/test_mcap_regressions.cpp.
for f in "$reg"/mcap/*.mcap "$reg"/mcap-manual/*.mcap; do
  for cmd in info validate; do
    if err="$(timeout 60 "$pivot" log "$cmd" "$f" 2>&1 >/dev/null)"; then run 60 ok log "$cmd" "$f"
    else run 60 "${err#pivot: error: }" log "$cmd" "$f"; fi
  done
  if timeout 60 "$pivot" log cat "$f" >/dev/null 2>"$dir/cat.err"; then run 60 ok log cat "$f"
  else run 60 "$(head -c 60 "$dir/cat.err" | sed 's/^pivot: error: //')" log cat "$f"; fi
  run 60 ok log recover "$f" "$dir/recovered.mcap"
done
run 10 "libprotobuf: String field" log cat "$reg/mcap-manual/cat_invalid_utf8_message.mcap"
run 10 "chunk CRC mismatch in chunk at byte 30" log validate "$reg/mcap-manual/push3_none_chunkcrc_bad.mcap"
run 10 "absurd uncompressed_size 1073741824 in chunk at byte 63" log cat "$reg/mcap-manual/bomb_zstd_1chunk.mcap"

# A log time past the last one prints nothing; a negative one is refused.
"$pivot" sim scene --seed 2 --out "$dir/s2.mcap" --save-scene "$dir/s2.json" >/dev/null
if [[ -z "$("$pivot" log cat "$dir/s2.mcap" --start 1e30)" ]]; then passes=$((passes + 1))
else echo "FAIL: log cat --start 1e30 printed messages"; fails=$((fails + 1)); fi
run 10 "--start must be a finite, non-negative number of seconds" log cat "$dir/s2.mcap" --start -1
# perceive writes /run/info like every other command.
"$pivot" perceive "$dir/s2.mcap" --out "$dir/p2.mcap" >/dev/null
if "$pivot" log cat "$dir/p2.mcap" --topic /run/info | grep -q '"command":"perceive'; then passes=$((passes + 1))
else echo "FAIL: perceive wrote no /run/info"; fails=$((fails + 1)); fi

# Clouds.
run 10 "element 'junk' declares 4611686018427387904 entries but no properties" perceive "$reg/clouds/hang-case_595.ply" --out "$dir/c.mcap"
run 10 "element 'junk' declares 9223372036854775807 entries but no properties" perceive "$reg/clouds/ply_noprop_huge.ply" --out "$dir/c.mcap"
run 10 "WIDTH 4611686018427387904 is larger than 2147483647" perceive "$reg/clouds/pcd_need_overflow.pcd" --out "$dir/c.mcap"
run 10 "WIDTH 4611686018427387904 is larger than 2147483647" perceive "$reg/clouds/pcd_wh_overflow.pcd" --out "$dir/c.mcap"
run 10 "FIELDS make a point of more than 1048576 bytes" perceive "$reg/clouds/pcd_offset_int_overflow.pcd" --out "$dir/c.mcap"
run 10 "the header has neither WIDTH nor POINTS before DATA" perceive "$reg/clouds/pcd_no_width_no_points.pcd" --out "$dir/c.mcap"
run 10 "the header has neither WIDTH nor POINTS before DATA" perceive "$reg/clouds/unclear_error-case_309.pcd" --out "$dir/c.mcap"

# Scenes: render and sim scene stop at the bad number, count or size.
for cmd in render "sim scene --scene"; do
  # shellcheck disable=SC2086
  set -- $cmd
  out=(--out "$dir/r")
  [[ $1 == sim ]] && out=(--out "$dir/r.mcap")
  run 20 "cameras[0].cx is 1e+300, outside [-320, 640]" "$@" "$reg/scene-files/cx_huge.json" "${out[@]}"
  run 20 "cameras[0].fx is 1e-300, outside [1, 1e+06]" "$@" "$reg/scene-files/fx_tiny.json" "${out[@]}"
  run 20 "cameras[0].width is 16384, not a whole number of pixels from 1 to 4096" "$@" "$reg/scene-files/cam_16384.json" "${out[@]}"
  run 20 "scene.cameras has 500 cameras; a scene holds at most 16" "$@" "$reg/scene-files/cams_500.json" "${out[@]}"
  run 20 "scene.objects has 3000 objects; a scene holds at most 64" "$@" "$reg/scene-files/objs_3000_apart.json" "${out[@]}"
  run 20 "cameras[1].cy is -1e+300, outside [-240, 480]" "$@" "$reg/scene/embree-abort-case_35/scene.json" "${out[@]}"
  run 20 "objects[0].scale[0] is 9.22337e+18, more than the 100 a scene allows" "$@" "$reg/scene/urdf-cycle-hang-case_74/scene.json" "${out[@]}"
  run 20 "the joints form a cycle (through joint" "$@" "$reg/urdf/scene_cycle.json" "${out[@]}"
  run 20 "XML nests more than 256 elements deep at line" "$@" "$reg/urdf/scene_deep_xml.json" "${out[@]}"
done
run 20 "objs_3000_apart.json: scene.objects has 3000 objects" sim push --scene "$reg/scene-files/objs_3000_apart.json" --out "$dir/p.mcap"

echo "cli_regressions: $passes passed, $fails failed"
[[ $fails -eq 0 ]]
