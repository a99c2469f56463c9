#!/usr/bin/env bash
# Builds the suite with AddressSanitizer and UndefinedBehaviorSanitizer in a second build folder,
# with clang, and runs it (docs/testing.md); the fuzz targets (tests/fuzz) are built in it too, as
# libFuzzer programs, for scripts/fuzz.sh. scripts/test.sh calls both after the plain suite.
# ASAN_BUILD_DIR (default build-asan) and JOBS (default: number of cores) can be set.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${ASAN_BUILD_DIR:-build-asan}
jobs=${JOBS:-$(nproc)}
# -O2: with the sanitizers clang compiles a framework unity source at -O1 hardly faster (19 s of
# CPU against 20 s), and the suite runs faster; -g1 (line tables) is all the reports' stack traces
# need.
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" -DPREFMARL_SANITIZERS=address,undefined \
  -DPREFMARL_BUILD_FUZZERS=ON -DPREFMARL_BUILD_TESTS=ON -DPREFMARL_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build_dir" -j "$jobs"

source scripts/sanitizer-options.sh
# --timeout 1200: the sanitizers make the numerical tests a few times slower than in build/.
# new_plugin_output_builds_and_passes_check_plugin is left out: the project `prefmarl new-plugin`
# writes links its own test program against this build's libraries without the sanitizers'
# runtime, which they need ("undefined reference to __asan_version_mismatch_check_v8").
ctest --test-dir "$build_dir" -j "$jobs" --output-on-failure --timeout 1200 \
  -E '^Mpi|^new_plugin_output_builds_and_passes_check_plugin$'
# Open MPI's components leave blocks that LeakSanitizer reports after MPI_Finalize has unloaded
# them (every frame in "<unknown module>", so no suppression can name them): the MPI tests run with
# leak detection off and every other check on.
ASAN_OPTIONS=$ASAN_OPTIONS:detect_leaks=0 ctest --test-dir "$build_dir" -j "$jobs" --output-on-failure --timeout 1200 -R '^Mpi'
