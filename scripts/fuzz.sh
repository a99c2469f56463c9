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
# FUZZ_TARGETS (names, space-separated) picks the targets; by default every one.
read -r -a targets <<< "${FUZZ_TARGETS:-label_records config bt_pairs episode_file label_server}"

# Whether the stack trace in log $1 starts in libhdf5: of its frames in libhdf5 or in the
# project's sources, the first is libhdf5's (frames of libc and of the sanitizers' runtime, above
# it, say nothing of who is at fault).
starts_in_libhdf5() {
  grep -E '^ +#[0-9]+ ' "$1" | grep -E 'libhdf5|/(framework|plugins|apps|tests)/' | head -1 | grep -q 'libhdf5'
}

# episode_file: Debian's libhdf5 (1.10.8) crashes (a SEGV, an overlapping memcpy or an allocation
# of gigabytes, in H5HG_read, in its variable-length conversions or while iterating attribute
# messages), runs out of memory or loops without end on some corrupted files (docs/testing.md). So
# its inputs run in child processes that may crash, run out of memory or hang; afterwards each
# input that did is run again and must have stopped inside libhdf5 (a hang is stopped with SIGABRT
# after 20 s, which the sanitizer answers with the stack where it was; an allocation past
# -rss_limit_mb is reported with the stack that made it). One that stopped in the project's code
# fails the run like any other finding.
triage_episode_file() {
  local work=$1 failed=0 input log
  for input in "$work"/crash-* "$work"/timeout-* "$work"/oom-*; do
    # An earlier run's triage logs lie beside the inputs: never judge a log as an input.
    [[ -e "$input" && "$input" != *.log ]] || continue
    log="$input.log"
    ASAN_OPTIONS="$ASAN_OPTIONS:handle_abort=1:detect_leaks=0" timeout -s ABRT 20 \
      "$build_dir/bin/fuzz_episode_file" "$input" > "$log" 2>&1 || true
    if starts_in_libhdf5 "$log"; then
      echo "fuzz: episode_file: $(basename "$input") stops inside libhdf5 (known, docs/testing.md)"
    else
      tail -40 "$log"
      echo "fuzz: episode_file: $(basename "$input") does not stop inside libhdf5 (log $log)" >&2
      failed=1
    fi
  done
  return $failed
}

for target in "${targets[@]}"; do
  work="$build_dir/fuzz/$target"
  mkdir -p "$work/corpus"
  echo "fuzz: $target for $seconds s"
  mode=()
  [ "$target" = episode_file ] && mode=(-fork=1 -ignore_timeouts=1 -ignore_crashes=1 -ignore_ooms=1)
  # -timeout: one input may take 10 s (a slow one is a finding too); -rss_limit_mb: an input that
  # makes a reader allocate gigabytes is one; -print_final_stats: the exec count for the log.
  status=0
  "$build_dir/bin/fuzz_$target" "$work/corpus" "tests/fuzz/corpus/$target" -max_total_time="$seconds" \
    -timeout=10 -rss_limit_mb=2048 -artifact_prefix="$work/" -print_final_stats=1 -close_fd_mask=1 "${mode[@]}" \
    > "$work/log.txt" 2>&1 || status=$?
  if [ "$target" = episode_file ]; then
    # Fork mode exits non-zero when a child crashed, ran out of memory or hung; the triage judges
    # those inputs. An input that leaked is a finding as in every other target.
    status=0
    compgen -G "$work/leak-*" > /dev/null && status=1
    triage_episode_file "$work" || status=1
  fi
  if [ "$status" != 0 ]; then
    tail -60 "$work/log.txt"
    echo "fuzz: $target failed; the input is in $work/ (full log $work/log.txt)" >&2
    exit 1
  fi
  grep -E '^(#[0-9]+ +DONE|stat::number_of_executed_units|stat::peak_rss_mb)|INFO: fuzzed for' "$work/log.txt" || true
done
