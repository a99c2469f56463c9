#!/usr/bin/env bash
# Builds prefmarl with its tests and runs the whole suite (the README's test command; .ci/run
# calls it), then the suite again built with AddressSanitizer and UndefinedBehaviorSanitizer
# (scripts/sanitize.sh) and every fuzz target for a bounded time (scripts/fuzz.sh); see
# docs/testing.md. Installs missing Debian packages first. BUILD_DIR (default build) and JOBS
# (default: number of cores) can be set in the environment; SANITIZE=0 skips the sanitizer build
# and the fuzzers, for a quick local run.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
build_dir=${BUILD_DIR:-build}
jobs=${JOBS:-$(nproc)}
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DPREFMARL_BUILD_TESTS=ON \
  -DPREFMARL_BUILD_BENCHMARKS=ON >/dev/null
cmake --build "$build_dir" -j "$jobs"
ctest --test-dir "$build_dir" -j "$jobs" --output-on-failure --timeout 600
if [ "${SANITIZE:-1}" != 0 ]; then
  bash scripts/sanitize.sh
  bash scripts/fuzz.sh
fi
