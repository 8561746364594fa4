#!/usr/bin/env bash
# `pivot run --server` (pivot-run, the DDS client as the planner's scorer) against `pivot serve`
# plays the task exactly as the in-process model does (the same plans, skills and outcome); without
# a server it fails within its wait with one line naming the domain. The server is started without a
# model, so it serves the shipped one: MODEL.pvw (the shipped file) plays the in-process side.
# Usage: cli_run_server.sh PIVOT MODEL.pvw DOMAIN SCRATCH
set -euo pipefail
pivot="$1" model="$2" domain="$3" dir="$4"
mkdir -p "$dir"
"$pivot" serve --domain "$domain" --transport loopback --workers 1 >/dev/null 2>&1 &
server=$!
trap 'kill -9 $server 2>/dev/null || true' EXIT
strip() { grep -E '^(round|  skill|task )'; }
remote="$("$pivot" run --seed 2 --max-skills 2 --server --domain "$domain" --transport loopback \
  --server-wait 20 --out "$dir/served.mcap" | strip)"
local="$("$pivot" run --seed 2 --max-skills 2 --model "$model" --out "$dir/local.mcap" | strip)"
kill -INT $server
wait $server
trap - EXIT
[[ -n "$remote" && "$remote" == "$local" ]] || { echo "served and in-process runs differ:"; echo "$remote"; echo "$local"; exit 1; }
"$pivot" log validate "$dir/served.mcap" >/dev/null
err="$("$pivot" run --seed 2 --server --domain "$domain" --transport loopback --server-wait 1 --out "$dir/none.mcap" 2>&1 || true)"
[[ "$err" == "pivot: error: run: server: no precondition server matched on domain $domain within 1 s" ]] ||
  { echo "bad error: $err"; exit 1; }
[[ ! -e "$dir/none.mcap" ]] || { echo "a log was left without a server"; exit 1; }
echo cli_run_server_ok
