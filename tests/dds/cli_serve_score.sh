#!/usr/bin/env bash
# `pivot-dds serve` + `pivot-dds score server` print the same probabilities as `pivot-dds score
# MODEL.pvw` (the in-process engine) for the same seeded random scene; SIGINT stops the server with
# exit 0; bad flags are one-line errors. Usage: cli_serve_score.sh PIVOT_DDS MODEL.pvw DOMAIN
set -euo pipefail
bin="$1" model="$2" domain="$3"
"$bin" serve "$model" --domain "$domain" --transport loopback --workers 1 >/dev/null 2>&1 &
server=$!
trap 'kill -9 $server 2>/dev/null || true' EXIT
remote="$("$bin" score server --domain "$domain" --transport loopback --params 5 --seed 9 --wait 20 | tail -n +2)"
local="$("$bin" score "$model" --params 5 --seed 9 | tail -n +2)"
kill -INT $server
wait $server
trap - EXIT
[[ "$(echo "$remote" | wc -l)" == 5 ]] || { echo "expected 5 probabilities, got: $remote"; exit 1; }
[[ "$remote" == "$local" ]] || { echo "server and in-process differ:"; echo "$remote"; echo "$local"; exit 1; }
err="$("$bin" score server --transport tcp 2>&1 || true)"
[[ "$err" == "pivot-dds: error: unknown transport 'tcp' (valid: udp, shm, loopback)" ]] || { echo "bad error: $err"; exit 1; }
echo cli_serve_score_ok
