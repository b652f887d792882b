#!/bin/sh
# The project's test command: installs the dependencies, builds everything in
# Release (build/) and runs all tests, then builds the tests again with
# AddressSanitizer + UndefinedBehaviorSanitizer (build-asan/) and runs them
# all but the learning proof (label "learning": minutes under the sanitizers).
#   scripts/check.sh             both passes
#   scripts/check.sh --fast      the Release pass only
#   scripts/check.sh --learning  the Release build, then only the learning proof
set -eu
cd "$(dirname "$0")/.."
jobs=$(nproc)

scripts/install-deps.sh

echo "== Release build and tests"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$jobs"
if [ "${1:-}" = "--learning" ]; then
  exec ctest --test-dir build --output-on-failure -L learning
fi
ctest --test-dir build --output-on-failure -j "$jobs"

if [ "${1:-}" = "--fast" ]; then exit 0; fi

echo "== ASan + UBSan build and tests"
# -O1 with line tables only: half the compile time of -O2 -g (57.9 s against 29.5 s for
# tests/bundle/test_bundle.cpp), and the sanitizers' reports still name file and line.
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DSLV_SANITIZE=ON -DSLV_BENCH=OFF
cmake --build build-asan -j "$jobs"
ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build-asan --output-on-failure -j "$jobs" -LE learning
