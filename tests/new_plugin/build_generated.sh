#!/usr/bin/env bash
# usage: build_generated.sh <work dir> <c++ compiler> <prefmarl cli>
# Writes one plugin of each kind with `prefmarl new-plugin`, builds the four in one configure (a
# superproject that adds each folder, as it stands) with the -Dprefmarl_DIR=... that new-plugin
# printed, runs their own tests and `check-plugin` on each.
set -euo pipefail
work=$1 cxx=$2 cli=$3
rm -rf "$work"
mkdir -p "$work"
declare -A kinds=([kit_rule]=evaluator [kit_model]=reward_model [kit_env]=environment [kit_selector]=query_selector [kit_teacher]=teacher)
{
  echo "cmake_minimum_required(VERSION 3.25)"
  echo "project(generated_plugins LANGUAGES CXX)"
  echo "enable_testing()"
} >"$work/CMakeLists.txt"
for name in kit_rule kit_model kit_env kit_selector kit_teacher; do
  printed=$("$cli" new-plugin "${kinds[$name]}" "$name" --out "$work/$name")
  echo "add_subdirectory($name)" >>"$work/CMakeLists.txt"
done
package_option=$(grep -o -- '-Dprefmarl_DIR=[^ ]*' <<<"$printed")
cmake -S "$work" -B "$work/build" -DCMAKE_CXX_COMPILER="$cxx" "$package_option" >/dev/null
cmake --build "$work/build" -j 2 >/dev/null
ctest --test-dir "$work/build" --output-on-failure
for name in kit_rule kit_model kit_env kit_selector kit_teacher; do
  "$cli" check-plugin "$work/build/plugins/prefmarl_$name.so"
done
