#!/usr/bin/env bash
# usage: build_generated.sh <work dir> <prefmarl build dir> <c++ compiler> <prefmarl cli>
# Writes one plugin of each kind with `prefmarl new-plugin`, builds the three in one configure (a
# superproject that adds each folder, as it stands), runs their own tests and `check-plugin` on each.
set -euo pipefail
work=$1 prefmarl_build=$2 cxx=$3 cli=$4
rm -rf "$work"
mkdir -p "$work"
declare -A kinds=([kit_rule]=evaluator [kit_model]=reward_model [kit_env]=environment)
{
  echo "cmake_minimum_required(VERSION 3.25)"
  echo "project(generated_plugins LANGUAGES CXX)"
  echo "enable_testing()"
} >"$work/CMakeLists.txt"
for name in kit_rule kit_model kit_env; do
  "$cli" new-plugin "${kinds[$name]}" "$name" --out "$work/$name" >/dev/null
  echo "add_subdirectory($name)" >>"$work/CMakeLists.txt"
done
cmake -S "$work" -B "$work/build" -DCMAKE_CXX_COMPILER="$cxx" -Dprefmarl_DIR="$prefmarl_build" >/dev/null
cmake --build "$work/build" -j 2 >/dev/null
ctest --test-dir "$work/build" --output-on-failure
for name in kit_rule kit_model kit_env; do
  "$cli" check-plugin "$work/build/plugins/prefmarl_$name.so"
done
