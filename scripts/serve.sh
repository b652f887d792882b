#!/bin/sh
# The main job from a fresh checkout: installs the dependencies, builds slv-server in Release
# (build/) and serves the shipped model, models/default, on port 8080 of this machine.
#
#   scripts/serve.sh                   http://127.0.0.1:8080
#   SLV_HOST=0.0.0.0 scripts/serve.sh  on every interface
#   SLV_PORT=9000 scripts/serve.sh     another port (every flag has its variable:
#                                      build/server/slv-server --help)
#
# Further arguments go to slv-server as flags; SIGINT or SIGTERM drains and stops it.
set -eu
cd "$(dirname "$0")/.."

scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$(nproc)" --target slv-server
# The server's own defaults are models/default and port 8080; the variables override them.
exec build/server/slv-server "$@"
