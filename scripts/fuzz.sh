#!/usr/bin/env bash
# Runs every fuzz target of tests/fuzz for FUZZ_SECONDS (default 60) each, starting from its
# committed corpus (docs/testing.md), in the sanitizer build of scripts/sanitize.sh. Inputs found
# on the way go to <build>/fuzz/<target>/, never into the committed corpus; an input that makes a
# target fail is written there as crash-*, leak-*, timeout-* or oom-*, and the script exits 1.
# ASAN_BUILD_DIR (default build-asan) as for scripts/sanitize.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${ASAN_BUILD_DIR:-build-asan}
seconds=${FUZZ_SECONDS:-60}
if [ ! -f "$build_dir/build.ninja" ]; then
  echo "fuzz: no sanitizer build in $build_dir; run scripts/sanitize.sh first" >&2
  exit 1
fi
cmake --build "$build_dir" --target prefmarl_fuzzers
source scripts/sanitizer-options.sh
# FUZZ_TARGETS (names, space-separated) picks the targets. episode_file is left out by default:
# Debian's libhdf5 (1.10.8) crashes (SEGV in H5HG_read) or loops without end on some corrupted
# global heaps, inside H5Aread of a variable-length string attribute on opening the file, and the
# fuzzer finds such a file within a minute; its corpus still runs in the suite
# (fuzz.episode_file.corpus). Run it by hand with FUZZ_TARGETS=episode_file.
read -r -a targets <<< "${FUZZ_TARGETS:-label_records config bt_pairs label_server}"
for target in "${targets[@]}"; do
  work="$build_dir/fuzz/$target"
  mkdir -p "$work/corpus"
  echo "fuzz: $target for $seconds s"
  mode=()
  if [ "$target" = episode_file ]; then
    # Each input in a child process, so libhdf5's hangs (above) are kept as timeout-* in $work/
    # without stopping the run; crashes, sanitizer reports and out-of-memory inputs still stop it.
    mode=(-fork=1 -ignore_timeouts=1 -ignore_ooms=0 -ignore_crashes=0)
  fi
  # -timeout: one input may take 10 s (a slow one is a finding too); -rss_limit_mb: an input that
  # makes a reader allocate gigabytes is one; -print_final_stats: the exec count for the log.
  "$build_dir/bin/fuzz_$target" "$work/corpus" "tests/fuzz/corpus/$target" -max_total_time="$seconds" \
    -timeout=10 -rss_limit_mb=2048 -artifact_prefix="$work/" -print_final_stats=1 -close_fd_mask=1 "${mode[@]}" \
    > "$work/log.txt" 2>&1 || {
    tail -60 "$work/log.txt"
    echo "fuzz: $target failed; the input is in $work/ (full log $work/log.txt)" >&2
    exit 1
  }
  grep -E '^(#[0-9]+ +DONE|stat::number_of_executed_units|stat::peak_rss_mb)|INFO: fuzzed for' "$work/log.txt" || true
done
