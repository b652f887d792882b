#!/bin/sh
# Stateless steps per second under wrk (Debian's HTTP load generator) against a running server:
# one error regression gives a state blob, then every request of every connection is the first
# step of that episode (POST /v1/step), so all connections do the same, independent work.
#
#   bench/wrk_step.sh [URL] [CONNECTIONS] [SECONDS]     defaults: http://127.0.0.1:8080 32 10
#
# Each keep-alive connection holds a server thread: start the server with more --http-threads
# than CONNECTIONS, e.g. with the random default-size model of bench_server:
#   build/bench/bench_server --save-model /tmp/bench-model
#   build/server/slv-server --model /tmp/bench-model --http-threads 34 --queue 64 &
# (with the default --queue of 16, 32 connections get 503 overloaded for part of their requests)
set -eu
url=${1:-http://127.0.0.1:8080}
connections=${2:-32}
seconds=${3:-10}
frame=$(dirname "$0")/../docs/images/scene_front_64.png
joints='[0, -0.785, 0, -2.356, 0, 1.571, 0.785, 0.04]'
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

state=$(curl -sf -F instruction='Lift the red cube' -F image=@"$frame" -F joints="$joints" \
  "$url/v1/regress" | jq -r .state)
jq -cn --arg state "$state" --arg image "$(base64 -w0 "$frame")" --argjson joints "$joints" \
  '{state: $state, image: $image, joints: $joints}' > "$work/body.json"
# wrk's Lua script: the same POST on every request.
cat > "$work/step.lua" <<LUA
wrk.method = "POST"
wrk.headers["Content-Type"] = "application/json"
local f = io.open("$work/body.json", "rb")
wrk.body = f:read("*a")
f:close()
LUA
wrk -t 2 -c "$connections" -d "${seconds}s" --latency -s "$work/step.lua" "$url/v1/step"
