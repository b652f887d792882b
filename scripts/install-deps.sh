#!/bin/sh
# Installs every Debian bookworm package the project builds, tests and runs with.
# This is the only place package names live: the README, .ci/run and the
# Dockerfile all call this script. It is idempotent and non-interactive.
#
#   scripts/install-deps.sh            build + test + run dependencies
#   scripts/install-deps.sh --runtime  only the shared libraries a built binary needs
set -eu

build_packages="
  build-essential g++ cmake ninja-build pkg-config git ca-certificates
  clang libclang-rt-14-dev
  libeigen3-dev
  nlohmann-json3-dev
  libcpp-httplib-dev
  libcli11-dev
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev
  libmujoco-dev
  libegl-dev libegl-mesa0 libgl1-mesa-dri
  libgtest-dev libgmock-dev libbenchmark-dev
  libyaml-cpp-dev curl jq wrk
  python3 python3-matplotlib python3-numpy python3-pil
"

runtime_packages="
  libcpp-httplib0.11 libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406 libgomp1
  libmujoco2.2.2 libegl1 libegl-mesa0 libgl1-mesa-dri ca-certificates
"

packages=$build_packages
if [ "${1:-}" = "--runtime" ]; then
  packages=$runtime_packages
fi

missing=""
for p in $packages; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing="$missing $p"
  fi
done

if [ -z "$missing" ]; then
  echo "install-deps: all packages present"
  exit 0
fi

echo "install-deps: installing$missing"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
# shellcheck disable=SC2086
$SUDO apt-get install -y -q --no-install-recommends $missing
