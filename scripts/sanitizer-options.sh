# The sanitizers' settings for scripts/sanitize.sh and scripts/fuzz.sh (sourced): every report
# stops the process with a stack trace; leaks are reported (LeakSanitizer works in this
# environment), except those of third-party libraries listed in tests/lsan-suppressions.txt.
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export ASAN_OPTIONS=detect_leaks=1:halt_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS="suppressions=$root/tests/lsan-suppressions.txt"
