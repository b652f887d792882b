#!/bin/sh
# Installs every Debian bookworm package the project builds, tests, trains and runs with.
# This is the only place package names live: the README, .ci/run and the
# Dockerfile all call this script. It is idempotent and non-interactive.
#
#   scripts/install-deps.sh              build + test + run dependencies
#   scripts/install-deps.sh --compile    only what building slv-server and slv-sim needs (the
#                                        container image's build stage)
#   scripts/install-deps.sh --runtime    only the shared libraries a built slv-server needs
#   scripts/install-deps.sh --runtime-sim  those and the ones slv-sim needs besides
#   scripts/install-deps.sh --container  the tools docker/prove.sh builds and runs the image with
set -eu

compile_packages="
  build-essential g++ cmake ninja-build pkg-config ca-certificates
  libeigen3-dev
  nlohmann-json3-dev
  libcpp-httplib-dev
  libcli11-dev
  libopencv-core-dev libopencv-imgproc-dev libpng-dev libjpeg62-turbo-dev
  libmujoco-dev
  libegl-dev libegl-mesa0 libgl1-mesa-dri
"

build_packages="$compile_packages
  git clang libclang-rt-14-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libyaml-cpp-dev curl jq wrk
  python3 python3-matplotlib python3-numpy python3-pil
  wordnet-base
"

runtime_packages="
  libcpp-httplib0.11 libopencv-core406 libopencv-imgproc406 libpng16-16 libjpeg62-turbo libgomp1
  ca-certificates
"

# slv-sim also simulates and renders (headless EGL through Mesa).
sim_runtime_packages="$runtime_packages
  libmujoco2.2.2 libegl1 libegl-mesa0 libgl1-mesa-dri
"

container_packages="
  podman buildah debootstrap debian-archive-keyring curl jq
"

case "${1:-}" in
  "") packages=$build_packages ;;
  --compile) packages=$compile_packages ;;
  --runtime) packages=$runtime_packages ;;
  --runtime-sim) packages=$sim_runtime_packages ;;
  --container) packages=$container_packages ;;
  *)
    echo "install-deps: unknown option $1 (--compile, --runtime, --runtime-sim or --container)" >&2
    exit 2
    ;;
esac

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
